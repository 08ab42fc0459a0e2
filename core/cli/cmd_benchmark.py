"""signretarget benchmark: export the evaluation as plain files, and score another method's results.

The *published benchmark* (a data set and its scorer, :mod:`core.benchmark`), a product
feature; not the speed measurements of ``signretarget bench`` / ``bench-capture``
(:mod:`.cmd_bench_engine`, :mod:`.cmd_bench_capture`: developer tools in ``tools/``).
"""

from __future__ import annotations

import shutil
import sys


def register(sub):
    p = sub.add_parser(
        "benchmark", help="export the evaluation as a benchmark folder, or score results against one",
        description="export: write the library (BVH on the source character), the characters (JSON and "
                    "BVH skeletons), the contact labels per frame, the metric definitions and a README "
                    "with the protocol.  score: score a folder of results (TARGET/WORD.bvh or .sgclip) "
                    "with the same metrics and recognizer as `signretarget evaluate`.")
    s = p.add_subparsers(dest="action", metavar="ACTION")
    e = s.add_parser("export", help="write a benchmark folder",
                     description="Write a benchmark folder DIR from a library.")
    e.add_argument("dir", metavar="DIR")
    e.add_argument("--library", metavar="DIR", help="library folder (default: the bundled library)")
    e.add_argument("--large", action="store_true", help="use the large library (resources/library_large)")
    e.add_argument("--targets", metavar="A,B,...", help="target characters (default: Lisa,Jali,YuXin,Susan,Lili)")
    e.add_argument("--no-baselines", action="store_true", help="do not write the identity and direct-copy results")
    e.add_argument("--quiet", action="store_true")
    e.set_defaults(func=run_export)
    c = s.add_parser("score", help="score results against a benchmark folder",
                     description="Score THEIRS (one folder per target: WORD.bvh or WORD.sgclip) against "
                                 "the benchmark folder given by --against.")
    c.add_argument("theirs", metavar="THEIRS")
    c.add_argument("--against", metavar="DIR", required=True, help="the benchmark folder")
    c.add_argument("--json", metavar="FILE", help="write the scores as JSON")
    c.add_argument("--quiet", action="store_true")
    c.set_defaults(func=run_score)
    p.set_defaults(func=lambda a: (p.print_help(), 2)[1])


def _progress(args):
    def say(msg):
        if not args.quiet:
            print(f"benchmark: {msg}", file=sys.stderr, flush=True)
    return say


def run_export(args):
    from ..benchmark.export import export
    from ..evaluation.evaluate import DEFAULT_TARGETS
    from .cmd_evaluate import pick_library
    from pathlib import Path
    from ..io.atomic import make_temp_folder, output_path, replace_folder
    from ..model.characters import get_character
    lib = pick_library(args.library, args.large)
    targets = [t.strip() for t in args.targets.split(",") if t.strip()] if args.targets else list(DEFAULT_TARGETS)
    for t in [lib.character] + targets:   # every input checked before anything is written
        get_character(t)
    out = output_path(args.dir, folder=True)
    if not out.exists():   # built beside, put in place whole (issue 27.9: no partial tree)
        tmp = make_temp_folder(out)
        try:
            m = export(tmp, lib, targets, baselines=not args.no_baselines,
                       progress=_progress(args))
            replace_folder(tmp, out)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
    else:   # into an existing folder: the files are staged (core.cli), new sub-folders removed
        before = {p for p in Path(out).iterdir()}
        try:
            m = export(out, lib, targets, baselines=not args.no_baselines,
                       progress=_progress(args))
        except BaseException:
            for p in sorted(set(Path(out).iterdir()) - before, reverse=True):
                if p.is_dir() and not p.is_symlink():
                    _remove_empty(p)
            raise
    print(f"wrote {len(m['words'])} words for {', '.join(m['targets'])} to {args.dir}")
    return 0


def _remove_empty(folder) -> None:
    """Remove ``folder`` and its sub-folders where they hold no files."""
    import os
    for d, _subs, files in os.walk(folder, topdown=False):
        if not files:
            try:
                os.rmdir(d)
            except OSError:
                pass


def run_score(args):
    from ..io.atomic import write_json_atomic
    from ..benchmark.score import score, table
    r = score(args.theirs, args.against, progress=_progress(args))
    print(table(r))
    if args.json:
        write_json_atomic(args.json, r)
    return 0
