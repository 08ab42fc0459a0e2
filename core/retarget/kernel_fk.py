"""Compiled forward kinematics for a few frames (numba), beside the numpy reference.

:func:`forward` gives what :func:`core.model.kinematics.forward` gives -- world
rotations (N, J, 3, 3), joint positions (N, J, 3) and sensitive points
(N, P, 3) of DOF values (N, 70) in radians -- in one compiled loop over
frames and joints instead of ~40 array operations.  For the one to a few
frames of the streaming path that is ~10 microseconds instead of ~150.  The
results agree with the numpy reference to ~1e-15 m (numpy's matrix products
round differently: the two are not bit for bit equal; ``tests/test_kernel.py``).

With the numpy reference selected (:func:`.kernel.backend`) :func:`forward` is
the numpy one.  Conventions as in :mod:`core.model.kinematics`: a DOF turns
about its principal axis with its sign; within a joint the DOF rotations are
applied in order (intrinsic); the root's offset is its world position.
"""

from __future__ import annotations

import numpy as np

from ..model import kinematics
from ..model.kinematics import Pose, check_dof
from ..model.skeleton import JOINT_NAMES, PARENT
from . import kernel
from .kernel import njit


def _tables():
    """(joint order parents first, parent, DOF per joint (J, 3) padded with -1, DOF count
    per joint, principal axis per DOF, sign per DOF)."""
    J = len(JOINT_NAMES)
    order = np.concatenate([[0]] + list(kinematics._LEVELS)).astype(np.int64)
    dofs = np.full((J, 3), -1, np.int64)
    count = np.zeros(J, np.int64)
    for j, lst in enumerate(kinematics._JOINT_DOF_AXES):
        count[j] = len(lst)
        for c, (i, _k, _s) in enumerate(lst):
            dofs[j, c] = i
    return (order, np.asarray(PARENT, np.int64), dofs, count,
            kinematics._DOF_AXIS.astype(np.int64), kinematics._DOF_SIGN.astype(np.float64))


_ORDER, _PARENT, _DOFS, _COUNT, _AXIS, _SIGN = _tables()


@njit(cache=True)
def _dof_rotations(q, axis, sign, Rd):
    """Rotation matrix of every DOF of one frame q (n_dof,) into Rd (n_dof, 3, 3)."""
    for d in range(q.size):
        a = q[d] * sign[d]
        c, s = np.cos(a), np.sin(a)
        k = axis[d]
        i, j = (k + 1) % 3, (k + 2) % 3
        Rd[d, :, :] = 0.0
        Rd[d, k, k] = 1.0
        Rd[d, i, i] = c
        Rd[d, j, j] = c
        Rd[d, i, j] = -s
        Rd[d, j, i] = s


@njit(cache=True)
def _local(Rd, dofs, n, L, T):
    """The local rotation of a joint with ``n`` DOF ``dofs`` into L (3, 3) (T: scratch)."""
    for a in range(3):
        for b in range(3):
            L[a, b] = (1.0 if a == b else 0.0) if n == 0 else Rd[dofs[0], a, b]
    for c in range(1, n):
        R = Rd[dofs[c]]
        for a in range(3):
            for b in range(3):
                T[a, b] = L[a, 0] * R[0, b] + L[a, 1] * R[1, b] + L[a, 2] * R[2, b]
        L[:, :] = T


@njit(cache=True)
def _forward(dof, axis, sign, order, parent, dofs, count, off, pj, po, rot, pos, pts, points):
    """FK of every frame of dof (N, n_dof) into rot (N, J, 3, 3), pos (N, J, 3) and,
    with ``points``, pts (N, P, 3)."""
    Rd = np.empty((dof.shape[1], 3, 3))
    L, T = np.empty((3, 3)), np.empty((3, 3))
    for f in range(dof.shape[0]):
        _dof_rotations(dof[f], axis, sign, Rd)
        R, X = rot[f], pos[f]
        for o in range(order.size):
            j = order[o]
            _local(Rd, dofs[j], count[j], L, T)
            p = parent[j]
            if p < 0:
                R[j] = L
                X[j] = off[j]
                continue
            for a in range(3):
                for b in range(3):
                    R[j, a, b] = R[p, a, 0] * L[0, b] + R[p, a, 1] * L[1, b] + R[p, a, 2] * L[2, b]
                X[j, a] = X[p, a] + (R[p, a, 0] * off[j, 0] + R[p, a, 1] * off[j, 1] + R[p, a, 2] * off[j, 2])
        if not points:
            continue
        for k in range(pj.size):
            j = pj[k]
            for a in range(3):
                pts[f, k, a] = X[j, a] + (R[j, a, 0] * po[k, 0] + R[j, a, 1] * po[k, 1]
                                          + R[j, a, 2] * po[k, 2])


def forward(character, dof, joints_only: bool = False) -> Pose:
    """World transforms of all joints and sensitive points of ``character`` for DOF
    values ``dof`` (N, 70) or (70,) radians, as :func:`core.model.kinematics.forward`;
    compiled unless the numpy reference is selected."""
    if kernel.backend() != "numba":
        return kinematics.forward(character, dof, joints_only)
    dof = np.ascontiguousarray(check_dof(dof))
    n, J = dof.shape[0], len(JOINT_NAMES)
    P = 0 if joints_only else len(character.point_joint)
    rot, pos, pts = np.empty((n, J, 3, 3)), np.empty((n, J, 3)), np.empty((n, P, 3))
    c = np.ascontiguousarray
    _forward(dof, _AXIS, _SIGN, _ORDER, _PARENT, _DOFS, _COUNT, c(character.offsets, dtype=np.float64),
             c(character.point_joint, dtype=np.int64), c(character.point_offset, dtype=np.float64),
             rot, pos, pts, not joints_only)
    return Pose(rot, pos, pts)


def warm_up() -> None:
    """Compile (or load from the disk cache) the compiled forward kinematics."""
    from ..model.characters import get_character
    forward(get_character("Joe"), np.zeros((1, len(_SIGN))))


__all__ = ["forward", "warm_up"]
