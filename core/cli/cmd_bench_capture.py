"""signretarget bench-capture: end-to-end capture latency and lost records (a benchmark).

The measuring code is a developer tool of the source checkout (``tools/bench_capture.py``);
an installed wheel has none and the command says so (exit status 2).
"""

from __future__ import annotations


def register(sub):
    p = sub.add_parser("bench-capture", help="benchmark capture latency and lost records",
                       description="Measure the latency from a record's last byte (written by an "
                                   "emulator) to the reconstructed and the retargeted pose, and the "
                                   "records lost, with a glove and a tracker streaming.")
    p.add_argument("--duration", type=float, default=60.0, metavar="S", help="take length (default 60)")
    p.add_argument("--rate", type=float, default=100.0, metavar="HZ", help="device rate (default 100)")
    p.add_argument("--tracker", choices=["fastrak", "flock"], default="fastrak")
    p.add_argument("--target", default="Lisa", help="character for live retargeting (default Lisa)")
    p.add_argument("--no-retarget", action="store_true", help="measure reconstruction only")
    p.add_argument("--json", metavar="FILE", help="also write the results as JSON")
    p.set_defaults(func=run)


def run(args):
    from .dev_tools import dev_tool
    return dev_tool("bench_capture", "signretarget bench-capture").run(args)
