"""The main window: files, errors as dialogs, settings kept between runs, retargeting."""

from pathlib import Path

import numpy as np
import pytest

from app import settings
from app.error_dialog import open_error_boxes
from app.main_window import ENGINE_MISSING, MainWindow
from core.model.characters import get_character

from conftest import THIRD_PARTY_BVH, sweep_clip

BVH = THIRD_PARTY_BVH / "test_freebvh.bvh"
pytestmark = pytest.mark.gui


def test_starts_on_the_bundled_library_even_when_empty(make_window, qtbot):
    w = make_window(load_bundled=True)
    qtbot.waitUntil(lambda: w.browser.title.text() != "No library" or w.browser.empty_hint.isVisible(),
                    timeout=20000)
    assert open_error_boxes() == []
    assert w.viewport.actors["source"].character.name == "Joe"
    assert w.viewport.actors["retargeted"] is not None


def test_malformed_clip_gives_a_one_line_dialog(make_window, tmp_path, open_file):
    w = make_window()
    bad = tmp_path / "bad.sgclip"
    bad.write_bytes(b"\x00\xffnot json")
    open_file(w, bad)
    (box,) = open_error_boxes()
    assert "bad.sgclip" in box.text() and "\n" not in box.text() and "Traceback" not in box.text()
    box.done(0)
    garbage = tmp_path / "nan.sgclip"
    garbage.write_text('{"format": "signretarget-clip", "version": 1, "fps": 30, '
                       '"dof_names": ["r_elbow_flexion"], "frames": [[NaN]]}')
    open_file(w, garbage)
    assert "non-finite" in open_error_boxes()[-1].text()
    assert w.clip is None and settings.recent_files() == []


def test_open_clip_adds_to_recent_files_and_retargets(make_window, qtbot, tmp_path, open_file):
    w = make_window()
    path = tmp_path / "wave.sgclip"
    sweep_clip(20, gloss="WAVE").save(path)
    open_file(w, path)
    assert w.clip.gloss == "WAVE" and settings.recent_files()[0] == str(path)
    qtbot.waitUntil(lambda: not w.runner.running, timeout=20000)
    assert w.result is not None and w.result.clip.n_frames == 20
    assert w.diagnostics.status.text() == "Retargeted."
    w.files.fill_recent_menu()
    assert [a.text() for a in w.recent_menu.actions()] == [str(path)]


def test_open_bvh_plays_on_its_own_skeleton(make_window, qtbot, open_file):
    if not BVH.exists():
        pytest.skip("third-party BVH not available")
    w = make_window()
    open_file(w, BVH)
    assert w.source.name == "test_freebvh" and w.clip.n_frames > 1
    assert w.viewport.actors["source"].character is w.source
    qtbot.waitUntil(lambda: not w.runner.running, timeout=30000)
    w.set_target(str(BVH))  # a BVH skeleton as the target
    assert w.target.name == "test_freebvh" and w.target_picker.current_spec() == str(BVH)
    assert w.viewport.actors["retargeted"].character is w.target


def test_target_from_character_file_and_bad_target(make_window, tmp_path):
    w = make_window()
    f = tmp_path / "Tall.character.json"
    get_character("Jali").copy(name="Tall").save(f)
    w.set_target(str(f))
    assert w.target.name == "Tall" and w.target_picker.current_spec() == str(f)
    w.set_target(str(tmp_path / "missing.character.json"))
    assert w.target.name == "Tall"
    assert "no such file" in open_error_boxes()[-1].text()


def test_settings_are_kept_between_runs(make_window, qtbot):
    w = make_window()
    w.set_target("YuXin")
    w.actions_by_name["two_panes"].setChecked(True)
    w.actions_by_name["markers"].setChecked(True)
    w.timeline.set_speed(0.5)
    w.close()
    w2 = make_window()
    assert w2.target.name == "YuXin" and w2.target_picker.current_spec() == "YuXin"
    assert w2.viewport.two_panes and w2.viewport.markers_visible
    assert w2.timeline.speed == 0.5


def test_engine_failure_falls_back_to_the_direct_copy(make_window, qtbot):
    w = make_window()
    w.set_clip(sweep_clip(10))
    qtbot.waitUntil(lambda: not w.runner.running, timeout=20000)
    w.retargeting.on_error(ImportError("No module named 'core.retarget.pipeline'"))
    assert w.diagnostics.status.text() == ENGINE_MISSING
    assert open_error_boxes() == []
    w.retargeting.on_error(RuntimeError("solver exploded"))
    assert open_error_boxes()[-1].text() == "RuntimeError: solver exploded"


def test_pairs_are_highlighted_when_the_hand_meets_the_head(make_window, qtbot):
    from app.demo_clip import demo_clip
    w = make_window()
    w.set_clip(demo_clip(60))
    qtbot.waitUntil(lambda: w.result is not None, timeout=20000)
    frames = [i for i, r in enumerate(w.result.diagnostics["relations"]) if r]
    w.timeline.set_frame(frames[len(frames) // 2])
    a = w.viewport.actors["retargeted"]
    assert a.pairs and a.pair_actor.GetVisibility()
    kind, p, q, _ = a.pairs[0]
    assert kind == "key"
    assert "Key pair" in w.diagnostics.frame_text()
    w.timeline.set_frame(0)
    assert not w.viewport.actors["retargeted"].pairs


def test_about_and_shortcuts_boxes_do_not_block(make_window):
    w = make_window()
    w.show_about()
    assert "Ge et al." in w._about_box.text()
    w._about_box.done(0)
    w.show_shortcuts()
    assert "Space" in w._shortcut_box.text() and "Home" in w._shortcut_box.text()
    w._shortcut_box.done(0)


def test_batch_needs_a_library(make_window):
    w = make_window()
    w.open_batch_dialog()
    assert "library" in open_error_boxes()[-1].text()


def test_retarget_can_be_cancelled(make_window, qtbot):
    w = make_window()
    w.set_clip(sweep_clip(300))
    if w.runner.running:
        w.retargeting.cancel_retarget()
        assert not w.runner.running and "cancelled" in w.viewport.title("retargeted")
    assert np.allclose(w.viewport.poses["retargeted"].points, w.viewport.poses["direct"].points)


RUN_SCRIPT = """
import sys
from PySide6.QtCore import QSettings, QTimer
from PySide6.QtWidgets import QApplication
QSettings.setPath(QSettings.IniFormat, QSettings.UserScope, sys.argv[1])
app = QApplication(["signretarget"])
from app.main_window import MainWindow, run
seen = []
def close_all():
    for w in QApplication.topLevelWidgets():
        if isinstance(w, MainWindow):
            seen.append((w.isVisible(), w.viewport.actors["retargeted"] is not None))
            w.close()
    app.quit()
QTimer.singleShot(2000, close_all)
rc = run([])
print("RESULT", type(rc).__name__, rc, seen)
"""


def test_run_shows_the_window_and_returns_an_int(tmp_path):
    """``signretarget`` with no arguments: app.main_window.run creates, shows and execs.

    In a child process: after ``exec`` returns Qt is closing down and timers stop,
    which would break the tests that follow in this process.
    """
    import subprocess
    import sys
    root = Path(__file__).resolve().parents[1]
    p = subprocess.run([sys.executable, "-c", RUN_SCRIPT, str(tmp_path)], cwd=root,
                       capture_output=True, text=True, timeout=300)
    assert "RESULT int 0 [(True, True)]" in p.stdout, p.stdout + p.stderr
    assert p.returncode == 0 and "Traceback" not in p.stderr


def test_capture_dock_shows_live_poses_and_opens_takes(make_window):
    w = make_window()
    if w.capture_panel is None:
        pytest.skip("app.capture is not installed")
    assert w.capture_dock.windowTitle() == "Capture"
    before = w.viewport.actors["source"].points.copy()
    live = sweep_clip(5).dof[-1]
    w.capture_panel.pose.emit(live)
    after = w.viewport.actors["source"].points
    assert np.abs(after - before).max() > 0.2
    assert np.allclose(w.viewport.actors["direct"].points.shape, after.shape)
    if hasattr(w.capture_panel, "set_live_targets"):
        assert w.capture_panel.live_targets == ["Lisa"]
        w.set_target("YuXin")
        assert w.capture_panel.live_targets == ["YuXin"]
        before = w.viewport.actors["retargeted"].points.copy()
        w.capture_panel.retargeted.emit("Lisa", live)  # not the current target: ignored
        assert np.array_equal(w.viewport.actors["retargeted"].points, before)
        w.capture_panel.retargeted.emit("YuXin", live)
        assert np.abs(w.viewport.actors["retargeted"].points - before).max() > 0.1
    take = sweep_clip(15, gloss="TAKE")
    w.capture_panel.take_recorded.emit(take)
    assert w.clip is take and w.timeline.n_frames == 15
