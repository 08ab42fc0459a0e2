"""Arms that end at the forearm, no wrist or hand joint (issue 22, Build 4; bvhTools'
test3.bvh): the wrist at the forearm's End Site, the hand following the forearm (wrist
DOF at rest), fingers at rest with the template's hand scaled by the stature, a note."""

from dataclasses import replace

import json

import numpy as np
import pytest

from conftest import real_data_dir
from core.formats.bvh import reader as B
from core.formats.bvh.convert import clip_from_bvh
from core.model.characters import get_character
from core.model.kinematics import forward
from core.model.root import apply_root
from core.model.skeleton import DOFS, JOINT_INDEX
from core.skeletons.model import MappingError, import_skeleton
from real_layouts import judge
from skeleton_generator import SPECS, build

SPEC = {s.name: s for s in SPECS}
NOTE = "no hand joints: the hands follow the forearms, fingers at rest"


def _dof(n=14):
    """Arms that swing and bend, wrists still (the file has no hand to turn)."""
    t = np.linspace(0.0, 1.0, n)
    dof = np.zeros((n, len(DOFS)))
    for i, d in enumerate(DOFS):
        if d.joint.endswith(("_shoulder", "_elbow")):
            dof[:, i] = np.radians(25.0) * np.sin(2 * np.pi * t + i)
    for s in "lr":
        dof[:, [i for i, d in enumerate(DOFS) if d.name == f"{s}_elbow_flexion"]] += np.radians(40.0)
    return dof


def _walk(n):
    root = np.zeros((n, 6))
    root[:, 2] = np.linspace(0.0, 0.3, n)
    root[:, 4] = np.radians(np.linspace(0.0, 30.0, n))
    return root


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """layout -> (path, character, original joint positions): the Blender (rigify) and
    Mixamo trees with the arms ending at the forearm, and the Mixamo one with
    meaningless names (the tree alone)."""
    folder = tmp_path_factory.mktemp("nohand")
    ch = get_character("Joe")
    dof = _dof()
    out = {}
    for key, spec in (("rigify", SPEC["rigify"]), ("mixamo", SPEC["mixamo"]),
                      ("bones", SPEC["mixamo"])):
        spec = replace(spec, hand=False, finger=None, metacarpal=None, tip=None, twist=None)
        bvh, Y, _ = build(spec, ch, dof, _walk(dof.shape[0]))
        if key == "bones":
            for i, j in enumerate(bvh.joints):
                j.name = f"bone{i:02d}"
        p = folder / f"{key}.bvh"
        B.write_bvh(p, bvh, digits=12)
        out[key] = (p, ch, Y)
    return out


@pytest.mark.parametrize("key", ["rigify", "mixamo", "bones"])
def test_an_arm_without_hand_joint_reads_with_the_note(files, key):
    p, ch, Y = files[key]
    b = B.read_bvh(p)
    assert not any("hand" in n.lower() for n in b.names if not n.startswith("bone"))
    clip, ich, rep = clip_from_bvh(p)
    assert any(NOTE in n for n in rep["notes"]), rep["notes"]
    sk = import_skeleton(B.read_bvh(p))
    for s in "lr":
        w = sk.mapping.joints[f"{s}_wrist"]
        assert w.endswith(" End Site") and w not in b.names
        assert sk.mapping.joints[f"{s}_elbow"] in b.names
    # the wrist is where the source's is, every frame (the End Site of its forearm)
    off = ich.offsets[0]
    Yi = apply_root(clip.root, forward(ich, clip.dof).positions, off) - off
    Yo = Y - Y[0, 0]
    for s in "lr":
        j = JOINT_INDEX[f"{s}_wrist"]
        assert np.linalg.norm(Yi[:, j] - Yo[:, j], axis=1).max() < 1e-4, key
    # the hand follows the forearm: no wrist DOF moves; the hand is the template's
    wrist = [i for i, d in enumerate(DOFS) if d.joint.endswith("_wrist")]
    assert np.abs(clip.dof[:, wrist]).max() < 1e-6
    stature = ich.measures["defining"]["stature"]
    assert ich.measures["defining"]["hand"] == pytest.approx(0.108 * stature, rel=1e-6)
    # judged like the other layouts (against bvhio's FK): upright, arms where the file's are
    got = judge(p, wide=False)
    assert abs(got["upright"] - got["source_upright"]) < 2.0, got
    assert max(m for m, _ in got["arms"].values()) < 1.0, got["arms"]


def test_info_says_so_and_its_mapping_file_reads_back(files, tmp_path):
    from core.cli.cmd_info import describe
    p = files["rigify"][0]
    out = tmp_path / "m.json"
    d0 = describe(p, write_mapping=str(out))
    assert any(NOTE in n for n in d0["notes"])
    assert "no hand joint" in d0["sensitive_points"]["left hand"]
    doc = json.loads(out.read_text())
    assert doc["joints"]["l_wrist"] == "DEF-forearm.L End Site" and "missing" not in doc
    d1 = describe(p, mapping=str(out))
    assert d1["skeleton"] == "mapping file"
    assert {r: v["joint"] for r, v in d1["mapped"].items()} == \
        {r: v["joint"] for r, v in d0["mapped"].items()}
    assert any(NOTE in n for n in d1["notes"])


def test_a_mapping_file_that_names_the_forearm_as_the_elbow_reads(files):
    """A mapping file that gives the forearm as the elbow and no wrist: the wrist is
    added at the forearm's End Site all the same."""
    p = files["bones"][0]
    sk0 = import_skeleton(B.read_bvh(p))
    given = {r: n for r, n in sk0.mapping.joints.items() if not r.endswith("_wrist")}
    sk = import_skeleton(B.read_bvh(p), mapping=given)
    assert sk.mapping.joints["l_wrist"] == sk0.mapping.joints["l_wrist"]
    assert any(NOTE in n for n in sk.mapping.notes)


def test_written_on_a_rig_without_hands_only_its_own_joints_come_out(files, tmp_path):
    from core.skeletons.rig import bvh_on_rig
    p = files["mixamo"][0]
    clip, ch, _ = clip_from_bvh(p)
    out, _ = bvh_on_rig(clip, ch, p)
    assert out.names == B.read_bvh(p).names
    B.write_bvh(tmp_path / "out.bvh", out)
    back, _, _ = clip_from_bvh(tmp_path / "out.bvh", character=ch)
    assert np.abs(forward(ch, back.dof).positions - forward(ch, clip.dof).positions).max() < 1e-6


def test_a_hand_s_end_site_is_no_forearm(files):
    """A last joint whose End Site is a hand's (0.45 of its bone, at the knuckles) is no
    forearm: no wrist is added (the arm chain is read as it is)."""
    b = B.read_bvh(files["bones"][0])
    sk0 = import_skeleton(B.read_bvh(files["bones"][0]))
    for s in "lr":
        j = b.joints[b.index(sk0.mapping.joints[f"{s}_elbow"])]
        j.end_site = j.end_site * (0.45 * np.linalg.norm(j.offset) / np.linalg.norm(j.end_site))
    try:
        sk = import_skeleton(b)
    except MappingError as e:
        assert "wrist" in str(e)
        return
    assert not any(n.endswith(" End Site") for n in sk.mapping.joints.values())
    assert not any(NOTE in n for n in sk.mapping.notes)


def _drop(bvh, name):
    """``bvh`` without joint ``name`` and everything below it (their channels too)."""
    gone = {bvh.index(name)}
    for i, j in enumerate(bvh.joints):
        if j.parent in gone:
            gone.add(i)
    keep = [i for i in range(len(bvh.joints)) if i not in gone]
    new = {o: n for n, o in enumerate(keep)}
    cols = bvh.columns()
    fc = [c for i in keep for c in range(cols[i], cols[i] + len(bvh.joints[i].channels))]
    joints = [replace(bvh.joints[i], parent=new.get(bvh.joints[i].parent, -1)) for i in keep]
    return B.Bvh(joints, bvh.frames[:, fc], bvh.frame_time)


def test_a_body_without_a_head_is_refused_and_its_template_reads_once_filled(tmp_path):
    """No neck or head at all (nothing above the joint the arms hang from): no joint
    carries a head's rotation, so the mapping refuses, naming the head (skullbase) and
    the template; the template, its head filled in, reads."""
    from core.cli import main
    spec = replace(SPEC["mixamo"], eyes=None)
    bvh, _, _ = build(spec, get_character("Joe"), _dof(6))
    p = tmp_path / "headless.bvh"
    B.write_bvh(p, _drop(bvh, "mixamorig:Neck"))
    with pytest.raises(MappingError) as e:
        clip_from_bvh(p)
    assert "no joint for skullbase" in str(e.value) and "no head joint found" in str(e.value)
    assert "--write-mapping" in str(e.value)
    out = tmp_path / "m.json"
    assert main(["info", str(p), "--write-mapping", str(out)]) == 2
    doc = json.loads(out.read_text())
    assert doc["missing"] == ["skullbase"] and doc["joints"]["skullbase"] is None
    doc["joints"]["skullbase"] = "mixamorig:Spine2"
    out.write_text(json.dumps(doc))
    clip, ch, rep = clip_from_bvh(p, mapping=str(out))
    assert rep["skeleton"] == "mapping file" and clip.n_frames == 6
    assert np.all(np.isfinite(clip.dof))


REAL = real_data_dir()


def test_the_real_test3_reads_upright_with_its_arms():
    p = None if REAL is None else REAL / "real_bvh" / "bvhtools" / "test3.bvh"
    if p is None or not p.exists():
        pytest.skip("real BVH files not here (set SIGNRETARGET_REAL_DATA)")
    clip, ch, rep = clip_from_bvh(p)
    assert any(NOTE in n for n in rep["notes"])
    got = judge(p, wide=False)
    assert abs(got["upright"] - got["source_upright"]) < 2.0, got
    assert max(m for m, _ in got["arms"].values()) < 3.0, got["arms"]
