"""core.editing: each command's do/undo, the stack (clean index, merge, cap, macros), and a
property test that random edits undone give back the original bit for bit."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import sweep_clip
from core.model.clip import ContactPin
from core.editing import (AddExtraPoint, AddPin, DeleteKeys, EditError, EditPin, Interpolate,
                          Mirror, Paste, RemoveExtraPoint, RemovePin, ScaleTiming, SetKeys, SetPoint,
                          SetPose, Trim, copy_range, mirror_dof, open_document)
from core.editing.rotations import interp_dof, joint_angles, joint_rotation
from core.model.skeleton import DOF_NAMES, N_DOF, dof

EL = dof("r_elbow_flexion")
SH = dof("r_shoulder_flexion")


@pytest.fixture
def doc():
    return open_document(sweep_clip(40))


def roundtrip(doc, cmd):
    """Push ``cmd``, check undo gives back the state bit for bit and redo the edited one."""
    before = doc.state()
    doc.stack.push(cmd)
    after = doc.state()
    assert after != before
    doc.stack.undo()
    assert doc.state() == before
    doc.stack.redo()
    assert doc.state() == after
    return after


def test_set_keys_clamps_and_undoes(doc):
    roundtrip(doc, SetKeys(doc, [5, 6], [EL], [[3.0], [-1.0]]))
    lo, hi = doc.limits[EL]
    assert doc.clip.dof[5, EL] == hi and doc.clip.dof[6, EL] == lo


def test_set_pose(doc):
    pose = np.full(N_DOF, 0.1)
    roundtrip(doc, SetPose(doc, 3, pose))
    assert np.allclose(doc.clip.dof[3], doc.clamp(pose, np.arange(N_DOF)))


def test_delete_keys_reinterpolates(doc):
    doc.clip.dof[20, EL] += 0.5            # a spike
    roundtrip(doc, DeleteKeys(doc, [20], [EL], "linear"))
    assert doc.clip.dof[20, EL] == pytest.approx(0.5 * (doc.clip.dof[19, EL] + doc.clip.dof[21, EL]))
    with pytest.raises(EditError):
        DeleteKeys(doc, np.arange(40), [EL])


@pytest.mark.parametrize("method", ["linear", "cubic"])
def test_interpolate_range(doc, method):
    doc.clip.dof[10:20, EL] = 0.0
    doc.clip.dof[10, EL], doc.clip.dof[20, EL] = 0.2, 1.2
    roundtrip(doc, Interpolate(doc, 10, 20, [EL], method))
    seg = doc.clip.dof[10:21, EL]
    assert np.all(np.diff(seg) > 0)
    if method == "linear":
        assert np.allclose(seg, np.linspace(0.2, 1.2, 11))
    with pytest.raises(EditError):
        Interpolate(doc, 10, 11, [EL], method)
    with pytest.raises(EditError):
        Interpolate(doc, 10, 20, [EL], "quintic")


def test_copy_paste(doc):
    block = copy_range(doc, 30, 35, [SH, EL])
    roundtrip(doc, Paste(doc, 0, block))
    assert np.array_equal(doc.clip.dof[0:6][:, [SH, EL]], block.values)
    roundtrip(doc, Paste(doc, 37, block))      # cut at the clip's end
    assert np.array_equal(doc.clip.dof[37:40][:, [SH, EL]], block.values[:3])


def test_mirror_swaps_sides_and_is_an_involution(doc):
    src = doc.clip.dof.copy()
    roundtrip(doc, Mirror(doc, 0, 39))
    assert np.allclose(doc.clip.dof[:, dof("l_shoulder_flexion")], src[:, SH])
    assert np.allclose(doc.clip.dof[:, SH], src[:, dof("l_shoulder_flexion")])
    rows = np.random.default_rng(1).normal(size=(5, N_DOF))
    assert np.array_equal(mirror_dof(mirror_dof(rows)), rows)
    assert np.array_equal(mirror_dof(rows)[:, dof("head_rotation")], -rows[:, dof("head_rotation")])
    assert np.array_equal(mirror_dof(rows)[:, dof("head_flexion")], rows[:, dof("head_flexion")])


def test_mirror_is_a_reflection_of_the_pose(joe):
    """The mirrored pose's world points are the original's reflected in x = 0, sides swapped."""
    from core.model.kinematics import forward
    from core.model.character import POINT_INDEX, POINT_NAMES
    c = sweep_clip(5)
    c.dof[:, dof("head_rotation")] = 0.3
    p = forward(joe, c.dof).points
    m = forward(joe, mirror_dof(c.dof)).points
    other = {"l": "r", "r": "l"}
    swap = [POINT_INDEX[other[n[0]] + n[1:] if n[:2] in ("l_", "r_") else n] for n in POINT_NAMES]
    refl = p[:, swap] * np.array([-1.0, 1.0, 1.0])
    assert np.abs(m - refl).max() < 1e-9


def test_scale_timing_moves_later_frames_and_pins(doc):
    doc.clip.pins.append(ContactPin("r_carpal_distal_phalanx_2_tip", "menton_pt", 30, 35))
    tail = doc.clip.dof[21:].copy()
    roundtrip(doc, ScaleTiming(doc, 10, 20, 2.0))
    assert doc.clip.n_frames == 50
    assert np.array_equal(doc.clip.dof[31:], tail)
    assert (doc.clip.pins[0].start, doc.clip.pins[0].end) == (40, 45)
    doc.stack.undo()
    assert doc.clip.n_frames == 40 and doc.clip.pins[0].start == 30


def test_trim(doc):
    doc.clip.pins.append(ContactPin("r_carpal_distal_phalanx_2_tip", "menton_pt", 2, 8))
    roundtrip(doc, Trim(doc, 5, 24))
    assert doc.clip.n_frames == 20
    assert (doc.clip.pins[0].start, doc.clip.pins[0].end) == (0, 3)


def test_pins(doc):
    pin = ContactPin("r_carpal_distal_phalanx_2_tip", "menton_pt", 12, 30, 2.0, "index on chin")
    roundtrip(doc, AddPin(doc, pin))
    roundtrip(doc, EditPin(doc, 0, ContactPin(pin.a, pin.b, 10, 20)))
    roundtrip(doc, RemovePin(doc, 0))
    for bad in (ContactPin("nowhere", "menton_pt", 1, 2), ContactPin(pin.a, pin.a, 1, 2),
                ContactPin(pin.a, pin.b, 5, 99), ContactPin(pin.a, pin.b, 5, 4),
                ContactPin(pin.a, pin.b, 1, 2, weight=0.0)):
        with pytest.raises(EditError):
            AddPin(doc, bad)


def test_points(doc, joe):
    roundtrip(doc, SetPoint(doc, "menton_pt", "skullbase", [0.0, -0.1, 0.09]))
    assert joe.point_offset[8].tolist() != [0.0, -0.1, 0.09]     # the bundled one is untouched
    roundtrip(doc, AddExtraPoint(doc, "mole", "skullbase", [0.03, 0.05, 0.08]))
    doc.stack.push(AddPin(doc, ContactPin("r_carpal_distal_phalanx_2_tip", "mole", 1, 5)))
    with pytest.raises(EditError):
        RemoveExtraPoint(doc, "mole")
    doc.stack.undo()
    roundtrip(doc, RemoveExtraPoint(doc, "mole"))
    with pytest.raises(EditError):
        SetPoint(doc, "menton_pt", "tail", [0, 0, 0])
    with pytest.raises(EditError):
        AddExtraPoint(doc, "menton_pt", "skullbase", [0, 0, 0])


def test_stack_clean_index_merge_and_cap(doc):
    st_ = doc.stack
    assert not doc.modified
    for k in range(5):                      # one drag: five steps, one undo step
        st_.push(SetKeys(doc, [5], [EL], [0.1 * k], merge_id="drag"))
    assert st_.index == 1 and doc.modified
    st_.end_merge()
    st_.push(SetKeys(doc, [5], [EL], [0.9], merge_id="drag"))
    assert st_.index == 2
    st_.set_clean()
    assert not doc.modified
    st_.push(SetKeys(doc, [5], [EL], [1.0], merge_id="drag"))   # not merged across a save
    assert st_.index == 3 and doc.modified
    st_.undo()
    assert not doc.modified
    st_.undo()
    assert doc.modified and doc.clip.dof[5, EL] == pytest.approx(0.4)
    st_.push(SetKeys(doc, [6], [EL], [0.0]))                    # the save point is gone
    assert doc.modified and not st_.can_redo()
    small = open_document(sweep_clip(10))
    small.stack.cap = 3
    for k in range(5):
        small.stack.push(SetKeys(small, [k], [EL], [0.5]))
    assert small.stack.index == 3


def test_macro_is_one_step_and_rolls_back(doc):
    before = doc.state()
    with doc.stack.macro("Two edits"):
        doc.stack.push(SetKeys(doc, [1], [EL], [0.5]))
        doc.stack.push(Mirror(doc, 0, 10))
    assert doc.stack.index == 1 and doc.stack.undo_text() == "Two edits"
    doc.stack.undo()
    assert doc.state() == before
    with pytest.raises(EditError):
        with doc.stack.macro("fails"):
            doc.stack.push(SetKeys(doc, [1], [EL], [0.5]))
            doc.stack.push(SetKeys(doc, [99], [EL], [0.5]))
    assert doc.state() == before and doc.stack.index == 0


def test_joint_rotation_roundtrip():
    rows = np.random.default_rng(3).uniform(-0.6, 0.6, size=(20, N_DOF))
    from core.editing.rotations import MULTI
    for joint, axes in MULTI.items():
        cols = [i for i, _, _ in axes]
        if len(cols) == 3:
            back = joint_angles(joint, joint_rotation(joint, rows), rows[:, cols] + 0.01)
            assert np.allclose(back, rows[:, cols], atol=1e-9), joint
    assert np.allclose(interp_dof([0, 1], rows[:2], [0, 1]), rows[:2], atol=1e-9)


# ---- property test -------------------------------------------------------------
def _edit(draw, doc):
    n = doc.clip.n_frames
    kind = draw(st.sampled_from(["keys", "delete", "interp", "paste", "mirror", "scale", "trim",
                                 "pin", "point", "pose"]))
    a = draw(st.integers(0, n - 1))
    b = draw(st.integers(a, n - 1))
    col = draw(st.integers(0, N_DOF - 1))
    if kind == "keys":
        return SetKeys(doc, [a, b], [col], draw(st.floats(-4, 4)), merge_id=draw(st.sampled_from([None, "d"])))
    if kind == "delete":
        return DeleteKeys(doc, [a], [col, SH], draw(st.sampled_from(["linear", "cubic"])))
    if kind == "interp" and b - a >= 2:
        return Interpolate(doc, a, b, [col], draw(st.sampled_from(["linear", "cubic"])))
    if kind == "paste":
        return Paste(doc, draw(st.integers(0, n - 1)), copy_range(doc, a, b))
    if kind == "mirror":
        return Mirror(doc, a, b)
    if kind == "scale" and n < 80:
        return ScaleTiming(doc, a, b, draw(st.sampled_from([0.5, 1.5, 2.0])))
    if kind == "trim" and b - a >= 3:
        return Trim(doc, a, b)
    if kind == "pin":
        return AddPin(doc, ContactPin("r_carpal_distal_phalanx_2_tip", "menton_pt", a, b))
    if kind == "point":
        return SetPoint(doc, "glabella_pt", "skullbase", draw(st.lists(st.floats(-0.2, 0.2), min_size=3, max_size=3)))
    return SetPose(doc, a, np.full(N_DOF, draw(st.floats(-1, 1))))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_random_edits_undo_bit_for_bit(data):
    doc = open_document(sweep_clip(24))
    doc.clip.root = np.random.default_rng(0).normal(scale=0.1, size=(24, 6))
    original = doc.state()
    k = data.draw(st.integers(1, 12))
    for _ in range(k):
        doc.stack.push(_edit(data.draw, doc))
    edited = doc.state()
    steps = doc.stack.index
    for _ in range(steps):
        doc.stack.undo()
    assert doc.state() == original
    for _ in range(steps):
        doc.stack.redo()
    assert doc.state() == edited
    assert len(DOF_NAMES) == N_DOF
