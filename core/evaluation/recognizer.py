"""An automatic recognizer standing in for a viewer: which word does a clip show?

It knows the standard clip of every word (on the standard character) and
compares a clip with each by dynamic time warping (DTW) over the per-frame
features of :mod:`core.evaluation.features`.  The cost of matching frame i of
the clip with frame j of a template is

    sum over relations of  |g_i - g_j|                           (how close)
                         + W_PAIR * c * mismatch(pair_i, pair_j)  (where)
    + W_SHAPE * mean |finger DOF_i - finger DOF_j|  (rad)         (hand shape)
    + W_ORIENT * mean (1 - cos) of finger and palm directions     (orientation)

where ``c = min(1 - g_i, 1 - g_j)`` makes the place count only when the
hands are close (the point of a far hand carries no meaning), and ``mismatch`` is the mean over the pair's two
ends of how far apart the two places are: their rest distance on Joe divided
by :data:`PLACE_SCALE` (0.25) hand lengths, capped at 1 -- eye and nose tip
(5.6 cm apart) or chin and mouth (4.5 cm) are entirely different places,
neighbouring knuckles (2 cm) half different, fingertip and finger pad (5 mm)
nearly the same.  The DTW cost is the accumulated cost of the best monotone
alignment divided by the sum of the two lengths.

The search is exact and scales with the library: lower bounds prune most
templates before the compiled DTW (:mod:`.dtw_kernel`); :func:`frame_costs`
and :func:`dtw` are the numpy reference of the same cost, used by
:meth:`Recognizer.reference_costs`.

Decision: the nearest word, accepted only if its cost is at most
:data:`REJECT` (otherwise the clip is rejected, ``word = None``), as a viewer
names the word a sign looks most like and gives up when it looks like none.
``REJECT`` = 0.1 is the cost of a clip whose closeness is off by 0.3 in one
relation (touching instead of about 7 mm apart on Joe, or the reverse) on a
third of its frames: a contact broken for its whole hold is rejected.  It is
a property of the feature scale, fixed before looking at any result.

What it measures: whether the contacts, hand shapes and orientations that
distinguish the words of this library survive.  What it cannot: a Deaf
viewer's judgement (naturalness, facial expression, movement quality,
whether a near-enough contact would still be read correctly).  See
``docs/evaluation.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.distance import cdist

from . import dtw_kernel as K
from .features import FIELDS, Features, clip_features

W_PAIR = 2.0
W_SHAPE = 1.0
W_ORIENT = 0.5
#: largest accepted DTW cost (see the module docstring)
REJECT = 0.1
#: frames are sampled every STEP-th frame (15 fps for 30 fps clips)
STEP = 2

#: distance between two places (hand lengths) at which a mismatch counts fully
PLACE_SCALE = 0.25


def _place_mismatch() -> np.ndarray:
    """(55, 55) how different two sensitive points are as places: rest distance on Joe / PLACE_SCALE hand lengths, capped at 1."""
    from ..model.characters import get_character
    from ..model.kinematics import rest_points
    joe = get_character("Joe")
    p = rest_points(joe)
    d = np.linalg.norm(p[:, None] - p[None], axis=-1) / (PLACE_SCALE * joe.hand_length())
    return np.minimum(d, 1.0)


_PLACE = _place_mismatch()


@dataclass
class Recognition:
    """The decision for one clip: ``word`` (None = rejected), the nearest word, costs, the runner-up."""

    word: str | None
    nearest: str
    cost: float
    second: str | None
    second_cost: float

    def to_dict(self):
        return {"word": self.word, "nearest": self.nearest, "cost": round(self.cost, 6),
                "second": self.second,
                "second_cost": round(self.second_cost, 6)}


def _mismatch(a1, a2):
    return _PLACE[a1, a2]


def frame_costs(x: Features, t: Features) -> np.ndarray:
    """(n_x, [T,] n_t) matching costs between the frames of ``x`` and those of ``t``.

    ``t`` may be a stack of T padded templates (arrays with a leading T axis).
    """
    lead = t.closeness.ndim - 2          # 1 for a template stack
    ex = (slice(None),) + (None,) * (lead + 1)

    def X(a):
        return a[ex]

    gi, gj = X(x.closeness), t.closeness[None]
    c = np.minimum(1.0 - gi, 1.0 - gj)
    mis = 0.5 * (_mismatch(X(x.key_a), t.key_a[None]) + _mismatch(X(x.key_b), t.key_b[None]))
    cost = (np.abs(gi - gj) + W_PAIR * c * mis).sum(axis=-1)
    ts = t.shape.reshape(-1, t.shape.shape[-1])
    shape = cdist(x.shape, ts, "cityblock") / x.shape.shape[-1]
    # mean over the 4 unit directions of (1 - cos) = 1 - (full 12-vector dot product) / 4
    orient = 1.0 - (x.orient @ t.orient.reshape(-1, 12).T) / 4.0
    cost += (W_SHAPE * shape + W_ORIENT * orient).reshape(cost.shape)
    return cost


def _stack(feats) -> tuple:
    """Templates padded to a common length (repeating their last frame) as one Features, and lengths."""
    M = max(f.n for f in feats)

    def pad(a):
        return np.concatenate([a, np.repeat(a[-1:], M - a.shape[0], axis=0)], axis=0)

    st = Features(*(np.stack([pad(getattr(f, k)) for f in feats]) for k in FIELDS))
    return st, np.array([f.n for f in feats])


def dtw(C: np.ndarray, n: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Normalised DTW costs of a batch: ``C`` (N, M, B) padded cost matrices, true sizes ``n``, ``m`` (B,).

    Returns (B,) = accumulated cost of the best path from (0, 0) to
    (n-1, m-1) divided by n + m.  Vectorised over the batch.
    """
    N, M, B = C.shape
    D = np.full((N + 1, M + 1, B), np.inf)
    D[0, 0] = 0.0
    for i in range(1, N + 1):
        up = D[i - 1]
        for j in range(1, M + 1):
            D[i, j] = C[i - 1, j - 1] + np.minimum(np.minimum(up[j - 1], up[j]), D[i, j - 1])
    b = np.arange(B)
    return D[n, m, b] / (n + m)


def _flat(feats) -> tuple:
    """The features of several clips as flat arrays (g, a, b, s, o), starts and lengths."""
    arrays = tuple(np.ascontiguousarray(np.concatenate([getattr(f, k) for f in feats]))
                   for k in FIELDS)
    length = np.array([f.n for f in feats], dtype=np.int64)
    start = np.concatenate([[0], np.cumsum(length)[:-1]]).astype(np.int64)
    return arrays, start, length


class Recognizer:
    """Nearest-word recognizer over standard clips (see the module docstring).

    ``stats`` counts the queries and the exact DTWs they needed (the rest of
    the templates were pruned by lower bounds).
    """

    def __init__(self, templates, character, step: int = STEP):
        self.glosses = [c.gloss for c in templates]
        if not self.glosses:
            raise ValueError("a recognizer needs at least one word")
        self.step = step
        self.features = [clip_features(c, character, step) for c in templates]
        self._T, self._start, self._len = _flat(self.features)
        g, _, _, sh, o = self._T
        self._env = K.envelopes(g, sh, o, self._start, self._len)
        self._ends = K.sorted_ends(self._env)
        self._mean = K.means(g, sh, o, self._start, self._len)
        self._w = np.array([W_PAIR, W_SHAPE, W_ORIENT])
        self.reject = REJECT
        self.stats = {"queries": 0, "templates": len(self.glosses), "dtw": 0}

    @classmethod
    def from_library(cls, library, character):
        return cls([c for _, c in library.clips()], character)

    def reference_costs(self, clip, character) -> np.ndarray:
        """(T,) DTW costs by the numpy reference (:func:`frame_costs`, :func:`dtw`), no pruning."""
        x = clip_features(clip, character, self.step)
        st, lengths = _stack(self.features)
        C = frame_costs(x, st).transpose(0, 2, 1)
        return dtw(C, np.full(len(lengths), x.n), lengths)

    def costs(self, clip, character) -> np.ndarray:
        """(T,) exact DTW cost of ``clip`` on ``character`` against every word, in ``glosses`` order."""
        X, s, n = _flat([clip_features(clip, character, self.step)])
        return K.all_costs(X, s[0], n[0], self._T, self._start, self._len, _PLACE, self._w)

    def _search(self, feat) -> Recognition:
        X, s, n = _flat([feat])
        env = K.envelopes(X[0], X[3], X[4], s, n)
        c1, k1, c2, k2, n_dtw = K.nearest_two(X, s[0], n[0], env, self._T, self._start,
                                              self._len, self._env, self._ends, self._mean,
                                              _PLACE, self._w)
        self.stats["queries"] += 1
        self.stats["dtw"] += int(n_dtw)
        return self._decide(float(c1), int(k1), float(c2), int(k2))

    def recognize_many(self, clips, characters) -> list:
        """Decisions for several clips (``characters``: one per clip, or a single character)."""
        if not isinstance(characters, (list, tuple)):
            characters = [characters] * len(clips)
        return [self._search(clip_features(c, ch, self.step)) for c, ch in zip(clips, characters)]

    def recognize_features(self, features) -> Recognition:
        """The decision for a clip's features (:func:`.features.pose_features` with this
        recognizer's ``step``)."""
        return self._search(features)

    def recognize(self, clip, character) -> Recognition:
        return self._search(clip_features(clip, character, self.step))

    def _decide(self, c1, k1, c2, k2) -> Recognition:
        ok = c1 <= self.reject
        return Recognition(word=self.glosses[k1] if ok else None, nearest=self.glosses[k1], cost=c1,
                           second=self.glosses[k2] if k2 >= 0 else None,
                           second_cost=c2 if k2 >= 0 else float("inf"))
