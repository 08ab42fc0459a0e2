"""Authoring helpers: hand shapes, hand orientation, keyframe interpolation, posing by IK."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from core.authoring.handshapes import SHAPES, apply_shape, shape_dof
from core.authoring.ik import FINGERS_LOCAL, PALM_LOCAL, hand_rotation
from core.authoring.keyframes import Arm, At, AuthoringError, Contact, Key, Sign, build_clip, interpolate
from core.authoring.raw import raw_capture
from core.model.character import POINT_INDEX
from core.model.kinematics import forward, limit_violations
from core.model.skeleton import hand_dofs


@pytest.mark.parametrize("side", ["l", "r"])
def test_every_shape_is_within_limits(joe, side):
    for name in SHAPES:
        q = apply_shape(np.zeros(70), side, name)
        assert not limit_violations(joe, q).any(), name
        assert set(shape_dof(side, name)) == set(hand_dofs(side))


def test_unknown_shape_names_the_known_ones():
    with pytest.raises(KeyError, match="fist"):
        shape_dof("r", "spock")


def test_fist_closes_the_hand(joe):
    tip = POINT_INDEX["r_carpal_distal_phalanx_3_tip"]
    palm = POINT_INDEX["r_palm_centre_pt"]
    d = {n: np.linalg.norm(np.subtract(*forward(joe, apply_shape(np.zeros(70), "r", n)).points[0, [tip, palm]]))
         for n in ("flat", "fist")}
    assert d["fist"] < 0.5 * d["flat"]


@pytest.mark.parametrize("side", ["l", "r"])
def test_hand_rotation_points_fingers_and_palm(side):
    f, p = np.array([0.3, 1.0, -0.2]), np.array([0.0, 0.0, 1.0])
    R = hand_rotation(side, f, p)
    assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    assert_allclose(R @ FINGERS_LOCAL, f / np.linalg.norm(f), atol=1e-12)
    pp = p - (p @ f) / (f @ f) * f
    assert_allclose(R @ PALM_LOCAL[side], pp / np.linalg.norm(pp), atol=1e-12)


def test_interpolation_holds_and_never_overshoots():
    poses = np.zeros((4, 70))
    poses[1, 0] = 1.0
    poses[2, 0] = 1.0
    poses[3, 0] = -0.5
    q = interpolate([0.0, 0.3, 0.6, 1.0], poses, fps=30.0)
    assert q.shape == (31, 70)
    assert_allclose(q[9:19, 0], 1.0)                 # the hold between equal keys is exact
    assert q[:, 0].max() <= 1.0 + 1e-12 and q[:, 0].min() >= -0.5 - 1e-12
    with pytest.raises(ValueError):
        interpolate([0.0, 0.01], poses[:2])


def test_a_small_sign_touches_and_stays_in_limits(joe):
    tip = "carpal_distal_phalanx_2_tip"
    arm = Arm("index", tip, At("head", "menton_pt"), (0.0, 0.3, -1.0), (0.0, -1.0, 0.0))
    sign = Sign("T", "test", "hand-head", [Key(0.0), Key(0.4, r=arm), Key(0.7, r=arm), Key(1.0)],
                [Contact(0.4, 0.7, f"r_{tip}", "menton_pt")])
    clip = build_clip(joe, sign)
    pts = forward(joe, clip.dof).points
    d = np.linalg.norm(pts[12:22, POINT_INDEX[f"r_{tip}"]] - pts[12:22, POINT_INDEX["menton_pt"]], axis=-1)
    assert d.max() < 1e-4
    assert not limit_violations(joe, clip.dof).any()
    assert clip.extra["contacts"] == [{"frames": [12, 21], "points": [f"r_{tip}", "menton_pt"]}]


def test_unreachable_target_is_an_authoring_error(joe):
    far = Arm("index", "carpal_distal_phalanx_2_tip", At("body", "vl1", offset=(0.0, 0.0, 2.0)), (0, 0, 1), (0, -1, 0))
    with pytest.raises(AuthoringError, match="cannot reach"):
        build_clip(joe, Sign("FAR", "", "none", [Key(0.0), Key(0.5, r=far)]))


def test_raw_capture_is_seeded(joe):
    sign = Sign("R", "", "none", [Key(0.0), Key(1.0, r=Arm("fist"))])
    clip = build_clip(joe, sign)
    a, b, c = raw_capture(clip), raw_capture(clip), raw_capture(clip, seed=1)
    assert np.array_equal(a.dof, b.dof) and not np.array_equal(a.dof, c.dof)
    assert a.extra["raw"]["dropped_frames"]
