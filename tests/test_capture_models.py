"""Glove and tracker body models: mapping, calibration, reconstruction and its inverse."""

import json

import numpy as np
import pytest

from core.capture.armmodel import (TrackerCalibration, TrackerRig, chain_forward, decompose,
                                   default_assignment, parse_assignment)
from core.capture.handmodel import (DIP_FROM_PIP, GloveCalibration, GuidedCalibration,
                                    REFERENCE_POSES, forward_matrix, glove_dofs,
                                    load_glove_calibration, performer_file,
                                    reconstruction_matrix, reference_pose_dof)
from core.capture.motion import SyntheticMotion
from core.model.characters import get_character
from core.errors import FormatError
from core.model.kinematics import forward, local_rotations
from core.model.skeleton import DOF_INDEX, JOINT_INDEX, N_DOF, dof, hand_dofs


def random_hand(rng, side):
    d = np.zeros(N_DOF)
    for i in hand_dofs(side):
        d[i] = np.radians(rng.uniform(0, 40))
    for name in ("thumb1_flexion", "middle1_abduction", "index1_roll", "middle1_roll",
                 "ring1_roll", "pinky1_roll"):
        d[dof(f"{side}_{name}")] = 0.0     # the glove does not measure these
    d[dof(f"{side}_wrist_flexion")] = np.radians(rng.uniform(-40, 40))
    d[dof(f"{side}_wrist_deviation")] = np.radians(rng.uniform(-20, 10))
    return d


@pytest.mark.parametrize("side", ["l", "r"])
def test_22_sensor_mapping_reconstructs_every_measured_dof(side):
    rng = np.random.default_rng(1)
    F, G = forward_matrix(22, side), reconstruction_matrix(22, side)
    for _ in range(5):
        d = np.degrees(random_hand(rng, side))
        np.testing.assert_allclose(G @ (F @ d), d, atol=1e-9)
    assert len(glove_dofs(22, side)) == 21 and len(glove_dofs(22, side, wrist=False)) == 19


def test_18_sensor_glove_derives_dip_from_pip():
    F, G = forward_matrix(18, "r"), reconstruction_matrix(18, "r")
    d = np.zeros(N_DOF)
    d[dof("r_ring2_flexion")] = 60.0
    d[dof("r_ring3_flexion")] = 10.0        # not sensed on an 18-sensor glove
    out = G @ (F @ d)
    assert out[dof("r_ring3_flexion")] == pytest.approx(60.0 * DIP_FROM_PIP)
    assert out[dof("r_ring2_flexion")] == pytest.approx(60.0)


def test_5dt_synergy_model():
    F, G = forward_matrix(5, "r"), reconstruction_matrix(5, "r")
    fist = np.degrees(reference_pose_dof("fist", "r"))
    for k in (0.0, 0.3, 1.0):          # curls of a fist's shape come back unchanged
        out = G @ (F @ (k * fist))
        curled = [dof(f"r_{d}{j}_flexion") for d in ("index", "middle", "ring", "pinky") for j in (1, 2, 3)]
        np.testing.assert_allclose(out[curled], k * fist[curled], atol=1e-4)
        assert out[dof("r_thumb3_flexion")] == pytest.approx(k * fist[dof("r_thumb3_flexion")], abs=1e-4)
    d = np.zeros(N_DOF)
    d[dof("r_index1_flexion")] = 90.0                 # any curl keeps its total
    assert (F @ (G @ (F @ d)))[1] == pytest.approx(90.0)
    cal = GloveCalibration(5, side="r")
    assert (cal.raw_min, cal.raw_max) == (0, 255)
    assert cal.raw(cal.offset).tolist() == [0] * 5 and cal.raw(cal.offset + cal.gain).tolist() == [255] * 5


def test_relative_abduction_sensors():
    F = forward_matrix(22, "l")
    d = np.zeros(N_DOF)
    d[dof("l_index1_abduction")], d[dof("l_ring1_abduction")], d[dof("l_pinky1_abduction")] = 10, 5, 20
    a = F @ d
    assert a[10] == 10 and a[14] == 5 and a[18] == 15       # spreads between neighbours


def test_glove_calibration_round_trip_within_resolution_and_file(tmp_path):
    cal = GloveCalibration(22, performer="Ana", side="l")
    angles = cal.offset + cal.gain * np.linspace(0.0, 0.99, 22)   # raw 1..254 covers [0, 253/254]
    back = cal.angles(cal.raw(angles))
    assert np.all(np.abs(back - angles) <= cal.resolution_deg / 2 + 1e-9)
    assert cal.raw(np.full(22, 1e4)).max() == 254 and cal.raw(np.full(22, -1e4)).min() == 1
    path = performer_file(tmp_path, "Ana María", "l")
    assert path.name == "Ana_Mar_a.l.glove.json"
    cal.save(path)
    again = load_glove_calibration(path)
    np.testing.assert_allclose(again.gain, cal.gain)
    assert again.side == "l" and again.performer == "Ana"
    path.write_text(json.dumps({"format": "signretarget-glove-calibration", "n_sensors": 22,
                                "gain_deg": [0] * 22, "offset_deg": [0] * 22}))
    with pytest.raises(FormatError, match="gain is zero"):
        load_glove_calibration(path)
    path.write_text("{not json")
    with pytest.raises(FormatError, match="invalid JSON"):
        load_glove_calibration(path)


@pytest.mark.parametrize("n", [22, 18])
def test_guided_calibration_recovers_the_performer(n):
    rng = np.random.default_rng(4)
    default = GloveCalibration(n, side="r")
    # another performer's glove: every sensor still covers its range, with other gains and zeros
    truth = GloveCalibration(n, gain=default.gain * rng.uniform(1.0, 1.25, n),
                             offset=default.offset - rng.uniform(0, 8, n), side="r")
    F = forward_matrix(n, "r")
    guided = GuidedCalibration(n, "r", performer="Bo")
    for name, _ in guided.steps:
        angles = F @ np.degrees(reference_pose_dof(name, "r"))
        guided.add(name, [truth.raw(angles + rng.normal(0, 0.2, n)) for _ in range(20)])
    assert guided.missing() == []
    fit = guided.fit()
    assert guided.unfitted == ["palm_arch"]
    k = [i for i in range(n) if i != (19 if n == 22 else 15)]
    probe = np.array([30.0] * n)
    raw = truth.raw(probe)
    err = np.abs(fit.angles(raw) - truth.angles(raw))[k]
    assert err.max() < 1.0, err                   # degrees, over the whole sensor range
    assert fit.method.startswith("guided") and len(REFERENCE_POSES) == 5


def test_chain_forward_equals_forward():
    c = get_character("Lisa")
    d = np.stack([SyntheticMotion().dof_at(t) for t in (0.3, 1.1, 2.9)])
    pose = forward(c, d, joints_only=True)
    rot, pos = chain_forward(c, d, ["r_wrist", "l_elbow", "vl1"])
    for j in rot:
        np.testing.assert_allclose(rot[j], pose.rotations[:, JOINT_INDEX[j]], atol=1e-12)
        np.testing.assert_allclose(pos[j], pose.positions[:, JOINT_INDEX[j]], atol=1e-12)


def test_decompose_inverts_every_joint():
    rng = np.random.default_rng(2)
    d = np.zeros(N_DOF)
    names = [n for n in DOF_INDEX if any(n.startswith(p) for p in (
        "chest_", "l_shoulder", "r_shoulder", "l_elbow", "r_elbow", "l_wrist", "r_wrist"))]
    for n in names:
        d[DOF_INDEX[n]] = np.radians(rng.uniform(-60, 60))
    local = local_rotations(d)[0]
    for j in ("vl1", "l_shoulder", "r_shoulder", "l_elbow", "r_elbow", "l_wrist", "r_wrist"):
        for i, v in decompose(j, local[JOINT_INDEX[j]]).items():
            assert v == pytest.approx(d[i], abs=1e-9)


@pytest.mark.parametrize("side,stations", [("r", 3), ("l", 3), ("r", 4), ("l", 2)])
def test_tracker_alignment_and_reconstruction_invert_the_rig(side, stations):
    joe = get_character("Joe")
    assign = default_assignment(range(1, stations + 1), side)
    rig = TrackerRig.default(assign, seed=stations)
    cal = TrackerCalibration(dict(assign))
    rest = rig.sensor_poses(joe, np.zeros(N_DOF))
    cal.align_rest({st: R for st, (_, R) in rest.items()})
    d = SyntheticMotion().dof_at(1.7)
    if stations == 4:
        d[dof("chest_flexion")], d[dof("chest_rotation")] = 0.2, -0.3
    poses = rig.sensor_poses(joe, d)
    out = cal.reconstruct({st: R[0] for st, (_, R) in poses.items()})
    assert sorted(out) == cal.dof_indices()
    for i, v in out.items():
        assert v == pytest.approx(d[i], abs=1e-9)
    if stations == 2:          # no hand sensor: the wrist is left to the glove
        assert dof(f"{side}_wrist_flexion") not in out


def test_tracker_calibration_file_round_trip_and_errors():
    cal = TrackerCalibration(parse_assignment("1=upper_arm, 2=forearm, 3=hand, 4=chest", "l"))
    assert cal.assignment == {1: "l_shoulder", 2: "l_elbow", 3: "l_wrist", 4: "vl1"}
    cal.mounting = {st: np.eye(3) for st in cal.assignment}
    again = TrackerCalibration.from_dict(json.loads(json.dumps(cal.to_dict())))
    assert again.aligned and again.assignment == cal.assignment
    with pytest.raises(FormatError, match="rotation"):
        TrackerCalibration.from_dict({"assignment": {"1": "l_elbow"}, "mounting": {"1": [[2, 0, 0]] * 3}})
    with pytest.raises(ValueError, match="segment"):
        parse_assignment("1=knee", "l")
