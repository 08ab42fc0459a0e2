"""Every contact of the source, kept on the target, and never made worse than the
direct copy (beyond the paper).

A *contact* is a pair of sensitive points closer than ``settings.contact``
source hand lengths (0.08: 1.5 cm on Joe) in a source frame: a point of one
hand with a point of the other hand or of the head (*cross* pairs), or the
fingertips and pads of two digits of the same hand (a pinch).

* :func:`finger_contacts` -- the arm IK holds one key pair per hand; every other
  cross contact whose point is on a finger is then held by that finger's IK
  (one contact per digit and frame, the closest; never the digit carrying the
  key point), for as long as the source holds it and faded in and out with the
  temporal ramp; no finger DOF moves more than ``MAX_FINGER_CHANGE`` for it.  So the fingertip pairs of a hand-hand sign are kept together
  instead of trading one for the closest pad pair.
* :func:`do_no_harm` -- per frame and relation (hands, r-head, l-head, and each
  hand's pinches), where the retargeted pose keeps the source's contacts worse
  than the direct copy does (the largest excess of a contact's distance over
  the source's, times the ratio of hand lengths for a larger hand, by more than ``HARM_TOL``), that side's fingers go back to the
  source's, or the arm(s) of the relation to the direct copy's angles, blended
  with the temporal ramp; ``diagnostics[side]["direct_blend"]`` (0..1) flags it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.character import HAND_SET, HEAD_SET, POINT_INDEX

assert all(np.array_equal(b, np.arange(b[0], b[-1] + 1)) for b in (HEAD_SET, HAND_SET["l"], HAND_SET["r"]))
from ..model.skeleton import DIGITS, arm_dofs, digit_dofs, hand_dofs
from . import kernel
from .fingerik import JOINT_DIGIT_NUMBER, solve_finger
from .mapping import map_fixed
from .weights import temporal_ramp

#: metres: a contact group counts as harmed when its error is above the direct copy's
#: by more than this
HARM_TOL = 0.00075

#: radians: the finger IK holding a contact moves no finger DOF more than this (15 deg)
MAX_FINGER_CHANGE = np.radians(15.0)

#: (side, points) of the fingertips and pads of each digit, for same-hand pinches
_PINCH = {s: [[POINT_INDEX[f"{s}_carpal_distal_phalanx_{k}_tip"], POINT_INDEX[f"{s}_distal_phalanx_{k}_pad_pt"]]
              for k in range(1, 6)] for s in "rl"}
#: per side the fingertips and pads in one array, and the digit (0..4) of every point (-1: none)
_TIPS = {s: np.array([p for digit in _PINCH[s] for p in digit]) for s in "rl"}
_TIP_DIGIT = np.full(len(POINT_INDEX), -1)
for _s in "rl":
    _TIP_DIGIT[_TIPS[_s]] = np.arange(_TIPS[_s].size) // 2


@dataclass
class Contacts:
    """Contact rows: frame, points a and b (a on a hand; the right one for hand-hand),
    source distance (m)."""

    frame: np.ndarray
    a: np.ndarray
    b: np.ndarray
    d: np.ndarray

    def take(self, m):
        return Contacts(self.frame[m], self.a[m], self.b[m], self.d[m])

    @property
    def size(self):
        return self.frame.size


def _rows(points, A, B, thr, same=False):
    """Rows (frame, a, b, d) of pairs A x B closer than thr (N,) in points (N, 55, 3),
    in (frame, a, b) order (the numpy reference of :func:`source_contacts`)."""
    D = np.linalg.norm(points[:, A, None, :] - points[:, None, B, :], axis=-1)
    m = D <= thr[:, None, None]
    if same:
        m &= np.triu(np.ones((len(A), len(B)), bool), 1)[None]
    f, i, j = np.nonzero(m)
    return f, A[i], B[j], D[f, i, j]


def _pair_sets(pinches):
    """The candidate pairs of :func:`source_contacts` set by set, in its row order: points
    a (n,), b (n,), the first pair of each set (sets + 1,), and each set's two sides:
    points and where each set's begin (sides of all sets, concatenated)."""
    sets = [(HAND_SET["r"], HAND_SET["l"], False), (HAND_SET["r"], HEAD_SET, False),
            (HAND_SET["l"], HEAD_SET, False)]
    sets += [(_TIPS[s], _TIPS[s], True) for s in "rl"] if pinches else []
    a, b, starts = [], [], [0]
    for A, B, same in sets:
        for i, p in enumerate(A):
            for q in B[i + 1:] if same else B:
                if not same or _TIP_DIGIT[p] != _TIP_DIGIT[q]:
                    a.append(p)
                    b.append(q)
        starts.append(len(a))
    side = [np.concatenate([np.asarray(x[k], np.int64) for x in sets]) for k in (0, 1)]
    at = [np.cumsum([0] + [len(x[k]) for x in sets]).astype(np.int64) for k in (0, 1)]
    return (np.array(a, np.int64), np.array(b, np.int64), np.array(starts, np.int64),
            side[0], at[0], side[1], at[1])


_PAIR_SETS = {p: _pair_sets(p) for p in (False, True)}


def source_contacts(points, hand_length, contact, pinches=True) -> Contacts:
    """All contacts of the source (points (N, 55, 3)); ``contact`` in hand lengths.  Rows
    set by set (right x left hand, right hand x head, left hand x head, right and left
    pinches), in (frame, a, b) order within a set; compiled with the arm-IK kernel
    (:func:`.kernel.pair_rows`) unless the numpy reference is selected."""
    thr = np.asarray(contact * np.asarray(hand_length), float)
    thr = np.full(points.shape[0], thr) if thr.ndim == 0 else np.ascontiguousarray(thr)
    if kernel.backend() == "numba":
        return Contacts(*kernel.pair_rows(np.ascontiguousarray(points, dtype=np.float64), *_PAIR_SETS[bool(pinches)],
                                          thr))
    parts = [_rows(points, HAND_SET["r"], HAND_SET["l"], thr),
             _rows(points, HAND_SET["r"], HEAD_SET, thr), _rows(points, HAND_SET["l"], HEAD_SET, thr)]
    if pinches:
        for s in "rl":
            f, a, b, d = _rows(points, _TIPS[s], _TIPS[s], thr, same=True)
            other = _TIP_DIGIT[a] != _TIP_DIGIT[b]
            parts.append((f[other], a[other], b[other], d[other]))
    f, a, b, d = (np.concatenate(x) for x in zip(*parts))
    return Contacts(f, a, b, d)


def _ramped(c: Contacts, seg, r, N):
    """Per row of ``c`` plus the frames the ramp adds around each pair's contact frames:
    rows (frame, a, b) and weights (0..1)."""
    if c.size == 0 or r <= 0 or N <= 1:
        return c.frame, c.a, c.b, np.ones(c.size)
    key = c.a.astype(np.int64) * 64 + c.b
    fs, aa, bb, ww = [], [], [], []
    for k in np.unique(key):
        fr = c.frame[key == k]
        lo, hi = max(fr.min() - 2 * r, 0), min(fr.max() + 2 * r, N - 1)
        w = np.zeros(hi - lo + 1)
        w[fr - lo] = 1.0
        w = temporal_ramp(w, seg[lo:hi + 1], r)
        idx = np.nonzero(w > 0)[0]
        fs.append(idx + lo)
        ww.append(w[idx])
        aa.append(np.full(idx.size, k // 64))
        bb.append(np.full(idx.size, k % 64))
    return np.concatenate(fs), np.concatenate(aa), np.concatenate(bb), np.concatenate(ww)


def job_contacts(job) -> Contacts:
    """The source contacts of a pipeline job (computed once, kept in ``job.contacts``)."""
    if job.contacts is None:
        job.contacts = source_contacts(job.Ps.points, job.ctx.hand_length, job.ctx.settings.contact)
    return job.contacts


def finger_contacts(job):
    """Finger IK holding the cross contacts of the source beside the key pairs."""
    c = job_contacts(job)
    c = c.take(contact_groups(c) < 3)
    frame, a, b, w = _ramped(c, job.seg, job.ramp_frames, job.N)
    if frame.size == 0:
        return
    target, Ps, q_out = job.ctx.target, job.Ps.points, job.q_out
    d_src = np.linalg.norm(Ps[frame, a] - Ps[frame, b], axis=1)
    for s in "rl":
        mine = np.where(_on(a, HAND_SET[s]), a, np.where(_on(b, HAND_SET[s]), b, -1))
        other = np.where(mine == a, b, a)
        digit = _digits(target, mine, s)
        key = job.goals[s]["k"][frame]
        ok = (mine >= 0) & (digit >= 0) & (digit != _digits(target, key, s)) & (mine != key)
        if not ok.any():
            continue
        rows = _closest_per_digit(np.nonzero(ok)[0], frame, digit, d_src)
        for k in np.unique(mine[rows]):
            rk = rows[mine[rows] == k]
            fr = frame[rk]
            Pt = job.ctx.forward(target, q_out[fr])
            ii = np.arange(fr.size)
            goal, _ = map_fixed(Ps[fr, mine[rk]], Ps[fr, other[rk]], Pt.points[ii, other[rk]])
            now = Pt.points[ii, k]
            goal = now + w[rk, None] * (goal - now)
            far = np.linalg.norm(goal - now, axis=1) > 1e-9      # Joe -> Joe moves nothing
            if not far.any():
                continue
            rk, fr, ii, goal = rk[far], fr[far], ii[far], goal[far]
            Pt = _Rows(Pt, far)
            q_new, _ = solve_finger(target, q_out[fr], Pt, int(k), goal)
            q_out[fr] = _limit_change(q_out[fr], q_new, s, DIGITS[_digits(target, np.array([k]), s)[0]])


class _Rows:
    """Some frames of a Pose (rotations, positions, points)."""

    def __init__(self, P, m):
        self.rotations, self.positions, self.points = P.rotations[m], P.positions[m], P.points[m]


def _limit_change(q_old, q_new, side, digit):
    """q_new with the digit's change scaled down so no DOF moves more than
    ``MAX_FINGER_CHANGE``: a contact is not worth another hand shape."""
    idx = digit_dofs(side, digit)
    dq = q_new[:, idx] - q_old[:, idx]
    big = np.abs(dq).max(1, keepdims=True)
    out = q_old.copy()
    out[:, idx] += dq * np.minimum(1.0, MAX_FINGER_CHANGE / np.maximum(big, 1e-12))
    return out


def _digits(target, points, side):
    """Digit number (0..4) of side's finger each point hangs on, -1 for none."""
    n = len(target.point_joint)          # the 55, and user points a pin named
    table = np.full(n + 1, -1)
    ks = np.concatenate([HAND_SET[side], np.arange(55, n)])
    table[ks] = JOINT_DIGIT_NUMBER[side][target.point_joint[ks]]
    return table[np.where(points >= 0, points, n)]


def _closest_per_digit(rows, frame, digit, d):
    """Of ``rows``, the one with the smallest source distance per (frame, digit)."""
    order = rows[np.lexsort((d[rows], digit[rows], frame[rows]))]
    pair = frame[order] * 8 + digit[order]
    first = np.concatenate([[True], pair[1:] != pair[:-1]])
    return order[first]


#: contact groups judged together: the relation of a row
GROUPS = ("hands", "r-head", "l-head", "r-pinch", "l-pinch")
#: per side, the groups its hand is in (the pinch last)
_SIDE_GROUPS = (("r", [0, 1, 3]), ("l", [0, 2, 4]))


def _on(points, block):
    """(rows,) bool: the points are in ``block`` (a contiguous range of point indices)."""
    return (points >= block[0]) & (points <= block[-1])


def contact_groups(c: Contacts):
    """(rows,) group number (index into GROUPS) of each contact row."""
    ar, br = _on(c.a, HAND_SET["r"]), _on(c.b, HAND_SET["r"])
    bl, bh = _on(c.b, HAND_SET["l"]), _on(c.b, HEAD_SET)
    # the first that holds of: ar & bl, ar & bh, ~ar & bh, ar & br; else the left pinch
    return np.where(ar, np.where(bl, 0, np.where(bh, 1, np.where(br, 3, 4))), np.where(bh, 2, 4))


def group_excess(c: Contacts, groups, d, N, scale=1.0):
    """(N, 5): per frame and group, the largest excess of ``d`` over the source
    distance times ``scale`` (the target's hand length over the source's where
    larger, else 1: the tip and the pad of a larger finger are farther apart)
    among the group's contacts (m, 0 where none is farther)."""
    out = np.zeros((N, len(GROUPS)))
    np.maximum.at(out, (c.frame, groups), np.maximum(d - scale * c.d, 0.0))
    return out


#: rounds of :func:`do_no_harm`; the first half fade over the temporal ramp, the others do not
NO_HARM_ROUNDS = 6


def do_no_harm(job, max_rounds=NO_HARM_ROUNDS):
    """Where the solved pose keeps a source contact group worse than the direct copy
    does, go back towards the direct copy (fingers of a pinch first, then the arms).

    A group is a relation (hands, r-head, l-head) or a hand's pinches; its error in
    a frame is the largest excess of a contact's distance over the source's
    (times the ratio of hand lengths when the target's hand is larger, :func:`group_excess`).  It
    is harmed where that error is above the direct copy's by more than
    ``HARM_TOL``.  Judging a group, not each pair, lets a fingertip held exactly
    on the mouth put the pad of the same (larger) finger a little farther than
    the direct copy -- which misses the mouth -- happens to have it.  Sets
    ``job.diag[side]["direct_blend"]`` (N,) 0..1: how far that arm was taken
    back to the direct copy's angles.
    """
    N = job.N
    c = job_contacts(job)
    for s in "rl":
        job.diag[s]["direct_blend"] = np.zeros(N)
    if c.size == 0:
        return
    groups = contact_groups(c)
    Pd = job.P_dir.points
    scale = max(1.0, job.ctx.target_hand_length / job.ctx.hand_length)
    d_dir = np.linalg.norm(Pd[c.frame, c.a] - Pd[c.frame, c.b], axis=1)
    allow = group_excess(c, groups, d_dir, N, scale) + HARM_TOL
    E = _excess(job, c, groups, scale, job.q_out)
    # first the fingers: those the contacts' finger IK moved where that made a group
    # worse than it was before, then a broken pinch's back to the source's
    if job.q_before_contacts is not None:
        changed = np.any(job.q_before_contacts != job.q_out, axis=1)
        if changed.any():
            was = np.where(changed[:, None], _excess(job, c, groups, scale, job.q_before_contacts, changed), E)
            E = _fingers_back(job, c, groups, scale, E, np.minimum(allow, was + 1e-6), [0, 1, 2],
                              job.q_before_contacts)
    E = _fingers_back(job, c, groups, scale, E, allow, [2], job.q_src)
    pinned = job.pinned
    sides = {s: np.zeros(N, bool) for s in "rl"}
    r = max(job.ramp_frames, 0)
    for rnd in range(max_rounds):
        harmed = E > allow
        if not harmed.any():
            return
        for s, gi in _SIDE_GROUPS:
            sides[s] |= harmed[:, gi].any(1) & ~pinned[s]
        hard = rnd >= max_rounds // 2
        for s in "rl":
            if sides[s].any():
                _blend_to_direct(job, s, sides[s], None if hard else r)
        E = _excess(job, c, groups, scale, job.q_out)


def _fingers_back(job, c, groups, scale, E, allow, which, q):
    """Hand DOF of each side back to those of q on the frames where one of its groups
    (``which``: positions in its list of groups) is above ``allow``; returns the new E."""
    moved = False
    for s, gi in _SIDE_GROUPS:
        fr = np.nonzero((E[:, [gi[k] for k in which]] > allow[:, [gi[k] for k in which]]).any(1))[0]
        if fr.size:
            hd = hand_dofs(s)
            job.q_out[np.ix_(fr, hd)] = q[np.ix_(fr, hd)]
            moved = True
    return _excess(job, c, groups, scale, job.q_out) if moved else E


def _blend_to_direct(job, s, frames, r):
    """Take arm s towards the direct copy's angles: fully on ``frames`` (N,) bool,
    fading over the temporal ramp (r frames, None: no fade) around them."""
    blend = frames.astype(float)
    if r and job.N > 1:
        blend = temporal_ramp(blend, job.seg, r)
    old = job.diag[s]["direct_blend"]
    blend = np.maximum(blend, old)
    # q = q_solved + blend (q_dir - q_solved), applied on top of the earlier blend
    t = np.where(old < 1, (blend - old) / np.where(old < 1, 1 - old, 1.0), 0.0)[:, None]
    idx = arm_dofs(s)
    job.q_out[:, idx] += t * (job.q_src[:, idx] - job.q_out[:, idx])
    job.diag[s]["direct_blend"] = blend


def _excess(job, c, groups, scale, q, frames=None):
    """(N, 5): the group errors of the pose q (see :func:`group_excess`), computed on
    ``frames`` (N,) bool only when given (zero elsewhere)."""
    if frames is not None:
        c, groups = c.take(frames[c.frame]), groups[frames[c.frame]]
    if c.size == 0:
        return np.zeros((job.N, len(GROUPS)))
    fr = np.unique(c.frame)
    P = job.ctx.forward(job.ctx.target, q[fr]).points
    i = np.searchsorted(fr, c.frame)
    d = np.linalg.norm(P[i, c.a] - P[i, c.b], axis=1)
    return group_excess(c, groups, d, job.N, scale)
