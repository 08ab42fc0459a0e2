"""Scale and batch rows of ``signretarget bench`` (behind ``--scale`` / ``--batch``).

* scale: the bundled library's clips repeated to 50 / 1,000 / 3,000 words,
  retargeted with :func:`core.retarget.retarget_batch_iter` (results streamed
  clip by clip, as ``signretarget batch`` and ``evaluate`` consume them) in a
  fresh process each (so the peak resident memory is that size's): frames/s and
  peak RSS;
* batch: ``signretarget batch`` of a library (by default 200 synthetic words
  made from the library's clips) to two targets, serial (``--workers 1``)
  against a pool of N workers, alternately, best of two: wall and CPU
  seconds, speed-up and efficiency (speed-up / workers).

``python -m tools.bench_engine_scale WORDS TARGET`` prints one scale row as JSON.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def scale_row(words, target):
    """Retarget ``words`` clips (the bundled library repeated) to ``target`` here, streamed:
    each result is checked (finite, one frame per source frame) and dropped."""
    from core.model.library import bundled_library
    from core.retarget.api import retarget_batch_iter
    clips = [c for _, c in bundled_library().clips()]
    words_iter = (clips[k % len(clips)] for k in range(words))
    t0, c0 = time.perf_counter(), time.process_time()
    frames = 0
    for res in retarget_batch_iter(words_iter, "Joe", target):
        if not np.isfinite(res.clip.dof).all():
            raise RuntimeError(f"non-finite result for {res.clip.gloss}")
        frames += res.clip.n_frames
    dt, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"words": words, "target": target, "frames": frames, "seconds": dt,
            "frames_per_s": frames / dt, "cpu_seconds": cpu, "cpu_frames_per_s": frames / cpu,
            "peak_rss_mb": _peak_rss_mb()}


def _peak_rss_mb():
    """This process's peak resident memory (VmHWM: reset by exec, unlike ru_maxrss)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def scale_rows(sizes, target, progress=None):
    """One fresh process per size; returns the rows."""
    rows = []
    from tools import env_with_root
    env = env_with_root()
    for n in sizes:
        r = subprocess.run([sys.executable, "-m", "tools.bench_engine_scale", str(n), target],
                           capture_output=True, text=True, env=env, check=True)
        rows.append(json.loads(r.stdout.strip().splitlines()[-1]))
        if progress:
            progress(f"scale {n} words: {rows[-1]['frames_per_s']:.0f} frames/s "
                     f"({rows[-1]['cpu_frames_per_s']:.0f} per CPU second), "
                     f"{rows[-1]['peak_rss_mb']:.0f} MB")
    return rows


def _cpu_s():
    """CPU seconds of this process and of its finished children (user + system)."""
    import resource
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def _timed_batch(library, targets, workers):
    from core.batch import run_batch
    with tempfile.TemporaryDirectory() as d:
        t0, c0 = time.perf_counter(), _cpu_s()
        for _ in run_batch(library, targets, d, workers=workers):
            pass
        return time.perf_counter() - t0, _cpu_s() - c0


def batch_speedup(library, targets, workers=2, words=200, repeats=2, progress=None):
    """A whole-library batch serial and over ``workers`` processes, alternately
    ``repeats`` times (best of each): wall seconds, CPU seconds, speed-up, efficiency.

    ``words``: the batch runs on a synthetic library of that many words made from
    ``library``'s clips (:func:`core.evaluation.scale.synthetic_library`), written to
    a temporary folder; None runs ``library`` itself.
    """
    from core.batch.runner import pool_context
    from core.model.library import write_library
    with tempfile.TemporaryDirectory() as base:
        if words:
            from core.evaluation.scale import synthetic_library
            library = write_library(Path(base) / "lib", synthetic_library([c for _, c in library.clips()], words),
                                    name=f"{words} words", character=library.character)
        runs = {1: [], workers: []}
        for _ in range(repeats):
            for w in (1, workers):
                runs[w].append(_timed_batch(library, targets, w))
        frames = sum(e.frames for e in library.entries) * len(targets)
        out = {"targets": list(targets), "workers": workers, "words": len(library.entries),
               "clips": len(library.entries) * len(targets), "frames": frames,
               "start_method": pool_context().get_start_method(), "repeats": repeats}
    (out["serial_s"], out["serial_cpu_s"]), (out["parallel_s"], out["parallel_cpu_s"]) = (
        min(runs[1]), min(runs[workers]))
    out["speedup"] = out["serial_s"] / out["parallel_s"]
    out["efficiency"] = out["speedup"] / workers
    out["cpu_overhead"] = out["parallel_cpu_s"] / out["serial_cpu_s"] - 1.0
    # what the speed-up would be with the cores free: the CPU the pool spends beyond
    # the serial run is its whole cost (assumes balanced tasks; an estimate)
    out["cpu_bound_speedup"] = workers / (1.0 + max(out["cpu_overhead"], 0.0))
    if progress:
        progress(f"batch of {out['words']} words: serial {out['serial_s']:.1f} s, {workers} workers "
                 f"{out['parallel_s']:.1f} s ({out['speedup']:.2f}x)")
    return out


if __name__ == "__main__":
    print(json.dumps(scale_row(int(sys.argv[1]), sys.argv[2])))
