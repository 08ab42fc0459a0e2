import numpy as np
from numpy.testing import assert_allclose

from core.model.kinematics import forward, limit_violations, clamp_to_limits
from core.model.skeleton import DOF_NAMES, JOINT_INDEX, N_DOF, arm_dofs, dof, hand_dofs
from core.model import transforms as T

J = JOINT_INDEX


def pose(**kw):
    q = np.zeros(N_DOF)
    for k, v in kw.items():
        q[dof(k)] = np.radians(v)
    return q


def test_dof_counts():
    assert len(arm_dofs("l")) == 32 and len(arm_dofs("r")) == 32
    assert len(hand_dofs("l")) == 25
    assert N_DOF == 70 and len(set(DOF_NAMES)) == N_DOF


def test_rest_pose_is_offsets(joe):
    p = forward(joe, np.zeros(N_DOF))
    assert_allclose(p.positions[0], joe.rest_joint_positions())
    assert_allclose(p.rotations[0], np.broadcast_to(np.eye(3), p.rotations[0].shape))


def test_shoulder_flexion_raises_arm_forward(joe):
    p = forward(joe, pose(l_shoulder_flexion=90, r_shoulder_flexion=90))
    for s in "lr":
        S, E = p.positions[0, J[f"{s}_shoulder"]], p.positions[0, J[f"{s}_elbow"]]
        assert_allclose(E - S, [0, 0, joe.upper_arm(s)], atol=1e-12)


def test_abduction_is_sideways_on_both_sides(joe):
    p = forward(joe, pose(l_shoulder_abduction=90, r_shoulder_abduction=90))
    L = p.positions[0, J["l_elbow"]] - p.positions[0, J["l_shoulder"]]
    R = p.positions[0, J["r_elbow"]] - p.positions[0, J["r_shoulder"]]
    assert_allclose(L, [joe.upper_arm(), 0, 0], atol=1e-12)
    assert_allclose(R, [-joe.upper_arm("r"), 0, 0], atol=1e-12)


def test_elbow_flexion_hand_computed(joe):
    # arm forward, elbow 90: forearm points up
    p = forward(joe, pose(l_shoulder_flexion=90, l_elbow_flexion=90))
    W = p.positions[0, J["l_wrist"]] - p.positions[0, J["l_elbow"]]
    assert_allclose(W, [0, joe.forearm(), 0], atol=1e-12)
    # hanging arm, elbow 45: forearm forward-down
    p = forward(joe, pose(l_elbow_flexion=45))
    W = p.positions[0, J["l_wrist"]] - p.positions[0, J["l_elbow"]]
    c = joe.forearm() / np.sqrt(2)
    assert_allclose(W, [0, -c, c], atol=1e-12)


def test_internal_rotation_brings_forearm_to_midline(joe):
    for s, sign in (("l", -1), ("r", 1)):
        p = forward(joe, pose(**{f"{s}_elbow_flexion": 90, f"{s}_shoulder_rotation": 90}))
        W = p.positions[0, J[f"{s}_wrist"]] - p.positions[0, J[f"{s}_elbow"]]
        assert_allclose(W, [sign * joe.forearm(s), 0, 0], atol=1e-12)


def test_finger_flexion_curls_towards_palm(joe):
    from core.model.character import POINT_INDEX
    p0 = forward(joe, np.zeros(N_DOF)).points[0]
    p1 = forward(joe, pose(l_index1_flexion=90, r_index1_flexion=90)).points[0]
    for s, palm_dir in (("l", -1), ("r", 1)):
        k = POINT_INDEX[f"{s}_carpal_distal_phalanx_2_tip"]
        assert np.sign(p1[k, 0] - p0[k, 0]) == palm_dir


def test_vectorised_matches_per_frame(joe):
    rng = np.random.default_rng(1)
    lo, hi = joe.limits[:, 0], joe.limits[:, 1]
    q = rng.uniform(lo, hi, size=(7, N_DOF))
    batch = forward(joe, q)
    for i in range(7):
        one = forward(joe, q[i])
        assert_allclose(batch.points[i], one.points[0], atol=1e-12)
        assert_allclose(batch.rotations[i], one.rotations[0], atol=1e-12)


def test_limits(joe):
    q = pose(l_elbow_flexion=170, r_wrist_flexion=-90)
    v = limit_violations(joe, q)[0]
    assert v[dof("l_elbow_flexion")] and v[dof("r_wrist_flexion")] and v.sum() == 2
    c = clamp_to_limits(joe, q)[0]
    assert_allclose(np.degrees(c[dof("l_elbow_flexion")]), 150)
    assert not limit_violations(joe, c).any()


def test_euler_roundtrip():
    rng = np.random.default_rng(0)
    for order in ("XZY", "YZX", "XYZ", "ZXY", "ZYX", "YXZ"):
        a = rng.uniform(-1.4, 1.4, size=(50, 3))
        R = T.matrix_from_euler(a, order)
        assert_allclose(T.euler_from_matrix(R, order), a, atol=1e-9)


def test_quaternion_and_rotvec_roundtrip():
    rng = np.random.default_rng(2)
    rv = rng.normal(size=(100, 3))
    rv *= (np.pi - 1e-3) * rng.uniform(0, 1, (100, 1)) / np.linalg.norm(rv, axis=1, keepdims=True)
    R = T.matrix_from_rotvec(rv)
    assert_allclose(T.rotvec_from_matrix(R), rv, atol=1e-9)
    q = T.quaternion_from_matrix(R)
    assert_allclose(T.matrix_from_quaternion(q), R, atol=1e-12)
