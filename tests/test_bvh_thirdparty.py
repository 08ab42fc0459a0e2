"""The two real third-party BVH files: loading, bvhio cross-check, characters and motion import."""

import bvhio
import numpy as np
import pytest
from numpy.testing import assert_allclose

from core.formats.bvh import reader as B
from core.formats.bvh.convert import character_from_bvh, clip_from_bvh
from core.formats.bvh.mapping import find
from core.model.characters import get_character
from core.cli import main
from core.model.clip import load_clip
from core.model.kinematics import forward, limit_violations
from core.model.skeleton import DOF_INDEX, JOINT_INDEX

from conftest import THIRD_PARTY_BVH

SHARED = THIRD_PARTY_BVH
MIXAMO = SHARED / "test_freebvh.bvh"
MOCAPBANK = SHARED / "test_mocapbank.bvh"
FILES = {"mixamo": MIXAMO, "mocapbank": MOCAPBANK}
#: joints, end sites, frames of the two files (their README)
SHAPE = {"mixamo": (55, 15, 69), "mocapbank": (19, 5, 455)}
CM = 0.04  # "within a few centimetres"


@pytest.fixture(scope="module", params=sorted(FILES))
def kind(request):
    return request.param


@pytest.fixture(scope="module")
def imported():
    """kind -> (clip, character, report) with the real joint limits."""
    return {k: clip_from_bvh(p) for k, p in FILES.items()}


def test_both_files_load(kind):
    b = B.read_bvh(FILES[kind])
    assert (len(b.joints), sum(j.end_site is not None for j in b.joints), b.n_frames) == SHAPE[kind]
    assert b.fps == pytest.approx(30.0, rel=1e-4)
    d = b.describe()
    assert d["skeleton"] == kind
    assert (d["units"], d["units_source"]) == ("cm", "inferred")
    assert 1.6 < d["height_m"] < 1.85


@pytest.mark.parametrize("name", sorted(FILES))
def test_world_positions_match_bvhio_on_every_frame(name):
    """Independent reader: bvhio (PyGLM float32), every joint on every frame."""
    path = FILES[name]
    ours = B.read_bvh(path)
    w = ours.world()
    h = bvhio.readAsHierarchy(str(path))
    layout = h.layout()
    assert {jt.Name for jt, _, _ in layout} == set(ours.names)
    cols = [ours.index(jt.Name) for jt, _, _ in layout]
    theirs = np.empty((ours.n_frames, len(layout), 3))
    for f in range(ours.n_frames):
        h.loadPose(f)
        theirs[f] = [tuple(jt.PositionWorld) for jt, _, _ in layout]
    err = np.abs(theirs - w.positions[:, cols])
    assert err.max() < 1e-3, f"max difference {err.max():.2e} file units"


def test_character_measures_come_from_the_skeleton(kind):
    ch = character_from_bvh(FILES[kind])
    b = B.read_bvh(FILES[kind])
    P = b.rest_positions() * 0.01
    arm = {"mixamo": ("LeftArm", "RightArm", "LeftForeArm", "LeftHand"),
           "mocapbank": ("LeftShoulder", "RightShoulder", "LeftElbow", "LeftWrist")}[kind]
    ls, rs, le, lw = (find(b.names, n) for n in arm)
    km = ch.key_measures()
    assert km["shoulder_width"] == pytest.approx(np.linalg.norm(P[ls] - P[rs]), abs=1e-4)
    assert ch.upper_arm("l") == pytest.approx(np.linalg.norm(P[le] - P[ls]), abs=1e-6)
    assert ch.forearm("l") == pytest.approx(np.linalg.norm(P[lw] - P[le]), abs=1e-6)
    assert km["stature"] == pytest.approx(b.stature()[0] * 0.01, abs=0.02)
    # rest shoulders sit where the BVH's are, relative to the hips
    rest = ch.rest_joint_positions()
    assert_allclose(rest[JOINT_INDEX["l_shoulder"]] - rest[0], P[ls] - P[0], atol=1e-9)
    if kind == "mixamo":  # fingers: hand length and fingertip from the skeleton
        tip = find(b.names, "LeftHandMiddle3")
        chain = P[tip] + b.joints[tip].end_site * 0.01
        assert km["hand"] == pytest.approx(np.linalg.norm(chain - P[lw]), abs=0.01)
    # sensitive points come from the scaled template and the file validates
    assert len(ch.point_offset) == 55
    ch.validate()


def test_character_round_trips_through_its_json_file(tmp_path, kind):
    ch = character_from_bvh(FILES[kind])
    p = tmp_path / "c.character.json"
    ch.save(p)
    again = get_character(p)
    assert_allclose(again.offsets, ch.offsets, atol=1e-6)
    assert_allclose(again.point_offset, ch.point_offset, atol=1e-6)


def test_imported_clip_is_valid_and_within_limits(imported, kind):
    clip, ch, rep = imported[kind]
    assert clip.n_frames == SHAPE[kind][2] and clip.fps == 30.0
    assert np.all(np.isfinite(clip.dof))
    assert not limit_violations(ch, clip.dof).any()
    assert rep["units"] == "cm" and rep["skeleton"] == kind
    assert clip.provenance["kind"] == "imported"
    # the clip names the BVH as its character, which get_character can rebuild
    assert_allclose(get_character(clip.character).offsets, ch.offsets)
    if kind == "mocapbank":
        assert "l_index1" in rep["unsourced_joints"]
        assert np.all(clip.dof[:, DOF_INDEX["l_index1_flexion"]] == 0.0)
    else:
        assert rep["unsourced_joints"] == []


def _bvh_targets(kind, ch):
    """The BVH's elbows, wrists and fingertips (metres) in our root frame, per frame."""
    b = B.read_bvh(FILES[kind])
    w = b.world(0.01)
    hips = 0
    RT = np.swapaxes(w.rotations[:, hips], 1, 2)

    def rel(p):
        return np.einsum("nab,nb->na", RT, p - w.positions[:, hips]) + ch.offsets[0]

    names = {"mixamo": {"elbow": "ForeArm", "wrist": "Hand"},
             "mocapbank": {"elbow": "Elbow", "wrist": "Wrist"}}[kind]
    out = {}
    for s, side in (("l", "Left"), ("r", "Right")):
        for g, n in names.items():
            out[f"{s}_{g}"] = ("joint", rel(w.positions[:, find(b.names, side + n)]))
        if kind == "mixamo":
            ends = {int(j): e for e, j in enumerate(w.end_joint)}
            for k, d in enumerate(("Thumb", "Index", "Middle", "Ring", "Pinky"), start=1):
                j = find(b.names, f"{side}Hand{d}3")
                out[f"{s}_carpal_distal_phalanx_{k}_tip"] = ("point", rel(w.end_positions[:, ends[j]]))
    return out


def _distances(kind, ch, dof):
    from core.model.character import POINT_INDEX
    pose = forward(ch, dof)
    d = {}
    for name, (what, target) in _bvh_targets(kind, ch).items():
        ours = pose.positions[:, JOINT_INDEX[name]] if what == "joint" else pose.points[:, POINT_INDEX[name]]
        d[name] = np.linalg.norm(ours - target, axis=1)
    return d


def test_motion_geometry_without_limits_within_a_few_cm_on_every_frame(kind):
    """Limits widened: what remains is the mapping itself (clavicles, spine, finger hinges)."""
    ch = character_from_bvh(FILES[kind])
    wide = ch.copy()
    wide.limits = np.tile(np.radians([-179.0, 179.0]), (len(ch.limits), 1))
    clip, _, rep = clip_from_bvh(FILES[kind], character=wide)
    d = _distances(kind, wide, clip.dof)
    worst = {k: round(float(v.max()), 4) for k, v in d.items()}
    assert max(worst.values()) < CM, worst
    # the report says the same
    for g in ("elbow", "wrist"):
        assert rep["position_error_m"][g]["max"] == pytest.approx(
            max(worst[f"{s}_{g}"] for s in "lr"), abs=1e-4)


def test_motion_with_real_limits(imported, kind):
    """With the character's limits: within a few cm wherever no arm DOF had to be clamped."""
    clip, ch, rep = imported[kind]
    d = _distances(kind, ch, clip.dof)
    wide = ch.copy()
    wide.limits = np.tile(np.radians([-179.0, 179.0]), (len(ch.limits), 1))
    free, _, _ = clip_from_bvh(FILES[kind], character=wide)
    for s in "lr":
        chain = [DOF_INDEX[n] for n in DOF_INDEX
                 if n.startswith(("chest", f"{s}_shoulder", f"{s}_elbow", f"{s}_wrist"))]
        ok = ~limit_violations(ch, free.dof)[:, chain].any(axis=1)
        assert ok.mean() > 0.25
        for g in ("elbow", "wrist"):
            assert d[f"{s}_{g}"][ok].max() < CM, (s, g, float(d[f"{s}_{g}"][ok].max()))
        assert d[f"{s}_elbow"].max() < CM
    if rep["clamped_deg"]:
        assert rep["max_clamped_deg"] == max(rep["clamped_deg"].values())
    if kind == "mixamo":
        assert max(v.max() for v in d.values()) < CM


def test_units_override_scales_the_character(kind):
    a = character_from_bvh(FILES[kind])
    b = character_from_bvh(FILES[kind], units="inch")
    assert b.upper_arm() == pytest.approx(a.upper_arm() * 2.54, rel=1e-9)
    clip, _, rep = clip_from_bvh(FILES[kind], units="inch")
    assert (rep["units"], rep["units_source"]) == ("inch", "given")


def test_cli_imports_third_party_files(tmp_path, capsys, kind):
    out = tmp_path / "x.sgclip"
    cf = tmp_path / "x.character.json"
    assert main(["convert", str(FILES[kind]), str(out), "--save-character", str(cf)]) == 0
    text = capsys.readouterr().out
    assert "units cm (inferred" in text and f"{kind} skeleton" in text
    clip = load_clip(out)
    assert clip.n_frames == SHAPE[kind][2]
    ch = get_character(cf)
    # the saved character, re-exported with the clip, reads back unchanged
    assert main(["convert", str(out), str(tmp_path / "y.bvh"), "--character", str(cf)]) == 0
    back, _, _ = clip_from_bvh(tmp_path / "y.bvh")
    assert np.degrees(np.abs(back.dof - clip.dof)).max() < 1e-6
    assert back.character == str(cf.resolve())
    assert_allclose(character_from_bvh(tmp_path / "y.bvh").offsets, ch.offsets, atol=1e-7)
