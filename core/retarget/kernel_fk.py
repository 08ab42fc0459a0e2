"""Compiled forward kinematics (numba), beside the numpy reference.

:func:`forward` gives what :func:`core.model.kinematics.forward` gives -- world
rotations (N, J, 3, 3), joint positions (N, J, 3) and sensitive points
(N, P, 3) of DOF values (N, 70) in radians -- in one compiled loop over
frames and joints instead of ~40 array operations: ~10 microseconds instead of
~150 for the one frame of the streaming path, ~6 ms instead of ~40-60 for the
2,224 frames of the bundled library.  Every stage of the engine uses it
(:class:`.arms.Context`).

It does the numpy reference's products in the same order and rounds each as
numpy's matmul does where its BLAS (OpenBLAS on x86-64) fuses multiply-adds:
a 3 x 3 product as ``fma(a2, b2, fma(a1, b1, a0 b0))``, a matrix times a vector
as ``fma(a2, x2, fma(a0, x0, a1 x1))``; the sines and cosines are numpy's.  So
on such a machine the two are equal bit for bit and the engine's results do not
depend on which one runs; with a BLAS that rounds otherwise they differ by
~1e-16 (``tests/test_kernel.py`` checks which holds).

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
from .kernel_base import backend, njit  # first: it settles numba's cache folder before numba loads

from llvmlite import ir  # noqa: E402, I001  (numba's own dependency)
from numba import types  # noqa: E402
from numba.extending import intrinsic  # noqa: E402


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


@intrinsic
def _fma(typingctx, a, b, c):
    """a * b + c rounded once (LLVM's ``llvm.fma``: the FMA instruction where the CPU has
    one, libm's ``fma`` elsewhere); float64 only."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        d = ir.DoubleType()
        fn = builder.module.declare_intrinsic("llvm.fma", [d], ir.FunctionType(d, [d, d, d]))
        return builder.call(fn, args)
    return sig, codegen


@njit(cache=True, nogil=True)
def _mm(A, B, C):
    """C = A @ B (3 x 3) rounded as OpenBLAS's dgemm rounds it: fma(a2, b2, fma(a1, b1, a0 b0))."""
    for a in range(3):
        for b in range(3):
            C[a, b] = _fma(A[a, 2], B[2, b], _fma(A[a, 1], B[1, b], A[a, 0] * B[0, b]))


@njit(cache=True, nogil=True)
def _mv(A, x, y, out):
    """out = y + A @ x (3 x 3, 3) with A @ x rounded as OpenBLAS's dgemv: fma(a2, x2, fma(a0, x0, a1 x1))."""
    for a in range(3):
        out[a] = y[a] + _fma(A[a, 2], x[2], _fma(A[a, 0], x[0], A[a, 1] * x[1]))


@njit(cache=True, nogil=True)
def _dof_matrix(axis, c, s, R):
    """The rotation of one DOF about principal axis ``axis`` as :func:`.kinematics.dof_rotations` builds it."""
    i, j = (axis + 1) % 3, (axis + 2) % 3
    for a in range(3):
        for b in range(3):
            R[a, b] = 0.0
    R[axis, axis] = 1.0
    R[i, i], R[j, j], R[i, j], R[j, i] = c, c, -s, s


@njit(cache=True, nogil=True)
def _forward(cos, sin, axis, order, parent, dofs, count, off, pj, po, rot, pos, pts, points):
    """FK of every frame from the cosines and sines of its signed DOF angles (N, n_dof) into
    rot (N, J, 3, 3), pos (N, J, 3) and, with ``points``, pts (N, P, 3).  The same products
    in the same order as :func:`core.model.kinematics.forward` (a joint's DOF rotations
    left to right, then its parent's rotation times that), each rounded as numpy's matmul
    rounds it, so the two agree bit for bit where numpy's BLAS fuses its multiply-adds."""
    L, T, D = np.empty((3, 3)), np.empty((3, 3)), np.empty((3, 3))
    for f in range(cos.shape[0]):
        for o in range(order.size):
            j = order[o]
            if count[j] == 0:
                for a in range(3):
                    for b in range(3):
                        L[a, b] = 1.0 if a == b else 0.0
            for c in range(count[j]):
                d = dofs[j, c]
                if c == 0:
                    _dof_matrix(axis[d], cos[f, d], sin[f, d], L)
                else:
                    _dof_matrix(axis[d], cos[f, d], sin[f, d], D)
                    _mm(L, D, T)
                    L[:, :] = T
            p = parent[j]
            if p < 0:
                rot[f, j] = L
                pos[f, j] = off[j]
            else:
                _mm(rot[f, p], L, rot[f, j])
                _mv(rot[f, p], off[j], pos[f, p], pos[f, j])
        if points:
            for k in range(pj.size):
                _mv(rot[f, pj[k]], po[k], pos[f, pj[k]], pts[f, k])


def forward(character, dof, joints_only: bool = False) -> Pose:
    """World transforms of all joints and sensitive points of ``character`` for DOF
    values ``dof`` (N, 70) or (70,) radians, as :func:`core.model.kinematics.forward`;
    compiled unless the numpy reference is selected."""
    if backend() != "numba":
        return kinematics.forward(character, dof, joints_only)
    dof = np.ascontiguousarray(check_dof(dof))
    n, J = dof.shape[0], len(JOINT_NAMES)
    P = 0 if joints_only else len(character.point_joint)
    rot, pos, pts = np.empty((n, J, 3, 3)), np.empty((n, J, 3)), np.empty((n, P, 3))
    c = np.ascontiguousarray
    a = dof * _SIGN
    _forward(np.cos(a), np.sin(a), _AXIS, _ORDER, _PARENT, _DOFS, _COUNT, c(character.offsets, dtype=np.float64),
             c(character.point_joint, dtype=np.int64), c(character.point_offset, dtype=np.float64),
             rot, pos, pts, not joints_only)
    return Pose(rot, pos, pts)


def warm_up() -> None:
    """Compile (or load from the disk cache) the compiled forward kinematics."""
    from ..model.characters import get_character
    forward(get_character("Joe"), np.zeros((1, len(_SIGN))))


__all__ = ["forward", "warm_up"]
