"""signretarget words: list a library's words."""

from __future__ import annotations

import json


def register(sub):
    p = sub.add_parser("words", help="list the words of a sign library",
                       description="List the words of a sign library (the bundled one by default) "
                                   "with gloss, meaning and contact class.")
    p.add_argument("--library", metavar="DIR", help="library folder (default: the bundled library)")
    p.add_argument("--json", action="store_true", help="print JSON, with each clip's file path")
    p.set_defaults(func=run)


def run(args):
    from ..model.library import bundled_library, load_library
    lib = load_library(args.library) if args.library else bundled_library()
    if args.json:
        print(json.dumps([{"gloss": e.gloss, "meaning": e.meaning, "contact_class": e.contact_class,
                           "frames": e.frames, "fps": e.fps, "path": str(lib.clip_path(e))}
                          for e in lib.entries], indent=1, ensure_ascii=False))
        return 0
    w = max([len(e.gloss) for e in lib.entries] + [5])
    print(f"{'gloss':{w}s}  {'contact':10s}  meaning")
    for e in lib.entries:
        print(f"{e.gloss:{w}s}  {e.contact_class:10s}  {e.meaning}")
    print(f"{len(lib.entries)} words in {lib.folder}")
    return 0
