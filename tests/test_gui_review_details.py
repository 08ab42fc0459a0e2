"""The review side's smaller items of issue 24.7: an approval without a reviewer id asks for
it; counts read "1 target", "1 reviewer"; the study's ELAN file gets its .eaf; the results
picker opens in the study's folder and "Computing the study results..." leaves the status bar."""

import pytest
from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QApplication, QFileDialog, QInputDialog

from app.main_window import MainWindow
from app.review.report_dialog import ReportDialog
from app.review.study_dialog import StudyDialog
from core.model.reviews import load_reviews
from core.review.results import build_result
from core.review.session import Session
from core.review.study import make_study

pytestmark = pytest.mark.gui


@pytest.fixture
def window(qtbot, small_library):
    w = MainWindow(load_bundled=False)
    qtbot.addWidget(w)
    w.show()
    qtbot.waitExposed(w, timeout=20000)
    w.set_library(small_library)
    w.set_target("Lisa")
    yield w
    w.close()


def answer_id_dialog(text, seen):
    """Answer the reviewer-id dialog once it is open (it runs modally): ``text``, or cancel
    when ``text`` is None."""
    def poll():
        for d in QApplication.topLevelWidgets():
            if isinstance(d, QInputDialog) and d.objectName() == "reviewerIdDialog" and d.isVisible():
                seen.append(d.labelText())
                if text is None:
                    d.reject()
                else:
                    d.setTextValue(text)
                    d.accept()
                return
        QTimer.singleShot(20, poll)
    QTimer.singleShot(20, poll)


def one_session(tmp_path, library, who="anna", n=1):
    st = make_study(library, ["Lisa"], ("direct", "retargeted"), "sample", n, seed=3,
                    library_path=str(library.folder))
    s = Session.create(tmp_path / f"{who}.review.jsonl", st, who)
    while (t := s.next_trial()) is not None:
        s.answer(t, "recognised", response_s=1.0)
    return s


def test_an_approval_without_a_reviewer_id_asks_for_it(window, qtbot, small_library, open_word):
    open_word(window, "EYE")
    qtbot.waitUntil(lambda: window.review.panel.gloss == "EYE", timeout=20000)
    panel = window.review.panel
    panel.reviewer.setText("")
    seen = []
    answer_id_dialog(None, seen)                         # cancelled: nothing stored
    window.review.actions["review_approve"].trigger()
    assert seen and load_reviews(small_library.folder).get("EYE", "Lisa").status == "unreviewed"
    assert panel.current().status == "unreviewed"        # the panel shows what is stored
    answer_id_dialog("cara", seen)
    window.review.actions["review_approve"].trigger()
    r = load_reviews(small_library.folder).get("EYE", "Lisa")
    assert len(seen) == 2 and (r.status, r.reviewer) == ("approved", "cara")
    assert panel.reviewer.text() == "cara" and "by cara" in panel.stamp.text()
    window.review.actions["review_needs_work"].trigger()  # the id is known now: no question
    assert len(seen) == 2 and load_reviews(small_library.folder).get("EYE", "Lisa").status == "needs-work"


def test_counts_of_one_are_singular(window, qtbot, small_library, tmp_path):
    dlg = StudyDialog(small_library, str(small_library.folder), window)
    qtbot.addWidget(dlg)
    for name, c in dlg.targets.items():
        c.setChecked(name == "Lisa")
    dlg.selection.setCurrentIndex(dlg.selection.findData("all"))
    dlg.reviewer.setText("ann")                          # the summary is refreshed
    text = dlg.summary.text()
    assert "on 1 target;" in text and "1 targets" not in text, text
    s = one_session(tmp_path, small_library)
    rep = ReportDialog(build_result([str(s.path)]), window)
    qtbot.addWidget(rep)
    info = rep.info.text()
    assert "from 1 reviewer (" in info and "1 reviewers" not in info, info


def test_study_results_and_elan_export(window, qtbot, small_library, tmp_path, monkeypatch):
    folder = tmp_path / "studies"
    folder.mkdir()
    s = one_session(folder, small_library, "anna")
    window.review.resume(s.path)                         # remembers the study's folder ...
    qtbot.waitUntil(lambda: window.review.trial_windows and window.review.trial_windows[0].ready,
                    timeout=60000)
    for t in list(window.review.trial_windows):
        t.close()
    asked = []
    monkeypatch.setattr(QFileDialog, "getOpenFileNames",
                        lambda _parent, _title, folder_, _filter: (asked.append(folder_), ([str(s.path)], ""))[1])
    window.review.results_dialog()                       # ... where the results picker opens
    assert asked == [str(folder)]
    qtbot.waitUntil(lambda: isinstance(getattr(window.review, "report", None), ReportDialog), timeout=60000)
    qtbot.addWidget(window.review.report)
    qtbot.waitUntil(lambda: window.review.report.isVisible(), timeout=20000)
    assert window.statusBar().currentMessage() != "Computing the study results..."
    window.review.report.close()
    window.review.export_study([str(s.path)], str(tmp_path / "study"))
    qtbot.waitUntil(lambda: not window.review.jobs, timeout=120000)
    assert (tmp_path / "study.eaf").is_file() and not (tmp_path / "study").exists()
    assert "study.eaf" in window.statusBar().currentMessage()
