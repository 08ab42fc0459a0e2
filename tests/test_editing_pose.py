"""Pose editing in core (``core.editing.pose``): picking on the body, one-DOF keys, IK drags,
sensitive points picked on the body -- each undone bit for bit."""

import numpy as np
import pytest

from core.editing import open_document
from core.editing.pose import (WRIST_POINT, blend_weights, drag_point, editable_joint, nearest_bone, nudge_dof,
                               pick_on_body, pick_point, set_dof)
from core.editing.commands import EditError
from core.model.character import POINT_INDEX
from core.model.characters import get_character
from core.model.kinematics import forward
from core.model.skeleton import DOFS, JOINT_INDEX, JOINT_NAMES, N_DOF, PARENT, arm_dofs, dof

from conftest import sweep_clip

TIP = "r_carpal_distal_phalanx_2_tip"


@pytest.fixture
def doc():
    return open_document(sweep_clip(20))


def world(doc, frame):
    return forward(doc.character, doc.clip.dof[frame][None])


def test_nearest_bone_finds_each_joint_from_a_point_on_its_bone(doc):
    pose = world(doc, 15)
    P = pose.positions[0]
    for joint in ("r_shoulder", "r_elbow", "l_elbow", "r_index2", "l_thumb1", "vl1"):
        j = JOINT_INDEX[joint]
        child = int(np.flatnonzero(PARENT == j)[0])
        x = 0.5 * (P[j] + P[child])
        hit = nearest_bone(doc.character, doc.clip.dof[15], x)
        assert hit.joint == joint
        assert hit.distance < 1e-9
        R = pose.rotations[0, j]
        assert np.allclose(P[j] + R @ hit.offset, x, atol=1e-12)


def test_fingertip_and_head_bones_and_editable_joints(doc):
    pose = world(doc, 19)
    tip = pose.points[0, POINT_INDEX[TIP]]
    j3 = pose.positions[0, JOINT_INDEX["r_index3"]]
    assert nearest_bone(doc.character, doc.clip.dof[19], 0.3 * j3 + 0.7 * tip).joint == "r_index3"
    top = pose.points[0, POINT_INDEX["skull_vertex_pt"]]
    assert nearest_bone(doc.character, doc.clip.dof[19], top + [0, 0.01, 0]).joint == "skullbase"
    assert editable_joint("vc7") == "vl1"          # the neck turns with the chest
    assert editable_joint("HumanoidRoot") is None   # the pelvis is fixed
    assert editable_joint("r_elbow") == "r_elbow"


def test_pick_on_a_named_part_gives_that_joints_frame(doc):
    pose = world(doc, 10)
    x = pose.positions[0, JOINT_INDEX["skullbase"]] + [0.0, 0.05, 0.09]   # the face
    hit = pick_on_body(doc.character, doc.clip.dof[10], x, part="skullbase")
    assert hit.joint == hit.editable == "skullbase"
    R = pose.rotations[0, JOINT_INDEX["skullbase"]]
    assert np.allclose(R @ hit.offset + pose.positions[0, JOINT_INDEX["skullbase"]], x)
    with pytest.raises(EditError):
        pick_on_body(doc.character, doc.clip.dof[10], x, part="tail")
    with pytest.raises(EditError):
        nearest_bone(doc.character, doc.clip.dof[10], [np.nan, 0, 0])


def test_set_and_nudge_clamp_to_limits_merge_and_undo_bit_for_bit(doc):
    before = doc.state()
    col = dof("r_elbow_flexion")
    lo, hi = doc.limits[col]
    doc.stack.push(set_dof(doc, 5, col, 1.0, merge_id="nudge"))
    assert doc.clip.dof[5, col] == 1.0
    for _ in range(200):                               # far past the upper limit
        doc.stack.push(nudge_dof(doc, 5, col, np.radians(1.0), merge_id="nudge"))
    assert doc.clip.dof[5, col] == hi
    assert doc.stack.index == 1 and doc.stack.undo_text() == "Set right elbow flexion"   # human names (issue 24)
    doc.stack.push(set_dof(doc, 5, col, -5.0))          # a typed value below the limit
    assert doc.clip.dof[5, col] == lo
    others = np.delete(np.arange(N_DOF), col)
    assert np.array_equal(doc.clip.dof[5, others], sweep_clip(20).dof[5, others])
    doc.stack.undo()
    doc.stack.undo()
    assert doc.state() == before
    with pytest.raises(EditError):
        set_dof(doc, 5, col, np.nan)
    with pytest.raises(EditError):
        nudge_dof(doc, 99, col, 0.1)


@pytest.mark.parametrize("point", [TIP, "wrist", "l_palm_centre_pt"])
def test_drag_lands_on_a_reachable_target_within_1mm(doc, point):
    side = "l" if point.startswith("l_") else "r"
    full = f"{side}_{WRIST_POINT}" if point == "wrist" else point
    frame = 12
    start = world(doc, frame).points[0, POINT_INDEX[full]]
    before = doc.state()
    q0 = doc.clip.dof[frame].copy()
    steps = [start + t * np.array([0.06, 0.05, 0.04]) for t in np.linspace(0.2, 1.0, 5)]
    for target in steps:                                # one drag: five steps, one undo step
        cmd = doc.stack.push(drag_point(doc, frame, side, point, target, merge_id="drag"))
        got = world(doc, frame).points[0, POINT_INDEX[full]]
        assert cmd.reached and np.linalg.norm(got - target) < 1e-3
    assert doc.stack.index == 1
    q1 = doc.clip.dof[frame]
    arm = [i for i in arm_dofs(side) if DOFS[i].joint.split("_", 1)[1] in ("shoulder", "elbow", "wrist")]
    kept = np.setdiff1d(np.arange(N_DOF), arm)
    assert np.array_equal(q1[kept], q0[kept])           # hand, body and other arm untouched
    lim = doc.limits
    assert np.all(q1 >= lim[:, 0]) and np.all(q1 <= lim[:, 1])
    assert np.array_equal(np.delete(doc.clip.dof, frame, 0), np.delete(sweep_clip(20).dof, frame, 0))
    doc.stack.undo()
    assert doc.state() == before
    doc.stack.redo()
    assert np.array_equal(doc.clip.dof[frame], q1)


def test_drag_out_of_reach_stays_within_limits_and_says_so(doc):
    frame = 12
    far = world(doc, frame).positions[0, JOINT_INDEX["r_shoulder"]] + [0.0, 0.0, 2.0]
    cmd = doc.stack.push(drag_point(doc, frame, "r", TIP, far))
    assert not cmd.reached and cmd.error > 0.5
    q = doc.clip.dof[frame]
    assert np.all(q >= doc.limits[:, 0]) and np.all(q <= doc.limits[:, 1])
    with pytest.raises(EditError):
        drag_point(doc, frame, "r", "menton_pt", far)    # not on a hand
    with pytest.raises(EditError):
        drag_point(doc, frame, "x", TIP, far)


def test_drag_respects_narrow_limits_of_the_character():
    ch = get_character("Joe").copy()
    ch.limits[dof("r_elbow_flexion")] = np.radians([10.0, 40.0])
    d = open_document(sweep_clip(20), ch)
    d.clip.dof[:] = np.clip(d.clip.dof, d.limits[:, 0], d.limits[:, 1])
    start = world(d, 10).points[0, POINT_INDEX[TIP]]
    d.stack.push(drag_point(d, 10, "r", TIP, start + [0.0, 0.3, 0.2]))
    el = d.clip.dof[10, dof("r_elbow_flexion")]
    assert np.radians(10.0) - 1e-12 <= el <= np.radians(40.0) + 1e-12


def test_pick_point_moves_a_sensitive_point_onto_the_body_and_undoes(doc):
    before = doc.state()
    frame = 8
    pose = world(doc, frame)
    e, w = (pose.positions[0, JOINT_INDEX[j]] for j in ("r_elbow", "r_wrist"))
    x = 0.5 * (e + w)                                   # the middle of the forearm
    doc.stack.push(pick_point(doc, frame, "r_ulnar_styloid_pt", x))
    k = POINT_INDEX["r_ulnar_styloid_pt"]
    assert JOINT_NAMES[doc.character.point_joint[k]] == "r_elbow"
    assert np.allclose(world(doc, frame).points[0, k], x, atol=1e-12)
    doc.stack.undo()
    assert doc.state() == before
    with pytest.raises(EditError):
        pick_point(doc, frame, "no_such_pt", x)


def test_blended_key_fades_over_the_radius_and_undoes(doc):
    before = doc.state()
    col = dof("r_elbow_flexion")
    q0 = doc.clip.dof.copy()
    doc.stack.push(set_dof(doc, 10, col, q0[10, col] + 0.4, radius=3))
    d = doc.clip.dof[:, col] - q0[:, col]
    assert d[10] == pytest.approx(0.4)
    assert np.all(d[:7] == 0) and np.all(d[14:] == 0)                  # frames 7..13 only
    assert np.allclose(d[7:10], d[13:10:-1]) and np.all(np.diff(d[7:11]) > 0)   # symmetric bell
    assert np.array_equal(np.delete(doc.clip.dof, col, 1), np.delete(q0, col, 1))
    assert doc.stack._done[-1].frames == (7, 13)
    doc.stack.undo()
    assert doc.state() == before


def test_blended_drag_measures_from_the_start_of_the_drag(doc):
    side, frame, radius = "r", 9, 4
    base = doc.clip.dof.copy()
    start = world(doc, frame).points[0, POINT_INDEX[TIP]]
    for t in np.linspace(0.25, 1.0, 4):
        doc.stack.push(drag_point(doc, frame, side, TIP, start + t * np.array([0.0, 0.05, 0.05]),
                                  merge_id="d", radius=radius, base=base))
    assert doc.stack.index == 1
    frames, w = blend_weights(doc.clip.n_frames, frame, radius)
    expect = base[frames] + w[:, None] * (doc.clip.dof[frame] - base[frame])
    assert np.allclose(doc.clip.dof[frames], np.clip(expect, doc.limits[:, 0], doc.limits[:, 1]), atol=1e-12)
    assert np.array_equal(doc.clip.dof[frame + radius + 1:], base[frame + radius + 1:])
    got = world(doc, frame).points[0, POINT_INDEX[TIP]]
    assert np.linalg.norm(got - (start + [0.0, 0.05, 0.05])) < 1e-3
