"""Compiled depths of points inside the body volumes (numba), beside the numpy reference.

How deep points lie inside the head ellipsoid (:func:`core.model.character.ellipsoid_depth`)
and inside the chest's rounded box (:func:`core.model.volumes.rounded_box_depth`),
each point first taken into the volume's frame, in one compiled loop per call
instead of ~10 array operations.  :func:`.guards.head_depth`,
:func:`.guards.torso_depth` and :func:`.guards.chest_goals` use them unless the
numpy reference is selected (:func:`.kernel.backend`); the results agree with
numpy's to ~1e-16 m (numpy's matrix products round differently;
``tests/test_kernel.py``).

Depths are metres along the ray from the volume's centre, 0 outside and for
missing (NaN) points.  Points (N, P, 3) world; frames (N, 3) origins and
(N, 3, 3) rotations (columns: the volume's axes in world).
"""

from __future__ import annotations

import numpy as np

from ..model.volumes import ROUNDNESS
from .kernel_base import njit


@njit(cache=True, nogil=True)
def _local(points, origin, R, f, p, shift, x):
    """Point p of frame f in the volume's frame, less ``shift`` (3,), into x (3,)."""
    for i in range(3):
        x[i] = ((points[f, p, 0] - origin[f, 0]) * R[f, 0, i] + (points[f, p, 1] - origin[f, 1]) * R[f, 1, i]
                + (points[f, p, 2] - origin[f, 2]) * R[f, 2, i]) - shift[i]


@njit(cache=True, nogil=True)
def _ray_depth(s, x):
    """Depth along the ray through x of a point at scaled radius s (1 on the surface)."""
    if not s < 1.0:
        return 0.0
    return np.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]) * (1.0 / max(s, 1e-9) - 1.0)


@njit(cache=True, nogil=True)
def ellipsoid_depths(points, centre, R, radii):
    """(N, P) depths of points (N, P, 3) inside ellipsoids centred at ``centre`` (N, 3),
    turned by R (N, 3, 3), with semi-axes ``radii`` (3,)."""
    N, P = points.shape[0], points.shape[1]
    out = np.empty((N, P))
    x, zero = np.empty(3), np.zeros(3)
    for f in range(N):
        for p in range(P):
            _local(points, centre, R, f, p, zero, x)
            a, b, c = x[0] / radii[0], x[1] / radii[1], x[2] / radii[2]
            out[f, p] = _ray_depth(np.sqrt(a * a + b * b + c * c), x)
    return out


@njit(cache=True, nogil=True)
def box_depths(points, origin, R, centre, half, roundness):
    """(N, P) depths of points (N, P, 3) inside rounded boxes riding on frames
    (``origin`` (N, 3), R (N, 3, 3)), centred at ``centre`` (3,) in that frame, half
    extents ``half`` (3,); ``roundness`` as :func:`~core.model.volumes.rounded_box_depth`."""
    N, P = points.shape[0], points.shape[1]
    out = np.empty((N, P))
    x = np.empty(3)
    e = 2.0 / roundness
    for f in range(N):
        for p in range(P):
            _local(points, origin, R, f, p, centre, x)
            F = np.abs(x[0] / half[0]) ** e + np.abs(x[1] / half[1]) ** e + np.abs(x[2] / half[2]) ** e
            out[f, p] = _ray_depth(F ** (roundness / 2.0), x)
    return out


@njit(cache=True, nogil=True)
def deepest_in_box(points, lo, hi, origin, R, centre, half, roundness):
    """Of points[:, lo:hi] (N, P, 3), per frame the first deepest inside the rounded
    boxes of :func:`box_depths`: its index (N,) from ``lo`` and its depth (N,)."""
    N = points.shape[0]
    j, deep = np.zeros(N, np.int64), np.empty(N)
    x = np.empty(3)
    e = 2.0 / roundness
    for f in range(N):
        for p in range(lo, hi):
            _local(points, origin, R, f, p, centre, x)
            F = np.abs(x[0] / half[0]) ** e + np.abs(x[1] / half[1]) ** e + np.abs(x[2] / half[2]) ** e
            d = _ray_depth(F ** (roundness / 2.0), x)
            if p == lo or d > deep[f]:
                j[f], deep[f] = p - lo, d
    return j, deep


def warm_up() -> None:
    """Compile (or load from the disk cache) the depth kernels."""
    pts, o, R = np.zeros((1, 1, 3)), np.zeros((1, 3)), np.eye(3)[None]
    ellipsoid_depths(pts, o, R, np.ones(3))
    box_depths(pts, o, R, np.zeros(3), np.ones(3), ROUNDNESS)
    deepest_in_box(pts, 0, 1, o, R, np.zeros(3), np.ones(3), ROUNDNESS)


__all__ = ["ellipsoid_depths", "box_depths", "deepest_in_box", "warm_up"]
