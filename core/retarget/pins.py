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

A pin may name a user point of the source character (``Character.extra_points``):
:func:`with_pin_points` appends the user points the pins name to the point arrays
of the source and of the target (rows 55, 56, ...; the characters' ``extra_points``
list them in that order, :func:`point_names`), so the pipeline holds them like
the 55.  On the target the point is the target's own user point of that name,
else the source's carried over (:func:`carry_point`).  A user point counts as on
a hand when it is fixed to that side's forearm (``*_elbow``), wrist or a finger,
as on the head when fixed to ``skullbase``; other user points cannot be pinned.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..model.character import HAND_SET, POINT_NAMES
from ..model.skeleton import JOINT_INDEX
from .weights import temporal_ramp

N_POINTS = len(POINT_NAMES)


def point_names(character) -> tuple:
    """The names of the rows of ``character``'s point arrays: the 55, then the user
    points :func:`with_pin_points` appended."""
    extra = len(character.point_joint) - N_POINTS
    return POINT_NAMES + tuple(p.name for p in character.extra_points[:extra])


def _extra_side(joint: str):
    """'l' / 'r' for a user point on that side's forearm, wrist or fingers, 'head' on
    the skullbase, else None."""
    if joint == "skullbase":
        return "head"
    side, _, rest = joint.partition("_")
    if side in ("l", "r") and rest != "shoulder" and rest:
        return side
    return None


def _side(idx, character):
    """'l', 'r', 'head' (a head point) or None (a user point no arm can hold)."""
    for s in "rl":
        if idx in HAND_SET[s]:
            return s
    if idx < N_POINTS:
        return "head"
    from ..model.skeleton import JOINT_NAMES
    return _extra_side(JOINT_NAMES[int(character.point_joint[idx])])


def classify(pin, character=None):
    """(relation, a, b) point indices with ``a`` the (right) hand point, or a warning str.

    ``character`` (the source, after :func:`with_pin_points`) gives the names and
    joints of user points; without it only the 55 are known.
    """
    names = point_names(character) if character is not None else POINT_NAMES
    index = {n: i for i, n in enumerate(names)}
    label = pin.name or (pin.a, pin.b)
    try:
        ia, ib = index[pin.a], index[pin.b]
    except KeyError as e:
        return f"pin {label}: unknown point {e.args[0]!r}"
    sa, sb = _side(ia, character), _side(ib, character)
    if None in (sa, sb):
        bad = pin.a if sa is None else pin.b
        return f"pin {label}: user point {bad!r} is on neither a hand nor the head"
    sa, sb = (None if sa == "head" else sa), (None if sb == "head" else sb)
    if sa is None:
        ia, ib, sa, sb = ib, ia, sb, sa
    if sa is None:
        return f"pin {label}: both points on the head"
    if sb is None:
        return (f"{sa}-head", ia, ib)
    if sa == sb:
        return f"pin {label}: both points on the same hand (not an arm constraint)"
    return ("hands", ia, ib) if sa == "r" else ("hands", ib, ia)


def check_pins(pins, n_frames, character=None):
    """(held, index, warnings): the pins that can be held, clamped to the clip and
    each named (its name or its number in ``pins``), ``index[k]`` the number of
    ``held[k]`` in ``pins``, and one-line warnings for the others.  ``character``
    as for :func:`classify`."""
    ok, index, warnings = [], [], []
    for j, p in enumerate(pins):
        label = p.name or str(j)
        c = classify(p, character)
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


def offset_pins(clips, bounds, character=None):
    """The pins of clips laid end to end (clip i from frame ``bounds[i][0]``), checked
    and shifted.  Returns (pins, local, warnings): ``local[k]`` the index of pin k
    in its own clip's ``pins``, ``warnings[i]`` the warnings of clip i."""
    out, local, warnings = [], [], []
    for clip, (a, b) in zip(clips, bounds):
        ok, index, w = check_pins(clip.pins, b - a, character)
        out += [replace(p, start=p.start + a, end=p.end + a) for p in ok]
        local += index
        warnings.append(w)
    return out, local, warnings


def apply_pins(tracks, pins, src_points, seg, ramp, secondary_threshold=0.03, character=None):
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
        rel, a, b = classify(pin, character)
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


# ---- user points --------------------------------------------------------------------
def carry_point(point, source, target) -> np.ndarray:
    """The offset (joint frame, m) on ``target`` of the source's user ``point``: on the
    head, the same place relative to the head ellipsoid (scaled per axis by the radii);
    on a wrist or finger, scaled by the hand lengths; on a forearm, by the forearm
    lengths; elsewhere by the lengths of the joint's segment."""
    o = np.asarray(point.offset, dtype=np.float64)
    if point.joint == "skullbase":
        cs, ct = (np.asarray(c.body["head"]["centre"], float) for c in (source, target))
        rs, rt = (np.asarray(c.body["head"]["radii"], float) for c in (source, target))
        return ct + (o - cs) * (rt / rs)
    side, _, rest = point.joint.partition("_")
    if side in ("l", "r") and rest == "elbow":
        return o * (target.forearm(side) / source.forearm(side))
    if side in ("l", "r") and rest != "shoulder":
        return o * (target.hand_length(side) / source.hand_length(side))
    j = JOINT_INDEX[point.joint]
    ls, lt = np.linalg.norm(source.offsets[j]), np.linalg.norm(target.offsets[j])
    return o * (lt / ls) if ls > 1e-9 else o


def pinned_user_points(pins, source) -> list:
    """The names of the source's user points that ``pins`` name, in the order first named."""
    known = {p.name for p in source.extra_points}
    out = []
    for pin in pins:
        out += [n for n in (pin.a, pin.b) if n in known and n not in out]
    return out


def with_pin_points(pins, source, target) -> tuple:
    """(source, target) with the user points ``pins`` name in their point arrays
    (copies; the inputs themselves when every such point is there already)."""
    have = list(point_names(source)[N_POINTS:])
    new = [n for n in pinned_user_points(pins, source) if n not in have]
    if not new:
        return source, target
    names = have + new
    src = {p.name: p for p in source.extra_points}
    own = {p.name: p for p in target.extra_points}
    t_off = [own[n].offset if n in own else carry_point(src[n], source, target) for n in names]
    return (_appended(source, names, [src[n].offset for n in names]),
            _appended(target, names, t_off, joints=[src[n].joint for n in names]))


def _appended(ch, names, offsets, joints=None):
    """``ch`` with points ``names`` (joints: its own user points', or ``joints``) at
    ``offsets`` in rows 55...; its ``extra_points`` lists them first, then the rest."""
    from ..model.character import ExtraPoint
    mine = {p.name: p for p in ch.extra_points}
    joints = joints or [mine[n].joint for n in names]
    listed = [ExtraPoint(n, j, tuple(float(v) for v in o)) for n, j, o in zip(names, joints, offsets)]
    pj = np.r_[ch.point_joint[:N_POINTS], [JOINT_INDEX[j] for j in joints]].astype(np.int64)
    po = np.r_[ch.point_offset[:N_POINTS], np.asarray(offsets, dtype=np.float64).reshape(-1, 3)]
    rest = [p for p in ch.extra_points if p.name not in names]
    return ch.copy(point_joint=pj, point_offset=po, extra_points=listed + rest)


__all__ = ["apply_pins", "carry_point", "check_pins", "classify", "offset_pins", "point_names",
           "with_pin_points"]
