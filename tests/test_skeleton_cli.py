"""signretarget info / convert on third-party skeletons: what was found, mapping files, errors."""

import json

import numpy as np
import pytest

from core.formats.bvh import reader as B
from core.model.characters import get_character
from core.cli import main
from skeleton_generator import SPECS, build

SPEC = {s.name: s for s in SPECS}


@pytest.fixture(scope="module")
def files(lib, tmp_path_factory):
    folder = tmp_path_factory.mktemp("rigs")
    clip = lib.load("NOSE")
    dof = clip.dof[10:20]
    out = {}
    for name in ("unreal", "cmu", "rigify"):
        bvh, _, _ = build(SPEC[name], get_character("Joe"), dof)
        out[name] = folder / f"{name}.bvh"
        B.write_bvh(out[name], bvh, digits=10)
    return out


def _info(capsys, *argv):
    assert main(["info", *map(str, argv)]) == 0
    return json.loads(capsys.readouterr().out)


def test_info_says_convention_axes_units_rest_pose_and_pairs(files, capsys):
    d = _info(capsys, files["unreal"])
    assert d["skeleton"] == "unreal" and d["units"] == "cm"
    assert d["axes"] == {"up": "+Z", "forward": "+Y", "exact": True}
    # the generator's Unreal rest: abducted 45 deg and raised 15 deg forward, elbows bent 10
    assert d["rest_pose"]["summary"] == "A-pose, palms in-down"
    left = d["rest_pose"]["left"]
    assert 40 < left["below_horizontal_deg"] < 45 and 5 < left["forward_deg"] < 15
    assert left["elbow_bend_deg"] == pytest.approx(10.0, abs=0.1)
    assert set(left["finger_curl_deg"]) == {"thumb", "index", "middle", "ring", "pinky"}
    assert 1.6 < d["height_m"] < 1.9
    assert d["mapped"]["l_shoulder"] == {"joint": "upperarm_l", "found_by": "names"}
    assert "composes into the next one, l_shoulder" in d["theirs_unused"]["clavicle_l"]
    assert d["theirs_unused"]["thigh_l"].startswith("legs: not used")
    assert "left fingertips" in d["sensitive_points"]


def test_info_names_what_is_missing(files, capsys):
    d = _info(capsys, files["cmu"])
    assert d["skeleton"] == "cmu"
    assert "no chain with five branches below the left arm: fingers are left at rest" in d["notes"]
    assert d["ours_unmapped"]["l_index1"] == "the file has no such joint: stays at rest"
    assert d["sensitive_points"]["left hand"].startswith("template")


def test_write_mapping_edit_and_read_back(files, capsys, tmp_path):
    m = tmp_path / "m.json"
    d = _info(capsys, files["rigify"], "--write-mapping", m)
    assert d["mapping_written"] == str(m)
    doc = json.loads(m.read_text())
    assert doc["convention"] == "rigify" and doc["joints"]["l_wrist"] == "DEF-hand.L"
    doc["joints"]["l_thumb1"] = None
    doc["joints"]["vl1"] = "DEF-spine.003"
    m.write_text(json.dumps(doc))
    d = _info(capsys, files["rigify"], "--mapping", m)
    assert "l_thumb1" not in d["mapped"]
    assert d["mapped"]["vl1"] == {"joint": "DEF-spine.003", "found_by": "mapping file"}
    out = tmp_path / "x.sgclip"
    assert main(["convert", str(files["rigify"]), str(out), "--mapping", str(m)]) == 0
    capsys.readouterr()


def test_a_mapping_file_with_an_unknown_joint_is_a_one_line_error(files, capsys, tmp_path):
    m = tmp_path / "bad.json"
    m.write_text('{"joints": {"l_elbw": "lowerarm_l"}}')
    assert main(["info", str(files["unreal"]), "--mapping", str(m)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "unknown joint 'l_elbw'" in err
    assert main(["convert", str(files["unreal"]), str(tmp_path / "o.sgclip"), "--mapping", str(m)]) == 2
    assert not (tmp_path / "o.sgclip").exists()


def test_a_skeleton_without_a_head_says_so(files, capsys, tmp_path):
    b = B.read_bvh(files["unreal"])
    for i, j in enumerate(b.joints):      # hide the names: the tree decides, and it has no head
        j.name = f"n{i}"
    heads = [i for i, n in enumerate(B.read_bvh(files["unreal"]).names) if n in ("neck_01", "head")]
    keep = [i for i in range(len(b.joints)) if i not in heads]
    remap = {o: n for n, o in enumerate(keep)}
    cols = np.concatenate([np.arange(c, c + len(b.joints[o].channels))
                           for o, c in enumerate(b.columns()) if o in remap])
    joints = [B.BvhJoint(b.joints[o].name, remap.get(b.joints[o].parent, -1), b.joints[o].offset,
                         b.joints[o].channels, b.joints[o].end_site) for o in keep]
    p = tmp_path / "headless.bvh"
    B.write_bvh(p, B.Bvh(joints=joints, frames=b.frames[:, cols], frame_time=b.frame_time))
    assert main(["convert", str(p), str(tmp_path / "h.sgclip")]) == 2
    err = capsys.readouterr().err
    assert "no head joint found" in err and "skullbase" in err


def test_a_mapping_file_next_to_the_rig_applies_everywhere(files, capsys, tmp_path):
    """NAME.mapping.json beside NAME.bvh: info, import, retarget onto it and writing on it."""
    import shutil
    rig = tmp_path / "avatar.bvh"
    shutil.copy(files["unreal"], rig)
    m = tmp_path / "m.json"
    _info(capsys, rig, "--write-mapping", m)
    doc = json.loads(m.read_text())
    doc["joints"]["vl1"] = "spine_03"
    (tmp_path / "avatar.mapping.json").write_text(json.dumps(doc))
    d = _info(capsys, rig)
    assert d["mapped"]["vl1"] == {"joint": "spine_03", "found_by": "mapping file"}
    assert "mapping file avatar.mapping.json next to the BVH applied" in d["notes"]
    src = tmp_path / "a.sgclip"
    from core.model.library import bundled_library
    bundled_library().load("EYE").save(src)
    out = tmp_path / "out.bvh"
    assert main(["retarget", str(src), "--target", str(rig), "-o", str(out)]) == 0
    capsys.readouterr()
    assert B.read_bvh(out).names == B.read_bvh(rig).names
