"""signretarget review-study: make a blind recognition study and its session files, show progress."""

from __future__ import annotations

import json


def register(sub):
    p = sub.add_parser(
        "review-study", help="make a blind recognition study session, or show a session's progress",
        description="'new' chooses the words and conditions of a blind recognition study and writes "
                    "a reviewer's session file (the trials in that reviewer's seeded blind order); "
                    "the session is then run in the application (Review > Open session). 'status' "
                    "shows a session's progress and any damage found in the file.")
    s = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    n = s.add_parser("new", help="a new session file for one reviewer",
                     description="Write a new session file. Pass --spec STUDY.json to give another "
                                 "reviewer the same study (same words, targets, conditions, seed).")
    n.add_argument("--reviewer", required=True, help="reviewer id, e.g. initials")
    n.add_argument("-o", "--output", required=True, metavar="SESSION", help="new session file (*.review.jsonl)")
    n.add_argument("--spec", metavar="STUDY.json", help="use this study (from --save-spec) instead of the options below")
    n.add_argument("--save-spec", metavar="STUDY.json", help="also write the study, to hand to other reviewers")
    n.add_argument("--library", metavar="DIR", help="library folder (default: the bundled library)")
    n.add_argument("--words", choices=["all", "sample", "class"], default="all",
                   help="all words, a seeded random sample of --n words, or the words of --classes")
    n.add_argument("--n", type=int, default=10, help="sample size (default 10)")
    n.add_argument("--classes", default="", metavar="A,B", help="contact classes, for --words class")
    n.add_argument("--targets", default="Lisa,Jali,YuXin,Susan,Lili", metavar="A,B,...",
                   help="target characters (default: the paper's five)")
    n.add_argument("--conditions", default="direct,retargeted", metavar="C,...",
                   help="direct, retargeted and optionally standard (default: direct,retargeted)")
    n.add_argument("--seed", type=int, default=0, help="seed of the sample and of the blind order")
    n.add_argument("--name", default="", help="study name")
    n.set_defaults(func=run_new)
    st = s.add_parser("status", help="progress of a session file",
                      description="Print how many trials are answered, the next one's number, and "
                                  "any damage found in the file.")
    st.add_argument("session", metavar="SESSION")
    st.add_argument("--json", action="store_true", help="print JSON")
    st.set_defaults(func=run_status)
    w = s.add_parser("export-web", help="the study as a self-contained web folder for remote reviewers",
                     description="Write DIR: index.html, its script and style, study.js and one H.264 video "
                                 "per trial drawn like the desktop trial window (one character, neutral "
                                 "colours, neutral file names), in each reviewer's seeded blind order. It "
                                 "opens from file:// or any static host, with no network. The key file "
                                 "(which video is which trial) is written beside STUDY, not into DIR: keep "
                                 "it for review-import-web. Rendering needs the GUI extras.")
    w.add_argument("study", metavar="STUDY", help="study file (--save-spec) or a session file of the study")
    w.add_argument("-o", "--output", required=True, metavar="DIR", help="the web folder (new, or an earlier export)")
    w.add_argument("--reviewers", required=True, metavar="A,B|N",
                   help="the remote reviewers' ids, or their number N (ids r01...rN)")
    w.add_argument("--key", metavar="KEY.json", help="key file (default: STUDY's name + .web-key.json beside it)")
    w.add_argument("--library", metavar="DIR", help="the study's library folder, if it moved")
    w.add_argument("--size", default="640x480", metavar="WxH",
                   help="video size in pixels, multiples of 16 (default 640x480)")
    w.add_argument("--fps", type=float, metavar="F",
                   help="video frame rate (default: the clips'; lower drops frames, the sign keeps its speed)")
    w.set_defaults(func=run_export_web)


def _split(s):
    return [x.strip() for x in s.split(",") if x.strip()]


def run_new(args):
    from ..io.atomic import write_json_atomic
    from ..model.library import bundled_library, load_library
    from ..review.session import Session
    from ..review.study import Study, make_study
    if args.spec:
        study = Study.load(args.spec)
    else:
        lib = load_library(args.library) if args.library else bundled_library()
        study = make_study(lib, _split(args.targets), _split(args.conditions), args.words, args.n,
                           _split(args.classes), args.seed, args.name, args.library or "")
    if args.save_spec:
        write_json_atomic(args.save_spec, study.to_dict())
    s = Session.create(args.output, study, args.reviewer)
    print(f"{s.path}: {s.total} trials for {s.reviewer} ({len(study.words)} words x "
          f"{len(study.targets)} targets, conditions {', '.join(study.conditions)}; study {study.id})")
    return 0


def run_status(args):
    from ..review.session import Session
    s = Session.open(args.session)
    nxt = s.next_trial()
    d = {"session": str(s.path), "reviewer": s.reviewer, "study": s.study.id, "answered": s.done,
         "trials": s.total, "next": None if nxt is None else s.order.index(nxt) + 1,
         "problems": s.recovery.summary().splitlines()}
    if args.json:
        print(json.dumps(d, indent=1, ensure_ascii=False))
        return 0
    print(f"{s.path}: {s.reviewer}, {s.done} of {s.total} trials answered"
          + (f", next is trial {d['next']}" if nxt else ", finished"))
    for line in d["problems"]:
        print(line)
    return 0


def run_export_web(args):
    import sys
    import time

    from ..errors import SignRetargetError
    from ..model.library import load_library
    from ..review import web
    study = web.load_study(args.study)
    reviewers = web.parse_reviewers(args.reviewers)
    try:
        size = tuple(int(v) for v in args.size.lower().split("x"))
        assert len(size) == 2
    except (ValueError, AssertionError):
        raise SignRetargetError(f"--size {args.size!r}: give WIDTHxHEIGHT, e.g. 640x480") from None
    if not web.gui_available():
        raise SignRetargetError(web.GUI_MISSING)
    key = args.key or web.key_path(args.study)
    lib = load_library(args.library) if args.library else None
    gen = web.export_steps(study, args.output, reviewers, key, library=lib, size=size, fps=args.fps)
    last = -1.0
    while True:
        try:
            done, total, msg = next(gen)
        except StopIteration as stop:
            r = stop.value
            break
        now = time.perf_counter()
        if now - last > 2 or done == total:
            print(f"review-study export-web: {msg} {done} of {total}", file=sys.stderr, flush=True)
            last = now
    print(f"{r['folder']}: {r['trials']} videos ({r['size'][0]}x{r['size'][1]}), {len(r['reviewers'])} reviewers "
          f"({', '.join(r['reviewers'])}), {r['bytes'] / 1e6:.1f} MB in {r['seconds']:.1f} s; study {study.id}")
    print(f"{r['key']}: the key (which video is which trial); keep it, do not upload it")
    return 0
