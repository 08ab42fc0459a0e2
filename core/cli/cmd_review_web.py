"""signretarget review-import-web: the answers of remote reviewers (the exported web page) back in."""

from __future__ import annotations


def register(sub):
    p = sub.add_parser(
        "review-import-web", help="import answers downloaded from a study's web page as session files",
        description="Check each answers file of the page written by 'review-study export-web' strictly "
                    "(its study and reviewer, the trial order, each trial answered once and in order, "
                    "plausible times, sizes, its checksum) and write each as a session file of the "
                    "study (web-REVIEWER-STUDYID.review.jsonl), so that review-report, the results "
                    "dialog and review-export-eaf count remote and desktop answers alike. A damaged "
                    "or foreign file stops the import with one line naming it; nothing is written.")
    p.add_argument("answers", nargs="+", metavar="ANSWERS", help="answers files (*.json) from the page")
    p.add_argument("--study", required=True, metavar="STUDY",
                   help="the study file (or a session file) the web folder was exported from")
    p.add_argument("--key", metavar="KEY.json", help="key file (default: STUDY's name + .web-key.json beside it)")
    p.add_argument("-o", "--output-dir", metavar="DIR", help="where the session files go (default: beside STUDY)")
    p.set_defaults(func=run)


def run(args):
    from pathlib import Path

    from ..review import web
    study = web.load_study(args.study)
    key = web.load_key(args.key or web.key_path(args.study), study)
    out = Path(args.output_dir) if args.output_dir else Path(args.study).parent
    for src, dst, reviewer, n, state in web.import_answers(args.answers, study, key, out):
        print(f"{src}: {n} answers of {reviewer} -> {dst}" + (" (already imported, unchanged)"
                                                              if state == "unchanged" else ""))
    return 0
