"""Relative-position mapping of sensitive points (Ge et al. 2005, section 5).

``s1, s2`` are the source points of a pair, ``t1, t2`` the same points on the
target before adapting.  The source key vector ``s1 - s2`` is reproduced
exactly on the target:

* one end fixed (hand-head; also hand-hand when one hand is already held by
  a head constraint): ``t1' = (s1 - s2) + t2``, ``t2' = t2``;
* both ends moving (hand-hand): the pair is re-centred on the midpoint of
  ``t1, t2``: ``t1' = (t1 + t2)/2 + (s1 - s2)/2``, ``t2' = (t1 + t2)/2 + (s2 - s1)/2``.

All functions broadcast over leading axes.
"""

from __future__ import annotations

import numpy as np


def map_fixed(s1, s2, t2):
    """One end fixed: returns (t1', t2')."""
    s1, s2, t2 = (np.asarray(a, dtype=np.float64) for a in (s1, s2, t2))
    return (s1 - s2) + t2, t2.copy()


def map_moving(s1, s2, t1, t2):
    """Both ends moving, centred on the midpoint of t1, t2: returns (t1', t2')."""
    s1, s2, t1, t2 = (np.asarray(a, dtype=np.float64) for a in (s1, s2, t1, t2))
    m = 0.5 * (t1 + t2)
    h = 0.5 * (s1 - s2)
    return m + h, m - h
