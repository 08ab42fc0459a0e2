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


def _split(s):
    return [x.strip() for x in s.split(",") if x.strip()]


def _stage(path, data: bytes):
    """``data`` in a new temporary sibling of ``path`` (fsynced), to be renamed over it on success."""
    import os
    import tempfile
    from pathlib import Path
    from ..io.atomic import WriteError, clean_leftovers, temp_prefix, write_all
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        clean_leftovers(path)
        fd, tmp = tempfile.mkstemp(prefix=temp_prefix(path), dir=path.parent)
    except OSError as e:
        raise WriteError(path, e, "study file") from None
    try:
        try:
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, (os.stat(path).st_mode if path.exists() else 0o666 & ~umask) & 0o777)
            write_all(fd, data, path, "study file")
            os.fsync(fd)
        except OSError as e:
            raise e if isinstance(e, WriteError) else WriteError(path, e, "study file") from None
        finally:
            os.close(fd)
    except BaseException:
        os.unlink(tmp)
        raise
    return tmp


def run_new(args):
    import os
    from pathlib import Path
    from ..errors import SignRetargetError
    from ..io.atomic import WriteError
    from ..model.library import bundled_library, load_library
    from ..review.session import Session
    from ..review.study import Study, check_targets, make_study
    if args.spec:
        study = Study.load(args.spec)
    else:
        lib = load_library(args.library) if args.library else bundled_library()
        study = make_study(lib, _split(args.targets), _split(args.conditions), args.words, args.n,
                           _split(args.classes), args.seed, args.name, args.library or "")
    # outputs are staged and committed only when the whole command succeeds: a failed command
    # leaves an existing --save-spec file (and -o) as they were
    staged = None
    if args.save_spec:
        if Path(args.save_spec).resolve() == Path(args.output).resolve():
            raise SignRetargetError(f"{args.save_spec}: --save-spec and -o name the same file")
        check_targets(study.targets, args.save_spec, "study file")
        text = json.dumps(study.to_dict(), indent=1, ensure_ascii=False, allow_nan=False) + "\n"
        staged = _stage(args.save_spec, text.encode("utf-8"))
    try:
        s = Session.create(args.output, study, args.reviewer)
    except BaseException:
        if staged:
            os.unlink(staged)
        raise
    if staged:
        try:
            os.replace(staged, args.save_spec)
        except OSError as e:
            os.unlink(staged)
            os.unlink(s.path)   # the session this command made: nothing is left of a failed command
            raise WriteError(args.save_spec, e, "study file") from None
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
