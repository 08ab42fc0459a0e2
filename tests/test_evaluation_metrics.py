"""Metrics on constructed cases with known answers."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from core.evaluation.metrics import clip_metrics, hand_penetration, head_penetration, jitter
from core.model.kinematics import forward
from core.retarget import direct
from core.model.skeleton import JOINT_INDEX, dof

pytestmark = pytest.mark.filterwarnings("ignore")


def test_identity_has_no_error(joe, lib):
    c = lib.load("EYE")
    m = clip_metrics(c, joe, c, joe)
    assert m.active.any()
    assert_allclose(m.errors, 0.0, atol=1e-9)
    assert m.same_pair.all() and m.limit_violations == 0
    assert m.hand_shape_deg.max() == 0.0 and m.jitter == m.source_jitter > 0


def test_head_moved_up_by_10mm_gives_10mm_error_on_head_contacts(joe, lib):
    off = joe.offsets.copy()
    off[JOINT_INDEX["skullbase"], 1] += 0.010
    target = joe.copy(offsets=off, name="JoeTallNeck")
    for gloss in ("EYE", "NOSE", "CHIN"):
        c = lib.load(gloss)
        m = clip_metrics(c, joe, direct(c, target), target)
        head = m.active[:, 1]                      # r-head relation
        assert head.sum() >= 5
        assert_allclose(m.key_error_mm[head, 1], 10.0, atol=1e-6)
        assert np.all(np.isnan(m.key_error_mm[~m.active]))


def test_contact_moved_from_eye_to_nose_changes_the_pair(joe, lib):
    eye, nose = lib.load("EYE"), lib.load("NOSE")
    assert eye.n_frames == nose.n_frames
    m = clip_metrics(eye, joe, nose, joe)
    a, b = eye.extra["contacts"][0]["frames"]
    assert not m.same_pair[a:b + 1, 1].any()
    # eye to nose tip on Joe: 3 cm sideways, 4.5 cm down, 2.7 cm forward
    assert np.all(m.key_error_mm[a:b + 1, 1] > 30.0)


def test_limit_violations_are_counted(joe, lib):
    c = lib.load("EYE")
    lim = joe.limits.copy()
    k = dof("r_elbow_flexion")
    lim[k, 1] = np.radians(60.0)
    target = joe.copy(limits=lim, name="StiffElbow")
    m = clip_metrics(c, joe, c, target)
    assert m.limit_violations == int((c.dof[:, k] > np.radians(60.0) + 1e-9).sum()) > 0


def test_jitter_of_a_single_spike(joe):
    q = np.zeros((10, 70))
    q[5, dof("l_elbow_flexion")] = 0.01
    assert jitter(q, 30.0) == pytest.approx(0.02 * 900.0)
    assert jitter(q[:2], 30.0) == 0.0


def test_hand_shape_deviation(joe, lib):
    c = lib.load("GOOD")
    t = c.copy()
    t.dof[:, dof("r_index2_flexion")] += np.radians(10.0)
    m = clip_metrics(c, joe, t, joe)
    assert_allclose(m.hand_shape_deg, 10.0, atol=1e-9)
    assert not m.active.any() and m.summary()["key_error_median_mm"] is None


def test_head_penetration_known_depth(joe, lib):
    c = lib.load("EYE")
    f = c.extra["contacts"][0]["frames"][0]
    pose = forward(joe, c.dof[f:f + 1])
    from core.model.character import POINT_INDEX
    tip = pose.points[0, POINT_INDEX["r_carpal_distal_phalanx_2_tip"]]
    wrist = pose.positions[0, JOINT_INDEX["r_wrist"]]
    u = (tip - wrist) / np.linalg.norm(tip - wrist)
    r = 0.03
    centre = tip + u * (r - 0.005)            # a small sphere 5 mm around the fingertip, beyond it
    body = dict(joe.body)
    body["head"] = {"centre": (centre - pose.positions[0, JOINT_INDEX["skullbase"]]).tolist(),
                    "radii": [r, r, r]}
    ball = joe.copy(body=body)
    assert head_penetration(ball, pose)[0] == pytest.approx(0.005, abs=1e-9)
    assert head_penetration(joe, forward(joe, np.zeros(70)))[0] == 0.0


def test_hand_penetration_known_depth(joe):
    from core.model.character import POINT_INDEX
    q = np.zeros((1, 70))
    pose = forward(joe, q)
    assert hand_penetration(joe, pose)[0] == 0.0          # hands apart at rest
    palm = joe.body["palm"]
    Rl, pl = pose.rotations[0, JOINT_INDEX["l_wrist"]], pose.positions[0, JOINT_INDEX["l_wrist"]]
    # 4 mm under the palmar surface of the left palm box (palmar = -X of the left wrist frame)
    local = np.array([-(palm["thickness"] / 2 - 0.004), -0.55 * palm["length"], 0.0])
    world = pl + Rl @ local
    Rr, pr = pose.rotations[0, JOINT_INDEX["r_wrist"]], pose.positions[0, JOINT_INDEX["r_wrist"]]
    po = joe.point_offset.copy()
    po[POINT_INDEX["r_hypothenar_pt"]] = Rr.T @ (world - pr)
    moved = joe.copy(point_offset=po)
    assert hand_penetration(moved, forward(moved, q))[0] == pytest.approx(0.004, abs=1e-9)


def test_clips_of_different_length_are_refused(joe, lib):
    with pytest.raises(ValueError, match="differ in length"):
        clip_metrics(lib.load("EYE"), joe, lib.load("GOOD"), joe)
    with pytest.raises(ValueError, match="influence"):
        clip_metrics(lib.load("EYE"), joe, lib.load("EYE"), joe, influence=float("nan"))
