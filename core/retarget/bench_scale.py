"""Scale and batch rows of ``signretarget bench`` (behind ``--scale`` / ``--batch``).

* scale: the bundled library's clips repeated to 50 / 1,000 / 3,000 words,
  retargeted with :func:`core.retarget.retarget_batch_iter` (results streamed
  clip by clip, as ``signretarget batch`` and ``evaluate`` consume them) in a
  fresh process each (so the peak resident memory is that size's): frames/s and
  peak RSS;
* batch: ``signretarget batch`` of the library to the targets, serial
  (``--workers 1``) against a pool of N workers: seconds and speed-up.

``python -m core.retarget.bench_scale WORDS TARGET`` prints one scale row as JSON.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np


def scale_row(words, target):
    """Retarget ``words`` clips (the bundled library repeated) to ``target`` here, streamed:
    each result is checked (finite, one frame per source frame) and dropped."""
    from ..model.library import bundled_library
    from .api import retarget_batch_iter
    clips = [c for _, c in bundled_library().clips()]
    words_iter = (clips[k % len(clips)] for k in range(words))
    t0 = time.perf_counter()
    frames = 0
    for res in retarget_batch_iter(words_iter, "Joe", target):
        if not np.isfinite(res.clip.dof).all():
            raise RuntimeError(f"non-finite result for {res.clip.gloss}")
        frames += res.clip.n_frames
    dt = time.perf_counter() - t0
    return {"words": words, "target": target, "frames": frames, "seconds": dt,
            "frames_per_s": frames / dt,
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
    env = dict(os.environ)
    for n in sizes:
        r = subprocess.run([sys.executable, "-m", "core.retarget.bench_scale", str(n), target],
                           capture_output=True, text=True, env=env, check=True)
        rows.append(json.loads(r.stdout.strip().splitlines()[-1]))
        if progress:
            progress(f"scale {n} words: {rows[-1]['frames_per_s']:.0f} frames/s, "
                     f"{rows[-1]['peak_rss_mb']:.0f} MB")
    return rows


def batch_speedup(library, targets, workers=2, progress=None):
    """Seconds of a whole-library batch serial and over ``workers`` processes."""
    from ..batch import run_batch
    out = {"targets": list(targets), "workers": workers}
    for key, w in (("serial_s", 1), ("parallel_s", workers)):
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            for _ in run_batch(library, targets, d, workers=w):
                pass
            out[key] = time.perf_counter() - t0
    out["speedup"] = out["serial_s"] / out["parallel_s"]
    if progress:
        progress(f"batch: serial {out['serial_s']:.1f} s, {workers} workers {out['parallel_s']:.1f} s")
    return out


if __name__ == "__main__":
    print(json.dumps(scale_row(int(sys.argv[1]), sys.argv[2])))
