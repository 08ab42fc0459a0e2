"""File > Open off the GUI thread (issue 14): a BVH file, a clip or a library folder is read
in a worker with progress and Cancel and shown in one step; errors reach the error
dialog; Cancel and a newer request leave the window as it was; edits are never lost
(pytest-qt under Xvfb, real files on disk; gates hold a read in its worker)."""

import threading

import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QMessageBox

from app import file_open, settings
from app.error_dialog import open_error_boxes
from conftest import press_later, settle, sweep_clip
from core.editing import SetKeys
from core.formats import library as library_format
from core.formats.bvh import convert as bvh_convert
from core.formats.bvh.convert import write_clip_bvh
from core.model.characters import get_character
from core.model.skeleton import dof

pytestmark = pytest.mark.gui
EL = dof("r_elbow_flexion")
HOLD_S = 60.0      # a gate never holds a worker longer than this
#: where File > Open's readers are looked up when called (the format registry's modules)
READERS = {"clip_from_bvh": bvh_convert, "load_library": library_format}


class FileGate:
    """Holds a reader that File > Open calls through :mod:`core.formats` (``clip_from_bvh``
    or ``load_library``) in its worker once it has reported ``at`` of its progress, reporting
    on while it waits (so a cancel stops it there); records the reading thread and how the
    reader ended."""

    def __init__(self, monkeypatch, name="clip_from_bvh", at=0.3):
        self.open, self.held, self.ended = threading.Event(), threading.Event(), threading.Event()
        self.thread = self.outcome = None
        module = READERS[name]
        real = getattr(module, name)

        def gated(*args, progress=None, **kwargs):
            self.thread = threading.current_thread()

            def hold(f):
                progress(f)
                if f >= at and not self.open.is_set():
                    self.held.set()
                    for _ in range(int(HOLD_S / 0.01)):
                        if self.open.wait(0.01):
                            break
                        progress(f)      # raises Cancelled once the request is dropped
            try:
                result = real(*args, progress=hold, **kwargs)
            except BaseException as e:
                self.outcome = type(e).__name__
                raise
            else:
                self.outcome = "read"
                return result
            finally:
                self.ended.set()
        monkeypatch.setattr(module, name, gated)


@pytest.fixture
def gates(monkeypatch):
    """``gates(name, at)`` makes a :class:`FileGate`; all are opened after the test."""
    made = []

    def make(name="clip_from_bvh", at=0.3):
        made.append(FileGate(monkeypatch, name, at))
        return made[-1]
    yield make
    for g in made:
        g.open.set()
        g.ended.wait(HOLD_S)


@pytest.fixture
def long_bvh(tmp_path):
    """A BVH file on the project skeleton, 1,200 frames (the reader reports every 512)."""
    path = tmp_path / "long.bvh"
    write_clip_bvh(path, sweep_clip(1200, gloss="LONG"), get_character("Joe"))
    return path


def shown(w) -> tuple:
    """What the window shows: clip, frames, document, timeline, source pane, title, edits."""
    return (w.clip.gloss if w.clip else None, w.clip.n_frames if w.clip else None,
            w.editing.doc.clip.gloss if w.editing.doc else None, w.timeline.n_frames,
            w.viewport.poses["source"].points.shape[0] if w.clip else None,
            w.windowTitle(), w.isWindowModified(), w.library, w.browser.open_gloss)


def on_show(w, open_word, small_library, qtbot, edited=False):
    """Open the library word HUMAN (its retargeting may still run: a fresh process compiles
    the engine first, which takes long on a loaded machine; nothing here waits for it);
    ``edited``: then make one unsaved edit (elbow key of frame 2 to 1.1 rad).  Returns the
    window's editing controller."""
    w.set_library(small_library)
    open_word(w, "HUMAN")
    if edited:
        w.editing.push(SetKeys(w.editing.doc, [2], [EL], [1.1]))
    return w.editing


def test_a_bvh_is_read_off_the_gui_thread_and_shown_in_one_step(make_window, qtbot, small_library,
                                                                 open_word, gates, long_bvh,
                                                                 monkeypatch):
    w = make_window()
    on_show(w, open_word, small_library, qtbot)
    before = shown(w)
    gate = gates()
    posed = []                                        # the poses of the whole clip: in the worker

    def motion(*args):
        posed.append((threading.current_thread(), file_open.motion.__wrapped__(*args)))
        return posed[-1][1]
    motion.__wrapped__ = file_open.motion
    monkeypatch.setattr(file_open, "motion", motion)
    opened = []
    w.clipOpened.connect(lambda clip: opened.append((clip.gloss, shown(w)[:5])))
    assert w.open_path(long_bvh)
    assert w.opening() == "long.bvh" and w.statusBar().currentMessage() == "Opening long.bvh..."
    assert gate.held.wait(HOLD_S)
    qtbot.waitUntil(lambda: w.open_progress.isVisible(), timeout=20000)   # a slow read shows its bar
    qtbot.waitUntil(lambda: w.open_progress.bar.value() >= 200, timeout=20000)   # parsed (30 % of 80)
    assert shown(w) == before and opened == []        # the word on show is whole and untouched
    w.timeline.set_frame(3)                           # and usable
    gate.open.set()
    qtbot.waitUntil(lambda: not w.opening(), timeout=60000)
    assert gate.thread is not threading.main_thread() and gate.outcome == "read"
    assert opened == [("LONG", ("LONG", 1200, "LONG", 1200, 1200))]   # clip, document, panes at once
    assert w.viewport.actors["source"].character is w.source
    assert [m.character for _, m in posed] == [w.source, w.target]       # source and direct copy
    assert all(t is not threading.main_thread() for t, _ in posed)
    for role, (_, m) in zip(("source", "direct"), posed):     # used as they are, not recomputed
        assert w.viewport.poses[role] is (m.fixed if m.rooted is None else m.rooted)
    assert not w.open_progress.isVisible() and settings.recent_files()[0] == str(long_bvh)
    assert w.browser.tree.selectedItems() == []


def test_a_malformed_bvh_gives_the_error_dialog_and_the_word_stays(make_window, qtbot, small_library,
                                                                    open_word, open_file, tmp_path):
    w = make_window()
    on_show(w, open_word, small_library, qtbot)
    before = shown(w)
    bad = tmp_path / "broken.bvh"
    bad.write_text("HIERARCHY\nROOT hips\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Xposition Yposition\n")
    open_file(w, bad)
    (box,) = open_error_boxes()
    assert "broken.bvh" in box.text() and "\n" not in box.text() and "Traceback" not in box.text()
    assert shown(w) == before and w.browser.tree.currentItem().text(0) == "HUMAN"
    assert settings.recent_files() == [] and not w.open_progress.isVisible()


def test_cancel_leaves_everything_as_it_was(editing_window, qtbot, small_library, open_word, gates,
                                            long_bvh):
    w = editing_window
    ed = on_show(w, open_word, small_library, qtbot, edited=True)    # Discard asked, deferred
    before = shown(w)
    gate = gates()
    seen = []
    press_later("saveChangesBox", QMessageBox.Discard, seen)
    opened = []
    w.clipOpened.connect(lambda clip: opened.append(clip.gloss))
    assert w.open_path(long_bvh)
    assert "HUMAN" in seen[0] and gate.held.wait(HOLD_S)
    qtbot.waitUntil(lambda: w.open_progress.isVisible(), timeout=20000)
    qtbot.mouseClick(w.open_progress.button, Qt.LeftButton)
    assert not w.opening() and not w.open_progress.isVisible()
    assert gate.ended.wait(HOLD_S) and gate.outcome == "Cancelled"   # the worker stopped
    settle(qtbot, w)                                 # any late event of the read is delivered
    assert opened == [] and shown(w) == before and open_error_boxes() == []
    assert ed.doc.modified and ed.doc.clip.dof[2, EL] == pytest.approx(1.1)
    assert w.browser.tree.currentItem().text(0) == "HUMAN" and settings.recent_files() == []
    press_later("saveChangesBox", QMessageBox.Cancel, seen)
    assert not ed.confirm_discard()                  # the Discard was taken back: asked again
    assert len(seen) == 2


def test_the_latest_request_wins(make_window, qtbot, small_library, open_word, gates, long_bvh,
                                 tmp_path):
    w = make_window()
    on_show(w, open_word, small_library, qtbot)
    gate = gates()
    opened = []
    w.clipOpened.connect(lambda clip: opened.append(clip.gloss))
    assert w.open_path(long_bvh)
    assert gate.held.wait(HOLD_S)
    sweep_clip(8, gloss="FILED").save(tmp_path / "filed.sgclip")
    assert w.open_path(tmp_path / "filed.sgclip")    # replaces the BVH still being read
    qtbot.waitUntil(lambda: opened == ["FILED"], timeout=60000)
    assert gate.ended.wait(HOLD_S) and gate.outcome == "Cancelled"
    settle(qtbot, w)
    assert opened == ["FILED"] and w.clip.gloss == "FILED" and not w.opening()
    assert settings.recent_files() == [str(tmp_path / "filed.sgclip")]


def test_a_word_picked_while_a_file_is_read_wins(make_window, qtbot, small_library, open_word, gates,
                                                 long_bvh):
    w = make_window()
    on_show(w, open_word, small_library, qtbot)
    gate = gates()
    assert w.open_path(long_bvh)
    assert gate.held.wait(HOLD_S)
    open_word(w, "FIGHT")
    assert gate.ended.wait(HOLD_S) and gate.outcome == "Cancelled"
    settle(qtbot, w)
    assert w.clip.gloss == "FIGHT" and not w.opening() and w.browser.tree.currentItem().text(0) == "FIGHT"


def test_a_library_folder_opens_in_a_worker_and_keeps_the_edits(editing_window, qtbot, small_library,
                                                                 open_word, gates, tmp_path):
    from core.model.library import write_library
    w = editing_window
    ed = on_show(w, open_word, small_library, qtbot, edited=True)
    other = write_library(tmp_path / "other", [sweep_clip(6, gloss=g) for g in ("ONE", "TWO")],
                          name="Other signs", character="Joe")
    gate = gates("load_library", at=0.0)
    assert w.open_path(other.folder)                 # no question: the clip on show stays
    assert w.opening() == "other" and gate.held.wait(HOLD_S)
    qtbot.waitUntil(lambda: w.open_progress.isVisible(), timeout=20000)
    assert w.library is small_library and w.browser.title.text() != "Other signs"
    gate.open.set()
    qtbot.waitUntil(lambda: not w.opening(), timeout=60000)
    assert gate.thread is not threading.main_thread()
    assert w.library.name == "Other signs" and w.library.glosses() == ["ONE", "TWO"]
    assert w.clip.gloss == "HUMAN" and ed.doc.modified and ed.doc.clip.dof[2, EL] == pytest.approx(1.1)
    assert settings.recent_files()[0] == str(other.folder)


def test_discard_then_the_bvh_opens_without_asking_again(editing_window, qtbot, small_library,
                                                         open_word, open_file, long_bvh):
    w = editing_window
    ed = on_show(w, open_word, small_library, qtbot, edited=True)
    seen = []
    press_later("saveChangesBox", QMessageBox.Discard, seen)
    open_file(w, long_bvh)
    assert len(seen) == 1 and w.clip.gloss == "LONG"
    assert not ed.doc.modified and not w.isWindowModified()


def test_cancel_in_the_save_question_reads_nothing(editing_window, qtbot, small_library, open_word,
                                                   long_bvh):
    w = editing_window
    ed = on_show(w, open_word, small_library, qtbot, edited=True)
    seen = []
    press_later("saveChangesBox", QMessageBox.Cancel, seen)
    assert not w.open_path(long_bvh)
    assert len(seen) == 1 and not w.opening() and w.clip.gloss == "HUMAN" and ed.doc.modified


def test_discard_then_a_broken_file_keeps_the_edits(editing_window, qtbot, small_library, open_word,
                                                    open_file, tmp_path):
    w = editing_window
    ed = on_show(w, open_word, small_library, qtbot, edited=True)
    bad = tmp_path / "bad.sgclip"
    bad.write_text('{"format": "signretarget-clip"')
    seen = []
    press_later("saveChangesBox", QMessageBox.Discard, seen)
    open_file(w, bad)
    assert "bad.sgclip" in open_error_boxes()[0].text()
    assert w.clip.gloss == "HUMAN" and ed.doc.modified and ed.doc.clip.dof[2, EL] == pytest.approx(1.1)
    press_later("saveChangesBox", QMessageBox.Cancel, seen)
    assert not ed.confirm_discard() and len(seen) == 2


def test_a_recent_file_opens_in_a_worker(make_window, qtbot, gates, long_bvh, open_file):
    w = make_window()
    open_file(w, long_bvh)                            # now in the recent files
    sweep_clip(8, gloss="OTHER").save(long_bvh.parent / "other.sgclip")
    open_file(w, long_bvh.parent / "other.sgclip")
    gate = gates()
    w.files.fill_recent_menu()
    entry = next(a for a in w.recent_menu.actions() if a.text() == str(long_bvh))
    entry.trigger()
    assert w.opening() == "long.bvh" and gate.held.wait(HOLD_S) and w.clip.gloss == "OTHER"
    gate.open.set()
    qtbot.waitUntil(lambda: not w.opening(), timeout=60000)
    assert w.clip.gloss == "LONG" and gate.thread is not threading.main_thread()


def test_a_file_dropped_on_the_window_opens_in_a_worker(make_window, qtbot, long_bvh):
    from PySide6.QtCore import QMimeData, QPointF, QUrl
    from PySide6.QtGui import QDropEvent
    w = make_window()
    assert w.acceptDrops()
    mime = QMimeData()
    mime.setUrls([QUrl("https://example.org/x.bvh"), QUrl.fromLocalFile(str(long_bvh))])
    assert file_open.dropped_path(mime) == long_bvh                # the first local file
    w.dropEvent(QDropEvent(QPointF(w.rect().center()), Qt.CopyAction, mime, Qt.LeftButton, Qt.NoModifier))
    assert w.opening() == "long.bvh"
    qtbot.waitUntil(lambda: not w.opening(), timeout=60000)
    assert w.clip.gloss == "LONG"
    text = QMimeData()
    text.setText("not a file")
    assert file_open.dropped_path(text) is None                    # refused when dragged in


def test_bench_open_reports_every_stall(tmp_path):
    import json
    from tools import bench_open
    out = tmp_path / "open.json"
    assert bench_open.main(["--frames", "600", "--words", "40", "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    rows = ["library"] + (["third_party_bvh", "long_bvh"] if bench_open.third_party() else [])
    for row in rows:
        assert d[row]["stall_ms_to_shown"] >= 0 and d[row]["seconds_to_shown"] > 0
    if "long_bvh" in d:
        assert d["long_bvh"]["frames"] == 600 and d["long_bvh"]["stall_ms_retarget"] >= 0
    assert d["library"]["words"] == 40
