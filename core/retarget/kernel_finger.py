"""Compiled finger-chain geometry of the finger IK (numba), beside the numpy reference.

One damped-least-squares step of :func:`.fingerik.solve_finger` needs, per frame,
the point's world position on the digit, its Jacobian in the digit's five DOF and
the normal equations ``A = J^T J + (damping + mu) I``, ``b = -(J^T r + mu (x - x0))``.
The numpy reference builds them in ~60 array operations per step (a few frames per
call: Python's overhead is most of it); :func:`system` does them in one compiled loop
over frames.  The linear solve and the clip to the limits stay numpy's, in
:func:`.fingerik.solve_finger`.

The products are numpy's, in the same order, each rounded as numpy's matmul rounds
it where its BLAS fuses multiply-adds (:mod:`.kernel_fk`); ``J^T r`` is summed as
numpy's einsum sums it (left to right, not fused).  So on such a machine the two
paths give the same steps bit for bit (``tests/test_kernel.py``).

A digit is packed as ``off`` (3, 3): the offsets of its joints 1..3 (metres, in the
parent joint's frame) and, per DOF of the digit in :func:`core.model.skeleton.digit_dofs`
order, ``level`` (1..3), ``axis`` (0..2) and ``sign`` (+-1).  Angles in radians.
"""

from __future__ import annotations

import numpy as np

from .kernel_base import njit
from .kernel_fk import _dof_matrix, _fma, _mm, _mv


def pack_digit(levels):
    """(off (3, 3), level (n,), axis (n,), sign (n,)) of :func:`.fingerik._chain`'s levels."""
    n = sum(len(d) for _, d in levels)
    off = np.ascontiguousarray([o for o, _ in levels], dtype=np.float64)
    level, axis, sign = np.zeros(n, np.int64), np.zeros(n, np.int64), np.zeros(n)
    for lv, (_, dofs) in enumerate(levels, start=1):
        for c, a, sg in dofs:
            level[c], axis[c], sign[c] = lv, a, sg
    return off, level, axis, sign


@njit(cache=True, nogil=True)
def _point(off, level, axis, sign, lvl, pl, Rw, W, x, m, axes, origins, used, P):
    """World position P (3,) of the point pl (3,) on level ``lvl`` of the digit for frame
    m; the world axis (times its sign) and the joint position of each DOF passed on the
    way into axes, origins (n, 3), ``used[c]`` = 1 for those DOF."""
    R, T, D = Rw[m].copy(), np.empty((3, 3)), np.empty((3, 3))
    pos, nxt = W[m].copy(), np.empty(3)
    for c in range(used.size):
        used[c] = 0
    for lv in range(1, 4):
        _mv(R, off[lv - 1], pos, nxt)
        pos[:] = nxt
        for c in range(level.size):
            if level[c] != lv:
                continue
            for a in range(3):
                axes[c, a] = sign[c] * R[a, axis[c]]
                origins[c, a] = pos[a]
            used[c] = 1
            t = sign[c] * x[m, c]
            _dof_matrix(axis[c], np.cos(t), np.sin(t), D)
            _mm(R, D, T)
            R[:, :] = T
        if lv == lvl:
            _mv(R, pl, pos, P)
            return


@njit(cache=True, nogil=True)
def points(off, level, axis, sign, lvl, pl, Rw, W, x):
    """World positions (M, 3) of the point for digit DOF x (M, n)."""
    M, n = x.shape
    out = np.empty((M, 3))
    axes, origins, used = np.empty((n, 3)), np.empty((n, 3)), np.empty(n, np.int64)
    for m in range(M):
        _point(off, level, axis, sign, lvl, pl, Rw, W, x, m, axes, origins, used, out[m])
    return out


@njit(cache=True, nogil=True)
def system(off, level, axis, sign, lvl, pl, Rw, W, x, x0, target, mu, dm):
    """The normal equations of one step for every frame: A (M, n, n), b (M, n), with
    ``dm`` = damping + mu."""
    M, n = x.shape
    A, b = np.empty((M, n, n)), np.empty((M, n))
    axes, origins, used = np.empty((n, 3)), np.empty((n, 3)), np.empty(n, np.int64)
    P, J, r = np.empty(3), np.empty((3, n)), np.empty(3)
    for m in range(M):
        _point(off, level, axis, sign, lvl, pl, Rw, W, x, m, axes, origins, used, P)
        for c in range(n):
            if used[c] == 0:
                J[0, c] = J[1, c] = J[2, c] = 0.0
                continue
            d0, d1, d2 = P[0] - origins[c, 0], P[1] - origins[c, 1], P[2] - origins[c, 2]
            a0, a1, a2 = axes[c, 0], axes[c, 1], axes[c, 2]
            J[0, c] = a1 * d2 - a2 * d1
            J[1, c] = a2 * d0 - a0 * d2
            J[2, c] = a0 * d1 - a1 * d0
        for a in range(3):
            r[a] = P[a] - target[m, a]
        for i in range(n):
            for j in range(n):
                g = _fma(J[2, i], J[2, j], _fma(J[1, i], J[1, j], J[0, i] * J[0, j]))
                A[m, i, j] = g + dm * (1.0 if i == j else 0.0)
            s = 0.0 + J[0, i] * r[0]
            s = s + J[1, i] * r[1]
            s = s + J[2, i] * r[2]
            b[m, i] = -(s + mu * (x[m, i] - x0[m, i]))
    return A, b


def warm_up():
    """Compile (or load from the disk cache) the finger kernels on a tiny digit."""
    off, level = np.zeros((3, 3)), np.array([1, 1, 1, 2, 3])
    axis, sign = np.array([2, 0, 1, 2, 2]), np.ones(5)
    R, W, x = np.eye(3)[None], np.zeros((1, 3)), np.zeros((1, 5))
    points(off, level, axis, sign, 3, np.zeros(3), R, W, x)
    system(off, level, axis, sign, 3, np.zeros(3), R, W, x, x, W, 0.01, 0.01)


__all__ = ["pack_digit", "points", "system", "warm_up"]
