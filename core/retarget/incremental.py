"""Incremental retargeting: after an edit, redo only the frames it can change.

An edit (a key, a pose drag step, a filter over a range) changes the source
angles of some frames ``a..b``.  Each stage of :data:`.sequence.STAGES` carries a
change a bounded number of frames further (``r`` = ``round(ramp x fps)``, the
temporal ramp's half-width):

* the weights of the relations (moving maximum then moving mean over +-r) and
  the pairs the ramp borrows from the nearest active frame: 2r, as the ramp of
  a contact pin's weight; with ``joint_acc`` a goal eased after a key-pair
  switch (:func:`.continuity.ease_switches`) 2r + 1 more;
* the arm IK's coherence (``smooth``): each frame's swivel is chosen nearest
  the elbow the previous frame passed on, and a hard frame warm starts from the
  previous hard one.  This chain has no fixed length: it is followed past the
  changed goals until a frame passes on the same elbow as in the previous
  result and is not hard (then every later frame is the same again), at most
  ``Reach.follow`` frames; it is entered at a frame whose predecessor was not
  hard, with the elbow that predecessor passed on (kept in ``result.trace``);
* the finger IK of the other contacts (``all_contacts``): 2r, their ramp;
* do no harm: 2r per round that fades (the first half of
  :data:`.contacts.NO_HARM_ROUNDS`), 6r;
* the joint-space smoothing (``joint_acc``, :mod:`.continuity`): a window is
  found from the frames within ``j`` = round(HALF_WINDOW x fps) + 2 + MERGE_GAP
  of a change (windows up to MERGE_GAP frames apart merge into one) and depends
  on its own frames and two either side, so every window within
  ``j`` of the changed arm frames is redone whole (the previous result's
  windows, ``diagnostics[side]["joint_window"]``, and the new ones);
* analysis, goals, the secondary finger IK, the diagnostics and the root
  motion: none (frame by frame); a NaN frame takes the previous valid one, so
  an edit reaches over the invalid frames after it.

So the frames that can change are ``a - 8r .. b + 8r`` and the arm chain's
span.  The frame-by-frame stages that feed the others (the poses of the source
and of the direct copy, the relation analysis, the source contacts) are kept
for the whole clip in ``result.trace["frames"]`` and redone on ``a..b`` only
(the first update after a whole retarget computes them once).  The temporal
stages run on a window that adds the distance over which a window's edge is
felt (10r, none at an end of the clip) to those frames and to where the
previous result's arm chain is likely to reach; where the chain reaches
further, on the whole clip.  The arm IK runs only on its span, the other frames
of the window take the arm angles of the previous result.  The frames that can
change are spliced into a copy of the previous result (angles, diagnostics,
trace).

The engine is deterministic frame by frame (nothing depends on how many frames
are solved together), so the spliced result equals a full retarget bit for bit
(``tests/test_incremental.py`` checks it on random edits).  Where that cannot
be guaranteed the whole clip is retargeted and :attr:`Update.full` says why:
no previous result with a trace, other settings, pins, frame rate or frame
count, a clip longer than one arm-IK chunk (:data:`.stages.CHUNK` frames: the
chunks would shift), or an arm chain that does not settle within ``Reach.follow``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import copy

from ..model.characters import get_character
from ..model.kinematics import Pose
from ..model.root import carry_root
from . import stages
from .analysis import RELATIONS, frame_relations
from .api import RetargetResult, RetargetSettings, direct, retarget
from .arms import Context, solve_arm, subpose
from .contacts import NO_HARM_ROUNDS, Contacts, contact_groups, source_contacts
from .continuity import HALF_WINDOW, MERGE_GAP
from .pins import check_pins
from .pipeline import _sanitize, retargeted_clip
from .sequence import ARM, FRAME, STAGES, TEMPORAL, check, run
from .weights import ARRAY_FIELDS, raise_weights, slice_track


@dataclass(frozen=True)
class Reach:
    """How many frames each stage carries a change (from the settings and frame rate)."""

    ramp: int        #: r, the temporal ramp's half-width
    front: int       #: weights, borrowed pairs and pins: 2r; the goals eased after a key-pair switch: 2r + 1 more
    fingers: int     #: the contacts' finger IK: 2r with ``all_contacts``
    no_harm: int     #: 2r per fading round of do no harm
    follow: int      #: arm chain frames followed before and after the changed goals
    joints: int = 0  #: the joint-space smoothing: its windows within this of a change

    @property
    def edge(self) -> int:
        """Frames next to a window's edge that the edge can spoil."""
        return self.front + self.fingers + self.no_harm + self.joints


def reach(settings: RetargetSettings, fps: float, n_frames: int) -> Reach:
    """The :class:`Reach` of ``settings`` on a clip of ``n_frames`` at ``fps``."""
    r = int(round(settings.ramp * fps)) if n_frames > 1 else 0
    r = max(r, 0)
    fingers = 2 * r if settings.finger_ik and settings.all_contacts else 0
    no_harm = 2 * r * (NO_HARM_ROUNDS // 2) if settings.do_no_harm else 0
    joints = int(round(HALF_WINDOW * fps)) + 2 + MERGE_GAP if settings.joint_acc > 0 and n_frames > 2 else 0
    front = 2 * r + (2 * r + 1 if settings.joint_acc > 0 and r > 0 else 0)
    return Reach(ramp=r, front=front, fingers=fingers, no_harm=no_harm, follow=max(4 * r, 16),
                 joints=joints)


@dataclass
class Update:
    """What :func:`retarget_update` did.

    ``result`` the new RetargetResult; ``frames`` (first, last) the frames
    recomputed and spliced, None when nothing changed; ``window`` the frames the
    stages ran on; ``solved`` how many arm-IK frames were solved again; ``full``
    why the whole clip was retargeted ("" when it was not).
    """

    result: RetargetResult
    frames: tuple | None = None
    window: tuple | None = None
    solved: int = 0
    full: str = ""


class _Whole(Exception):
    """The edit cannot be spliced exactly: retarget the whole clip (the message says why)."""


class _Narrow(_Whole):
    """The window is too narrow for the arm chain: run the stages on the whole clip."""


def edited_frames(old, new):
    """(first, last) frames whose angles or root motion differ between two clips of
    the same length, None when none does.  Raises ValueError where the change is
    not frame by frame (frame count, frame rate, pins)."""
    if old.n_frames != new.n_frames:
        raise ValueError("the frame count changed")
    if old.fps != new.fps:
        raise ValueError("the frame rate changed")
    if list(old.pins) != list(new.pins):
        raise ValueError("the pins changed")
    diff = _rows_differ(old.dof, new.dof)
    ro, rn = getattr(old, "root", None), getattr(new, "root", None)
    if (ro is None) != (rn is None):
        diff[:] = True
    elif ro is not None:
        diff |= _rows_differ(ro, rn)
    idx = np.nonzero(diff)[0]
    return None if idx.size == 0 else (int(idx[0]), int(idx[-1]))


def _rows_differ(x, y):
    x, y = np.asarray(x), np.asarray(y)
    same = (x == y) | (np.isnan(x) & np.isnan(y))
    return ~same.all(axis=1)


def retarget_update(prev: RetargetResult, clip, source, target, frames,
                    settings: RetargetSettings | None = None, context=None, sequence=None) -> Update:
    """Retarget ``clip`` after an edit of ``frames`` (first, last; None: no change),
    reusing ``prev`` -- the result of the clip before the edit, with the same source,
    target and settings.  The result equals ``retarget(clip, source, target, settings)``.

    ``context`` (optional) a :class:`.arms.Context` of (source, target, settings)
    to reuse.  Falls back to a full retarget where the splice cannot be exact
    (:attr:`Update.full` says why).  ``sequence``: the stages (default
    :data:`.sequence.STAGES`, and the same as ``prev`` was computed with).
    """
    settings = settings or RetargetSettings()
    seq = STAGES if sequence is None else check(sequence)
    source, target = get_character(source), get_character(target)
    if frames is None and prev is not None:
        return Update(result=prev)
    try:
        _check(prev, clip, source, target, settings)
        return _update(prev, clip, source, target, tuple(frames), settings, context, seq)
    except _Whole as why:
        return Update(result=retarget(clip, source, target, settings, seq), frames=(0, clip.n_frames - 1),
                      window=(0, clip.n_frames - 1), full=str(why))


def _check(prev, clip, source, target, settings):
    """Raise :class:`_Whole` where ``prev`` cannot be reused for ``clip``."""
    tr = None if prev is None else prev.trace
    if tr is None:
        raise _Whole("no previous result with a trace")
    prov = prev.clip.provenance or {}
    checks = [
        (settings.method != "paper", "direct copy"),
        (prev.clip.n_frames != clip.n_frames, "the frame count changed"),
        (tr["fps"] != clip.fps, "the frame rate changed"),
        (list(tr["pins"]) != list(clip.pins), "the pins changed"),
        (prov.get("settings") != settings.to_dict(), "other settings"),
        (prov.get("source") != source.name or prov.get("target") != target.name, "other characters"),
        (clip.n_frames > stages.CHUNK, f"longer than {stages.CHUNK} frames"),
    ]
    for bad, why in checks:
        if bad:
            raise _Whole(why)


def _update(prev, clip, source, target, frames, settings, context, seq):
    """The frame-by-frame stages on the edited frames, the others on a window, the
    arm IK on its span, the splice; the whole clip as the window where the arm chain
    reaches past the first one."""
    N = clip.n_frames
    q_src, invalid = _sanitize(clip.dof)
    edited = _extend_invalid(frames, invalid)
    R = reach(settings, clip.fps, N)
    ctx = context if context is not None and context.settings_dict == settings.to_dict() \
        else Context(source, target, settings)
    per_frame = _frame_cache(prev, ctx, q_src, edited, seq)
    g = (edited[0] - R.front, edited[1] + R.front)
    c0, c1 = _chain_bounds(prev, g, R.follow)
    margin = R.front + R.fingers + R.no_harm + R.joints + R.edge
    try:
        window = (max(min(c0 - 1, g[0]) - margin, 0), min(max(c1, g[1]) + margin, N - 1))
        return _in_window(prev, ctx, clip, q_src, invalid, per_frame, g, R, window, seq)
    except _Narrow:
        return _in_window(prev, ctx, clip, q_src, invalid, per_frame, g, R, (0, N - 1), seq)


def _in_window(prev, ctx, clip, q_src, invalid, per_frame, g, R, window, seq):
    """The update with the stages of ``seq`` on frames ``window`` (first, last): the
    frame-by-frame ones from ``per_frame``, the arm passes on their span only, the
    splice span settled once the last arm or temporal stage has run."""
    N = clip.n_frames
    lo, hi = window
    job = _window_job(ctx, q_src[lo:hi + 1], clip, lo, per_frame)
    front_ok = (lo + R.front if lo > 0 else 0, hi - R.front if hi < N - 1 else N - 1)
    settle = max((i for i, st in enumerate(seq) if st.kind in (ARM, TEMPORAL)), default=len(seq) - 1)
    spans, solved, out = [], 0, None
    for i, stage in enumerate(seq):
        if stage.kind == FRAME:
            pass                                 # from the cache (per_frame)
        elif stage.kind == ARM:
            sp, n = _arms(job, prev, lo, stage.passes(job), g, R.follow, front_ok)
            spans += sp
            solved += n
        else:
            for _ in run(stage, job):
                pass
        if i == settle:
            out = _out_span(prev, job, lo, g, spans, R, window)
    res = _splice(prev, job, clip, lo, out, invalid, ctx)
    res.trace["frames"] = per_frame
    carry_root(res.clip, clip, ctx.source, ctx.target)
    return Update(result=res, frames=out, window=(lo, hi), solved=solved)


def _out_span(prev, job, lo, g, spans, R, window):
    """The frames the update changes (first, last): the changed goals and the arm
    spans, widened to the joint-smoothing windows and by the contact stages' reach;
    :class:`_Narrow` where that comes too close to the window's edge."""
    N = prev.clip.n_frames
    lo, hi = window
    span = (min([g[0]] + [s[0] for s in spans]), max([g[1]] + [s[1] for s in spans]))
    span = _joint_span(prev, job, lo, span, R)
    out = (max(span[0] - R.fingers - R.no_harm, 0), min(span[1] + R.fingers + R.no_harm, N - 1))
    if out[0] < (lo + R.edge if lo > 0 else 0) or out[1] > (hi - R.edge if hi < N - 1 else N - 1):
        raise _Narrow("the arm chain reaches past the window")
    return out


def _runs(mask, off=0):
    """(first, last) of each run of True in ``mask``, shifted by ``off``."""
    e = np.flatnonzero(np.diff(np.r_[0, mask.astype(np.int8), 0]))
    return [(int(a) + off, int(b) - 1 + off) for a, b in zip(e[::2], e[1::2])]


def _joint_span(prev, job, lo, span, R):
    """``span`` (first, last changed arm frame) widened to every joint-smoothing window,
    of the previous result or of the window job, within ``R.joints`` of it.  A window
    of the job that its edge may have cut or missed must stay clear of what the
    later stages make of the widened span."""
    N, n = prev.clip.n_frames, job.N
    a, b = span
    for s in "rl":
        for c0, c1 in _runs(prev.diagnostics[s]["joint_window"]) + _runs(job.diag[s]["joint_window"], lo):
            if c1 >= span[0] - R.joints and c0 <= span[1] + R.joints:
                a, b = min(a, c0), max(b, c1)
    reach_out = 2 * (R.fingers + R.no_harm)
    for s in "rl":
        for c0, c1 in _runs(job.diag[s]["joint_window"], lo):
            cut = (lo > 0 and c0 < lo + R.joints) or (lo + n < N and c1 > lo + n - 1 - R.joints)
            if cut and c1 >= a - reach_out and c0 <= b + reach_out:
                raise _Narrow("a joint-smoothing window reaches past the window")
    return a, b


def _chain_bounds(prev, g, follow):
    """(first, last) frame the arm chains of an edit whose goals change on ``g`` are
    likely to reach, from the previous result: back over its hard solved frames, on
    over ``follow`` solved frames (a window from them mostly holds the spans)."""
    first, last = g
    for s in "rl":
        solved = np.nonzero(prev.diagnostics[s]["solved"])[0]
        if solved.size == 0:
            continue
        hard = prev.trace[s]["hard"]
        i = int(np.searchsorted(solved, g[0]))
        while i > 0 and hard[solved[i - 1]]:
            i -= 1
        first = min(first, int(solved[min(i, solved.size - 1)]))
        j = int(np.searchsorted(solved, g[1], side="right")) - 1 + follow
        last = max(last, int(solved[min(max(j, 0), solved.size - 1)]))
    return first, last


def _extend_invalid(frames, invalid):
    """The edited frames and the invalid frames after them (they copy the last valid one)."""
    a, b = max(int(frames[0]), 0), min(int(frames[1]), invalid.size - 1)
    while b + 1 < invalid.size and invalid[b + 1]:
        b += 1
    return a, b


def _window_job(ctx, q, clip, lo, frames):
    """A pipeline job on frames ``lo..`` of ``clip`` (``q`` sanitised), its pins shifted,
    with the poses, relation tracks and source contacts of those frames from ``frames``."""
    from dataclasses import replace
    n = q.shape[0]
    pins = [replace(p, start=p.start - lo, end=p.end - lo) for p in clip.pins]
    job = stages.Job(ctx=ctx, q_src=q, seg=np.zeros(n, np.int64), fps=clip.fps, clip_pins=pins)
    job.start_trace()
    sl = slice(lo, lo + n)
    job.Ps, job.P_dir = (Pose(P.rotations[sl], P.positions[sl], P.points[sl])
                         for P in (frames["Ps"], frames["P_dir"]))
    job.tracks = raise_weights({rel: slice_track(t, sl) for rel, t in frames["tracks"].items()}, {})
    c = frames["contacts"]
    c = c.take((c.frame >= lo) & (c.frame < lo + n))
    job.contacts = Contacts(c.frame - lo, c.a, c.b, c.d)
    return job


# ---- the stages that work frame by frame, kept from update to update -----------------
def _frame_cache(prev, ctx, q_src, edited, seq):
    """Poses of the source and of the direct copy, relation tracks before the ramp and
    source contacts of the whole clip: the previous update's with the ``edited``
    frames (first, last) computed again, or all computed (the first update)."""
    old = prev.trace.get("frames")
    if old is None:
        return _frames_of(ctx, q_src, seq)
    rows = np.arange(edited[0], edited[1] + 1)
    part = _frames_of(ctx, q_src[rows], seq)
    poses = {k: Pose(*(_put(getattr(old[k], f), getattr(part[k], f), rows)
                       for f in ("rotations", "positions", "points"))) for k in ("Ps", "P_dir")}
    tracks = {}
    for rel, t in old["tracks"].items():
        t = copy.copy(t)
        for f in ARRAY_FIELDS:
            setattr(t, f, _put(getattr(t, f), getattr(part["tracks"][rel], f), rows))
        tracks[rel] = t
    return dict(poses, tracks=tracks, contacts=_merge_contacts(old["contacts"], part["contacts"], rows))


def _frames_of(ctx, q, seq):
    """The frame-by-frame (``FRAME``) stages of ``seq`` (poses, analysis) and the source
    contacts of angles q (n, 70)."""
    job = stages.Job(ctx=ctx, q_src=q, seg=np.zeros(q.shape[0], np.int64), fps=1.0, clip_pins=[])
    for stage in seq:
        if stage.kind == FRAME:
            for _ in run(stage, job):
                pass
    c = source_contacts(job.Ps.points, ctx.hand_length, ctx.settings.contact)
    return {"Ps": job.Ps, "P_dir": job.P_dir, "tracks": job.tracks, "contacts": c}


def _merge_contacts(old, part, rows):
    """The contact rows of ``old`` with those of frames ``rows`` replaced by ``part``'s
    (frames from 0), in the order :func:`.contacts.source_contacts` gives: by group,
    then frame, then as found."""
    keep = old.take((old.frame < rows[0]) | (old.frame > rows[-1]))
    c = Contacts(*(np.concatenate([getattr(keep, f), x]) for f, x in
                   (("frame", part.frame + rows[0]), ("a", part.a), ("b", part.b), ("d", part.d))))
    return c.take(np.lexsort((c.frame, contact_groups(c))))


# ---- the arm stages on their span ------------------------------------------------------
def _arms(job, prev, lo, passes, g, follow, ok):
    """An arm stage's passes (``(side, frames)``) on the window: frames of a pass
    outside its span take the previous result's arm angles, diagnostics and trace.
    Returns the spans (first, last frame) and the frames solved."""
    spans, solved = [], 0
    for s, frames in passes:
        n, sp = _pass(job, prev, lo, s, frames, g, follow, ok)
        spans += sp
        solved += n
    return spans, solved


def _pass(job, prev, lo, s, frames, g, follow, ok):
    """One arm pass of side ``s`` over ``frames`` (window indices, sorted): solved
    again from the first frame at or after the changed goals ``g`` (entered after a
    frame that was not hard) to where the chain settles, in pieces of 1, 2, 4, ...
    frames past the changed goals (each entered with the elbow the last one passed
    on); returns (frames solved, spans)."""
    F = frames + lo
    old = prev.trace[s]
    chained = job.ctx.settings.smooth
    p0 = int(np.searchsorted(F, g[0]))
    p1 = int(np.searchsorted(F, g[1], side="right")) - 1
    if p0 >= F.size or (not chained and p1 < p0):
        _copy_rows(job, prev, lo, s, frames)
        return 0, []
    while chained and p0 > 0 and old["hard"][F[p0 - 1]]:
        p0 -= 1
    if F[p0] < ok[0] or (F[p0] > 0 and F[p0] - 1 < lo):
        raise _Narrow("the arm chain reaches past the window")
    if not chained:
        return _keep(job, prev, lo, s, frames, p0, p1, [_solve(job, prev, lo, s, frames, p0, p1)])
    parts, start, entry, step, end = [], p0, None, 1, max(p1, p0)
    while True:
        end = min(end + step, F.size - 1)
        if F[end] > ok[1]:
            raise _Narrow("the arm chain reaches past the window")
        parts.append(_solve(job, prev, lo, s, frames, start, end, entry))
        c = _settled(parts[-1], old, F, start, g[1], end)
        if c is not None:
            return _keep(job, prev, lo, s, frames, p0, c, parts)
        if end - max(p1, p0) >= follow:
            raise _Whole("the arm chain did not settle")
        if parts[-1].hard[-1]:      # the next frame may warm start from it: again from p0
            parts, start, entry = [], p0, None
        else:
            start, entry = end + 1, parts[-1].chain_elbow[-1]
        step *= 2


_SOLUTION = ("G", "terms", "unreachable", "clamped", "chain_elbow", "hard", "rotvec", "psi")


def _keep(job, prev, lo, s, frames, p0, c, parts):
    """Frames ``frames[p0..c]`` from the solved pieces, the others of the pass from
    ``prev``; returns (frames solved, spans)."""
    sol = {f: np.concatenate([getattr(p, f) for p in parts]) for f in _SOLUTION
           if getattr(parts[0], f) is not None}
    _copy_rows(job, prev, lo, s, np.r_[frames[:p0], frames[c + 1:]])
    fr, k = frames[p0:c + 1], slice(0, c + 1 - p0)
    d, t = job.diag[s], job.trace[s]
    d["G"][fr], d["G_terms"][fr] = sol["G"][k], sol["terms"][k]
    d["unreachable"][fr], d["clamped"][fr] = sol["unreachable"][k], sol["clamped"][k]
    d["solved"][fr] = True
    job.arm_x[s][fr] = np.c_[sol["rotvec"][k], sol["psi"][k]]
    if "chain_elbow" in sol:
        t["chain_elbow"][fr], t["hard"][fr] = sol["chain_elbow"][k], sol["hard"][k]
    return sum(p.G.size for p in parts), [(int(frames[p0]) + lo, int(frames[c]) + lo)]


def _solve(job, prev, lo, s, frames, p0, pmax, entry=None):
    """Arm IK of ``frames[p0..pmax]`` entered as in the full run: after a gap the
    direct copy's elbow of the frame before, else the elbow the previous frame passed
    on (``entry``, or the previous result's)."""
    ctx, F = job.ctx, frames + lo
    fr = frames[p0:pmax + 1]
    ext = np.full((fr.size, 3), np.nan)
    gap = np.concatenate([[F[p0] > 0 and (p0 == 0 or F[p0] != F[p0 - 1] + 1)], fr[1:] != fr[:-1] + 1])
    ext[gap] = job.P_dir.positions[fr[gap] - 1, ctx.chains_t[s].elbow]
    if job.ctx.settings.smooth and p0 > 0 and not gap[0]:
        ext[0] = prev.trace[s]["chain_elbow"][F[p0 - 1]] if entry is None else entry
        if not np.isfinite(ext[0]).all():
            raise _Whole("no elbow kept for the frame before the edit")
    g = job.goals[s]
    return solve_arm(ctx, s, job.q_out, subpose(job.P_dir, fr), job.Ps, g["k"], g["goal"], fr,
                     breaks=np.zeros(fr.size, bool), prev_elbows=ext)


def _settled(sol, old, F, p0, last_changed, pmax):
    """The first position past the frames whose goals changed (``last_changed``)
    whose frame passes on what it did in the previous result (the same elbow, not
    hard): every later frame is then as it was.  None if none up to ``pmax``."""
    for p in range(p0, pmax + 1):
        k = p - p0
        if F[p] > last_changed and not sol.hard[k] and not old["hard"][F[p]] \
                and np.array_equal(sol.chain_elbow[k], old["chain_elbow"][F[p]]):
            return p
    return pmax if pmax == F.size - 1 else None


def _copy_rows(job, prev, lo, s, frames):
    """The previous result's arm angles, diagnostics and trace on ``frames`` (window)."""
    if frames.size == 0:
        return
    F = frames + lo
    dofs = job.ctx.chains_t[s].dof_idx
    job.q_out[np.ix_(frames, dofs)] = prev.trace["q_arms"][np.ix_(F, dofs)]
    for k in ("G", "G_terms", "unreachable", "clamped", "solved"):
        job.diag[s][k][frames] = prev.diagnostics[s][k][F]
    for k in ("chain_elbow", "hard"):
        job.trace[s][k][frames] = prev.trace[s][k][F]
    job.arm_x[s][frames] = prev.trace[s]["x"][F]


# ---- the splice -------------------------------------------------------------------------
def _splice(prev, job, clip, lo, out, invalid, ctx):
    """A copy of ``prev`` with frames ``out`` (first, last) from the window job."""
    a, b = out
    full, win = slice(a, b + 1), slice(a - lo, b + 1 - lo)
    q = prev.clip.dof.copy()
    q[full] = job.q_out[win]
    pd, jd = prev.diagnostics, job.diag
    diag = {s: {k: _put(pd[s][k], v[win], full) for k, v in jd[s].items()} for s in "rl"}
    for rel in RELATIONS:
        k = f"{rel}_key_vector_error"
        diag[k] = _put(pd[k], jd[k][win], full)
    pins, _, warnings = check_pins(clip.pins, clip.n_frames)
    diag["tracks"] = {rel: _splice_track(pd["tracks"][rel], job.tracks[rel], lo, full, win, job, clip)
                      for rel in RELATIONS}
    diag["relations"] = list(pd["relations"])
    for i in range(a, b + 1):
        rels = frame_relations(diag["tracks"], i, pins)
        for r in rels:
            r["key_vector_error"] = float(diag[f"{r['relation']}_key_vector_error"][i])
        diag["relations"][i] = rels
    diag["pin_warnings"] = warnings
    diag["invalid_input"] = invalid
    trace = {s: {k: _put(prev.trace[s][k], v[win], full) for k, v in job.trace[s].items()} for s in "rl"}
    trace.update(q_arms=_put(prev.trace["q_arms"], job.trace["q_arms"][win], full),
                 pins=list(clip.pins), fps=clip.fps)
    base = direct(clip, ctx.target)
    return RetargetResult(clip=retargeted_clip(clip, base, q, ctx), direct=base, diagnostics=diag, trace=trace)


def _put(old, rows, sl):
    new = np.array(old, copy=True)
    new[sl] = rows
    return new


def _splice_track(old, new, lo, full, win, job, clip):
    """A relation track of the previous result with the window's frames ``win``:
    frame numbers shifted to the clip's, pin numbers to the clip's own."""
    t = copy.copy(old)
    for f in ARRAY_FIELDS:
        setattr(t, f, _put(getattr(old, f), getattr(new, f)[win], full))
    held = new.held_from[win]
    t.held_from[full] = np.where(held >= 0, held + lo, -1)
    _, index_w, _ = check_pins(job.clip_pins, job.N)
    _, index_f, _ = check_pins(clip.pins, clip.n_frames)
    to_full = np.array([index_f.index(j) for j in index_w] or [-1], np.int64)
    pin = new.pin[win]
    t.pin[full] = np.where(pin >= 0, to_full[np.maximum(pin, 0)], -1)
    return t


__all__ = ["Reach", "Update", "edited_frames", "reach", "retarget_update"]
