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
def _forward(dof, axis, sign, order, parent, dofs, count, off, pj, po, rot, pos, pts, points):
    """FK of every frame of dof (N, n_dof) into rot (N, J, 3, 3), pos (N, J, 3) and,
    with ``points``, pts (N, P, 3).  One function of scalar loops (quick to compile):
    per joint the product of its DOF rotations (about principal axes), then the
    parent's rotation times it."""
    L, T = np.empty((3, 3)), np.empty((3, 3))
    for f in range(dof.shape[0]):
        for o in range(order.size):
            j = order[o]
            for a in range(3):
                for b in range(3):
                    L[a, b] = 1.0 if a == b else 0.0
            for c in range(count[j]):
                d = dofs[j, c]
                t = dof[f, d] * sign[d]
                cs, sn = np.cos(t), np.sin(t)
                k = axis[d]
                u, v = (k + 1) % 3, (k + 2) % 3
                # T = L @ Rd: columns k unchanged, u and v turned
                for a in range(3):
                    T[a, k] = L[a, k]
                    T[a, u] = L[a, u] * cs + L[a, v] * sn
                    T[a, v] = -L[a, u] * sn + L[a, v] * cs
                for a in range(3):
                    for b in range(3):
                        L[a, b] = T[a, b]
            p = parent[j]
            for a in range(3):
                if p < 0:
                    for b in range(3):
                        rot[f, j, a, b] = L[a, b]
                    pos[f, j, a] = off[j, a]
                    continue
                for b in range(3):
                    rot[f, j, a, b] = rot[f, p, a, 0] * L[0, b] + rot[f, p, a, 1] * L[1, b] + rot[f, p, a, 2] * L[2, b]
                pos[f, j, a] = pos[f, p, a] + (rot[f, p, a, 0] * off[j, 0] + rot[f, p, a, 1] * off[j, 1]
                                               + rot[f, p, a, 2] * off[j, 2])
        if not points:
            continue
        for k in range(pj.size):
            j = pj[k]
            for a in range(3):
                pts[f, k, a] = pos[f, j, a] + (rot[f, j, a, 0] * po[k, 0] + rot[f, j, a, 1] * po[k, 1]
                                               + rot[f, j, a, 2] * po[k, 2])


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
