"""The Cleanup panel driven through its widgets (pytest-qt under Xvfb): a recipe's
before/after preview, its summary, Apply as one undoable command."""

import numpy as np
import pytest

from core.editing.filters import Recipe, clean
from core.model.clip import load_clip
from core.io.resources import library_dir
from core.model.skeleton import DOF_INDEX, dof

pytestmark = pytest.mark.gui
RAW = library_dir() / "raw" / "bless.sgclip"


@pytest.fixture
def win(editing_window, qtbot, open_file):
    w = editing_window
    open_file(w, RAW)
    qtbot.waitUntil(lambda: w.editing.doc is not None, timeout=20000)
    w.editing.cleanup_dock.show()
    w.editing.cleanup_dock.raise_()
    qtbot.waitExposed(w.editing.cleanup, timeout=20000)
    return w


def ready(panel, qtbot):
    qtbot.waitUntil(panel.wait_idle, timeout=20000)
    return panel.result


def test_lowpass_preview_apply_undo(win, qtbot):
    ed, panel = win.editing, win.editing.cleanup
    original = ed.doc.clip.dof.copy()
    win.panels_menu.aboutToShow.emit()                            # View > Panels lists it
    assert "Cleanup" in [a.text() for a in win.panels_menu.actions()]
    panel.keep.setChecked(False)       # the low-pass alone (the contact hold: its own test)
    panel.set_step("lowpass", hz=3.0)
    r = ready(panel, qtbot)
    assert r.recipe == Recipe(lowpass_hz=3.0, keep_contacts=False)
    i = DOF_INDEX["r_elbow_flexion"]
    (bx, by), (ax, ay) = panel.curves(i)
    assert np.allclose(by, np.degrees(original[:, i]))            # before: the document
    assert ay.shape == by.shape and not np.allclose(ay, by)       # after: filtered, drawn
    want = clean(ed.doc.clip, ed.doc.limits, Recipe(lowpass_hz=3.0))
    assert np.allclose(ay, np.degrees(want.dof[:, i]))
    assert "low-pass 3 Hz" in panel.summary.text() and "RMS change" in panel.summary.text()
    assert np.array_equal(ed.doc.clip.dof, original)              # a preview changes nothing
    panel.cutoff.setValue(1.5)                                    # the preview follows
    r2 = ready(panel, qtbot)
    assert r2 is not r and r2.recipe.lowpass_hz == 1.5
    assert np.abs(np.diff(r2.after.dof[:, i], 2)).sum() < np.abs(np.diff(r.after.dof[:, i], 2)).sum()
    assert panel.apply_b.isEnabled() and panel.apply()
    assert np.allclose(ed.doc.clip.dof, r2.after.dof) and win.isWindowModified()
    assert ed.doc.stack.index == 1 and "low-pass 1.5 Hz" in win.actions_by_name["undo"].text()
    win.actions_by_name["undo"].trigger()
    assert np.array_equal(ed.doc.clip.dof, original) and not win.isWindowModified()
    ready(panel, qtbot)
    (_bx, by), _ = panel.curves(i)
    assert np.allclose(by, np.degrees(original[:, i]))            # the preview follows the undo


def test_recipe_summary_counts_and_bad_parameters(win, qtbot):
    panel, doc = win.editing.cleanup, win.editing.doc
    raw = load_clip(RAW)
    panel.set_step("fill_gaps")
    panel.set_step("despike")
    r = ready(panel, qtbot)
    assert r.gaps_filled > 0 and r.spikes_removed > 0
    assert f"gaps filled: {r.gaps_filled} frames" in panel.summary.text()
    panel.show_largest_change()
    assert panel.dof.currentText() == r.max_change[1]
    panel.set_step("savgol", window=4, order=2)                   # even window: refused, one line
    assert ready(panel, qtbot) is None and "odd" in panel.summary.text()
    assert not panel.apply_b.isEnabled() and not panel.apply()
    panel.sg_window.setValue(9)
    ready(panel, qtbot)
    panel.set_step("trim", start=6, end=41)                       # frame numbers 6..41 = indices 5..40
    panel.set_step("resample", fps=60.0)
    r = ready(panel, qtbot)
    assert r.after.fps == 60.0 and r.after.n_frames == 71
    assert r.after_x[0] == 5 and r.after_x[-1] == pytest.approx(40)
    assert panel.apply()
    assert doc.clip.n_frames == 71 and doc.clip.fps == 60.0 and win.timeline.n_frames == 71
    assert np.array_equal(raw.dof, load_clip(RAW).dof)            # nothing written to the file
    doc.stack.undo()
    assert doc.clip.n_frames == raw.n_frames and np.array_equal(doc.clip.dof, raw.dof)


def test_preview_follows_the_curve_editor(win, qtbot):
    ed = win.editing
    ed.curves.show_dof(dof("r_wrist_flexion"))
    assert ed.cleanup.preview_dof() == dof("r_wrist_flexion")


def test_keep_the_contacts_is_on_and_can_be_turned_off(win, qtbot):
    """Issue 24: the summary gives the contact distances before and after; the hold is on
    by default and keeps them; unticked, the low-pass moves them apart."""
    panel = win.editing.cleanup
    assert panel.keep.isChecked()
    panel.set_step("fill_gaps")
    panel.set_step("lowpass", hz=6.0)
    kept = ready(panel, qtbot)
    assert kept.recipe.keep_contacts and kept.contacts.rows > 0
    assert kept.contacts.after_max_cm == pytest.approx(kept.contacts.before_max_cm, abs=0.05)
    assert "contacts on" in panel.summary.text() and "(kept)" in panel.summary.text()
    panel.keep.setChecked(False)
    loose = ready(panel, qtbot)
    assert not loose.recipe.keep_contacts and "(kept)" not in panel.summary.text()
    assert loose.contacts.after_max_cm > kept.contacts.after_max_cm + 0.1
