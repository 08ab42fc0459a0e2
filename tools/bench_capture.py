"""End-to-end capture latency and lost records (``signretarget bench-capture``; a benchmark).

Starts a CyberGlove and a tracker emulator as separate processes (so they do
not share the interpreter with the capture side), captures from them at
``--rate`` with a :class:`CaptureSession`, and matches every reconstructed
sample with the time the emulator wrote that record's last byte (both on
``CLOCK_MONOTONIC``).  Live retargeting (``core.retarget.stream.
StreamRetargeter`` onto ``--target``, :class:`core.capture.live.LiveRetarget`)
runs in its own thread on the newest pose, as the GUI does; its latency is
measured from the same last byte.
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

from core.errors import SignRetargetError
from tools import ROOT


def _spawn(device, link, log, rate, duration):
    cmd = [sys.executable, "-m", "core", "emulate", device, "--link", link, "--rate", str(rate),
           "--write-log", log, "--lead", "0.5", "--duration", str(duration)]
    root = ROOT
    env = dict(os.environ, PYTHONPATH=str(root) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                            env=env, cwd=root)
    line = proc.stdout.readline().strip()
    if not line:
        proc.kill()
        raise SignRetargetError(f"the {device} emulator did not start")
    return proc


def _percentiles(ms):
    if not len(ms):
        return {"n": 0, "p50_ms": None, "p99_ms": None, "max_ms": None}
    a = np.asarray(ms)
    return {"n": int(a.size), "p50_ms": round(float(np.percentile(a, 50)), 3),
            "p99_ms": round(float(np.percentile(a, 99)), 3), "max_ms": round(float(a.max()), 3)}


def run(args):
    from core.capture.devices import make_driver
    from core.capture.live import LiveRetarget
    from core.capture.session import CaptureSession
    if not args.duration > 0:
        raise SignRetargetError("--duration must be positive")
    live, done = None, []
    retarget_note = "not requested (--no-retarget)"
    if not args.no_retarget:
        live = LiveRetarget([args.target], lambda t, pose, q, t_done: done.append(
            (pose.device, pose.seq, t_done)))
        retarget_note = f"{live.engine} Joe -> {args.target}, newest pose"
    poses = []
    with tempfile.TemporaryDirectory(prefix="sr-bench-") as tmp:
        links = {d: os.path.join(tmp, d) for d in ("cyberglove", args.tracker)}
        logs = {d: os.path.join(tmp, d + ".json") for d in links}
        procs = {d: _spawn(d, links[d], logs[d], args.rate, args.duration + 30) for d in links}
        try:
            def on_pose(p):
                poses.append((p.device, p.seq, p.t_ns, p.t_done_ns))
                if live is not None:
                    live.offer(p)
            opts = {"birds": 3} if args.tracker == "flock" else {}
            session = CaptureSession(make_driver("cyberglove", links["cyberglove"]),
                                     make_driver(args.tracker, links[args.tracker], **opts),
                                     on_pose=on_pose)
            session.start()
            session.calibrate_rest(0.3)
            if live is not None:
                live.start()
            t_start = time.monotonic_ns()
            session.start_recording()
            time.sleep(args.duration)
            t_end = time.monotonic_ns()
            clip = session.stop_recording()
            session.stop()
            if live is not None:
                live.stop()
            stats = {k: v.to_dict() for k, v in session.stats().items()}
        finally:
            for p in procs.values():
                p.terminate()
            for p in procs.values():
                try:
                    p.wait(10)
                except subprocess.TimeoutExpired:
                    p.kill()
        writes = {}
        for d, f in logs.items():
            try:
                writes[d] = np.array(json.loads(Path(f).read_text())["write_ns"], dtype=np.int64)
            except (OSError, ValueError, KeyError):
                raise SignRetargetError(f"the {d} emulator left no write log") from None
    role_dev = {"glove": "cyberglove", "tracker": args.tracker}
    table = {}
    seq_write = {}
    for role, dev in role_dev.items():
        w = writes[dev]
        got = [(s, t, td) for r, s, t, td in poses if r == role]
        offset = _anchor(w, got)
        lat = []
        for s, t, td in got:
            k = s - 1 + offset
            if 0 <= k < len(w) and t_start <= t <= t_end:
                lat.append((td - w[k]) / 1e6)
        seq_write[role] = (w, offset)
        in_take = int(np.sum((w >= t_start) & (w <= t_end - 50_000_000)))
        recv = sum(1 for _, t, _ in got if t_start <= t <= t_end)
        table[role] = {"device": dev, "reconstructed": _percentiles(lat),
                       "frames_written_in_take": in_take, "samples_in_take": recv,
                       "lost": max(0, in_take - recv), "stream": stats[role]}
    if live is not None:
        for role in role_dev:
            w, offset = seq_write[role]
            lat = [(t - w[s - 1 + offset]) / 1e6 for r, s, t in done
                   if r == role and 0 <= s - 1 + offset < len(w) and t_start <= t <= t_end]
            table[role]["retargeted"] = _percentiles(lat)
        table["retarget_coverage"] = {"poses": live.offered, "retargeted": live.done,
                                      "errors": live.errors}
    result = {"duration_s": args.duration, "rate_hz": args.rate, "retarget": retarget_note,
              "frames_in_take": clip.n_frames, "results": table,
              "goal": "p99 < 10 ms, 0 lost on a clean stream"}
    _print(result)
    if args.json:
        from core.io.atomic import write_json_atomic
        write_json_atomic(args.json, result)
    return 0


def _anchor(w, got) -> int:
    """Index offset from a sample's sequence number to its write: ``k = seq - 1 + offset``.

    The last sample of the first read came from the last record written before
    that read (the tracker's first cycles went to the rest alignment and made
    no sample); later samples follow in order, exact on a stream without losses.
    """
    if not got:
        return 0
    t0 = got[0][1]
    s_last = max(s for s, t, _ in got if t == t0)
    return int(np.searchsorted(w, t0, side="right")) - 1 - (s_last - 1)


def _print(r):
    print(f"capture benchmark: {r['duration_s']:g} s at {r['rate_hz']:g} Hz; retarget: {r['retarget']}")
    print(f"{'device':<12}{'stage':<15}{'n':>8}{'p50 ms':>10}{'p99 ms':>10}{'max ms':>10}{'lost':>8}")
    for role, t in r["results"].items():
        if role == "retarget_coverage":
            continue
        for stage in ("reconstructed", "retargeted"):
            if stage not in t:
                continue
            s = t[stage]
            fmt = (lambda v: f"{v:>10.3f}" if v is not None else f"{'-':>10}")
            print(f"{t['device']:<12}{stage:<15}{s['n']:>8}{fmt(s['p50_ms'])}{fmt(s['p99_ms'])}"
                  f"{fmt(s['max_ms'])}{t['lost'] if stage == 'reconstructed' else '':>8}")
    cov = r["results"].get("retarget_coverage")
    if cov:
        print(f"live retargeting kept up with {cov['retargeted']} of {cov['poses']} poses (newest first)")
    print(f"goal: {r['goal']}")
