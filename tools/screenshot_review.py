"""Screenshots of the review tools for ``docs/review.md``:
``python -m tools.screenshot_review [FOLDER]`` (default ``docs``).

Writes ``review-trial.png`` (the blind trial window on the first trial of a
10-word sample on Lisa, mid-sign),
``review-panel.png`` (the main window with the Review panel) and
``review-results.png`` (the results dialog).  The results are of two *scripted*
reviewers (answers drawn at random with seed 1, 90 % recognised after
retargeting, 50 % before) -- a picture of the dialog, not a measurement.
Needs a display: ``xvfb-run -a -s "-screen 0 1600x1000x24"``.
"""

from __future__ import annotations

import random
import sys
import tempfile
import time
from pathlib import Path

import app  # noqa: F401  (selects PySide6 for qtpy)


def _pump(qapp, seconds=0.3):
    t = time.perf_counter() + seconds
    while time.perf_counter() < t:
        qapp.processEvents()
        time.sleep(0.01)


def _scripted_sessions(study, folder):
    from core.review.session import Session
    paths = []
    for who in ("anna", "ben"):
        s = Session.create(Path(folder) / f"{who}.review.jsonl", study, who)
        rnd = random.Random(f"1:{who}")
        while (t := s.next_trial()) is not None:
            p = 0.9 if t.condition == "retargeted" else 0.5
            s.answer(t, "recognised" if rnd.random() < p else rnd.choice(["not-recognised", "unsure"]),
                     response_s=rnd.uniform(1, 4))
        paths.append(s.path)
    return paths


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    out = Path(argv[0] if argv else "docs")
    out.mkdir(parents=True, exist_ok=True)
    from PySide6.QtCore import QSettings
    from PySide6.QtWidgets import QApplication
    QSettings.setPath(QSettings.IniFormat, QSettings.UserScope, tempfile.mkdtemp(prefix="srshot-"))
    qapp = QApplication.instance() or QApplication(["screenshot"])
    from core.review.results import build_result
    from core.model.library import bundled_library, write_library
    from core.model.reviews import WordReview, load_reviews
    from core.review.session import Session
    from core.review.study import make_study

    from app.main_window import MainWindow
    from app.native_view import grab_window   # Qt alone cannot read the native 3D views
    from app.word_open import wait_opened
    from app.review.report_dialog import ReportDialog
    from app.review.trial_window import TrialWindow
    tmp = Path(tempfile.mkdtemp(prefix="srreview-"))
    lib = write_library(tmp / "lib", [c for _, c in bundled_library().clips()], name="Standard signs")
    study = make_study(lib, ["Lisa", "Jali"], ("direct", "retargeted"), "sample", 10, seed=5,
                       library_path=str(lib.folder))
    # the trial window, mid-sign: a sample of 10 words on Lisa (issue 24.1: one body, one head)
    trials = make_study(lib, ["Lisa"], ("direct", "retargeted"), "sample", 10, seed=11,
                        library_path=str(lib.folder))
    s = Session.create(tmp / "demo.review.jsonl", trials, "anna")
    t = TrialWindow(s, lib)
    t.resize(720, 760)
    t.show()
    while not t.ready:
        _pump(qapp, 0.1)
    t.view.stop()
    t.view.show_frame(t.view.n_frames() // 2)
    t.comment.setText("")
    _pump(qapp)
    grab_window(t).save(str(out / "review-trial.png"))
    t.close()
    # the main window with the review panel
    store = load_reviews(lib.folder)
    store.set(WordReview("EYE", "Lisa", "needs-work", "anna", note="the fingertip lands beside the eye",
                         aspects=("contact", "location")))
    store.set(WordReview("CHIN", "Lisa", "approved", "anna"))
    store.save()
    w = MainWindow(load_bundled=False)
    w.resize(1600, 1000)
    w.show()
    w.set_library(lib)
    w.set_target("Lisa")
    w.browser.select("EYE")
    wait_opened(qapp, w)
    t_end = time.perf_counter() + 30
    while w.runner.running and time.perf_counter() < t_end:
        _pump(qapp, 0.05)
    w.review.dock.show()
    w.review.panel.reviewer.setText("anna")
    w.review.refresh_word()
    w.timeline.set_frame(w.timeline.n_frames // 2)
    _pump(qapp, 0.5)
    w.viewport.render_now()
    grab_window(w).save(str(out / "review-panel.png"))
    # the results of two scripted reviewers
    result = build_result(_scripted_sessions(study, tmp), lib, True, say=lambda m: None)
    d = ReportDialog(result, w)
    d.show()
    _pump(qapp)
    d.grab().save(str(out / "review-results.png"))
    d.close()
    w.close()
    print(f"saved review-trial.png, review-panel.png, review-results.png in {out}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
