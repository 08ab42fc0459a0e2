"""The benchmark's streaming row: per-frame latency of one frame at a time, as live
capture retargets (:class:`~core.retarget.stream.StreamRetargeter`).

The streaming path and its peer -- the same path on the clip path's numpy
forward kinematics (``reference=True``; the compiled relation pairs, contact rows
and body depths are shared by both, so the ratio measures the kinematics only) --
take the same frames in turn, frame by frame,
so both see the same machine load.  Each frame is timed in wall time
(``perf_counter``) and in the thread's CPU time (``thread_time``): on a loaded
machine the CPU time is the honest figure, wall time adds the waits for a core.
Milliseconds.
"""

from __future__ import annotations

import time

import numpy as np

from core.retarget.stream import StreamRetargeter

#: frames streamed before timing (compilation, caches)
WARM_FRAMES = 20


def _stats(wall, cpu) -> dict:
    """p50 / p99 / max of wall and thread CPU times (s) in ms."""
    w, c = np.asarray(wall) * 1000, np.asarray(cpu) * 1000
    return {"p50_ms": float(np.percentile(w, 50)), "p99_ms": float(np.percentile(w, 99)),
            "max_ms": float(w.max()), "cpu_p50_ms": float(np.percentile(c, 50)),
            "cpu_p99_ms": float(np.percentile(c, 99)), "cpu_max_ms": float(c.max())}


def stream_row(source, target, frames) -> dict:
    """Latency of streaming ``frames`` (N, 70) rad from ``source`` onto ``target``:
    the streaming path's p50 / p99 / max (wall and thread CPU, ms) at the top level,
    its peer's under ``"reference"``, and the ratios of the peer's p50 to ours."""
    paths = {"stream": StreamRetargeter(source, target),
             "reference": StreamRetargeter(source, target, reference=True)}
    for sr in paths.values():
        for q in frames[:WARM_FRAMES]:
            sr.step(q)
        sr.reset()
    times = {k: ([], []) for k in paths}
    for q in frames:
        for k, sr in paths.items():
            t, c = time.perf_counter(), time.thread_time()
            sr.step(q)
            times[k][1].append(time.thread_time() - c)
            times[k][0].append(time.perf_counter() - t)
    out = {"target": paths["stream"].target.name, "frames": int(len(frames)), **_stats(*times["stream"]),
           "reference": _stats(*times["reference"])}
    out["speedup_p50"] = out["reference"]["p50_ms"] / out["p50_ms"]
    cpu = out["cpu_p50_ms"]      # 0 where the thread clock is coarser than a frame
    out["speedup_cpu_p50"] = out["reference"]["cpu_p50_ms"] / cpu if cpu > 0 else float("nan")
    return out


def format_stream(s) -> list:
    """Lines of the bench table for the streaming row ``s``."""
    r = s["reference"]
    return [f"streamed one frame at a time onto {s['target']} ({s['frames']} frames), ms:",
            f"  compiled single-frame path: wall p50 {s['p50_ms']:.3f}, p99 {s['p99_ms']:.3f}, max {s['max_ms']:.2f}; "
            f"thread CPU p50 {s['cpu_p50_ms']:.3f}, p99 {s['cpu_p99_ms']:.3f}, max {s['cpu_max_ms']:.2f}",
            f"  peer, numpy kinematics:     wall p50 {r['p50_ms']:.3f}, p99 {r['p99_ms']:.3f}, max {r['max_ms']:.2f}; "
            f"thread CPU p50 {r['cpu_p50_ms']:.3f}, p99 {r['cpu_p99_ms']:.3f}, max {r['cpu_max_ms']:.2f}",
            f"  p50 speed-up {s['speedup_p50']:.2f}x wall, {s['speedup_cpu_p50']:.2f}x thread CPU "
            "(goal: p50 <= 1 ms, p99 <= 5 ms)"]


__all__ = ["stream_row", "format_stream"]
