"""signretarget batch: a whole library to several targets, over all cores or a Dask cluster."""

from __future__ import annotations

import sys
import time

from .options import number


def register(sub):
    p = sub.add_parser(
        "batch", help="retarget a whole library to several targets (all cores, or a Dask cluster)",
        description="Retarget every clip of LIBRARY to each target and write one library per "
                    "target under DIR (DIR/<library>-<target>/). Clips are written as they "
                    "finish; a re-run skips those already written, so an interrupted batch "
                    "(Ctrl-C) resumes where it stopped. Results are identical to a serial run.")
    p.add_argument("library", metavar="LIBRARY", help="library folder (with library.json)")
    p.add_argument("--targets", required=True, metavar="A,B,...",
                   help="target characters: bundled names or character files")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="output folder")
    p.add_argument("--source", default="Joe", metavar="NAME|FILE", help="source character (default Joe)")
    p.add_argument("--workers", type=number(1, integer=True), metavar="N",
                   help="worker processes (default: all cores; 1: in this process); never more "
                        "than the tasks or the cores")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run the tasks on the Dask cluster of this scheduler (tcp://host:8786)")
    p.add_argument("--connect-timeout", metavar="S", default=5.0,
                   type=number(0, 3600, lo_open=True, unit="s"),
                   help="seconds to wait for the scheduler (default 5)")
    p.add_argument("--method", choices=["paper", "direct"], default="paper",
                   help="paper (default) or direct (copy joint angles)")
    p.add_argument("--force", action="store_true", help="redo clips already written")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--strict", action="store_true",
                   help="a failed plausibility check (a BVH target, or a clip imported with "
                        "warnings or whose root jumps) is an error (exit 2), not a warning")
    p.set_defaults(func=run)


def _bar(done, total, message, t0):
    width = 30
    k = int(width * done / total) if total else width
    rate = done / max(time.perf_counter() - t0, 1e-9)
    return f"\r[{'#' * k}{'.' * (width - k)}] {done}/{total} clips {rate:5.1f}/s {message[:40]:40s}"


def _warnings(library, targets) -> list:
    """[(path, message)]: plausibility of the BVH targets (core.formats.bvh.plausibility),
    the warnings the library's clips were imported with, and jumps of their root."""
    from .. import formats
    from ..model.library import load_library
    from ..model.plausibility import check_jumps
    from ..model.root import root_transform
    from .options import bvh_rig_warnings
    out = []
    for t in targets:
        out += bvh_rig_warnings(t)
    lib = load_library(library)
    for e, c in lib.clips():
        where = lib.clip_path(e)
        out += [(where, w) for w in (c.provenance.get("warnings") or [])
                if isinstance(w, str)]
        if c.root is not None and not c.provenance.get("warnings"):
            out += [(where, x.message) for x in check_jumps(root_transform(c.root, c.n_frames)[1],
                                                           c.fps, "the root")]
    return out


def run(args):
    from ..batch import run_batch
    from ..retarget import RetargetSettings
    if args.workers is not None and args.workers < 1:
        raise ValueError("--workers must be at least 1")
    targets = [t for t in args.targets.split(",") if t.strip()]
    if not targets:
        raise ValueError("--targets names no character")
    settings = RetargetSettings(method=args.method)
    warnings = _warnings(args.library, targets)
    from .options import strict_or_warn
    strict_or_warn(warnings, args.strict)
    t0 = time.perf_counter()
    gen = run_batch(args.library, targets, args.output, source=args.source, settings=settings,
                    workers=args.workers, scheduler=args.scheduler, resume=not args.force,
                    connect_timeout=args.connect_timeout)
    while True:
        try:
            done, total, message = next(gen)
        except StopIteration as stop:
            written = stop.value
            break
        if not args.quiet:
            print(_bar(done, total, message, t0), end="", file=sys.stderr, flush=True)
    if not args.quiet:
        print(file=sys.stderr)
    for folder in written:
        print(folder)
    _avatar_words(args, targets)
    return 0


def _avatar_words(args, targets):
    """Each avatar target (.glb/.gltf/.vrm) also gets every word as WORD.glb (and .vrma)."""
    from .. import formats
    from ..batch.tasks import output_folder
    from ..model.library import load_library
    for t in targets:
        f = formats.find_format(t, "load_character")
        if f is None or f.name != "gltf":
            continue
        from ..formats.gltf.export import export_words
        ch = formats.load_character(t)
        out = export_words(output_folder(args.output, load_library(args.library), ch), ch, t)
        print(f"{len(out)} animation files on the avatar {t}")
