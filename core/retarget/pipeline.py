"""Whole-clip retargeting: analysis -> mapping -> arm IK -> finger IK (streams: :mod:`.stream`).

Per frame, on the source (the clip on its own character):

1. sensitive-point analysis gives, for the relations ``r-head``, ``l-head`` and
   ``hands``, the key pair, the secondary pair and a weight (0..1);
2. each hand takes the relation it is closest in (head or the other hand);
   hand-head pairs are mapped with one end fixed, hand-hand pairs with both
   ends moving -- or with one end fixed when the other hand is held by the head;
3. the goal of the key point is blended from where direct copying would put it
   to the mapped position by the relation's weight, so constraints fade in and
   out without pops; frames whose goal equals the direct position keep the
   source angles exactly (so Joe -> Joe returns the input);
4. the arm IK (:mod:`.armik`) places the key point, maximising G; with
   ``settings.smooth`` the elbow is kept coherent from frame to frame;
5. the finger IK (:mod:`.fingerik`) moves a secondary point on a finger to its
   mapped position.

NaN or infinite input frames are flagged ``invalid_input`` and replaced by the
previous valid frame (or the rest pose), so the output never holds NaN.
"""

from __future__ import annotations

import numpy as np

from ..model.characters import get_character
from . import stages
from .result import RetargetResult, RetargetSettings, direct
from .arms import Context
from .pins import offset_pins, with_pin_points
from .sequence import ARM, STAGES, check, run
from .weights import slice_track


def _sanitize(q):
    q = np.array(q, dtype=np.float64)
    bad = ~np.all(np.isfinite(q), axis=1)
    if bad.any():
        last = np.zeros(q.shape[1])
        for i in range(q.shape[0]):
            if bad[i]:
                q[i] = last
            else:
                last = q[i]
    return q, bad


def progress_steps(sequence, n_frames):
    """The progress steps of a whole-clip run of ``sequence``: one per ``progress``
    stage, one per chunk of each arm stage, and the last one."""
    chunks = (n_frames + stages.CHUNK - 1) // stages.CHUNK
    return 1 + sum(1 for s in sequence if s.progress) + sum(chunks for s in sequence if s.kind == ARM)


def retarget_steps(clip, source, target, settings: RetargetSettings, state=None, context=None,
                   segments=None, trace=True, sequence=None):
    """Generator: yields (done, total); returns a RetargetResult.

    Runs every stage of :data:`.sequence.STAGES` (or of ``sequence``) in order on
    every frame.  ``state`` (a dict, optional)
    carries the last solved elbow of each arm from one call to the next, so a
    stream retargeted frame by frame stays coherent.  ``segments`` (N,) ints:
    the frames hold several sequences (clips) one after the other; temporal
    coherence never crosses from one to the next.  ``trace``: keep in the
    result what :mod:`.incremental` needs to redo only the frames an edit changes.
    """
    given = get_character(source)
    source, target = with_pin_points(clip.pins, given, get_character(target))
    if source is not given:
        context = None        # pins name user points: the characters hold them now
    base = direct(clip, target)
    q_src, invalid = _sanitize(clip.dof)
    N = q_src.shape[0]
    seq = STAGES if sequence is None else check(sequence)
    total = progress_steps(seq, N)
    done = 0
    yield done, total
    if settings.method == "direct":
        out = base.copy(dof=q_src)
        return RetargetResult(clip=out, direct=base, diagnostics={"invalid_input": invalid})
    ctx = context if context is not None else Context(source, target, settings)
    seg = np.zeros(N, np.int64) if segments is None else np.asarray(segments)
    job = stages.Job(ctx=ctx, q_src=q_src, seg=seg, fps=clip.fps, clip_pins=clip.pins, state=state)
    if trace:
        job.start_trace()
        job.trace.update(pins=list(clip.pins), fps=clip.fps)
    for stage in seq:
        for _ in run(stage, job):
            done += 1
            yield done, total
        if stage.progress:
            done += 1
            yield done, total
    job.diag["invalid_input"] = invalid
    yield total, total
    return RetargetResult(clip=retargeted_clip(clip, base, job.q_out, ctx), direct=base,
                          diagnostics=job.diag, trace=job.trace)


def retargeted_clip(clip, base, q, ctx):
    """The direct copy ``base`` of ``clip`` with the angles ``q`` (N, 70) and the
    provenance of a retargeting with the context ``ctx``."""
    return base.copy(dof=q, provenance={
        "kind": "retargeted", "method": "paper", "from": clip.gloss or clip.path,
        "source": ctx.source.name, "target": ctx.target.name, "settings": dict(ctx.settings_dict),
        "parent": clip.provenance})


def _local_track(t, sl, pin_local):
    """A track over concatenated clips cut to one clip: frame and pin numbers local."""
    t = slice_track(t, sl)
    t.held_from = np.where(t.held_from >= 0, t.held_from - sl.start, -1)
    t.pin = np.where(t.pin >= 0, np.asarray(pin_local, np.int64)[np.maximum(t.pin, 0)], -1)
    return t


def _local_relations(rels, a):
    out = []
    for frame in rels:
        out.append([dict(r, held_from=None if r["held_from"] is None else r["held_from"] - a)
                    for r in frame])
    return out


def split_result(res: RetargetResult, clips, bounds, pin_local=(), pin_warnings=None) -> list:
    """Cut a result over concatenated clips back into one result per clip.

    ``pin_local`` and ``pin_warnings`` as returned by :func:`.pins.offset_pins`.
    """
    out = []
    d = res.diagnostics
    pin_local = list(pin_local) or [-1]
    for ci, (clip, (a, b)) in enumerate(zip(clips, bounds)):
        sl = slice(a, b)
        dd = {}
        for k, v in d.items():
            if k in ("l", "r"):
                dd[k] = {kk: vv[sl] for kk, vv in v.items()}
            elif k == "tracks":
                dd[k] = {rel: _local_track(t, sl, pin_local) for rel, t in v.items()}
            elif k == "relations":
                dd[k] = _local_relations(v[sl], a)
            elif k == "pin_warnings":
                dd[k] = list(pin_warnings[ci]) if pin_warnings else []
            else:
                dd[k] = v[sl]
        prov = dict(res.clip.provenance, **{"from": clip.gloss or clip.path, "parent": clip.provenance})
        out.append(RetargetResult(
            clip=clip.copy(dof=res.clip.dof[sl].copy(), character=res.clip.character, provenance=prov),
            direct=direct(clip, res.clip.character), diagnostics=dd))
    return out


#: frames per block of :func:`retarget_batch_steps`: memory and the per-frame cost
#: stay bounded whatever the number of clips
BLOCK_FRAMES = 4096


def clip_blocks(clips, block_frames=BLOCK_FRAMES):
    """Consecutive clips in groups of at most ``block_frames`` frames (a longer clip
    alone), a new group wherever the frame rate changes.

    Generator over any iterable of clips: the clips are read one block ahead, so a
    library can be streamed from disk without holding it."""
    cur, n = [], 0
    for c in clips:
        if cur and (n + c.n_frames > block_frames or c.fps != cur[0].fps):
            yield cur
            cur, n = [], 0
        cur.append(c)
        n += c.n_frames
    if cur:
        yield cur


def _batch_events(clips, source, target, settings, block_frames):
    """Blocks of clips through :func:`retarget_steps`: yields ``(frames done, None, None)``
    while a block runs and ``(frames done, clip, RetargetResult)`` per clip once it is done."""
    source, target = get_character(source), get_character(target)
    ctx = Context(source, target, settings)
    base = 0
    for group in clip_blocks(clips, block_frames):
        n = sum(c.n_frames for c in group)
        steps = _block_steps(group, source, target, settings, ctx)
        while True:
            try:
                d, t = next(steps)
            except StopIteration as stop:
                results = stop.value
                break
            yield base + (n * d) // max(t, 1), None, None
        del steps
        base += n
        for c, res in zip(group, results):
            yield base, c, res
        del results, group


def retarget_batch_iter(clips, source, target, settings: RetargetSettings, block_frames=BLOCK_FRAMES):
    """Retarget many clips block by block, yielding ``(clip, RetargetResult)`` clip by clip.

    ``clips``: any iterable (a generator reading a library from disk is fine); it is
    consumed one block (:func:`clip_blocks`) ahead of the results.  Nothing of a block
    (poses, analysis, candidate arrays) outlives it, so the memory in use is bounded by
    the block size and by what the caller keeps, whatever the number of clips.
    Temporal coherence never crosses from one clip to the next, so the results equal
    one pass over all clips.
    """
    for _, clip, res in _batch_events(clips, source, target, settings, block_frames):
        if res is not None:
            yield clip, res


def retarget_batch_steps(clips, source, target, settings: RetargetSettings, block_frames=BLOCK_FRAMES):
    """Retarget many clips, vectorised over blocks of clips (much faster than one by one).

    Generator: yields (done, total) in frames; returns a list of RetargetResult,
    one per clip (:func:`retarget_batch_iter` streams them instead).
    """
    clips = list(clips)
    total = sum(c.n_frames for c in clips)
    out = []
    for done, _, res in _batch_events(clips, source, target, settings, block_frames):
        if res is None:
            yield done, total
        else:
            out.append(res)
    yield total, total
    return out


def _block_steps(clips, source, target, settings, ctx):
    """One block of clips laid end to end through :func:`retarget_steps`."""
    from ..model.clip import Clip
    bounds, a = [], 0
    for c in clips:
        bounds.append((a, a + c.n_frames))
        a += c.n_frames
    seg = np.concatenate([np.full(c.n_frames, i) for i, c in enumerate(clips)])
    given = source
    source, target = with_pin_points([p for c in clips for p in c.pins], source, target)
    if source is not given:
        ctx = None            # the block's pins name user points: a context with them
    pins, pin_local, pin_warnings = offset_pins(clips, bounds, source)
    big = Clip(dof=np.concatenate([c.dof for c in clips]), fps=clips[0].fps,
               character=clips[0].character, pins=pins)
    res = yield from retarget_steps(big, source, target, settings, context=ctx, segments=seg, trace=False)
    return split_result(res, clips, bounds, pin_local, pin_warnings)


__all__ = ["retarget_steps", "retarget_batch_steps"]
