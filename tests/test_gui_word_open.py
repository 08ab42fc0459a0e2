"""Opening a word off the GUI thread (issue 14): a word not read ahead is read in a worker
and shown in one step; the latest request wins; errors reach the error dialog; edits in
progress are never lost (pytest-qt under Xvfb, real library files)."""

import threading

import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QMessageBox

from app import word_cache
from conftest import press_later, settle
from app.error_dialog import open_error_boxes
from core.editing import SetKeys
from core.model.skeleton import dof

pytestmark = pytest.mark.gui
EL = dof("r_elbow_flexion")


@pytest.fixture
def cold(monkeypatch):
    """Nothing is read ahead: every word opened is read in the opening worker."""
    monkeypatch.setattr(word_cache, "MAX_WORDS", 0)


class Gate:
    """Holds the reading of some words of a library until released; records the threads
    that read each word (the library's own ``load`` does the reading)."""

    def __init__(self, library, glosses):
        self.glosses, self.open = set(glosses), threading.Event()
        self.threads = {}
        real = library.load

        def load(entry):
            self.threads[entry.gloss] = threading.current_thread()
            if entry.gloss in self.glosses:
                self.open.wait(20)
            return real(entry)
        library.load = load


def shown(w) -> tuple:
    """What the window shows of its clip: gloss, frames of clip, document, timeline, panes."""
    return (w.clip.gloss if w.clip else None, w.clip.n_frames if w.clip else None,
            w.editing.doc.clip.gloss if w.editing.doc else None, w.timeline.n_frames,
            w.viewport.poses["source"].points.shape[0] if w.clip else None)


def test_a_word_not_read_ahead_opens_in_a_worker_all_at_once(make_window, qtbot, small_library, cold,
                                                            open_word):
    w = make_window()
    w.set_library(small_library)
    open_word(w, "HUMAN")
    before = shown(w)
    gate = Gate(small_library, ["EYE"])
    opened = []
    w.clipOpened.connect(lambda clip: opened.append((clip.gloss, shown(w))))
    w.browser.select("EYE")
    assert w.opening() == "EYE" and w.statusBar().currentMessage() == "Opening EYE..."
    qtbot.wait(100)                                  # the GUI runs on while the word is read
    assert shown(w) == before and opened == []       # the word on show is whole and untouched
    gate.open.set()
    qtbot.waitUntil(lambda: not w.opening(), timeout=20000)
    assert gate.threads["EYE"] is not threading.main_thread()
    assert [g for g, _ in opened] == ["EYE"]
    n = small_library.load(small_library.entry("EYE")).n_frames
    assert opened[0][1] == ("EYE", n, "EYE", n, n)   # clip, document, timeline and panes together
    assert w.browser.tree.currentItem().text(0) == "EYE"
    # "Opening EYE..." is gone; the word's own retarget may already have said it finished
    assert w.statusBar().currentMessage() in ("", "Retargeting finished")


def test_the_latest_request_wins(make_window, qtbot, small_library, cold):
    w = make_window()
    w.set_library(small_library)
    gate = Gate(small_library, ["EYE"])
    opened = []
    w.clipOpened.connect(lambda clip: opened.append(clip.gloss))
    w.browser.select("EYE")                          # held in its worker
    w.browser.select("FIGHT")
    qtbot.waitUntil(lambda: opened == ["FIGHT"], timeout=20000)
    gate.open.set()                                  # EYE's late result is dropped
    settle(qtbot, w)
    assert opened == ["FIGHT"] and w.clip.gloss == "FIGHT" and not w.opening()
    assert w.browser.tree.currentItem().text(0) == "FIGHT"


def test_a_file_opened_while_a_word_is_read_wins(make_window, qtbot, small_library, cold, tmp_path):
    from conftest import sweep_clip
    w = make_window()
    w.set_library(small_library)
    gate = Gate(small_library, ["EYE"])
    w.browser.select("EYE")
    sweep_clip(8, gloss="FILED").save(tmp_path / "filed.sgclip")
    assert w.open_path(tmp_path / "filed.sgclip")
    assert w.opening() == "filed.sgclip"             # EYE is dropped: the file is read instead
    qtbot.waitUntil(lambda: not w.opening(), timeout=20000)
    assert w.clip.gloss == "FILED" and w.statusBar().currentMessage() != "Opening EYE..."
    gate.open.set()
    settle(qtbot, w)
    assert w.clip.gloss == "FILED" and w.browser.tree.selectedItems() == []


def test_a_word_read_ahead_opens_at_once(make_window, qtbot, small_library):
    w = make_window()
    w.set_library(small_library)
    entry = small_library.entry("FIGHT")
    qtbot.waitUntil(lambda: w.words.get(small_library, entry) is not None, timeout=20000)
    w.browser.select("FIGHT")
    assert w.clip.gloss == "FIGHT" and not w.opening()


def test_a_broken_word_reaches_the_error_dialog_and_the_open_word_stays(make_window, qtbot, small_library,
                                                                       cold, open_word):
    w = make_window()
    w.set_library(small_library)
    open_word(w, "HUMAN")
    small_library.clip_path(small_library.entry("EYE")).write_text('{"format": "signretarget-clip"')
    w.browser.select("EYE")
    qtbot.waitUntil(lambda: bool(open_error_boxes()), timeout=20000)
    text = open_error_boxes()[0].text()
    assert "eye" in text.lower() and "\n" not in text and "Traceback" not in text
    assert not w.opening() and w.clip.gloss == "HUMAN"
    assert w.browser.tree.currentItem().text(0) == "HUMAN"        # the selection goes back


def test_an_edit_made_while_a_word_is_read_is_asked_about_again(editing_window, qtbot, small_library,
                                                                cold, open_word):
    w = editing_window
    w.set_library(small_library)
    open_word(w, "HUMAN")
    gate = Gate(small_library, ["EYE"])
    w.browser.select("EYE")                          # nothing to save yet: no question
    ed = w.editing
    ed.push(SetKeys(ed.doc, [2], [EL], [1.1]))       # the window stays usable: an edit
    seen = []
    press_later("saveChangesBox", QMessageBox.Cancel, seen)
    gate.open.set()
    qtbot.waitUntil(lambda: bool(seen), timeout=20000)
    qtbot.waitUntil(lambda: not w.opening(), timeout=20000)
    assert "HUMAN" in seen[0]
    assert w.clip.gloss == "HUMAN" and w.isWindowModified() and ed.doc.clip.dof[2, EL] == pytest.approx(1.1)
    assert w.browser.tree.currentItem().text(0) == "HUMAN"


def test_closing_while_a_word_is_read_applies_nothing(qtbot, small_library, cold):
    from app.main_window import MainWindow
    w = MainWindow(load_bundled=False)
    w.show()
    qtbot.waitExposed(w, timeout=20000)
    w.set_library(small_library)
    gate = Gate(small_library, ["EYE"])
    opened = []
    w.clipOpened.connect(lambda clip: opened.append(clip.gloss))
    w.browser.select("EYE")
    threading.Timer(0.3, gate.open.set).start()
    w.close()                                        # waits for the reading worker, drops its result
    qtbot.wait(200)
    assert opened == [] and w.clip is None
    w.deleteLater()


def test_discard_then_a_broken_word_keeps_the_edits_unsaved(editing_window, qtbot, small_library,
                                                            cold, open_word):
    """'Discard' for a word that then cannot be read takes nothing away: the edits stay,
    still unsaved (asked about on close), with their recovery file."""
    w = editing_window
    w.set_library(small_library)
    open_word(w, "HUMAN")
    ed = w.editing
    ed.push(SetKeys(ed.doc, [2], [EL], [1.1]))
    ed.autosave_now()
    small_library.clip_path(small_library.entry("EYE")).write_text('{"format": "signretarget-clip"')
    seen = []
    press_later("saveChangesBox", QMessageBox.Discard, seen)
    w.browser.select("EYE")
    qtbot.waitUntil(lambda: bool(open_error_boxes()), timeout=20000)
    assert "HUMAN" in seen[0]
    assert w.clip.gloss == "HUMAN" and ed.doc.clip.dof[2, EL] == pytest.approx(1.1)
    assert ed.doc.modified and w.isWindowModified()
    press_later("saveChangesBox", QMessageBox.Cancel, seen)
    assert not ed.confirm_discard()                  # still asked: the edits were not dropped
    assert len(seen) == 2


def test_discard_then_the_word_opens_without_asking_again(editing_window, qtbot, small_library,
                                                          cold, open_word):
    w = editing_window
    w.set_library(small_library)
    open_word(w, "HUMAN")
    ed = w.editing
    ed.push(SetKeys(ed.doc, [2], [EL], [1.1]))
    seen = []
    press_later("saveChangesBox", QMessageBox.Discard, seen)
    w.browser.select("EYE")
    qtbot.waitUntil(lambda: w.clip.gloss == "EYE", timeout=20000)
    assert len(seen) == 1 and not ed.doc.modified and not w.isWindowModified()


def test_a_save_into_the_library_keeps_the_words_read_ahead(editing_window, qtbot, small_library,
                                                            open_word):
    w = editing_window
    w.set_library(small_library)
    open_word(w, "HUMAN")
    entry = small_library.entry("FIGHT")
    qtbot.waitUntil(lambda: w.words.get(w.library, entry) is not None, timeout=20000)
    ed = w.editing
    ed.push(SetKeys(ed.doc, [2], [EL], [1.1]))
    assert ed.save()
    assert w.words.get(w.library, w.library.entry("FIGHT")) is not None
    w.browser.select("FIGHT")
    assert w.clip.gloss == "FIGHT" and not w.opening()


def test_cancel_of_a_word_being_read_leaves_the_word_on_show(make_window, qtbot, small_library, cold,
                                                             open_word):
    w = make_window()
    w.set_library(small_library)
    open_word(w, "HUMAN")
    before = shown(w)
    gate = Gate(small_library, ["EYE"])
    opened = []
    w.clipOpened.connect(lambda clip: opened.append(clip.gloss))
    w.browser.select("EYE")
    qtbot.waitUntil(lambda: w.open_progress.isVisible(), timeout=20000)   # a slow read: Cancel
    assert w.open_progress.bar.maximum() == 0                             # busy: no fraction
    qtbot.mouseClick(w.open_progress.button, Qt.LeftButton)
    assert not w.opening() and not w.open_progress.isVisible()
    assert w.browser.tree.currentItem().text(0) == "HUMAN"                # the selection goes back
    gate.open.set()
    settle(qtbot, w)                                 # EYE's late result is dropped
    assert opened == [] and shown(w) == before and open_error_boxes() == []
