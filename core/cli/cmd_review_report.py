"""signretarget review-report: the results of blind recognition sessions (the paper's Table 2)."""

from __future__ import annotations

import sys

from ..review.results import build_result


def register(sub):
    p = sub.add_parser(
        "review-report", help="results of blind recognition sessions: Table 2, per word, agreement",
        description="Merge the session files of one study (several reviewers or machines), print "
                    "the recognition rate per target before and after retargeting in the paper's "
                    "Table 2 layout with 95%% Wilson intervals, Fleiss' kappa across reviewers and "
                    "the automatic recognizer's rates on the same trials. Damaged files are read as "
                    "far as they are whole; what was lost and any trial answered twice is reported.")
    p.add_argument("sessions", nargs="+", metavar="SESSION", help="session files (*.review.jsonl)")
    p.add_argument("--html", metavar="FILE", help="write an HTML report with plots")
    p.add_argument("--csv", metavar="FILE", help="write the rates as CSV")
    p.add_argument("--json", metavar="FILE", help="write the full result as JSON")
    p.add_argument("--library", metavar="DIR",
                   help="the study's library folder, if it moved (default: the path in the session)")
    p.add_argument("--no-recognizer", action="store_true",
                   help="skip the automatic recognizer's rates (they need retargeting the study's words)")
    p.set_defaults(func=run)


def run(args):
    from ..io.atomic import write_json_atomic, write_text_atomic
    from ..model.library import load_library
    from ..review.report import csv_text, html_report
    from ..review.stats import table
    lib = load_library(args.library) if args.library else None
    result = build_result(args.sessions, lib, not args.no_recognizer,
                          say=lambda m: print(m, file=sys.stderr, flush=True))
    print(table(result))
    for line in result["problems"]:
        print(f"review-report: {line}", file=sys.stderr)
    if args.csv:
        write_text_atomic(args.csv, csv_text(result))
    if args.html:
        write_text_atomic(args.html, html_report(result))
    if args.json:
        write_json_atomic(args.json, result)
    return 0
