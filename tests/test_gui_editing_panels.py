"""The pins panel (with its bars on the timeline) and the sensitive-point editor, driven
through their widgets (pytest-qt under Xvfb)."""

import numpy as np
import pytest

from core.model.character import POINT_INDEX, load_character

pytestmark = pytest.mark.gui


@pytest.fixture
def win(editing_window, qtbot, lib, open_word):
    w = editing_window
    w.set_library(lib)
    open_word(w, "CHIN")
    qtbot.waitUntil(lambda: w.result is not None, timeout=60000)
    return w


def test_pin_current_pair_edit_remove_and_bars(win, qtbot):
    ed = win.editing
    win.timeline.set_frame(20)
    ed.curves.set_range(15, 25)
    assert ed.pins.pin_current_pair()
    pin = ed.doc.clip.pins[0]
    assert (pin.start, pin.end) == (15, 25) and pin.a.startswith("r_")
    assert ed.pins.table.rowCount() == 1 and ed.pins.table.item(0, 3).text() == "16"   # numbered from 1
    (x0, x1), = ed.pin_bars.spans()
    assert 0 < x0 < x1 < ed.pin_bars.width()
    ed.pins.table.item(0, 4).setText("31")               # typed in the table: frame number 31
    assert ed.doc.clip.pins[0].end == 30 and ed.doc.stack.index == 2
    ed.pins.table.item(0, 4).setText("999")                        # past the clip: refused
    assert ed.doc.clip.pins[0].end == 30 and ed.pins.table.item(0, 4).text() == "31"
    ed.pins.a.setCurrentIndex(POINT_INDEX["l_palm_centre_pt"])
    ed.pins.b.setCurrentIndex(POINT_INDEX["r_palm_centre_pt"])
    assert ed.pins.pin_points() and len(ed.doc.clip.pins) == 2
    ed.pins.table.setCurrentCell(0, 0)
    assert ed.pins.remove_selected() and len(ed.doc.clip.pins) == 1
    with qtbot.waitSignal(ed.retargeted, timeout=60000):       # the edit's own retargeting
        win.actions_by_name["undo"].trigger()
    assert len(ed.doc.clip.pins) == 2 and win.result.clip.pins == ed.doc.clip.pins
    kinds = {r["kind"] for i in range(15, 31) for r in win.result.frame_info(i)["relations"]}
    assert "pin" in kinds                                           # the retargeting uses it


def test_point_editor_types_resets_adds_and_saves(win, qtbot, tmp_path):
    ed = win.editing
    pe = ed.points
    assert pe.table.rowCount() == 55
    r = POINT_INDEX["menton_pt"]
    before = ed.doc.character.point_offset[r].copy()
    pe.table.item(r, 4).setText(f"{1000 * before[1] - 12.0:.1f}")   # chin 12 mm lower
    assert ed.doc.character.point_offset[r][1] == pytest.approx(before[1] - 0.012, abs=1e-4)
    assert win.isWindowModified()
    pe.table.item(r, 2).setText("tail")                            # unknown joint: refused
    assert pe.table.item(r, 2).text() == "skullbase"
    pe.table.setCurrentCell(r, 0)
    assert pe.reset_selected()
    assert np.array_equal(ed.doc.character.point_offset[r], before)
    pe.table.item(r, 3).setText("5.0")
    assert pe.save_character(tmp_path / "joe-edited.character.json")
    back = load_character(tmp_path / "joe-edited.character.json")
    assert back.point_offset[r][0] == pytest.approx(0.005)
    assert pe.add_point("mole", "skullbase", (30.0, 50.0, 80.0))
    assert pe.table.rowCount() == 56
    pe.table.setCurrentCell(55, 0)
    assert pe.remove_selected() and pe.table.rowCount() == 55
