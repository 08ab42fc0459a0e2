"""Body guards of the arm IK: keep the hand out of the head, hand and forearm out of the torso.

Both are costs subtracted from G while the arm IK searches (beyond the paper):

* :class:`HeadGuard` -- the deepest of the guarded hand points inside the
  target's head ellipsoid, beyond the depth the source already had (+ 2 mm);
* :class:`TorsoGuard` -- the deepest of the same hand points, and of samples
  of the forearm (at 1/3, 2/3 and 3/3 of the way from elbow to wrist), inside
  the target's chest, the rounded box of :mod:`core.model.volumes` that
  the evaluation measures penetration against, beyond the depth the source's
  hand (or forearm) had in the source's chest (+ 2 mm).

Each costs ``weight`` (20) of G per metre.  Frames where no constraint moves a
hand keep the direct copy and so no IK runs there; where that copy pushes the
hand into the chest beyond the source's depth, :func:`chest_goals` gives the
hand a goal out of it (the torso guard then keeps the rest of the hand out).  Depths are metres along the ray
from the volume's centre.  Rows that are not ``active`` (the goal far from the
volume) cost nothing and are not computed.  :class:`Guards` holds both for one
arm's problems; the compiled kernel (:mod:`.kernel`) computes the same costs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.volumes import FOREARM_SAMPLES, ROUNDNESS, rounded_box_depth
from ..model.character import HAND_SET, ellipsoid_depth
from ..model.skeleton import JOINT_INDEX
from . import kernel, kernel_body

# FOREARM_SAMPLES (fractions of the way from elbow to wrist sampled on the forearm)
# lives with the body volumes (core.model.volumes); kept importable from here
#: cost of a guard, G per metre of excess depth
WEIGHT = 20.0
#: depth beyond the source's that is free, metres
SLACK = 0.002


def head_depth(points, centre, R, radii):
    """Deepest of points (N, P, 3) inside head ellipsoids (centre (N,3), R (N,3,3)), metres
    (compiled, :func:`.kernel_body.ellipsoid_depths`, unless the numpy reference is selected)."""
    if kernel.backend() == "numba":
        return kernel_body.ellipsoid_depths(*_c(points, centre, R, radii)).max(-1)
    return ellipsoid_depth((points - centre[:, None]) @ R, radii).max(-1)


def torso_depths(points, origin, R, centre, half):
    """(N, P): how deep points (N, P, 3) lie inside chests riding on ``origin`` (N, 3),
    ``R`` (N, 3, 3) (the vl1 joint), box centre ``centre`` (3,) in that frame, half
    extents ``half`` (3,), metres (compiled, :func:`.kernel_body.box_depths`, unless the
    numpy reference is selected)."""
    if kernel.backend() == "numba":
        return kernel_body.box_depths(*_c(points, origin, R, centre, half), ROUNDNESS)
    return rounded_box_depth((points - origin[:, None]) @ R - centre, half)


def torso_depth(points, origin, R, centre, half):
    """Deepest of points (N, P, 3) inside chests (see :func:`torso_depths`), metres."""
    return torso_depths(points, origin, R, centre, half).max(-1)


def deepest_in_chest(points, block, origin, R, centre, half):
    """Of the points ``block`` (a contiguous range of point indices) of points (N, P, 3),
    per frame the first deepest inside the chests of :func:`torso_depths`: its position
    in ``block`` (N,) and its depth (N,), metres.  Raises ValueError if ``block`` is not
    a contiguous increasing range (the compiled kernel scans ``block[0] .. block[-1]``)."""
    block = np.asarray(block)
    if block.size == 0 or np.any(np.diff(block) != 1):
        raise ValueError(f"deepest_in_chest: block must be a contiguous range of point indices, got {block.tolist()}")
    if kernel.backend() == "numba":
        return kernel_body.deepest_in_box(*_c(points), int(block[0]), int(block[-1]) + 1,
                                          *_c(origin, R, centre, half), ROUNDNESS)
    depth = torso_depths(points[:, block], origin, R, centre, half)
    j = np.argmax(depth, 1)
    return j, depth[np.arange(depth.shape[0]), j]


def _c(*arrays):
    """The arrays as C-contiguous float64 (the compiled kernels' layout)."""
    return tuple(np.ascontiguousarray(a, dtype=np.float64) for a in arrays)


@dataclass
class HeadGuard:
    """Keeps the hand out of the head: hand points in the wrist frame and the head
    ellipsoid, per problem.  A point deeper inside the head than ``allow`` costs
    ``weight`` per metre of G."""

    fh: np.ndarray       # (N, P, 3) hand points in the wrist frame
    centre: np.ndarray   # (N, 3) head ellipsoid centre, world
    R: np.ndarray        # (N, 3, 3) head rotation, world
    radii: np.ndarray    # (3,)
    allow: np.ndarray    # (N,) depth already present in the source (+ SLACK), metres
    active: np.ndarray   # (N,) bool
    weight: float = WEIGHT

    def take(self, rows):
        return HeadGuard(self.fh[rows], self.centre[rows], self.R[rows], self.radii,
                         self.allow[rows], self.active[rows], self.weight)

    def cost(self, Rh, W, bx):
        """Penalty for hand rotations Rh (N, ..., 3, 3) and wrists W (N, ..., 3);
        ``bx`` broadcasts a per-problem array against the candidate axes."""
        out = np.zeros(W.shape[:-1])
        a = np.nonzero(self.active)[0]
        if a.size == 0:
            return out
        fh = bx(self.fh)[a]                                           # (n, ..., P, 3)
        pts = W[a][..., None, :] + fh @ np.swapaxes(Rh[a], -1, -2)    # (n, ..., P, 3)
        x = (pts - bx(self.centre)[a][..., None, :]) @ bx(self.R)[a]  # head frame
        depth = ellipsoid_depth(x, self.radii)
        out[a] = self.weight * np.maximum(depth.max(-1) - bx(self.allow)[a], 0.0)
        return out


@dataclass
class TorsoGuard:
    """Keeps hand and forearm out of the chest: a point of the hand (or of the
    forearm) deeper inside the chest than the source's hand (or forearm) was costs
    ``weight`` per metre of G."""

    fh: np.ndarray          # (N, P, 3) hand points in the wrist frame
    origin: np.ndarray      # (N, 3) vl1 joint, world
    R: np.ndarray           # (N, 3, 3) vl1 rotation, world
    centre: np.ndarray      # (3,) box centre in the vl1 frame
    half: np.ndarray        # (3,) half extents
    allow_hand: np.ndarray  # (N,) source hand depth (+ SLACK), metres
    allow_fore: np.ndarray  # (N,) source forearm depth (+ SLACK), metres
    active: np.ndarray      # (N,) bool
    weight: float = WEIGHT

    def take(self, rows):
        return TorsoGuard(self.fh[rows], self.origin[rows], self.R[rows], self.centre, self.half,
                          self.allow_hand[rows], self.allow_fore[rows], self.active[rows], self.weight)

    def _depth(self, pts, a, bx):
        """Deepest of points (n, ..., P, 3) of the active rows ``a``."""
        o = _lift(bx(self.origin)[a], pts.ndim - 1, 1)[..., None, :]
        R = _lift(bx(self.R)[a], pts.ndim, 2)
        return rounded_box_depth((pts - o) @ R - self.centre, self.half, ROUNDNESS).max(-1)

    def cost(self, Rh, W, E, bx):
        """Penalty for hand rotations Rh (N, ..., 3, 3), wrists W (N, ..., 3) and elbows
        E (N, ..., [K,] 3): E may carry one more axis (swivels on one circle)."""
        out = np.zeros(E.shape[:-1])
        a = np.nonzero(self.active)[0]
        if a.size == 0:
            return out
        hand = _lift(self.hand_excess(Rh, W, bx)[a], out.ndim, 0)
        Wa = _lift(W[a], E.ndim, 1)
        fore = E[a][..., None, :] + np.array(FOREARM_SAMPLES)[:, None] * (Wa - E[a])[..., None, :]
        ef = self._depth(fore, a, bx) - _lift(bx(self.allow_fore)[a], out.ndim, 0)
        out[a] = self.weight * np.maximum(np.maximum(hand, ef), 0.0)
        return out

    def hand_excess(self, Rh, W, bx):
        """Depth of the hand beyond the allowance (N, ...); 0 on inactive rows."""
        out = np.zeros(W.shape[:-1])
        a = np.nonzero(self.active)[0]
        if a.size:
            pts = W[a][..., None, :] + bx(self.fh)[a] @ np.swapaxes(Rh[a], -1, -2)
            out[a] = self._depth(pts, a, bx) - bx(self.allow_hand)[a]
        return out


def _lift(x, ndim, core):
    """``x`` with axes of length 1 inserted before its last ``core`` axes, to ``ndim`` axes."""
    k = x.ndim - core
    return x.reshape(x.shape[:k] + (1,) * (ndim - x.ndim) + x.shape[k:])


@dataclass
class Guards:
    """The guards of one arm's problems (either may be None)."""

    head: HeadGuard | None = None
    torso: TorsoGuard | None = None

    def take(self, rows):
        return Guards(None if self.head is None else self.head.take(rows),
                      None if self.torso is None else self.torso.take(rows))

    def cost(self, Rh, W, E, bx):
        """Total penalty, shape of E[..., 0]."""
        out = np.zeros(E.shape[:-1])
        if self.head is not None:
            out = out + _lift(self.head.cost(Rh, W, bx), out.ndim, 0)
        if self.torso is not None:
            out = out + self.torso.cost(Rh, W, E, bx)
        return out


def chest_goals(ctx, goals, moved, Ps, P_dir):
    """Goals out of the chest for the frames the other constraints leave to the direct copy.

    Per side, on frames where that hand has no goal of its own (not in ``moved``,
    not waiting for the other hand) and the direct copy puts a point of the hand
    deeper into the target's chest than the source's hand is in the source's
    (+ :data:`SLACK`), the deepest point becomes the key point, its goal that
    point pushed out along the ray from the chest's centre by the excess (so it
    ends at the source's depth + SLACK).  Updates ``goals`` and ``moved`` in
    place; returns per side (N,) bool, the frames given such a goal.
    """
    v = JOINT_INDEX["vl1"]
    centre, half = ctx.torso_t
    cs, hs = ctx.torso_s
    O, R = P_dir.positions[:, v], P_dir.rotations[:, v]
    out = {}
    for s in "rl":
        hand, g = HAND_SET[s], goals[s]
        N = g["k"].shape[0]
        j, deep = deepest_in_chest(P_dir.points, hand, O, R, centre, half)
        excess = deep - deepest_in_chest(Ps.points, hand, Ps.positions[:, v], Ps.rotations[:, v], cs, hs)[1] - SLACK
        free = np.ones(N, bool)
        free[moved[s]] = False
        m = free & ~g["fixed_to_other"] & (excess > 0)
        out[s] = m
        if not m.any():
            continue
        xl = ((P_dir.points[np.arange(N), hand[j]] - O)[:, None] @ R)[:, 0] - centre   # chest frame
        ray = np.einsum("nij,nj->ni", R, xl / np.maximum(np.linalg.norm(xl, axis=1, keepdims=True), 1e-12))
        k = hand[j]
        g["k"] = np.where(m, k, g["k"])
        g["goal"] = np.where(m[:, None], P_dir.points[np.arange(N), k] + np.maximum(excess, 0)[:, None] * ray,
                             g["goal"])
        g["w"] = np.where(m, 1.0, g["w"])
        g["rel"] = np.where(m, "chest", g["rel"])
        moved[s] = np.union1d(moved[s], np.nonzero(m)[0])
    return out
