"""signretarget bench (alias bench-engine): the engine's speed -- throughput, streaming latency,
an ikpy peer, scale and batch rows (not a test).

The measuring code is a developer tool of the source checkout (``tools/bench_engine*.py``);
an installed wheel has none and the command says so (exit status 2).  Not to be confused
with ``signretarget benchmark`` (:mod:`.cmd_benchmark`), the published benchmark data set.
"""

from __future__ import annotations

import json
import sys


def register(sub):
    p = sub.add_parser("bench", aliases=["bench-engine"], help="benchmark the retargeting engine (prints a table)",
                       description="Full-pipeline frames/s over a library for every target, per-frame "
                                   "latency when streamed onto the first target (p50 / p99 / max in wall and thread CPU time, "
                                   "beside the same path on numpy forward kinematics), an ikpy IK peer on the same "
                                   "arm goals (position + hand orientation), and jitter: peak arm joint "
                                   "acceleration against the source's (the engine, without its joint-space "
                                   "smoothing, every frame independent) and world-space peaks.")
    p.add_argument("--library", metavar="DIR", help="library (default: the bundled one)")
    p.add_argument("--targets", metavar="A,B,...", help="targets (default: all but Joe)")
    p.add_argument("--stream-frames", type=int, default=300, help="library frames streamed one at a time for the latency row (default 300)")
    p.add_argument("--peer-goals", type=int, default=120, help="arm goals given to both IK solvers (ours and ikpy)")
    p.add_argument("--scale", metavar="N,N,...",
                   help="also a scale row per library size in words (the library repeated, e.g. "
                        "50,1000,3000): frames/s and peak memory, each in a fresh process")
    p.add_argument("--batch", type=int, metavar="WORKERS",
                   help="also time 'signretarget batch' onto two targets serial and with WORKERS "
                        "processes (alternately, best of two): speed-up and efficiency")
    p.add_argument("--batch-words", type=int, default=200, metavar="N",
                   help="words of the synthetic library the batch row runs on, made from the "
                        "library's clips (default 200; 0: the library itself)")
    p.add_argument("--json", metavar="FILE", help="also write the results as JSON")
    p.set_defaults(func=run)


def _say(message):
    print(message, file=sys.stderr, flush=True)


def run(args):
    from ..io.atomic import write_json_atomic
    from .dev_tools import dev_tool
    bench = dev_tool("bench_engine", "signretarget bench")
    format_table, run_bench = bench.format_table, bench.run_bench
    targets = args.targets.split(",") if args.targets else None
    r = run_bench(args.library, targets, args.stream_frames, args.peer_goals, progress=_say)
    if args.scale:
        scale_rows = dev_tool("bench_engine_scale", "signretarget bench").scale_rows
        r["scale"] = scale_rows([int(n) for n in args.scale.split(",")], list(r["targets"])[0], _say)
    if args.batch:
        from ..model.library import bundled_library, load_library
        batch_speedup = dev_tool("bench_engine_scale", "signretarget bench").batch_speedup
        lib = load_library(args.library) if args.library else bundled_library()
        r["batch"] = batch_speedup(lib, list(r["targets"])[:2], args.batch, args.batch_words or None,
                                   progress=_say)
    print(format_table(r))
    if args.json:
        write_json_atomic(args.json, json.loads(json.dumps(r)))
    return 0
