"""Review in the main window: the panel marks words, the library filters by review state, a blind
study from the setup dialog to the results."""

import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QApplication

from app.main_window import MainWindow
from app.review.report_dialog import ReportDialog
from app.review.study_dialog import StudyDialog
from core.model.reviews import load_reviews
from core.review.session import read_events

pytestmark = pytest.mark.gui


@pytest.fixture
def window(qtbot, small_library):
    w = MainWindow(load_bundled=False)
    qtbot.addWidget(w)
    w.resize(1400, 800)
    w.show()
    qtbot.waitExposed(w, timeout=20000)
    w.set_library(small_library)
    w.set_target("Lisa")
    yield w
    w.close()


def test_review_panel_marks_words_and_the_library_filters_by_state(window, qtbot, small_library, open_word):
    open_word(window, "EYE")
    qtbot.waitUntil(lambda: window.review.panel.gloss == "EYE", timeout=20000)
    panel = window.review.panel
    assert "EYE" in panel.heading.text() and panel.on.currentData() == "Lisa"
    panel.reviewer.setText("anna")
    assert not window.review.dock.isVisible()                # hidden until asked for
    window.review.actions["review_needs_work"].trigger()
    assert window.review.dock.isVisible()
    panel.aspects["contact"].setChecked(True)
    panel.note.setPlainText("index finger lands on the nose")
    qtbot.mouseClick(panel.save_button, Qt.LeftButton)
    r = load_reviews(small_library.folder).get("EYE", "Lisa")
    assert (r.status, r.reviewer, r.aspects, r.note) == ("needs-work", "anna", ("contact",),
                                                         "index finger lands on the nose")
    open_word(window, "FIGHT")
    qtbot.waitUntil(lambda: panel.gloss == "FIGHT", timeout=20000)
    window.review.actions["review_approve"].trigger()
    f = window.review.filter
    f.setCurrentIndex(f.findData("needs-work"))
    assert window.browser.visible_glosses() == ["EYE"]
    f.setCurrentIndex(f.findData("approved"))
    assert window.browser.visible_glosses() == ["FIGHT"]
    f.setCurrentIndex(f.findData("unreviewed"))
    assert sorted(window.browser.visible_glosses()) == ["HESITATE", "HUMAN"]
    f.setCurrentIndex(0)
    assert len(window.browser.visible_glosses()) == 4
    panel.on.setCurrentIndex(1)                         # the library's own clip, on Joe
    assert panel.current().target == "Joe" and panel.current().status == "unreviewed"
    # a note typed and not saved is kept when another word is opened
    panel.on.setCurrentIndex(0)
    panel.note.setPlainText("stiff")
    open_word(window, "HUMAN")
    qtbot.waitUntil(lambda: panel.gloss == "HUMAN", timeout=20000)
    assert load_reviews(small_library.folder).get("FIGHT", "Lisa").note == "stiff"


def test_study_from_the_dialog_to_the_results(window, qtbot, small_library, tmp_path):
    dlg = StudyDialog(small_library, str(small_library.folder), window)
    qtbot.addWidget(dlg)
    dlg.reviewer.setText("ben")
    for name, c in dlg.targets.items():
        c.setChecked(name in ("Lisa", "Jali"))
    dlg.selection.setCurrentIndex(dlg.selection.findData("all"))
    dlg.path.setText(str(tmp_path / "ben.review.jsonl"))
    dlg.accept()
    assert dlg.session is not None and dlg.session.total == 16
    trials = window.review.open_trials(dlg.session)
    qtbot.waitUntil(lambda: trials.ready and trials.trial is not None, timeout=30000)
    trials.activateWindow()
    qtbot.waitUntil(lambda: QApplication.activeWindow() is trials, timeout=20000)
    for k in range(16):
        t = trials.trial
        qtbot.keyClick(trials, Qt.Key_R if t.condition == "retargeted" else Qt.Key_N)
        qtbot.waitUntil(lambda t=t: trials.trial != t, timeout=20000)
    _h, answers, _e, _r = read_events(tmp_path / "ben.review.jsonl")
    assert len(answers) == 16
    trials.close()
    window.review.results([str(tmp_path / "ben.review.jsonl")])
    qtbot.waitUntil(lambda: isinstance(getattr(window.review, "report", None), ReportDialog), timeout=60000)
    rep = window.review.report
    qtbot.addWidget(rep)
    assert rep.table.item(0, 0).text().startswith("0.0%") and rep.table.item(1, 0).text().startswith("100.0%")
    rep.write(tmp_path / "r.html", __import__("core.review.report", fromlist=["x"]).html_report)
    assert "<svg" in (tmp_path / "r.html").read_text()
    rep.close()


def test_word_exported_to_elan_with_its_three_pane_video(window, qtbot, tmp_path, open_word):
    import imageio_ffmpeg
    import pympi
    open_word(window, "EYE")
    qtbot.waitUntil(lambda: window.review.panel.gloss == "EYE" and not window.runner.running, timeout=20000)
    window.review.panel.reviewer.setText("ben")       # a review is stored with its reviewer's id
    window.review.set_status("needs-work")
    timer = window.review.export_word_video(tmp_path / "eye.eaf")
    qtbot.waitUntil(lambda: not timer.isActive(), timeout=60000)
    video = tmp_path / "eye.mp4"
    reader = imageio_ffmpeg.read_frames(str(video))
    meta = next(reader)
    frames = sum(1 for _ in reader)
    assert frames == window.clip.n_frames and tuple(meta["size"]) == (1200, 432)
    eaf = pympi.Elan.Eaf(str(tmp_path / "eye.eaf"))
    media = eaf.get_linked_files()
    assert media[0]["MIME_TYPE"] == "video/mp4" and media[0]["RELATIVE_MEDIA_URL"] == "./eye.mp4"
    assert [v for *_x, v, _p in eaf.get_ref_annotation_data_for_tier("status@ben")] == ["needs-work"]
    assert not list(tmp_path.glob(".*part*"))
