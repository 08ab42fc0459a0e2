"""The curve editor dock driven with the mouse and its buttons (pytest-qt under Xvfb)."""

import numpy as np
import pytest
from PySide6.QtCore import QEvent, QPoint, QPointF, Qt
from PySide6.QtGui import QMouseEvent
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication

from core.model.skeleton import dof

from conftest import sweep_clip

pytestmark = pytest.mark.gui
EL = dof("r_elbow_flexion")


@pytest.fixture
def win(editing_window, qtbot, tmp_path, open_file):
    w = editing_window
    sweep_clip(30).save(tmp_path / "s.sgclip")
    open_file(w, tmp_path / "s.sgclip")
    w.editing.curves_dock.show()
    w.editing.curves_dock.raise_()
    qtbot.waitExposed(w.editing.curves, timeout=20000)
    return w


def widget_pos(ed, frame, deg):
    """Widget coordinates (of the plot's viewport) of a point (frame index from 0, degrees):
    the plot's x axis is the frame number, from 1 as the timeline."""
    import pyqtgraph as pg
    sp = ed.vb.mapViewToScene(pg.Point(float(frame + 1), float(deg)))
    return ed.plot.mapFromScene(sp)


def drag(widget, a: QPoint, b: QPoint, steps=6):
    vp = widget.viewport()
    QTest.mousePress(vp, Qt.LeftButton, Qt.NoModifier, a)
    for k in range(1, steps + 1):
        p = a + (b - a) * (k / steps)
        ev = QMouseEvent(QEvent.MouseMove, QPointF(p), QPointF(vp.mapToGlobal(p)),
                         Qt.NoButton, Qt.LeftButton, Qt.NoModifier)
        QApplication.sendEvent(vp, ev)
        QTest.qWait(10)
    QTest.mouseRelease(vp, Qt.LeftButton, Qt.NoModifier, b)


def test_tree_plots_curve_with_limit_band(win):
    ed = win.editing.curves
    ed.show_dof(EL)
    x, y = ed.plotted[EL].getData()
    assert len(x) == 30 and np.allclose(y, np.degrees(win.editing.doc.clip.dof[:, EL]))
    lo, hi = ed.band.getRegion()
    assert (lo, hi) == pytest.approx(tuple(np.degrees(win.editing.doc.limits[EL])))


def test_drag_a_key_is_one_undo_step_and_clamps(win, qtbot):
    ed = win.editing.curves
    ed.show_dof(EL)
    ed.plot.setYRange(-20, 200, padding=0)
    ed.plot.setXRange(1, 30, padding=0)
    QTest.qWait(50)
    doc = win.editing.doc
    before = doc.clip.dof[:, EL].copy()
    y15 = np.degrees(before[15])
    drag(ed.plot, widget_pos(ed, 15, y15), widget_pos(ed, 15, y15 + 30))
    after = doc.clip.dof[:, EL]
    assert np.degrees(after[15] - before[15]) == pytest.approx(30, abs=3)
    assert np.array_equal(np.delete(after, 15), np.delete(before, 15))
    assert doc.stack.index == 1                                        # one undo step
    drag(ed.plot, widget_pos(ed, 15, y15 + 30), widget_pos(ed, 15, 190))
    assert doc.clip.dof[15, EL] == doc.limits[EL, 1]                   # clamped to the limit
    assert doc.stack.index == 2
    win.actions_by_name["undo"].trigger()
    win.actions_by_name["undo"].trigger()
    assert np.array_equal(doc.clip.dof[:, EL], before)


def test_click_seeks_and_range_buttons(win, qtbot):
    ed = win.editing.curves
    ed.show_dof(EL)
    ed.plot.setXRange(1, 30, padding=0)
    ed.plot.setYRange(-20, 200, padding=0)
    QTest.qWait(50)
    QTest.mouseClick(ed.plot.viewport(), Qt.LeftButton, Qt.NoModifier, widget_pos(ed, 12, 170))
    assert win.timeline.frame == 12 and ed.frame_line.value() == 13    # frame number 13 = index 12
    doc = win.editing.doc
    ed.set_range(4, 8)
    ed.method.setCurrentText("linear")
    doc.clip.dof[6, EL] += 0.3        # (direct poke, then the button fixes it as a command)
    ed.buttons["Interpolate"].click()
    assert np.allclose(doc.clip.dof[4:9, EL], np.linspace(doc.clip.dof[4, EL], doc.clip.dof[8, EL], 5))
    ed.buttons["Copy"].click()
    win.timeline.set_frame(20)
    ed.buttons["Paste"].click()
    assert np.array_equal(doc.clip.dof[20:25, EL], doc.clip.dof[4:9, EL])
    ed.set_range(0, 29)
    right = doc.clip.dof[:, EL].copy()
    ed.buttons["Mirror L/R"].click()
    assert np.array_equal(doc.clip.dof[:, dof("l_elbow_flexion")], right)
    assert doc.clip.dof[:, EL].max() == 0.0                            # the left arm was at rest
    ed.factor.setValue(2.0)
    ed.set_range(0, 9)
    ed.buttons["Scale timing"].click()
    assert doc.clip.n_frames == 39 and win.timeline.n_frames == 39
    win.timeline.set_frame(3)
    ed.value.setValue(45.0)
    ed.buttons["Set key"].click()
    assert np.degrees(doc.clip.dof[3, EL]) == pytest.approx(45.0)
    assert doc.stack.index == 5
    for _ in range(5):
        win.actions_by_name["undo"].trigger()
    assert doc.stack.index == 0 and doc.clip.n_frames == 30 and not win.isWindowModified()


def test_one_frame_numbering_and_the_key_under_the_frame_line_drags(win, qtbot):
    """Issue 24.4: the curve editor counts frames from 1 as the timeline (the red line at the
    timeline's frame number), no range is selected until one is dragged (not a zero-width
    line at frame 0), a drag off the keys selects a range from the pressed frame, and the key
    under the current frame is dragged, not the frame line."""
    ed = win.editing.curves
    ed.show_dof(EL)
    ed.plot.setXRange(1, 30, padding=0)
    ed.plot.setYRange(-20, 200, padding=0)
    win.timeline.set_frame(19)
    QTest.qWait(50)
    shown = int(win.timeline.label.text().split()[1].split("/")[0])
    assert shown == 20 and ed.frame_line.value() == shown
    assert not ed.has_range() and not ed.region.isVisible() and ed.range_label.text() == "no range"
    assert ed.selected_range() == (19, 19)                 # the buttons act on the current frame
    doc = win.editing.doc
    before = doc.clip.dof[:, EL].copy()
    y = np.degrees(before[19])
    drag(ed.plot, widget_pos(ed, 19, y), widget_pos(ed, 19, y + 30))
    after = doc.clip.dof[:, EL]
    assert np.degrees(after[19] - before[19]) == pytest.approx(30, abs=3)   # the key moved
    assert win.timeline.frame == 19 and ed.frame_line.value() == 20          # the line did not
    assert doc.stack.index == 1
    y = max((-10.0, 60.0, 120.0), key=lambda v: np.abs(np.degrees(after[3:11]) - v).min())
    drag(ed.plot, widget_pos(ed, 4, y), widget_pos(ed, 9, y))               # off the keys (and legend)
    assert ed.has_range() and ed.selected_range() == (4, 9)
    assert ed.range_label.text() == "frames 5-10"
    assert doc.stack.index == 1                                              # no edit
    win.editing.pins.a.setCurrentIndex(0)
    win.editing.pins.b.setCurrentIndex(1)
    assert win.editing.pins.pin_points()
    table = win.editing.pins.table
    assert (table.item(0, 3).text(), table.item(0, 4).text()) == ("5", "10")
    assert (doc.clip.pins[0].start, doc.clip.pins[0].end) == (4, 9)
