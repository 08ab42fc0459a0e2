"""Constraint weights over time: extra weights, the temporal ramp, borrowed pairs.

A relation's weight (0..1, from :mod:`.analysis`) says how strongly its key pair
is held in a frame.  These helpers raise it where the target needs it, make it
fade in and out over a minimum number of frames, and give the frames the ramp
made active the pair of the contact they fade towards.
"""

from __future__ import annotations

import copy

import numpy as np

from .analysis import RelationTrack

#: RelationTrack fields that are arrays over frames
ARRAY_FIELDS = ("key_a", "key_b", "d1", "sec_a", "sec_b", "d2", "weight", "held_from", "d1_own", "pin")


def temporal_ramp(w, seg, r):
    """Make constraint weights (N,) fade in and out over at least 2r + 1 frames.

    A moving maximum over +-r frames, then a moving average over +-r frames,
    within each segment (edges repeated): frames at full weight stay at full weight
    (the contact is untouched), and a hand moving fast near contact no longer
    switches the constraint on or off within a single frame.  All segments in one
    pass: each is padded with its own edge values and laid end to end, and only the
    windows that lie within one segment's padded run are kept.
    """
    w = np.asarray(w)
    if w.size == 0:
        return w.copy()
    order = np.argsort(seg, kind="stable")
    s = np.asarray(seg)[order]
    starts = np.flatnonzero(np.r_[True, s[1:] != s[:-1]])
    ends = np.r_[starts[1:], s.size]
    run = ends - starts + 2 * r                              # padded length of each segment
    first = np.cumsum(run) - run                             # where each padded run begins
    g = np.repeat(np.arange(starts.size), run)
    pos = np.arange(g.size) - first[g] - r + starts[g]       # padded slot -> frame (in order)
    src = np.clip(pos, starts[g], ends[g] - 1)
    keep = (np.arange(g.size) - first[g]) < run[g] - 2 * r   # windows within one run
    out = np.empty_like(w)
    x = w[order]
    dil = np.lib.stride_tricks.sliding_window_view(x[src], 2 * r + 1).max(1)[keep[:g.size - 2 * r]]
    out[order] = np.lib.stride_tricks.sliding_window_view(dil[src], 2 * r + 1).mean(1)[keep[:g.size - 2 * r]]
    return out


def slice_track(t, sl):
    """The track restricted to frames ``sl`` (a slice or an index array)."""
    return RelationTrack(name=t.name, **{f: getattr(t, f)[sl] for f in ARRAY_FIELDS})


def borrow_pairs(t, w0, seg):
    """Frames that only the ramp made active take the key pair of the nearest frame
    (same segment) that was active before the ramp: they fade towards the coming
    (or from the past) contact, not towards whatever far pair happens to be closest.
    ``t.held_from`` records that frame."""
    new = (w0 <= 0) & (t.weight > 0)
    if not new.any():
        return
    act = np.nonzero(w0 > 0)[0]
    if act.size == 0:
        t.weight = np.where(new, 0.0, t.weight)
        return
    for i in np.nonzero(new)[0]:
        cand = act[seg[act] == seg[i]]
        if cand.size == 0:
            t.weight[i] = 0.0
            continue
        j = cand[np.argmin(np.abs(cand - i))]
        t.key_a[i], t.key_b[i], t.d1[i] = t.key_a[j], t.key_b[j], t.d1[j]
        t.sec_a[i], t.sec_b[i], t.d2[i] = -1, -1, np.inf
        t.held_from[i] = j


def raise_weights(tracks, extra):
    """Copies of the tracks whose weights are at least ``extra[relation]`` (N,)."""
    out = {}
    for rel, t in tracks.items():
        t = copy.copy(t)
        for f in ARRAY_FIELDS:
            setattr(t, f, getattr(t, f).copy())
        if rel in extra:
            t.weight = np.maximum(t.weight, extra[rel])
        out[rel] = t
    return out


def ramp_tracks(tracks, seg, r):
    """Apply :func:`temporal_ramp` (half-width r frames) and :func:`borrow_pairs` to
    every track, in place."""
    for t in tracks.values():
        w0 = t.weight
        t.weight = temporal_ramp(w0, seg, r)
        borrow_pairs(t, w0, seg)
