"""Forward kinematics, vectorised over frames.

``forward(character, dof)`` takes an ``(N, n_dof)`` array of DOF values in
radians and returns world rotations ``(N, n_joints, 3, 3)``, world joint
positions ``(N, n_joints, 3)`` and world sensitive-point positions
``(N, 55, 3)``.  Conventions: see :mod:`core.transforms` and
:mod:`core.skeleton`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .skeleton import DOFS, JOINT_NAMES, N_DOF, PARENT
from .transforms import matrix_from_axis_angle, matrix_from_axis_index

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


def local_rotations(dof: np.ndarray) -> np.ndarray:
    """Local joint rotations (N, J, 3, 3) from DOF values (N, n_dof) in radians."""
    dof = check_dof(dof)
    n = dof.shape[0]
    out = np.broadcast_to(np.eye(3), (n, len(JOINT_NAMES), 3, 3)).copy()
    for j, lst in enumerate(_JOINT_DOF_AXES):
        if not lst:
            continue
        R = None
        for i, k, s in lst:
            Ri = matrix_from_axis_index(k, s * dof[:, i])
            R = Ri if R is None else R @ Ri
        out[:, j] = R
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
    for j in range(J):
        p = PARENT[j]
        if p < 0:
            rot[:, j] = local[:, j]
            pos[:, j] = off[j]
        else:
            rot[:, j] = rot[:, p] @ local[:, j]
            pos[:, j] = pos[:, p] + rot[:, p] @ off[j]
    if joints_only:
        return Pose(rot, pos, np.empty((n, 0, 3)))
    pj = character.point_joint
    pts = pos[:, pj] + np.einsum("njab,jb->nja", rot[:, pj], character.point_offset)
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
