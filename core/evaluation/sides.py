"""The two sides of every target in ``evaluate``, run in this process or over all cores.

A *side* is "before" (the direct copy) or "after" (the retargeted clips) of one
target: the clips shown on the target, one decision of the recognizer and the
metrics per word, reduced to the target's statistics and the per-word fields.
Sides are independent, so ``evaluate`` runs the 2 x targets of them over a
process pool (:func:`run_sides`); the library's words, the recognizer and the
source side of the metrics are computed once, before the pool starts, and given
to every worker once (inherited when the workers are forked).  The result is
the same whatever the number of workers.
"""

from __future__ import annotations

import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass

from ..model.characters import get_character
from ..model.kinematics import forward
from ..retarget import direct
from ..retarget.analysis import analyse
from .features import pose_features
from .metrics import clip_metrics, constants
from .summary import contact_error_max_mm, contact_stats, retarget_all, side_stats


@dataclass
class Shared:
    """What every side needs: the words, their source character, the recognizer of the
    standard clips and the source side of each word's metrics."""

    clips: list
    source: object
    rec: object
    srcs: list


_SHARED: Shared | None = None


def _init(shared):
    global _SHARED
    _SHARED = shared


class Clock:
    """CPU seconds of this process per stage: ``with clock("metrics"): ...``; ``clock.cpu`` the totals."""

    def __init__(self):
        self.cpu = {}
        self._stage = None

    def __call__(self, stage):
        self._stage = stage
        return self

    def __enter__(self):
        self._t0 = time.process_time()

    def __exit__(self, *exc):
        self.cpu[self._stage] = self.cpu.get(self._stage, 0.0) + time.process_time() - self._t0


def judge(shared, shown, target, clock=None):
    """Decisions and metrics of the clips ``shown`` on ``target`` (one per word), from one
    forward kinematics and one analysis per clip; ``clock``: a :class:`Clock` for the stages
    ``kinematics`` (forward kinematics, analysis, features), ``recognition`` and ``metrics``."""
    clock = clock or Clock()
    rec, recs, metrics = shared.rec, [], []
    k = constants(target)
    for c, x, sc in zip(shared.clips, shown, shared.srcs):
        with clock("kinematics"):
            pose = forward(target, x.dof)
            tracks = analyse(pose.points, k.hand_length)
            feat = pose_features(x.dof, pose, tracks, target, rec.step, k.units)
        with clock("recognition"):
            recs.append(rec.recognize_features(feat))
        with clock("metrics"):
            metrics.append(clip_metrics(c, shared.source, x, target, src=sc, pose=pose, tracks=tracks,
                                        const=k))
    return recs, metrics


def run_side(spec, when, shared=None):
    """One side of one target: ``{"name", "when", "stats", "words", "peaks", "seconds", "cpu"}``,
    or ``{"name", "when", "engine_error"}`` when the engine cannot be imported;
    ``when`` = ``"standard"``: the standard clips recognized on their own character
    (``spec``), ``{"name", "when", "recognized" (bool per word), "cpu"}``.

    ``words``: per word the decision and its largest key and contact errors;
    ``peaks``: per word the peak acceleration on the target (for the after side's
    ratio to the direct copy); ``seconds``: time spent retargeting (after side); ``cpu``:
    CPU seconds of the process per stage (:class:`Clock`).
    """
    shared = shared or _SHARED
    target = get_character(spec)
    out = {"name": target.name, "when": when, "seconds": None}
    clock = Clock()
    if when == "standard":
        with clock("recognition"):
            recs = shared.rec.recognize_many(shared.clips, target)
        return dict(out, recognized=[r.word == c.gloss for r, c in zip(recs, shared.clips)], cpu=clock.cpu)
    if when == "before":
        with clock("direct copy"):
            shown = [direct(c, target.name) for c in shared.clips]   # a name: direct() formats eagerly
    else:
        t1 = time.perf_counter()
        try:
            with clock("retargeting"):
                shown = retarget_all(shared.clips, shared.source, target)
        except ImportError as e:
            return dict(out, engine_error=f"the retargeting engine is not available ({e})")
        out["seconds"] = time.perf_counter() - t1
    recs, metrics = judge(shared, shown, target, clock)
    with clock("metrics"):
        stats = side_stats(metrics, recs, shared.clips)
        stats["contacts"] = contact_stats(metrics)
        words = [(r.to_dict(), m.summary()["key_error_max_mm"], contact_error_max_mm(m))
                 for r, m in zip(recs, metrics)]
    out.update(stats=stats, peaks=[m.contacts["peak_acceleration"] for m in metrics], words=words,
               cpu=clock.cpu)
    return out


def _pooled_side(spec, when):
    """:func:`run_side` in a worker, with ``worker_cpu_s``: the CPU seconds the worker spent on it
    (a forkserver's workers are not this process's children, so their CPU is counted here)."""
    t0 = time.process_time()
    r = run_side(spec, when)
    r["worker_cpu_s"] = time.process_time() - t0
    return r


def run_sides(jobs, shared, workers=1, say=None):
    """Run the sides ``jobs`` ((target, when) pairs); yields their results as they finish.

    ``workers`` > 1: a process pool of that many (:func:`core.batch.runner.pool_context`).
    """
    say = say or (lambda m: None)
    if workers <= 1 or len(jobs) <= 1:
        for spec, when in jobs:
            say(f"{getattr(spec, 'name', spec)}: {when}")
            yield run_side(spec, when, shared)
        return
    from ..batch.runner import pool_context
    with ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=pool_context(),
                             initializer=_init, initargs=(shared,)) as pool:
        pending = {pool.submit(_pooled_side, spec, when) for spec, when in jobs}
        say(f"{len(jobs)} sides over {min(workers, len(jobs))} processes")
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                r = f.result()
                say(f"{r['name']}: {r['when']} done")
                yield r
