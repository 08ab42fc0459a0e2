"""How the recognizer scales with the library: synthetic libraries of N words, time per decision.

A library of N words is made from the given clips by deterministic variation
(seeded by the word and variant number): a time stretch of 0.8-1.25, offsets
of up to 0.25 rad on every finger DOF and up to 0.08 rad on every arm DOF --
distinct words of the same kinds, not signs of a real language.  Queries are
direct copies of a sample of those words on a target character, as in
``evaluate``; the time per decision extrapolates to the whole evaluation of
N words on five targets (before and after: 10 N decisions, plus N on the
standard character).
"""

from __future__ import annotations

import dataclasses
import functools
import time
import zlib

import numpy as np

from ..model.skeleton import N_DOF, arm_dofs, hand_dofs
from .recognizer import Recognizer

_FINGER = np.array(hand_dofs("l") + hand_dofs("r"))
_ARM = np.array(sorted(set(arm_dofs("l") + arm_dofs("r")) - set(_FINGER.tolist())))


def variant(clip, k: int):
    """Variant ``k`` of ``clip`` (k = 0: the clip itself), gloss ``GLOSS~k``."""
    if k == 0:
        return clip
    rng = np.random.default_rng(zlib.crc32(f"{clip.gloss}/{k}".encode()))
    n = max(3, int(round(clip.n_frames * rng.uniform(0.8, 1.25))))
    src = np.linspace(0.0, clip.n_frames - 1.0, n)
    dof = np.stack([np.interp(src, np.arange(clip.n_frames), clip.dof[:, d]) for d in range(N_DOF)], axis=1)
    dof[:, _FINGER] += rng.uniform(-0.25, 0.25, _FINGER.size)
    dof[:, _ARM] += rng.uniform(-0.08, 0.08, _ARM.size)
    return dataclasses.replace(clip, dof=dof, gloss=f"{clip.gloss}~{k}")


def synthetic_library(clips, n_words: int) -> list:
    """``n_words`` clips: the given ones, then their variants 1, 2, ... in turn."""
    return [variant(clips[i % len(clips)], i // len(clips)) for i in range(n_words)]


@dataclasses.dataclass
class SyntheticLibrary:
    """A library of ``n_words`` synthetic words (:func:`synthetic_library`) made from ``base``'s,
    in memory: what :func:`core.evaluation.evaluate.evaluate_library` reads of a library."""

    base: object
    n_words: int

    @property
    def folder(self):
        return f"{self.base.folder} (synthetic, {self.n_words} words)"

    @property
    def character(self):
        return self.base.character

    @functools.cached_property
    def words(self) -> list:
        return synthetic_library([c for _, c in self.base.clips()], self.n_words)

    def clips(self):
        return ((None, c) for c in self.words)

    def load(self, gloss):
        for c in self.words:
            if c.gloss.lower() == gloss.lower():
                return c
        raise KeyError(f"no word {gloss!r} in {self.folder}")


def recognizer_scale(clips, source, target, sizes=(50, 200, 1000, 3162), queries: int = 60) -> list:
    """Per library size: seconds to build the recognizer, ms per decision (wall and CPU time of
    this process, which other processes on the machine do not inflate), exact DTWs per decision.

    ``queries`` words spread over the library are copied directly to
    ``target`` (a Character) and recognized against all N words.
    """
    from ..retarget import direct
    Recognizer(clips[:2], source).recognize(direct(clips[0], target.name), target)   # compile outside the timing
    rows = []
    for n in sizes:
        words = synthetic_library(clips, n)
        t0 = time.perf_counter()
        rec = Recognizer(words, source)
        build = time.perf_counter() - t0
        pick = words[:: max(1, n // queries)][:queries]
        qs = [direct(c, target.name) for c in pick]
        t1, c1 = time.perf_counter(), time.process_time()
        rec.recognize_many(qs, target)
        per = (time.perf_counter() - t1) / len(qs)
        cpu = (time.process_time() - c1) / len(qs)
        rows.append({"words": n, "build_s": build, "ms_per_decision": 1000.0 * per,
                     "cpu_ms_per_decision": 1000.0 * cpu,
                     "dtw_per_decision": rec.stats["dtw"] / max(rec.stats["queries"], 1),
                     "estimated_recognition_s_five_targets": build + per * 11 * n,
                     "estimated_recognition_cpu_s_five_targets": build + cpu * 11 * n})
    return rows
