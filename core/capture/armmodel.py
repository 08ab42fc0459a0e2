"""Tracker sensors <-> arm DOF: body calibration, reconstruction and its inverse.

Frames: the tracker reports each sensor's rotation ``Q`` (sensor to
transmitter) and position in the transmitter frame.  ``A`` (3x3) maps
transmitter axes into the world frame of :mod:`core.model.transforms` (Y up, the
performer faces +Z, left is +X); the default is a FASTRAK transmitter with x
forward, y to the performer's right, z down.  A sensor taped on a segment has
a fixed mounting ``M`` (segment frame in the sensor frame), so the segment's
world rotation is ``W = A Q M``.  Every joint frame is world-aligned in the
rest pose, so one rest-pose sample gives ``M = (A Q_rest)^T`` and then

    local = W_parent^T W_child = A Q_p,rest Q_p^T Q_c Q_c,rest^T A^T,

decomposed into the joint's DOF axes and signs (:mod:`core.model.skeleton`) with
:func:`core.model.transforms.euler_from_matrix` (shoulder, chest: three DOF) or
:func:`core.model.transforms.euler_two_from_matrix` (elbow, wrist: two).  A
shoulder's parent is the chest (``vl1``): without a chest sensor the chest is
taken as upright and still, so arm DOF are chest-relative only with one.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import FormatError
from ..model.skeleton import DOFS, JOINT_DOFS, JOINT_INDEX, JOINT_NAMES, N_DOF, PARENT
from ..model.transforms import (euler_from_matrix, euler_two_from_matrix, matrix_from_axis_angle,
                          matrix_from_axis_index)

SEGMENTS = {"chest": "vl1", "upper_arm": "shoulder", "forearm": "elbow", "hand": "wrist"}
#: transmitter x forward (+Z), y to the performer's right (-X), z down (-Y)
FASTRAK_TRANSMITTER = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])


def segment_joint(segment: str, side: str) -> str:
    """Skeleton joint a segment name stands for: ``upper_arm`` on ``l`` -> ``l_shoulder``."""
    if segment in JOINT_INDEX:
        return segment
    if segment not in SEGMENTS:
        raise ValueError(f"unknown body segment {segment!r} (one of {', '.join(SEGMENTS)})")
    j = SEGMENTS[segment]
    return j if j == "vl1" else f"{side}_{j}"


def parse_assignment(text: str, side: str) -> dict[int, str]:
    """``"1=upper_arm,2=forearm,3=hand"`` -> {station: joint name}."""
    out = {}
    for part in filter(None, (p.strip() for p in text.split(","))):
        st, _, seg = part.partition("=")
        if not st.strip().isdigit() or not seg:
            raise ValueError(f"bad station assignment {part!r} (expected N=segment)")
        out[int(st)] = segment_joint(seg.strip(), side)
    return out


def default_assignment(stations, side: str) -> dict[int, str]:
    """Stations in order: upper arm, forearm, hand, then the chest (a fourth sensor)."""
    segs = ["upper_arm", "forearm", "hand", "chest"]
    return {st: segment_joint(segs[i], side) for i, st in enumerate(sorted(stations)[:4])}


def _joint_axes(joint: str):
    """[(dof index, axis index, sign)] in application order."""
    out = []
    for i in JOINT_DOFS[joint]:
        ax = np.array(DOFS[i].axis)
        k = int(np.argmax(np.abs(ax)))
        out.append((i, k, float(np.sign(ax[k]))))
    return out


def decompose(joint: str, local: np.ndarray) -> dict[int, float]:
    """DOF values (radians) of ``joint`` from its local rotation (3, 3)."""
    axes = _joint_axes(joint)
    order = "".join("XYZ"[k] for _, k, _ in axes)
    if len(axes) == 3:
        ang = euler_from_matrix(local, order)
    elif len(axes) == 2:
        ang = euler_two_from_matrix(local, order)
    else:
        raise ValueError(f"joint {joint} has {len(axes)} DOF")
    return {i: s * float(a) for (i, _, s), a in zip(axes, ang)}


def chordal_mean(rotations) -> np.ndarray:
    """The rotation nearest (Frobenius) to the mean of several rotations (k, 3, 3)."""
    U, _, Vt = np.linalg.svd(np.mean(np.asarray(rotations), axis=0))
    R = U @ Vt
    if np.linalg.det(R) < 0:
        U[:, -1] *= -1
        R = U @ Vt
    return R


@dataclass
class TrackerCalibration:
    """Which station sits on which segment, and how (saved with every take).

    ``assignment`` {station: joint name}; ``transmitter`` the 3x3 ``A``;
    ``mounting`` {station: 3x3 ``M``}, filled by :meth:`align_rest`.
    """

    assignment: dict
    transmitter: np.ndarray = field(default_factory=lambda: FASTRAK_TRANSMITTER.copy())
    mounting: dict = field(default_factory=dict)

    @property
    def aligned(self) -> bool:
        return all(st in self.mounting for st in self.assignment)

    @property
    def joints(self) -> list[str]:
        """Assigned joints, parents before children."""
        return sorted(self.assignment.values(), key=JOINT_INDEX.__getitem__)

    def align_rest(self, samples: dict) -> None:
        """Mountings from rest-pose samples {station: rotations (k, 3, 3) or (3, 3)}."""
        missing = [st for st in self.assignment if st not in samples or not len(samples[st])]
        if missing:
            raise ValueError(f"no rest-pose samples from station(s) {missing}")
        for st in self.assignment:
            R = np.asarray(samples[st], dtype=np.float64)
            Q = chordal_mean(R.reshape(-1, 3, 3))
            self.mounting[st] = (self.transmitter @ Q).T

    def dof_indices(self) -> list[int]:
        """DOF this tracker sets."""
        by_joint = {j: st for st, j in self.assignment.items()}
        out = []
        for j in self.joints:
            p = JOINT_NAMES[PARENT[JOINT_INDEX[j]]]
            if p in by_joint or p in ("vl1", "HumanoidRoot"):
                out += JOINT_DOFS[j]
        return sorted(out)

    def reconstruct(self, rotations: dict) -> dict[int, float]:
        """DOF values (radians) from sensor rotations {station: (3, 3)} (sensor to transmitter)."""
        A = self.transmitter
        world = {}
        for st, j in self.assignment.items():
            if st in rotations and st in self.mounting:
                world[j] = A @ rotations[st] @ self.mounting[st]
        out = {}
        for j in self.joints:
            if j not in world:
                continue
            p = JOINT_NAMES[PARENT[JOINT_INDEX[j]]]
            if p in world:
                Wp = world[p]
            elif p in ("vl1", "HumanoidRoot"):
                Wp = np.eye(3)
            else:
                continue
            out.update(decompose(j, Wp.T @ world[j]))
        return out

    def to_dict(self) -> dict:
        return {"assignment": {str(k): v for k, v in sorted(self.assignment.items())},
                "transmitter": np.round(self.transmitter, 9).tolist(),
                "mounting": {str(k): np.round(v, 9).tolist() for k, v in sorted(self.mounting.items())}}

    @classmethod
    def from_dict(cls, d, path=None) -> "TrackerCalibration":
        try:
            a = {int(k): str(v) for k, v in d["assignment"].items()}
            bad = [v for v in a.values() if v not in JOINT_INDEX]
            if bad:
                raise ValueError(f"unknown joint {bad[0]!r}")
            A = _rotation(d.get("transmitter", FASTRAK_TRANSMITTER.tolist()))
            m = {int(k): _rotation(v) for k, v in (d.get("mounting") or {}).items()}
        except (KeyError, TypeError, ValueError, AttributeError) as e:
            raise FormatError(f"bad tracker calibration: {e}", path) from None
        return cls(a, A, m)


def _rotation(v) -> np.ndarray:
    R = np.asarray(v, dtype=np.float64)
    if R.shape != (3, 3) or not np.all(np.isfinite(R)) or not np.allclose(R @ R.T, np.eye(3), atol=1e-5):
        raise ValueError("not a 3x3 rotation matrix")
    return R


@dataclass
class TrackerRig:
    """The emulator's physical setup: where the transmitter is, how sensors are taped on.

    ``origin`` transmitter position in the world (m); ``offsets`` sensor
    position in its segment frame (m); ``mounting`` the true ``M`` per station.
    """

    assignment: dict
    transmitter: np.ndarray = field(default_factory=lambda: FASTRAK_TRANSMITTER.copy())
    origin: np.ndarray = field(default_factory=lambda: np.array([0.0, 1.15, 0.35]))
    mounting: dict = field(default_factory=dict)
    offsets: dict = field(default_factory=dict)

    @classmethod
    def default(cls, assignment: dict, seed: int = 7) -> "TrackerRig":
        """Sensors taped on at a few tens of degrees off the segment axes (seeded)."""
        rng = np.random.default_rng(seed)
        mounting, offsets = {}, {}
        for st, j in assignment.items():
            axis = rng.normal(size=3)
            axis /= np.linalg.norm(axis)
            mounting[st] = matrix_from_axis_angle(axis, np.radians(rng.uniform(10, 40)))
            offsets[st] = np.array([0.0, -0.08, 0.03]) if j != "vl1" else np.array([0.0, 0.1, 0.1])
        return cls(dict(assignment), mounting=mounting, offsets=offsets)

    def sensor_poses(self, character, dof) -> dict:
        """{station: (positions (N, 3) m, rotations (N, 3, 3))} in the transmitter frame."""
        rot, pos = chain_forward(character, dof, list(self.assignment.values()))
        A = self.transmitter
        out = {}
        for st, j in self.assignment.items():
            W = rot[j]
            Q = A.T @ W @ self.mounting[st].T
            p = pos[j] + W @ self.offsets[st]
            out[st] = ((p - self.origin) @ A, Q)
        return out


def chain_forward(character, dof, joints) -> tuple[dict, dict]:
    """World rotations (N, 3, 3) and positions (N, 3) of ``joints`` and their ancestors only.

    The same result as :func:`core.model.kinematics.forward` for those joints, at a
    fraction of the cost (an emulator computes one frame per record).
    """
    dof = np.asarray(dof, dtype=np.float64).reshape(-1, N_DOF)
    need = []
    for j in joints:
        k = JOINT_INDEX[j]
        while k >= 0 and k not in need:
            need.append(k)
            k = PARENT[k]
    rot, pos = {}, {}
    n = dof.shape[0]
    for k in sorted(need):
        R = None
        for i, ax, sign in _joint_axes(JOINT_NAMES[k]):
            Ri = matrix_from_axis_index(ax, sign * dof[:, i])
            R = Ri if R is None else R @ Ri
        if R is None:
            R = np.tile(np.eye(3), (n, 1, 1))
        p = PARENT[k]
        if p < 0:
            rot[k], pos[k] = R, np.tile(character.offsets[k], (n, 1))
        else:
            rot[k] = rot[p] @ R
            pos[k] = pos[p] + rot[p] @ character.offsets[k]
    return ({JOINT_NAMES[k]: v for k, v in rot.items()},
            {JOINT_NAMES[k]: v for k, v in pos.items()})
