"""signretarget characters: list the bundled characters with their key measures."""

from __future__ import annotations

import json


def register(sub):
    p = sub.add_parser("characters", help="list the bundled characters and their key measures",
                       description="List the bundled characters (the standard Joe first) with "
                                   "stature, head height, shoulder width, arm and hand lengths in metres.")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=run)


def run(args):
    from ..model.characters import bundled_names, get_character
    rows = []
    for n in bundled_names():
        c = get_character(n)
        rows.append({"name": n, **c.key_measures(), "description": c.description})
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    cols = ["stature", "head_height", "shoulder_width", "upper_arm", "forearm", "hand"]
    print(f"{'name':8s} " + " ".join(f"{c:>14s}" for c in cols) + "  description")
    for r in rows:
        print(f"{r['name']:8s} " + " ".join(f"{r[c]:14.3f}" for c in cols) + "  " + r["description"])
    print("(lengths in metres)")
    return 0
