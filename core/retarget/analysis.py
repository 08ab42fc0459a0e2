"""Sensitive-point analysis (Ge et al. 2005, section 4), vectorised over frames.

For every frame and each of the three relations -- ``hands`` (right hand x
left hand, 22 x 22 distances), ``r-head`` and ``l-head`` (22 x 11) -- the key
pair is the pair of points with the smallest distance d1 and the secondary
pair the one with the second smallest distance d2, kept only when
``d2 <= secondary_threshold`` (the paper's "d2 <= 3", read as 3 cm).

Which relations become constraints: a relation is *active* in a frame when
its d1 is below ``influence`` source hand lengths; its weight is 1 below
``full`` hand lengths and falls smoothly (smoothstep) to 0 at ``influence``.
Scaling by the hand length makes the rule the same for a child and an adult.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.character import HAND_SET, HEAD_SET, POINT_NAMES
from . import kernel

RELATIONS = ("hands", "r-head", "l-head")
_SETS = {"hands": (HAND_SET["r"], HAND_SET["l"]),
         "r-head": (HAND_SET["r"], HEAD_SET),
         "l-head": (HAND_SET["l"], HEAD_SET)}


@dataclass
class RelationTrack:
    """One relation over N frames.  Point indices are into POINT_NAMES."""

    name: str
    key_a: np.ndarray       # (N,) first point (a hand point; right hand for "hands")
    key_b: np.ndarray       # (N,) second point (head point, or left-hand point)
    d1: np.ndarray          # (N,)
    sec_a: np.ndarray       # (N,) -1 where no secondary pair
    sec_b: np.ndarray
    d2: np.ndarray          # (N,) inf where no secondary pair
    weight: np.ndarray      # (N,) 0..1
    held_from: np.ndarray = None   # (N,) frame whose pair the temporal ramp borrowed, -1: own
    d1_own: np.ndarray = None      # (N,) source distance of the pair (key_a, key_b) in the frame itself
    pin: np.ndarray = None         # (N,) index into the clip's pins holding the pair, -1: none

    def __post_init__(self):
        n = self.d1.shape[0]
        if self.held_from is None:
            self.held_from = np.full(n, -1, np.int64)
        if self.d1_own is None:
            self.d1_own = self.d1.copy()
        if self.pin is None:
            self.pin = np.full(n, -1, np.int64)

    @property
    def pinned(self):
        """(N,) bool: frames whose pair is a user contact pin."""
        return self.pin >= 0

    def key_vector(self, points):
        """s_a - s_b for points (N, 55, 3)."""
        i = np.arange(points.shape[0])
        return points[i, self.key_a] - points[i, self.key_b]


def smoothstep(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x)


def analyse(points, hand_length, secondary_threshold=0.03, influence=0.6, full=0.3):
    """Key and secondary pairs of every relation for points (N, 55, 3).

    ``hand_length`` is a number or one per frame (N,) (frames of different
    characters analysed in one call).  Returns ``{relation: RelationTrack}``.
    NaN points never become pairs.  Compiled with the arm-IK kernel, a relation per
    call (:func:`.kernel.relation_pairs`), unless the numpy reference is selected.
    """
    points = np.asarray(points, dtype=np.float64)
    N = points.shape[0]
    out = {}
    hl = np.asarray(hand_length, dtype=np.float64)
    lo, hi = full * hl, influence * hl
    if kernel.backend() == "numba":
        points = np.ascontiguousarray(points)
        lo_n, hi_n = (np.ascontiguousarray(x) if np.ndim(x) else np.full(N, x) for x in (lo, hi))
        for rel, (A, B) in _SETS.items():
            key_a, key_b, sec_a, sec_b, dd, w = kernel.relation_pairs(points, A, B, secondary_threshold, lo_n, hi_n)
            out[rel] = RelationTrack(name=rel, key_a=key_a, key_b=key_b, d1=dd[:, 0], sec_a=sec_a, sec_b=sec_b,
                                     d2=dd[:, 1], weight=w)
        return out
    for rel, (A, B) in _SETS.items():
        two, dd = _two_nearest(points, A, B)
        ia, ib = np.divmod(two, len(B))
        d1, d2 = dd[:, 0], dd[:, 1]
        has2 = d2 <= secondary_threshold
        w = np.where(np.isfinite(d1), 1.0 - smoothstep((d1 - lo) / np.maximum(hi - lo, 1e-12)), 0.0)
        out[rel] = RelationTrack(
            name=rel, key_a=A[ia[:, 0]], key_b=B[ib[:, 0]], d1=d1,
            sec_a=np.where(has2, A[ia[:, 1]], -1), sec_b=np.where(has2, B[ib[:, 1]], -1),
            d2=np.where(has2, d2, np.inf), weight=w)
    return out


def relation_weights(points, hand_length, influence=0.6, full=0.3):
    """``{relation: weight (N,)}`` of :func:`analyse` for points (N, 55, 3), without its
    tracks (the direct copy's only raise the source's weights)."""
    if kernel.backend() == "numba":
        points = np.ascontiguousarray(points, dtype=np.float64)
        N = points.shape[0]
        lo, hi = (np.full(N, x * float(hand_length)) for x in (full, influence))
        return {rel: kernel.relation_pairs(points, A, B, 0.0, lo, hi)[5] for rel, (A, B) in _SETS.items()}
    return {rel: t.weight for rel, t in analyse(points, hand_length, 0.0, influence, full).items()}


def _two_nearest(points, A, B):
    """Flat indices into A x B and distances (N, 2) of the two closest pairs per frame,
    nearest first; ties go to the first pair in A x B order (exact ties are common:
    mirror-symmetric poses).  The numpy reference of :func:`.kernel.two_nearest`."""
    N = points.shape[0]
    D = np.linalg.norm(points[:, A, None, :] - points[:, None, B, :], axis=-1)  # (N, a, b)
    D = np.where(np.isfinite(D), D, np.inf).reshape(N, -1)
    r = np.arange(N)
    i1 = np.argmin(D, 1)
    d1 = D[r, i1]
    D[r, i1] = np.inf
    i2 = np.argmin(D, 1)
    i2 = np.where(i2 == i1, np.where(i1 == 0, 1, 0), i2)    # rows with one finite pair at most
    return np.stack([i1, i2], 1), np.stack([d1, D[r, i2]], 1)


def frame_relations(tracks, i, pins=(), names=POINT_NAMES) -> list:
    """Plain-dict description of the active relations of frame i (for diagnostics).

    Each dict: ``relation``, ``kind`` (``"key"``, or ``"pin"`` for a user contact
    pin, then ``pin`` its name or number), ``key`` (point names), ``d1`` (m),
    ``d1_own`` (m, the source distance of that pair in this frame itself), ``held_from`` (the frame whose
    pair the temporal ramp borrowed, or None for the frame's own pair),
    ``weight``, ``secondary``, ``d2``.  ``names``: the names of the point rows (the 55,
    then any user points a pin named).
    """
    out = []
    for rel in RELATIONS:
        t = tracks[rel]
        if t.weight[i] <= 0:
            continue
        held = int(t.held_from[i])
        d = {"relation": rel, "kind": "key", "key": [names[t.key_a[i]], names[t.key_b[i]]],
             "d1": float(t.d1[i]), "d1_own": float(t.d1_own[i]), "held_from": held if held >= 0 else None,
             "weight": float(t.weight[i]), "secondary": None, "d2": None}
        if t.pin[i] >= 0:
            k = int(t.pin[i])
            d["kind"] = "pin"
            d["pin"] = (pins[k].name or str(k)) if k < len(pins) else str(k)
        if t.sec_a[i] >= 0:
            d["secondary"] = [names[t.sec_a[i]], names[t.sec_b[i]]]
            d["d2"] = float(t.d2[i])
        out.append(d)
    return out
