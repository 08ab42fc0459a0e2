"""Compiled per-frame geometry of the metrics and features (numba), without numpy's temporaries.

Each gives the same values as the numpy expression it replaces (named in its
docstring; the sums are taken in the same order), so results do not change.
Units are those of the inputs (metres).
"""

from __future__ import annotations

import numpy as np

from .. import numba_setup  # noqa: F401  (settles numba's cache folder before numba loads)
from numba import njit  # noqa: E402


@njit(cache=True, nogil=True)
def pair_distances(points, a, b):
    """(N, P) distances of the point pairs ``a``, ``b`` (P,) of ``points`` (N, K, 3):
    ``np.linalg.norm(points[:, a] - points[:, b], axis=-1)``."""
    out = np.empty((points.shape[0], a.shape[0]))
    for n in range(points.shape[0]):
        for k in range(a.shape[0]):
            dx = points[n, a[k], 0] - points[n, b[k], 0]
            dy = points[n, a[k], 1] - points[n, b[k], 1]
            dz = points[n, a[k], 2] - points[n, b[k], 2]
            out[n, k] = np.sqrt(dx * dx + dy * dy + dz * dz)
    return out


@njit(cache=True, nogil=True)
def to_frame(R, x, c):
    """(N, P, 3) points ``x`` (N, P, 3) in the frames of rotations ``R`` (N, 3, 3) at origins
    ``c`` (N, 3): ``np.einsum("nji,npj->npi", R, x - c[:, None])``."""
    out = np.empty(x.shape)
    for n in range(x.shape[0]):
        for p in range(x.shape[1]):
            d0 = x[n, p, 0] - c[n, 0]
            d1 = x[n, p, 1] - c[n, 1]
            d2 = x[n, p, 2] - c[n, 2]
            for i in range(3):
                out[n, p, i] = R[n, 0, i] * d0 + R[n, 1, i] * d1 + R[n, 2, i] * d2
    return out


@njit(cache=True, nogil=True)
def relative_direction(Rh, Rw, loc):
    """(N, 3) the direction ``loc`` (3,) of frames ``Rw`` (N, 3, 3) seen in frames ``Rh``:
    ``np.einsum("nji,njk,k->ni", Rh, Rw, loc)``."""
    out = np.empty((Rh.shape[0], 3))
    for n in range(Rh.shape[0]):
        for i in range(3):
            s = 0.0
            for j in range(3):
                for k in range(3):
                    s += Rh[n, j, i] * Rw[n, j, k] * loc[k]
            out[n, i] = s
    return out
