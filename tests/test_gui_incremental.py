"""Retargeting after an edit in the window (pytest-qt under Xvfb, the real engine):
only the affected frames, off the GUI thread, the newest edit's result on show."""

import numpy as np
import pytest

from core.editing import SetKeys, SetPoint
from core.model.character import POINT_INDEX
from core.model.kinematics import forward
from core.model.skeleton import JOINT_NAMES, dof
from core.retarget import retarget

pytestmark = pytest.mark.gui
EL = dof("r_elbow_flexion")


@pytest.fixture
def win(editing_window, qtbot, lib, open_word):
    w = editing_window
    w.set_library(lib)
    open_word(w, "HEAD")
    qtbot.waitUntil(lambda: w.result is not None and w.editing._base is not None, timeout=60000)
    return w


def test_an_edit_is_retargeted_on_its_frames_and_shown(win, qtbot):
    ed = win.editing
    n = ed.doc.clip.n_frames
    win.timeline.set_frame(12)
    with qtbot.waitSignal(ed.retargeted, timeout=30000) as sig:
        ed.push(SetKeys(ed.doc, [12], [EL], [1.4]))
    job = sig.args[0]
    assert job.update.full == "" and job.update.frames[0] <= 12 <= job.update.frames[1]
    assert job.cpu_s > 0.0
    full = retarget(ed.doc.clip, ed.doc.character, win.target)
    assert np.array_equal(win.result.clip.dof, full.clip.dof)
    pane = win.viewport.poses["retargeted"].points                # what the pane draws
    assert pane.shape[0] == n
    assert np.allclose(pane[12], forward(win.target, full.clip.dof[[12]]).points[0])


def test_stale_results_are_dropped_and_the_newest_edit_wins(win, qtbot):
    ed = win.editing
    shown = []
    ed.retargeted.connect(shown.append)
    for k, v in enumerate((0.5, 0.9, 1.3, 1.7)):       # four edits before the loop runs
        ed.push(SetKeys(ed.doc, [20 + k], [EL], [v]))
    qtbot.waitUntil(lambda: bool(shown) and shown[-1].serial == ed.updater.serial, timeout=30000)
    qtbot.wait(300)                                     # nothing late replaces it
    assert [j.serial for j in shown] == [ed.updater.serial]
    full = retarget(ed.doc.clip, ed.doc.character, win.target)
    assert np.array_equal(win.result.clip.dof, full.clip.dof)
    with qtbot.waitSignal(ed.retargeted, timeout=30000):    # the next edit starts from it
        ed.undo()
    assert np.array_equal(win.result.clip.dof, retarget(ed.doc.clip, ed.doc.character, win.target).clip.dof)


def test_moving_a_sensitive_point_retargets_the_whole_clip(win, qtbot):
    ed = win.editing
    ch = ed.doc.character
    k = "menton_pt"
    i = POINT_INDEX[k]
    off = ch.point_offset[i] + np.array([0.0, -0.01, 0.0])
    with qtbot.waitSignal(win.runner.done, timeout=60000):
        ed.push(SetPoint(ed.doc, k, JOINT_NAMES[ch.point_joint[i]], off))
    assert ed._base is not None and ed._base.key == ed._points_key()
    with qtbot.waitSignal(ed.retargeted, timeout=30000):    # then incremental again
        ed.push(SetKeys(ed.doc, [5], [EL], [1.0]))
    assert np.array_equal(win.result.clip.dof, retarget(ed.doc.clip, ed.doc.character, win.target).clip.dof)
