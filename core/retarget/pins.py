"""User contact pins (:class:`core.model.clip.ContactPin`) as retargeting constraints.

A pin "right index fingertip on the chin, frames 12-30" makes the pair (a, b) the
key pair of its relation on those frames, whatever the automatic analysis found:
the source's vector from b to a -- hence its distance -- is held on the target by
the same mapping and arm IK as an automatic pair.  Its weight fades in and out
with the temporal ramp like any constraint: frames just outside the pin take the
pin's pair where its ramped weight is at least the automatic one, with
``held_from`` the nearest pinned frame.  Inside the pin its pair always wins.

A pin is arm-level: one point on a hand and one on the head (relation ``r-head``
or ``l-head``) or one on each hand (``hands``).  Pins between two head points or
two points of the same hand cannot be held by the arms; they are skipped with a
one-line warning in the diagnostics (``pin_warnings``), as are pins with unknown
point names, empty frame ranges or a weight that is not positive.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..model.character import HAND_SET, POINT_INDEX
from .weights import temporal_ramp


def _side(idx):
    for s in "rl":
        if idx in HAND_SET[s]:
            return s
    return None


def classify(pin):
    """(relation, a, b) point indices with ``a`` the (right) hand point, or a warning str."""
    try:
        ia, ib = POINT_INDEX[pin.a], POINT_INDEX[pin.b]
    except KeyError as e:
        return f"pin {pin.name or (pin.a, pin.b)}: unknown point {e.args[0]!r}"
    sa, sb = _side(ia), _side(ib)
    if sa is None:
        ia, ib, sa, sb = ib, ia, sb, sa
    if sa is None:
        return f"pin {pin.name or (pin.a, pin.b)}: both points on the head"
    if sb is None:
        return (f"{sa}-head", ia, ib)
    if sa == sb:
        return f"pin {pin.name or (pin.a, pin.b)}: both points on the same hand (not an arm constraint)"
    return ("hands", ia, ib) if sa == "r" else ("hands", ib, ia)


def check_pins(pins, n_frames):
    """(held, index, warnings): the pins that can be held, clamped to the clip and
    each named (its name or its number in ``pins``), ``index[k]`` the number of
    ``held[k]`` in ``pins``, and one-line warnings for the others."""
    ok, index, warnings = [], [], []
    for j, p in enumerate(pins):
        label = p.name or str(j)
        c = classify(p)
        s, e = max(int(p.start), 0), min(int(p.end), n_frames - 1)
        w = float(p.weight)
        if isinstance(c, str):
            warnings.append(c)
        elif s > e or not np.isfinite(w) or w <= 0:
            warnings.append(f"pin {label}: no frames or no weight, skipped")
        else:
            ok.append(replace(p, start=s, end=e, weight=min(w, 1.0), name=label))
            index.append(j)
    return ok, index, warnings


def offset_pins(clips, bounds):
    """The pins of clips laid end to end (clip i from frame ``bounds[i][0]``), checked
    and shifted.  Returns (pins, local, warnings): ``local[k]`` the index of pin k
    in its own clip's ``pins``, ``warnings[i]`` the warnings of clip i."""
    out, local, warnings = [], [], []
    for clip, (a, b) in zip(clips, bounds):
        ok, index, w = check_pins(clip.pins, b - a)
        out += [replace(p, start=p.start + a, end=p.end + a) for p in ok]
        local += index
        warnings.append(w)
    return out, local, warnings


def apply_pins(tracks, pins, src_points, seg, ramp, secondary_threshold=0.03):
    """Make the pins the key pairs of their relations (tracks modified in place).

    ``pins`` as returned by :func:`check_pins`; ``tracks`` after the temporal
    ramp; ``src_points`` (N, 55, 3) on the source; ``seg`` (N,) segment ids;
    ``ramp`` the ramp half-width in frames (see :func:`.weights.temporal_ramp`).
    An automatic key pair a pin displaces becomes the secondary pair where it is
    within ``secondary_threshold`` (m) and closer than the secondary.  A later
    pin overrides an earlier one on the frames they share.
    """
    N = src_points.shape[0]
    for k, pin in enumerate(pins):
        rel, a, b = classify(pin)
        wp = np.zeros(N)
        wp[pin.start:pin.end + 1] = pin.weight
        wr = temporal_ramp(wp, seg, ramp) if ramp > 0 and N > 1 else wp
        t = tracks[rel]
        inside = wp > 0
        take = inside | ((wr > 0) & (wr >= t.weight))
        _demote_key(t, take, a, b, secondary_threshold)
        fr = np.nonzero(take)[0]
        t.key_a[fr], t.key_b[fr] = a, b
        t.d1[fr] = np.linalg.norm(src_points[fr, a] - src_points[fr, b], axis=1)
        t.weight[fr] = np.where(inside[fr], pin.weight, wr[fr])
        t.pin[fr] = k
        t.held_from[fr] = np.where(inside[fr], -1, np.clip(fr, pin.start, pin.end))


def _demote_key(t, take, a, b, threshold):
    """The automatic key pair of frames a pin takes becomes their secondary pair when
    it is closer than the current secondary (so the finger IK can still follow it)."""
    m = take & (t.weight > 0) & ~t.pinned & ((t.key_a != a) | (t.key_b != b))
    m &= (t.d1 < t.d2) & (t.d1 <= threshold)
    t.sec_a[m], t.sec_b[m], t.d2[m] = t.key_a[m], t.key_b[m], t.d1[m]


__all__ = ["apply_pins", "check_pins", "classify", "offset_pins"]
