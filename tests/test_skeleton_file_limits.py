"""The character built from a motion file carries joint limits that cover its own motion.

The performer in the file made its poses: clamping the *source* to the anatomical limits
of the character it is read onto only lost the file's motion (``docs/bvh.md``, *Joint
limits from the file's motion*).  A file whose performer raises an arm past the
character's shoulder flexion (200 deg) and hyperextends an elbow (-15 deg) is written by
``tests/skeleton_generator.py`` from Joe's motion on the Mixamo layout, imported with no
option, and its arms must follow the file's within 2 deg in the torso frame; every DOF
the file stays inside keeps the anatomical limits; ``info`` and the import report say
which limits were widened.
"""

import numpy as np

from core.cli.cmd_info import describe
from core.formats.bvh import reader as B
from core.formats.bvh.convert import character_from_bvh, clip_from_bvh
from core.formats.bvh.reader import read_bvh
from core.model.characters import get_character
from core.model.kinematics import forward
from core.model.root import apply_root
from core.model.skeleton import DOF_INDEX, JOINT_INDEX, N_DOF
from core.skeletons.character import MOTION_MARGIN, third_party_character
from core.skeletons.model import import_skeleton
from real_layouts import _ang, _torso, ROLES
from skeleton_generator import SPECS, build

MIXAMO = {s.name: s for s in SPECS}["mixamo"]
PEAK = {"l_shoulder_flexion": 200.0, "r_elbow_flexion": -15.0}


def _take(tmp_path):
    """A 30-frame take from Joe's rest: the left arm raised forward to 200 deg, the right
    elbow straightened to 15 deg of hyperextension, the right shoulder 40 deg forward."""
    joe = get_character("Joe")
    t = np.linspace(0.0, 1.0, 30)[:, None]
    dof = np.zeros((30, N_DOF))
    for name, peak in PEAK.items():
        dof[:, DOF_INDEX[name]] = np.radians(peak) * t[:, 0]
    dof[:, DOF_INDEX["r_shoulder_flexion"]] = np.radians(40.0) * t[:, 0]
    dof[:, DOF_INDEX["l_elbow_flexion"]] = np.radians(30.0)
    bvh, Y, _ = build(MIXAMO, joe, dof)
    p = tmp_path / "beyond.bvh"
    B.write_bvh(p, bvh, digits=9)
    return p, Y


def _arm_errors(clip, ch, Y):
    P = apply_root(clip.root, forward(ch, clip.dof, joints_only=True).positions, ch.offsets[0])
    R = {r: P[:, JOINT_INDEX[r]] for r in ROLES}
    S = {r: Y[:, JOINT_INDEX[r]] for r in ROLES}
    FR, FS = _torso(R), _torso(S)
    out = {}
    for s in "lr":
        for seg, (a, b) in (("upper_arm", ("shoulder", "elbow")), ("forearm", ("elbow", "wrist"))):
            vs = np.einsum("nab,nb->na", FS, S[f"{s}_{b}"] - S[f"{s}_{a}"])
            vr = np.einsum("nab,nb->na", FR, R[f"{s}_{b}"] - R[f"{s}_{a}"])
            out[f"{s}_{seg}"] = float(_ang(vs, vr).max())
    return out


def test_a_performer_beyond_the_limits_imports_as_the_file_moves(tmp_path):
    p, Y = _take(tmp_path)
    clip, ch, rep = clip_from_bvh(p)
    err = _arm_errors(clip, ch, Y)
    assert max(err.values()) < 2.0, err
    assert rep["max_clamped_deg"] < 1e-6, rep["clamped_deg"]
    # the anatomical character of the same file: the arm clamped at its limits, far off
    anat = third_party_character(import_skeleton(read_bvh(p)), "beyond")
    clip0, _, rep0 = clip_from_bvh(p, character=anat)
    err0 = _arm_errors(clip0, anat, Y)
    assert err0["l_upper_arm"] > 10.0 and err0["r_forearm"] > 5.0, err0
    # limits: the file's range plus the margin where it goes beyond, anatomical elsewhere
    lo, hi = np.degrees(anat.limits).T
    got_lo, got_hi = np.degrees(ch.limits).T
    i, k = DOF_INDEX["l_shoulder_flexion"], DOF_INDEX["r_elbow_flexion"]
    assert abs(got_hi[i] - (200.0 + MOTION_MARGIN)) < 0.5 and got_lo[i] == lo[i]
    assert abs(got_lo[k] - (-15.0 - MOTION_MARGIN)) < 0.5 and got_hi[k] == hi[k]
    changed = np.flatnonzero((got_lo != lo) | (got_hi != hi))
    assert set(changed) >= {i, k}
    assert np.all(got_lo <= lo) and np.all(got_hi >= hi)
    assert np.all(got_hi - got_lo <= 360.0 + 1e-9)
    # the file's own character is the same whether read alone or for its motion
    np.testing.assert_array_equal(character_from_bvh(p).limits, ch.limits)
    # the note, in the import's report and in info
    note = [n for n in rep["notes"] if n.startswith("joint limits widened to the file's motion")]
    assert len(note) == 1 and "l_shoulder_flexion to 202°" in note[0], rep["notes"]
    assert f"on {len(changed)} DOF" in note[0]
    info = describe(p)
    assert note[0] in info["notes"], info["notes"]
    assert not any("widened" in n for n in rep0["notes"])


def test_a_file_inside_the_limits_keeps_the_anatomical_ones(tmp_path):
    """Joe's own library motion stays inside Joe's limits: the file's character keeps
    the anatomical limits (and its abduction to 180 deg), no note."""
    joe = get_character("Joe")
    t = np.linspace(0.0, 1.0, 10)[:, None]
    dof = np.zeros((10, N_DOF))
    dof[:, DOF_INDEX["l_shoulder_flexion"]] = np.radians(60.0) * t[:, 0]
    dof[:, DOF_INDEX["l_elbow_flexion"]] = np.radians(30.0) + np.radians(60.0) * t[:, 0]
    dof[:, DOF_INDEX["r_shoulder_abduction"]] = np.radians(20.0) * t[:, 0]
    dof[:, DOF_INDEX["r_elbow_flexion"]] = np.radians(20.0)
    for s in "lr":
        for d in ("index", "middle", "ring", "pinky"):
            dof[:, DOF_INDEX[f"{s}_{d}2_flexion"]] = np.radians(10.0)
    bvh, _, _ = build(MIXAMO, joe, dof)
    p = tmp_path / "inside.bvh"
    B.write_bvh(p, bvh, digits=9)
    anat = third_party_character(import_skeleton(read_bvh(p)), "inside")
    _, ch, rep = clip_from_bvh(p)
    np.testing.assert_array_equal(ch.limits, anat.limits)
    assert not any("widened" in n for n in rep["notes"])
    assert not any("widened" in n for n in describe(p)["notes"])
