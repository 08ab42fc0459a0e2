"""Widget tests (pytest-qt): timeline, library browser, target picker, diagnostics, errors."""

import sys

import numpy as np
import pytest

from app import diagnostics_model as dm
from app import settings
from app.diagnostics_panel import DiagnosticsPanel
from app.error_dialog import install_excepthook, one_line, open_error_boxes
from app.library_browser import LibraryBrowser
from app.target_picker import BVH_ITEM, FILE_ITEM, TargetPicker
from app.timeline import Timeline
from core.model.characters import bundled_names, get_character
from core.errors import FormatError
from core.retarget import retarget

from conftest import sweep_clip


# ---- timeline ----------------------------------------------------------------------
@pytest.fixture
def timeline(qtbot):
    t = Timeline()
    qtbot.addWidget(t)
    t.set_clip(10, 30.0)
    return t


def test_timeline_steps_and_clamps(timeline):
    seen = []
    timeline.frameChanged.connect(seen.append)
    timeline.step(1)
    timeline.step(1)
    assert timeline.frame == 2 and seen == [1, 2]
    timeline.last()
    assert timeline.frame == 9
    timeline.step(5)
    assert timeline.frame == 9
    timeline.first()
    timeline.step(-1)
    assert timeline.frame == 0
    assert "frame 1/10" in timeline.label.text()


def test_timeline_plays_to_the_end_without_loop(timeline, qtbot):
    timeline.loop_box.setChecked(False)
    timeline.set_speed(2.0)
    assert timeline.speed_box.currentText() == "2x"
    timeline.play()
    assert timeline.playing and timeline.play_button.text() == "Pause"
    qtbot.waitUntil(lambda: not timeline.playing, timeout=20000)
    assert timeline.frame == 9


def test_timeline_loops(timeline, qtbot):
    seen = []
    timeline.frameChanged.connect(seen.append)
    timeline.set_speed(2.0)
    timeline.play()
    qtbot.waitUntil(lambda: any(b < a for a, b in zip(seen, seen[1:])), timeout=20000)
    timeline.pause()
    assert not timeline.playing


# ---- library browser -------------------------------------------------------------
def test_browser_search_and_filter(qtbot, small_library):
    b = LibraryBrowser()
    qtbot.addWidget(b)
    b.set_library(small_library)
    assert sorted(b.visible_glosses()) == ["EYE", "FIGHT", "HESITATE", "HUMAN"]
    b.search.setText("fig")
    assert b.visible_glosses() == ["FIGHT"]
    b.search.setText("motion hum")  # matches the meaning
    assert b.visible_glosses() == ["HUMAN"]
    b.search.clear()
    b.contact.setCurrentIndex(b.contact.findData("hand-head"))
    assert b.visible_glosses() == ["EYE"]
    with qtbot.waitSignal(b.entryActivated, timeout=20000) as sig:
        b.select("eye")
    assert sig.args[0].gloss == "EYE"
    with pytest.raises(KeyError):
        b.select("NOPE")


def test_browser_double_click_opens_once(qtbot, small_library):
    from PySide6.QtCore import Qt
    b = LibraryBrowser()
    qtbot.addWidget(b)
    b.show()
    b.set_library(small_library)
    opened = []
    b.entryActivated.connect(lambda e: opened.append(e.gloss))
    item = b.tree.topLevelItem(1)
    rect = b.tree.visualItemRect(item)
    qtbot.mousePress(b.tree.viewport(), Qt.LeftButton, pos=rect.center())
    qtbot.mouseRelease(b.tree.viewport(), Qt.LeftButton, pos=rect.center())
    qtbot.mouseDClick(b.tree.viewport(), Qt.LeftButton, pos=rect.center())
    qtbot.mouseRelease(b.tree.viewport(), Qt.LeftButton, pos=rect.center())
    assert opened == [item.text(0)]


def test_browser_empty_library_explains(qtbot):
    b = LibraryBrowser()
    qtbot.addWidget(b)
    b.set_library(None, "nothing here")
    assert b.visible_glosses() == [] and b.empty_hint.text() == "nothing here"


# ---- target picker ---------------------------------------------------------------
def test_target_picker_lists_targets_and_files(qtbot, tmp_path):
    p = TargetPicker()
    qtbot.addWidget(p)
    items = [p.itemText(i) for i in range(p.count()) if p.itemText(i)]
    assert items == [n for n in bundled_names() if n != "Joe"] + [FILE_ITEM, BVH_ITEM]
    f = str(tmp_path / "Big.character.json")
    p.set_spec(f)
    assert p.current_spec() == f and p.currentText() == "Big.character.json"
    with qtbot.waitSignal(p.targetChosen, timeout=20000) as sig:
        p.activated.emit(p.findData("YuXin"))
    assert sig.args == ["YuXin"] and p.current_spec() == "YuXin"


# ---- diagnostics -----------------------------------------------------------------
def test_diagnostics_model_reads_relations_in_several_spellings():
    info = {"relations": [
        {"relation": "r-head", "key": ["r_carpal_distal_phalanx_2_tip", "pronasale_pt"], "d1": 0.02,
         "secondary": None, "d2": None, "weight": 1.0},
        {"name": "hands", "key_pair": ("l_palm_centre_pt", "r_palm_centre_pt"), "d1": [0.1],
         "secondary_pairs": [["l_thenar_pt", "r_thenar_pt"]], "d2": float("nan")},
        "garbage"],
        "r": {"G": 0.5, "G_terms": [0.1, 0.2, 0.3], "key_error": 0.004, "unreachable": True, "clamped": False}}
    rels = dm.relations(info)
    assert [r["relation"] for r in rels] == ["r-head", "hands"]
    assert rels[1]["d1"] == pytest.approx(0.1) and rels[1]["d2"] is None
    assert dm.highlight_pairs(info) == [
        ("key", "r_carpal_distal_phalanx_2_tip", "pronasale_pt", None),
        ("key", "l_palm_centre_pt", "r_palm_centre_pt", None),
        ("secondary", "l_thenar_pt", "r_thenar_pt", None)]
    (row,) = dm.side_rows(info)
    assert row["side"] == "right arm" and row["terms"] == [0.1, 0.2, 0.3] and row["unreachable"]


def test_clip_summary_counts_flags():
    diag = {"relations": [[], [{"relation": "hands"}], []],
            "r": {"G": np.array([1.0, np.nan, 0.5]), "key_error": np.array([np.nan, 0.01, 0.03]),
                  "unreachable": np.array([False, True, True]), "clamped": np.array([True, False, False])}}
    s = dm.clip_summary(diag, 3)
    assert s["frames_with_relations"] == 1
    assert s["right arm"] == {"max_key_error": pytest.approx(0.03), "mean_G": pytest.approx(0.75),
                              "unreachable_frames": 2, "clamped_frames": 1}


def test_diagnostics_panel_shows_a_real_result(qtbot):
    from app.demo_clip import demo_clip
    clip = demo_clip(60)
    result = retarget(clip, get_character("Joe"), get_character("Lisa"))
    frames = [i for i, r in enumerate(result.diagnostics["relations"]) if r]
    assert frames, "the demo clip should bring the hand near the head"
    panel = DiagnosticsPanel()
    qtbot.addWidget(panel)
    panel.set_result(result)
    panel.set_frame(frames[len(frames) // 2])
    text = panel.frame_text()
    assert "r-head" in text and "Key pair" in text and "alpha term" in text
    assert "Right arm" in text
    panel.set_result(None, "engine missing")
    assert panel.frame_text() == "" and panel.status.text() == "engine missing"


# ---- settings and errors ---------------------------------------------------------
def test_recent_files_newest_first_without_duplicates(_isolated_settings):
    for k in range(12):
        settings.add_recent(f"/x/{k}.sgclip")
    settings.add_recent("/x/5.sgclip")
    lst = settings.recent_files()
    assert lst[0] == "/x/5.sgclip" and len(lst) == settings.MAX_RECENT and len(set(lst)) == len(lst)
    assert str(_isolated_settings) in settings.settings().fileName()


def test_one_line_messages():
    assert one_line(FormatError("bad field", "/a/b.sgclip", 7)) == "/a/b.sgclip:7: bad field"
    assert one_line(ValueError("first\nsecond")) == "ValueError: first"
    assert len(one_line(RuntimeError("x" * 1000))) == 300
    assert one_line(FileNotFoundError(2, "No such file or directory", "/nope")) == \
        "No such file or directory: /nope"


def test_excepthook_shows_a_one_line_dialog(qtbot):
    old = sys.excepthook
    try:
        install_excepthook()
        try:
            raise ValueError("broken thing\nwith details")
        except ValueError as e:
            sys.excepthook(type(e), e, e.__traceback__)
        boxes = open_error_boxes()
        assert boxes and boxes[-1].text() == "ValueError: broken thing"
        for b in boxes:
            b.done(0)
        assert open_error_boxes() == []
    finally:
        sys.excepthook = old


def test_sweep_fixture_moves_the_right_hand():
    from core.model.kinematics import forward
    from core.model.character import POINT_INDEX
    pts = forward(get_character("Joe"), sweep_clip(10).dof).points
    tip = POINT_INDEX["r_carpal_distal_phalanx_3_tip"]
    assert np.linalg.norm(pts[-1, tip] - pts[0, tip]) > 0.3


def test_runner_delivers_only_the_latest_clip(qtbot):
    from app.retarget_runner import RetargetRunner
    runner = RetargetRunner()
    results, progress = [], []
    runner.done.connect(results.append)
    runner.progress.connect(progress.append)
    joe, lisa = get_character("Joe"), get_character("Lisa")
    runner.start(sweep_clip(60, gloss="FIRST"), joe, lisa)
    runner.start(sweep_clip(30, gloss="SECOND"), joe, lisa)
    qtbot.waitUntil(lambda: not runner.running, timeout=20000)
    assert runner.shutdown(10000)
    qtbot.wait(50)
    assert [r.clip.gloss for r in results] == ["SECOND"]
    assert progress and progress[-1] == 1.0 and all(0.0 <= p <= 1.0 for p in progress)
    assert not runner.cancel()


def test_retargeting_leaves_the_shared_thread_pool_at_normal_priority(qtbot):
    """The runner lowers its worker threads; Qt's global pool (batch, loading, review
    workers) must not inherit a lowered thread afterwards."""
    import os
    import threading

    from PySide6.QtCore import QThreadPool
    from superqt.utils import create_worker

    from app.retarget_runner import RetargetRunner
    runner = RetargetRunner()
    runner.start(sweep_clip(10), get_character("Joe"), get_character("Lisa"))
    qtbot.waitUntil(lambda: not runner.running, timeout=20000)
    assert runner.shutdown(10000)
    seen = []
    for _ in range(2 * max(QThreadPool.globalInstance().maxThreadCount(), 1)):
        w = create_worker(lambda: os.getpriority(os.PRIO_PROCESS, threading.get_native_id()),
                          _start_thread=False)
        w.returned.connect(seen.append)
        w.start()
        qtbot.waitUntil(lambda n=len(seen): len(seen) > n, timeout=20000)
    assert set(seen) == {os.getpriority(os.PRIO_PROCESS, 0)}


def test_a_looping_timeline_keeps_its_clock_over_the_wrap(qtbot):
    """Frame k is shown at k / fps on the wall clock, loop after loop: the wrap from the
    last frame to the first loses no time (restarting the clock there lost a timer tick's
    latency per loop, about 1 % of the frames of a 2 s clip)."""
    tl = Timeline()
    qtbot.addWidget(tl)
    tl.set_clip(10, 30.0)
    now = {"ms": 0.0}
    tl._elapsed_ms = lambda: now["ms"]
    tl.play()
    for ms, frame in [(100.0, 3), (350.0, 0), (400.0, 2), (690.0, 0), (705.0, 1), (1010.0, 0)]:
        now["ms"] = ms                  # a tick that comes late: 350 ms is frame 10.5, i.e. 0
        tl._tick()
        assert tl.frame == frame, (ms, tl.frame)
    tl.pause()
