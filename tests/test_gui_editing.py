"""Editing in the window (pytest-qt under Xvfb, the real engine and files): Edit > Undo/Redo,
the modified marker, Save / Save As / library save / retargeted / BVH, "Save changes?"."""

from pathlib import Path

import numpy as np
import pytest
from PySide6.QtWidgets import QMessageBox

from core.model.clip import load_clip
from core.editing import SetKeys
from core.model.library import load_library
from core.model.skeleton import dof

from conftest import press_later, sweep_clip

pytestmark = pytest.mark.gui
EL = dof("r_elbow_flexion")


@pytest.fixture
def win(editing_window):
    return editing_window


@pytest.fixture
def opened(win, open_file):
    """``opened(path)``: File > Open ``path`` in the window and wait until it is shown."""
    return lambda path: open_file(win, path)


def test_edit_undo_redo_and_modified_marker(win, qtbot, tmp_path, opened):
    c = sweep_clip(30)
    c.save(tmp_path / "sweep.sgclip")
    opened(tmp_path / "sweep.sgclip")
    ed = win.editing
    assert not win.isWindowModified() and "[*]" in win.windowTitle()
    assert not win.actions_by_name["undo"].isEnabled()
    ed.push(SetKeys(ed.doc, [10], [EL], [1.4]))
    assert win.isWindowModified()
    assert win.actions_by_name["undo"].isEnabled()
    assert win.actions_by_name["undo"].text() == "&Undo Set keys"
    assert win.clip.dof[10, EL] == pytest.approx(1.4)                 # the window shows the edit
    assert win.viewport.poses["source"] is not None
    win.timeline.set_frame(10)
    win.actions_by_name["undo"].trigger()
    assert not win.isWindowModified() and win.clip.dof[10, EL] == pytest.approx(c.dof[10, EL])
    win.actions_by_name["redo"].trigger()
    assert win.isWindowModified() and win.clip.dof[10, EL] == pytest.approx(1.4)
    assert win.actions_by_name["undo"].shortcut().toString() == "Ctrl+Z"
    qtbot.waitUntil(lambda: win.result is not None and not win.runner.running, timeout=30000)
    assert win.result.clip.n_frames == 30


def test_save_save_as_and_export(win, qtbot, tmp_path, opened):
    c = sweep_clip(20)
    c.save(tmp_path / "a.sgclip")
    opened(tmp_path / "a.sgclip")
    ed = win.editing
    ed.push(SetKeys(ed.doc, [3], [EL], [0.9]))
    win.actions_by_name["save"].trigger()                             # Save: back to a.sgclip
    assert not win.isWindowModified()
    assert load_clip(tmp_path / "a.sgclip").dof[3, EL] == pytest.approx(0.9)
    ed.push(SetKeys(ed.doc, [4], [EL], [0.8]))
    assert ed.save_as(tmp_path / "b")                                 # extension added
    assert load_clip(tmp_path / "b.sgclip").dof[4, EL] == pytest.approx(0.8)
    assert "b" in win.windowTitle() or ed.doc.path.endswith("b.sgclip")
    qtbot.waitUntil(lambda: win.result is not None and not win.runner.running, timeout=30000)
    assert ed.save_retargeted(tmp_path / "b.Lisa")
    r = load_clip(tmp_path / "b.Lisa.sgclip")
    assert r.provenance["kind"] == "retargeted"
    labels = [x[0] for x in ed.bvh_choices()]
    assert labels[0].startswith("Joe") and any("retargeted" in x for x in labels)
    assert ed.export_bvh(tmp_path / "b", 1)
    assert (tmp_path / "b.bvh").read_text().startswith("HIERARCHY")


def test_library_word_saved_back_and_as_new(win, qtbot, small_library, open_word):
    win.set_library(small_library)
    open_word(win, "EYE")
    ed = win.editing
    assert ed.doc.library == str(small_library.folder)
    ed.push(SetKeys(ed.doc, [2], [EL], [1.0]))
    assert ed.save()
    lib = load_library(small_library.folder)
    assert lib.load("EYE").dof[2, EL] == pytest.approx(1.0) and len(lib) == 4
    ed.push(SetKeys(ed.doc, [2], [EL], [0.5]))
    assert ed.save_as_word("EYE B")
    lib = load_library(small_library.folder)
    assert len(lib) == 5 and lib.load("EYE B").dof[2, EL] == pytest.approx(0.5)
    assert lib.load("EYE").dof[2, EL] == pytest.approx(1.0)
    assert "EYE B" in win.browser.visible_glosses()


@pytest.mark.parametrize("answer", ["cancel", "discard", "save"])
def test_save_changes_on_opening_another_word(win, qtbot, small_library, answer, open_word):
    win.set_library(small_library)
    open_word(win, "EYE")
    ed = win.editing
    ed.push(SetKeys(ed.doc, [2], [EL], [1.2]))
    seen = []
    button = {"cancel": QMessageBox.Cancel, "discard": QMessageBox.Discard, "save": QMessageBox.Save}[answer]
    press_later("saveChangesBox", button, seen)
    win.browser.select("FIGHT")              # asks at once, before the word is read
    assert seen and "EYE" in seen[0]
    saved = load_library(small_library.folder).load("EYE").dof[2, EL]
    if answer == "cancel":
        assert not win.opening() and win.clip.gloss == "EYE" and win.isWindowModified()
        assert win.browser.tree.currentItem().text(0) == "EYE"      # the selection goes back
    else:
        qtbot.waitUntil(lambda: win.clip.gloss == "FIGHT", timeout=20000)
        assert not win.isWindowModified() and len(seen) == 1
        assert (saved == pytest.approx(1.2)) == (answer == "save")


def test_close_asks_and_cancel_keeps_the_window(win, qtbot, tmp_path, opened):
    sweep_clip(10).save(tmp_path / "c.sgclip")
    opened(tmp_path / "c.sgclip")
    win.editing.push(SetKeys(win.editing.doc, [2], [EL], [1.2]))
    seen = []
    press_later("saveChangesBox", QMessageBox.Cancel, seen)
    assert not win.close()
    assert seen and win.isVisible()


def test_an_edit_just_before_closing_does_not_reach_the_closed_viewport(qtbot, tmp_path, monkeypatch):
    """The retargeting an edit schedules is dropped when the window closes (its timer
    used to fire after the render window was gone and crash in VTK)."""
    from app.main_window import MainWindow
    monkeypatch.setenv("SIGNRETARGET_RECOVERY_DIR", str(tmp_path / "recovery"))
    w = MainWindow(load_bundled=False)
    w.show()
    qtbot.waitExposed(w, timeout=20000)
    w.set_target("Lisa")
    w.set_clip(sweep_clip(12))
    ed = w.editing
    ed.push(SetKeys(ed.doc, [2], [dof("r_elbow_flexion")], [1.1]))
    ed.doc.stack.set_clean()
    ed._retarget.start()          # as an edit does when the whole clip is retargeted
    w.close()
    assert not ed._retarget.isActive()
    w.viewport.set_title("retargeted", "Lisa: updating...")     # after close: no VTK call
    assert w.viewport.title("retargeted") == "Lisa: updating..."
    qtbot.wait(100)
    w.deleteLater()


def test_a_bundled_word_saves_to_the_users_folder(win, qtbot, open_word, monkeypatch):
    """Issue 24 item 3: Edit EYE of the bundled library, Ctrl+S and Save As: the dialog
    opens in the user's data folder with a new name (one Enter saves there), Save to library
    as new word does not add to the bundled library; the installed files stay as they were."""
    from PySide6.QtWidgets import QFileDialog
    from core.io.resources import library_dir
    from core.io.userdata import edits_dir
    from core.model.library import bundled_library
    installed = {p: p.read_bytes() for p in library_dir().iterdir() if p.is_file()}
    asked = []

    def enter(parent, caption, start, *a, **k):   # the dialog as one Enter answers it
        asked.append(start)
        return start, ""
    monkeypatch.setattr(QFileDialog, "getSaveFileName", enter)
    try:
        win.set_library(bundled_library())
        open_word(win, "EYE")
        ed = win.editing
        ed.push(SetKeys(ed.doc, [2], [EL], [1.0]))
        win.actions_by_name["save"].trigger()                         # Ctrl+S
        assert len(asked) == 1
        first = Path(asked[0])
        assert first.parent == edits_dir() and first.name == "eye-edited.sgclip"
        assert not win.isWindowModified() and ed.doc.path == str(first)
        assert load_clip(first).dof[2, EL] == pytest.approx(1.0)
        ed.push(SetKeys(ed.doc, [3], [EL], [0.7]))
        win.actions_by_name["save"].trigger()                         # now the user's copy
        assert len(asked) == 1 and load_clip(first).dof[3, EL] == pytest.approx(0.7)
        open_word(win, "EYE")
        ed.push(SetKeys(ed.doc, [2], [EL], [0.3]))
        assert ed.save_as()                                            # Save As: a new name there
        second = Path(asked[-1])
        assert second.parent == edits_dir() and second != first
        assert load_clip(first).dof[2, EL] == pytest.approx(1.0)      # the first copy is kept
        ed.push(SetKeys(ed.doc, [2], [EL], [0.4]))
        assert ed.save_as_word("EYE B") and len(asked) == 3           # redirected to Save As
        assert "EYE B" not in bundled_library().glosses()
    finally:
        changed = [p.name for p, b in installed.items() if p.read_bytes() != b]
        for p, b in installed.items():
            p.write_bytes(b)
        extra = [p.name for p in library_dir().iterdir() if p.is_file() and p not in installed]
        for n in extra:
            (library_dir() / n).unlink()
    assert not changed and not extra, (changed, extra)
