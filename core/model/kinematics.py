"""Forward kinematics, vectorised over frames.

``forward(character, dof)`` takes an ``(N, n_dof)`` array of DOF values in
radians and returns world rotations ``(N, n_joints, 3, 3)``, world joint
positions ``(N, n_joints, 3)`` and world sensitive-point positions
``(N, 55, 3)``.  Conventions: see :mod:`core.model.transforms` and
:mod:`core.model.skeleton`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .skeleton import DOFS, JOINT_NAMES, N_DOF, PARENT
from .transforms import matrix_from_axis_angle

# Precompute per-joint DOF lists with principal-axis indices and signs.
_JOINT_DOF_AXES = []
for _j in JOINT_NAMES:
    lst = []
    for _i, _d in enumerate(DOFS):
        if _d.joint == _j:
            ax = np.array(_d.axis)
            k = int(np.argmax(np.abs(ax)))
            lst.append((_i, k, float(np.sign(ax[k]))))
    _JOINT_DOF_AXES.append(lst)


@dataclass
class Pose:
    """World-space result of forward kinematics for N frames."""

    rotations: np.ndarray   # (N, J, 3, 3)
    positions: np.ndarray   # (N, J, 3)
    points: np.ndarray      # (N, 55, 3)


def check_dof(dof) -> np.ndarray:
    """Return DOF values as float64 (N, n_dof); accepts a single frame (n_dof,)."""
    a = np.asarray(dof, dtype=np.float64)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != N_DOF:
        raise ValueError(f"Expected DOF array of shape (N, {N_DOF}), got {np.shape(dof)}")
    return a


_DOF_AXIS = np.array([int(np.argmax(np.abs(d.axis))) for d in DOFS])
_DOF_SIGN = np.array([float(np.sign(d.axis[k])) for d, k in zip(DOFS, _DOF_AXIS)])


def dof_rotations(dof: np.ndarray) -> np.ndarray:
    """Rotation matrix of every single DOF, (N, n_dof, 3, 3), built in one pass."""
    a = dof * _DOF_SIGN
    c, s = np.cos(a), np.sin(a)
    n = dof.shape[0]
    out = np.zeros((n, N_DOF, 3, 3))
    d = np.arange(N_DOF)
    k = _DOF_AXIS
    i, j = (k + 1) % 3, (k + 2) % 3
    out[:, d, k, k] = 1.0
    out[:, d, i, i] = c
    out[:, d, j, j] = c
    out[:, d, i, j] = -s
    out[:, d, j, i] = s
    return out


def _groups():
    """Joints grouped by DOF count (for batched local rotations) and by tree depth."""
    by_count = {}
    for j, lst in enumerate(_JOINT_DOF_AXES):
        if lst:
            by_count.setdefault(len(lst), []).append((j, [i for i, _k, _s in lst]))
    count_groups = [(np.array([j for j, _ in g]), np.array([d for _, d in g]))
                    for _, g in sorted(by_count.items())]
    depth = np.zeros(len(JOINT_NAMES), dtype=int)
    for j, p in enumerate(PARENT):
        depth[j] = 0 if p < 0 else depth[p] + 1
    levels = [np.nonzero(depth == d)[0] for d in range(1, depth.max() + 1)]
    return count_groups, levels


_COUNT_GROUPS, _LEVELS = _groups()


def local_rotations(dof: np.ndarray) -> np.ndarray:
    """Local joint rotations (N, J, 3, 3) from DOF values (N, n_dof) in radians."""
    dof = check_dof(dof)
    n = dof.shape[0]
    Rd = dof_rotations(dof)
    out = np.broadcast_to(np.eye(3), (n, len(JOINT_NAMES), 3, 3)).copy()
    for joints, dofs in _COUNT_GROUPS:
        R = Rd[:, dofs[:, 0]]
        for c in range(1, dofs.shape[1]):
            R = R @ Rd[:, dofs[:, c]]
        out[:, joints] = R
    return out


def forward(character, dof, joints_only: bool = False) -> Pose:
    """World transforms of all joints and all sensitive points for all frames."""
    dof = check_dof(dof)
    local = local_rotations(dof)
    n = dof.shape[0]
    J = len(JOINT_NAMES)
    rot = np.empty((n, J, 3, 3))
    pos = np.empty((n, J, 3))
    off = character.offsets
    rot[:, 0] = local[:, 0]
    pos[:, 0] = off[0]
    for js in _LEVELS:          # joints of one tree depth at a time
        ps = PARENT[js]
        Rp = rot[:, ps]
        rot[:, js] = Rp @ local[:, js]
        pos[:, js] = pos[:, ps] + (Rp @ off[js][..., None])[..., 0]
    if joints_only:
        return Pose(rot, pos, np.empty((n, 0, 3)))
    pj = character.point_joint
    pts = pos[:, pj] + (rot[:, pj] @ character.point_offset[..., None])[..., 0]
    return Pose(rot, pos, pts)


def rest_points(character) -> np.ndarray:
    """World positions of the sensitive points in the rest pose, (55, 3)."""
    return forward(character, np.zeros(N_DOF)).points[0]


def limit_violations(character, dof, tol: float = 1e-9) -> np.ndarray:
    """Boolean (N, n_dof): where a DOF lies outside the character's limits."""
    dof = check_dof(dof)
    lo, hi = character.limits[:, 0], character.limits[:, 1]
    return (dof < lo - tol) | (dof > hi + tol)


def clamp_to_limits(character, dof) -> np.ndarray:
    dof = check_dof(dof)
    return np.clip(dof, character.limits[:, 0], character.limits[:, 1])


__all__ = ["Pose", "forward", "local_rotations", "rest_points", "limit_violations",
           "clamp_to_limits", "check_dof", "matrix_from_axis_angle"]
