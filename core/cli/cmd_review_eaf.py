"""signretarget review-export-eaf / review-import-eaf: ELAN interchange of reviews and studies."""

from __future__ import annotations

import sys


def register(sub):
    e = sub.add_parser(
        "review-export-eaf", help="export word reviews or a study's answers to ELAN (.eaf)",
        description="Write an ELAN annotation file: a gloss tier, per reviewer a rating tier under a "
                    "controlled vocabulary, an aspect tier and notes; the key-pair distances per "
                    "frame go to a linked time-series CSV (OUT_distances.csv, OUT_tsconf.xml). "
                    "With --sessions: the study's trials and answers; else the library's word reviews.")
    e.add_argument("output", metavar="OUT.eaf")
    e.add_argument("--library", metavar="DIR", help="library folder (default: the bundled library)")
    e.add_argument("--words", metavar="A,B", help="only these words (default: every reviewed word)")
    e.add_argument("--targets", metavar="A,B", help="only reviews on these characters")
    e.add_argument("--all", action="store_true", help="also words not reviewed yet")
    e.add_argument("--sessions", nargs="+", metavar="SESSION", help="export a study from its session files")
    e.add_argument("--no-series", action="store_true", help="no linked time-series files")
    e.set_defaults(func=run_export)
    i = sub.add_parser(
        "review-import-eaf", help="import word reviews edited in ELAN back into a library",
        description="Read an .eaf written by review-export-eaf (and edited in ELAN) and store its "
                    "status, aspects and notes as the library's word reviews (reviews.json).")
    i.add_argument("input", metavar="IN.eaf")
    i.add_argument("--library", metavar="DIR", help="library folder (default: the bundled library)")
    i.add_argument("--dry-run", action="store_true", help="show what would change, save nothing")
    i.set_defaults(func=run_import)


def _split(s):
    return [x.strip() for x in s.split(",") if x.strip()] if s else None


def run_export(args):
    from ..errors import SignRetargetError
    from ..model.library import bundled_library, load_library
    from ..review import elan
    lib = load_library(args.library) if args.library else None
    if args.sessions:
        from ..review.merge import merge_sessions
        from ..review.stimuli import prepare, study_library
        m = merge_sessions(args.sessions)
        lib = study_library(m.study, lib)
        path = elan.export_study(args.output, m.study, m.answers, prepare(lib, m.study), not args.no_series)
        print(f"{path}: {len(m.study.trials())} trials, {len(m.answers)} answers of "
              f"{len(m.reviewers)} reviewers")
        return 0
    from ..model.reviews import load_reviews
    lib = lib or bundled_library()
    store = load_reviews(lib.folder)
    try:
        items = elan.review_items(lib, store, _split(args.targets), _split(args.words), not args.all)
    except KeyError as e:
        raise SignRetargetError(str(e).strip("'\"")) from None
    if not items:
        raise SignRetargetError(f"no reviewed word to export in {lib.folder} (use --all for every word)")
    path = elan.export_reviews(args.output, items, not args.no_series)
    print(f"{path}: {len(items)} words")
    return 0


def run_import(args):
    from ..model.library import bundled_library, load_library
    from ..review.elan import import_reviews
    from ..model.reviews import load_reviews
    lib = load_library(args.library) if args.library else bundled_library()
    store = load_reviews(lib.folder)
    # everything is read, checked and merged in memory; reviews.json is written (atomically)
    # only when the merged reviews validate against the schema its reader uses
    reviews, problems = import_reviews(args.input)
    known = {g.lower() for g in lib.glosses()}
    changes = []
    for r in reviews:
        if r.gloss.lower() not in known:
            problems.append(f"{args.input}: word {r.gloss!r} is not in library {lib.folder}; skipped")
            continue
        if store.get(r.gloss, r.target) != r:
            changes.append(f"{r.gloss} on {r.target}: {store.get(r.gloss, r.target).status} -> {r.status} "
                           f"({r.reviewer})")
            store.set(r, stamp=False)
    store.check()
    changed = len(changes)
    for line in changes:
        print(line)
    for line in problems:
        print(f"review-import-eaf: {line}", file=sys.stderr)
    if not args.dry_run and changed:
        store.save()
    print(f"{len(reviews)} reviews read, {changed} changed" + (" (dry run, nothing saved)" if args.dry_run else
                                                                  f", saved to {store.path}" if changed else ""))
    return 0
