"""Every-contact metrics and body volumes on constructed cases with known answers."""

import dataclasses

import numpy as np
import pytest

from core.model.character import HAND_SET, HEAD_SET, POINT_INDEX
from core.evaluation.contacts import CONTACT, KINDS, body_drift, contact_metrics, contact_pairs, prf
from core.evaluation.penetration import penetration
from core.model.volumes import torso_box
from core.model.kinematics import forward
from core.model.skeleton import DOF_INDEX, JOINT_INDEX


def _metrics(src, s_char, tgt, t_char):
    return contact_metrics(src, forward(s_char, src.dof), s_char, tgt, forward(t_char, tgt.dof), t_char)


def test_pairs_exclude_head_head_and_neighbours(joe):
    a, b, kind = contact_pairs(joe)
    head = set(HEAD_SET.tolist())
    assert not any(i in head and j in head for i, j in zip(a, b))
    tip, pad = POINT_INDEX["r_carpal_distal_phalanx_2_tip"], POINT_INDEX["r_distal_phalanx_2_pad_pt"]
    assert not any({i, j} == {tip, pad} for i, j in zip(a, b))          # always 5 mm apart
    thumb = POINT_INDEX["r_carpal_distal_phalanx_1_tip"]
    assert any({i, j} == {tip, thumb} for i, j in zip(a, b))             # a pinch is a contact
    assert set(kind.tolist()) == {0, 1, 2}
    assert 0.0149 < CONTACT * joe.hand_length() < 0.0151


def test_identity_is_perfect(joe, lib):
    for word in ("EYE", "HUMAN", "EARRING", "GOOD"):
        c = lib.load(word)
        m = _metrics(c, joe, c, joe)
        for k in KINDS:
            tp, fp, fn = m["counts"][k]
            assert fp == 0 and fn == 0
        assert np.all(m["distance_error_m"] < 1e-12)
        assert np.all(m["palm_normal_deg"] < 1e-5) and np.all(m["finger_direction_deg"] < 1e-5)
        assert np.all(m["hand_shape_free_deg"] == 0.0) and m["body_drift_m"] is None
    human = _metrics(lib.load("HUMAN"), joe, lib.load("HUMAN"), joe)
    assert human["counts"]["hand-hand"][0] > 0 and human["contact_frames"] > 0


def test_broken_hand_contact_is_a_miss_and_an_extra_one_a_false_alarm(joe, lib):
    c = lib.load("HUMAN")
    apart = dataclasses.replace(c, dof=c.dof.copy())
    apart.dof[:, DOF_INDEX["l_shoulder_abduction"]] += np.radians(25.0)   # left hand far from the right
    m = _metrics(c, joe, apart, joe)
    tp, fp, fn = m["counts"]["hand-hand"]
    assert tp == 0 and fp == 0 and fn > 0
    assert prf(tp, fp, fn)["recall"] == 0.0
    assert m["distance_error_m"].max() > 0.03
    r = _metrics(apart, joe, c, joe)["counts"]["hand-hand"]
    assert r[0] == 0 and r[1] == fn and r[2] == 0 and prf(*r)["precision"] == 0.0


def test_wrist_flexion_turns_palm_and_fingers_by_its_angle(joe, lib):
    c = lib.load("GOOD")
    bent = dataclasses.replace(c, dof=c.dof.copy())
    bent.dof[:, DOF_INDEX["r_wrist_flexion"]] += np.radians(30.0)
    m = _metrics(c, joe, bent, joe)
    n = c.n_frames
    palm = m["palm_normal_deg"].reshape(n, 2)
    fingers = m["finger_direction_deg"].reshape(n, 2)
    np.testing.assert_allclose(palm[:, 1], 0.0, atol=1e-5)                 # the left hand did not move
    turned = np.maximum(palm[:, 0], fingers[:, 0])
    np.testing.assert_allclose(turned, 30.0, atol=1e-4)


def test_hand_shape_error_counts_only_frames_without_contact(joe, lib):
    c = lib.load("EYE")
    curled = dataclasses.replace(c, dof=c.dof.copy())
    curled.dof[:, DOF_INDEX["r_middle1_flexion"]] += np.radians(20.0)
    m = _metrics(c, joe, curled, joe)
    assert m["hand_shape_free_deg"].max() == pytest.approx(20.0)
    contact = _metrics(c, joe, c, joe)["contact_frames"]
    # 25 right-hand DOF on each free frame, 25 left-hand DOF on every frame
    assert m["hand_shape_free_deg"].size == 25 * (c.n_frames - contact) + 25 * c.n_frames


def test_prf_known_values():
    assert prf(8, 2, 0) == {"tp": 8, "fp": 2, "fn": 0, "precision": 0.8, "recall": 1.0, "f1": pytest.approx(16 / 18)}
    assert prf(0, 0, 0)["f1"] is None


def test_body_drift(joe, lib):
    from core.model.characters import get_character
    lili = get_character("Lili")
    c = lib.load("GOOD")
    root = np.zeros((c.n_frames, 6))
    root[:, 0] = np.linspace(0.0, 0.1, c.n_frames)                       # 10 cm to the side
    moving = dataclasses.replace(c, root=root)
    assert body_drift(moving, joe, moving, joe) == pytest.approx(0.0, abs=1e-12)
    assert body_drift(moving, joe, c, joe) == pytest.approx(0.1)
    from core.evaluation.contacts import _stature
    assert body_drift(moving, joe, c, lili) == pytest.approx(0.1 * _stature(lili) / _stature(joe))


def test_penetration_known_depths(joe, lib):
    q = np.zeros((1, 70))
    rest = forward(joe, q)
    assert penetration(joe, rest)["head"][0] == 0.0 and penetration(joe, rest)["torso"][0] == 0.0
    centre, half = torso_box(joe)
    j = JOINT_INDEX["vl1"]
    world = rest.positions[0, j] + rest.rotations[0, j] @ (centre + np.array([0.0, 0.0, half[2] - 0.005]))
    po = joe.point_offset.copy()
    w = JOINT_INDEX["r_wrist"]
    po[POINT_INDEX["r_palm_centre_pt"]] = rest.rotations[0, w].T @ (world - rest.positions[0, w])
    moved = joe.copy(point_offset=po)
    assert penetration(moved, forward(moved, q))["torso"][0] == pytest.approx(0.005, abs=1e-9)
    # a finger segment through the head is seen although no sensitive point is inside
    sleep = forward(joe, lib.load("SLEEP").dof)
    from core.model.volumes import hand_probes
    assert hand_probes(sleep).shape[1] > 44 and penetration(joe, sleep)["head"].max() > 0.0
