"""signretarget review-word: set or list the review status of words in a library."""

from __future__ import annotations


def register(sub):
    p = sub.add_parser(
        "review-word", help="mark a word approved or needing work, or list the reviews of a library",
        description="Without --status: list the reviews of the library (reviews.json beside a user's "
                    "library; for the bundled or a read-only library, in the user's data folder, "
                    "$SIGNRETARGET_DATA_DIR or the platform's). With --status: set the review of "
                    "GLOSS on --target and save it atomically.")
    p.add_argument("gloss", nargs="?", metavar="GLOSS", help="the word (omit to list)")
    p.add_argument("--library", metavar="DIR", help="library folder (default: the bundled library)")
    p.add_argument("--target", metavar="NAME", help="character the word was judged on (default: the library's)")
    p.add_argument("--status", choices=["unreviewed", "approved", "needs-work"])
    p.add_argument("--reviewer", default="", help="reviewer id")
    p.add_argument("--note", default="", help="free note")
    p.add_argument("--aspects", default="", metavar="A,B",
                   help="aspects at fault: contact, handshape, orientation, location, movement, non-manual")
    p.set_defaults(func=run)


def run(args):
    from ..errors import SignRetargetError
    from ..model.library import bundled_library, load_library
    from ..model.reviews import WordReview, load_reviews
    lib = load_library(args.library) if args.library else bundled_library()
    store = load_reviews(lib.folder)
    if args.status is None:
        for r in store.all():
            print(f"{r.gloss:12s} {r.target:8s} {r.status:11s} {r.reviewer:8s} {r.date:25s} "
                  f"{' '.join(r.aspects):20s} {r.note}")
        print(f"{len(store.reviews)} reviews in {store.path}")
        return 0
    if not args.gloss:
        raise SignRetargetError("--status needs a GLOSS")
    try:
        gloss = lib.entry(args.gloss).gloss
    except KeyError as e:
        raise SignRetargetError(str(e).strip("'\"")) from None
    try:
        r = WordReview(gloss, args.target or lib.character, args.status, args.reviewer, note=args.note,
                       aspects=tuple(a.strip() for a in args.aspects.split(",") if a.strip()))
    except ValueError as e:
        raise SignRetargetError(str(e)) from None
    r = store.set(r)
    store.save()
    print(f"{r.gloss} on {r.target}: {r.status} ({store.path})")
    return 0
