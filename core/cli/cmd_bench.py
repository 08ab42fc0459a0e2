"""signretarget bench: throughput, streaming latency and a numerical-IK peer (not a test)."""

from __future__ import annotations

import json
import sys


def register(sub):
    p = sub.add_parser("bench", help="benchmark the retargeting engine (prints a table)",
                       description="Full-pipeline frames/s over a library for every target, per-frame "
                                   "latency when streamed, a scipy least_squares IK peer on the same "
                                   "key-point goals, and jitter with/without temporal coherence.")
    p.add_argument("--library", metavar="DIR", help="library (default: the bundled one)")
    p.add_argument("--targets", metavar="A,B,...", help="targets (default: all but Joe)")
    p.add_argument("--stream-frames", type=int, default=300, help="frames streamed for latency")
    p.add_argument("--peer-goals", type=int, default=120, help="goals given to the peer IK")
    p.add_argument("--json", metavar="FILE", help="also write the results as JSON")
    p.set_defaults(func=run)


def run(args):
    from ..atomic import write_json_atomic
    from ..retarget.bench import format_table, run_bench
    targets = args.targets.split(",") if args.targets else None
    r = run_bench(args.library, targets, args.stream_frames, args.peer_goals,
                  progress=lambda m: print(m, file=sys.stderr, flush=True))
    print(format_table(r))
    if args.json:
        write_json_atomic(args.json, json.loads(json.dumps(r)))
    return 0
