"""Whole-clip retargeting API."""

from __future__ import annotations

from ..io.progress import run_to_end
from ..model.root import carry_root
from . import pipeline
from .result import RetargetResult, RetargetSettings, direct

__all__ = ["RetargetResult", "RetargetSettings", "direct", "retarget", "retarget_steps", "retarget_batch",
           "retarget_batch_iter", "retarget_batch_steps"]


def retarget_steps(clip, source, target, settings: RetargetSettings | None = None, sequence=None):
    """Generator form of :func:`retarget` for GUIs: yields ``(done, total)``.
    ``sequence``: the stages to run (default :data:`.sequence.STAGES`)."""
    res = yield from pipeline.retarget_steps(clip, source, target, settings or RetargetSettings(),
                                             sequence=sequence)
    carry_root(res.clip, clip, source, target)   # root motion, scaled by the hip heights
    return res


def retarget(clip, source, target, settings: RetargetSettings | None = None, sequence=None) -> RetargetResult:
    """Retarget one clip from ``source`` to ``target`` (names, files or Characters);
    ``sequence``: the stages to run (default :data:`.sequence.STAGES`)."""
    return run_to_end(retarget_steps(clip, source, target, settings, sequence))


def retarget_batch_steps(clips, source, target, settings: RetargetSettings | None = None):
    """Generator form of :func:`retarget_batch`: yields ``(done, total)``."""
    clips = list(clips)
    results = yield from pipeline.retarget_batch_steps(clips, source, target, settings or RetargetSettings())
    for res, clip in zip(results, clips):
        carry_root(res.clip, clip, source, target)   # root motion, as retarget_steps
    return results


def retarget_batch_iter(clips, source, target, settings: RetargetSettings | None = None):
    """Retarget many clips, yielding one RetargetResult per clip as soon as its block is done.

    The bounded-memory form of :func:`retarget_batch`: ``clips`` may be any iterable
    (e.g. ``(c for _, c in library.clips())``, read lazily), the engine works in blocks
    of :data:`core.retarget.pipeline.BLOCK_FRAMES` frames and keeps nothing once a
    result is yielded, so memory depends on the block size and on what the caller
    keeps, not on the number of clips.  Same results as :func:`retarget_batch`.
    """
    for clip, res in pipeline.retarget_batch_iter(clips, source, target, settings or RetargetSettings()):
        carry_root(res.clip, clip, source, target)   # root motion, as retarget_steps
        yield res


def retarget_batch(clips, source, target, settings: RetargetSettings | None = None) -> list:
    """Retarget many clips at once (vectorised in blocks); one RetargetResult per clip.

    Gives the same result as :func:`retarget` clip by clip, several times faster.
    Holds every result; :func:`retarget_batch_iter` streams them instead.
    """
    return list(retarget_batch_iter(clips, source, target, settings))
