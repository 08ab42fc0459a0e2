"""Sensitive-point editor > Save character...: moved and user points saved in the
character file and read back the same; never into the installed resources (pytest-qt)."""

import numpy as np
import pytest

from core.io.resources import characters_dir
from core.model.character import POINT_INDEX, ExtraPoint, load_character

pytestmark = pytest.mark.gui


@pytest.fixture
def win(editing_window, qtbot, lib, open_word):
    w = editing_window
    w.set_library(lib)
    open_word(w, "CHIN")
    qtbot.waitUntil(lambda: w.editing.doc is not None, timeout=20000)
    return w


def test_save_character_keeps_moved_and_user_points(win, tmp_path):
    pe = win.editing.points
    r = POINT_INDEX["menton_pt"]
    pe.table.item(r, 4).setText("-120.0")                        # chin moved by typing
    assert pe.add_point("mole", "skullbase", (30.0, 50.0, 80.0))
    assert pe.add_point("ring_tip", "r_ring3", (0.0, -20.0, 0.0))
    assert pe.save_character(tmp_path / "joe-mole")              # .character.json added
    back = load_character(tmp_path / "joe-mole.character.json")
    assert back.point_offset[r][1] == pytest.approx(-0.12)
    assert back.extra_points == [ExtraPoint("mole", "skullbase", (0.03, 0.05, 0.08)),
                                 ExtraPoint("ring_tip", "r_ring3", (0.0, -0.02, 0.0))]
    assert pe.table.rowCount() == 57


def test_save_character_refuses_the_installed_resources(win, qtbot):
    from app.error_dialog import open_error_boxes
    before = {p.name: p.read_bytes() for p in characters_dir().iterdir()}
    pe = win.editing.points
    assert not pe.save_character(characters_dir() / "Joe.character.json")
    assert {p.name: p.read_bytes() for p in characters_dir().iterdir()} == before
    qtbot.waitUntil(lambda: bool(open_error_boxes()), timeout=20000)
    assert "installed characters" in open_error_boxes()[0].text()


def test_default_folder_is_never_the_bundled_library(win, tmp_path):
    from pathlib import Path
    from app.editing.points_editor import character_path, default_folder
    assert default_folder(win.editing.doc) == Path.home()       # CHIN is in the bundled library
    assert character_path(tmp_path / "a.json").name == "a.character.json"
    assert character_path(tmp_path / "b.character.json").name == "b.character.json"


def test_a_pin_on_a_user_point_is_retargeted_and_shown(win, qtbot):
    ed = win.editing
    # once the clip is retargeted, edits are retargeted incrementally from that result: a
    # user point added then must still reach the engine (it once did not)
    qtbot.waitUntil(lambda: not win.runner.running and ed._base is not None, timeout=60000)
    k = POINT_INDEX["menton_pt"]
    chin = 1000.0 * ed.doc.character.point_offset[k]
    assert ed.points.add_point("mole", "skullbase", tuple(chin + (-30.0, 20.0, 0.0)))
    names = [ed.pins.b.itemData(i) for i in range(ed.pins.b.count())]
    assert names[-1] == "mole" and ed.pins.b.itemText(len(names) - 1) == "user point mole"
    ed.pins.a.setCurrentIndex(POINT_INDEX["r_carpal_distal_phalanx_2_tip"])
    ed.pins.b.setCurrentIndex(len(names) - 1)
    ed.curves.set_range(12, 30)
    assert ed.pins.pin_points()
    qtbot.waitUntil(lambda: not win.runner.running and win.result is not None
                    and win.result.clip.pins == ed.doc.clip.pins, timeout=120000)
    rel = [r for r in win.result.frame_info(20)["relations"] if r["kind"] == "pin"]
    assert rel and rel[0]["key"] == ["r_carpal_distal_phalanx_2_tip", "mole"]
    assert win.result.diagnostics["pin_warnings"] == []
    win.timeline.set_frame(20)                       # the panes and diagnostics show the frame
    win.retargeting.show_frame(20)
    qtbot.wait(50)


def test_typing_moves_a_user_point(win):
    pe = win.editing.points
    assert pe.add_point("mole", "skullbase", (30.0, 50.0, 80.0))
    pe.table.item(55, 4).setText("45.0")
    assert win.editing.doc.extra_points[0].offset == pytest.approx((0.03, 0.045, 0.08))
    pe.table.item(55, 2).setText("tail")                             # unknown joint: refused
    assert pe.table.item(55, 2).text() == "skullbase"
    win.actions_by_name["undo"].trigger()
    assert win.editing.doc.extra_points[0].offset == pytest.approx((0.03, 0.05, 0.08))
