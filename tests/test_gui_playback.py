"""Issue 14, smooth playback: the native viewport, frame-due ticks, diagnostics while
playing, root motion in the viewport, and the window at scale 2 on 2560x1600
(pytest-qt under Xvfb; the scale-2 check runs the window in its own Xvfb)."""

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PySide6.QtWidgets import QApplication

from app.native_view import NativeInteractor, grab_window
from app.viewport import BACKGROUND
from core.model.character import POINT_INDEX
from core.model.kinematics import forward
from core.model.root import apply_root

from conftest import sweep_clip

pytestmark = pytest.mark.gui
ROOT = Path(__file__).resolve().parents[1]


def walking_clip(n=20):
    """The sweep clip walking 0.4 m to the signer's left and turning 90 degrees left."""
    clip = sweep_clip(n, gloss="WALK")
    t = np.linspace(0.0, 1.0, n)
    root = np.zeros((n, 6))
    root[:, 0] = 0.4 * t
    root[:, 4] = np.radians(90.0) * t
    clip.root = root
    return clip


def viewport_pixels(w):
    """How many pixels of the whole window's screenshot, inside the viewport, are not
    background (what a user sees there)."""
    img = grab_window(w).toImage()
    vp = w.viewport.plotter
    top_left = vp.mapTo(w, vp.rect().topLeft())
    dpr = img.devicePixelRatio()
    x0, y0 = int(top_left.x() * dpr), int(top_left.y() * dpr)
    x1, y1 = x0 + int(vp.width() * dpr), y0 + int(vp.height() * dpr)
    ptr = img.convertToFormat(img.Format.Format_RGB888)
    arr = np.frombuffer(ptr.constBits(), np.uint8).reshape(ptr.height(), ptr.bytesPerLine())
    arr = arr[:, :3 * ptr.width()].reshape(ptr.height(), ptr.width(), 3)[y0:y1, x0:x1]
    return int((np.abs(arr.astype(float) - np.array(BACKGROUND) * 255).sum(axis=2) > 30).sum())


def test_viewport_is_one_native_render_window_with_three_panes(make_window, qtbot):
    w = make_window()
    if QApplication.instance().platformName() != "xcb":
        pytest.skip("the native viewport is tested on X11")
    plotter = w.viewport.plotter
    assert isinstance(plotter, NativeInteractor)
    rw = plotter.render_window
    # the three panes, after the one renderer that clears the whole window for them
    # (app.viewport.one_clear: one clear instead of three scissored ones)
    assert rw.GetRenderers().GetNumberOfItems() == 4
    assert rw.GetRenderers().GetItemAsObject(0) is w.viewport._background
    assert [rw.GetRenderers().GetItemAsObject(k) for k in (1, 2, 3)] == list(plotter.renderers)
    assert not any(r.GetErase() for r in plotter.renderers)
    assert rw.GetMultiSamples() <= 1 and not rw.GetLineSmoothing() and not rw.GetPolygonSmoothing()
    assert all(not r.GetUseDepthPeeling() for r in plotter.renderers)
    w.set_clip(sweep_clip(12))
    w.viewport.render_now()
    # the screenshot of the whole window shows the characters (Qt alone cannot read a
    # native OpenGL window: grab_window paints the render in)
    assert viewport_pixels(w) > 0.05 * w.viewport.plotter.width() * w.viewport.plotter.height()


def test_one_whole_window_clear_draws_what_three_pane_clears_draw(make_window, qtbot):
    """The background renderer's one clear gives the picture each pane's own clear gave,
    with three panes and with two."""
    w = make_window()
    w.set_clip(sweep_clip(12))
    w.viewport.set_frame(5)
    vp = w.viewport
    for two in (False, True):
        vp.set_two_panes(two)
        one = vp.grab_image().astype(int)
        vp._background.SetDraw(False)
        for r in vp.plotter.renderers:
            r.SetErase(True)
        three = vp.grab_image().astype(int)
        vp._background.SetDraw(True)
        for r in vp.plotter.renderers:
            r.SetErase(False)
        assert (np.abs(one - np.array(BACKGROUND) * 255).max(axis=2) > 30).mean() > 0.02  # figures drawn
        assert np.abs(one - three).max() <= 2, two


def test_playback_timer_waits_for_the_next_frame(make_window, qtbot):
    w = make_window()
    w.set_clip(sweep_clip(40))
    w.timeline.set_speed(0.1)            # 3 frames/s: the next frame is due in about 333 ms
    t0 = time.perf_counter()
    w.timeline.play()
    left = w.timeline._timer.remainingTime()
    spent_ms = 1000.0 * (time.perf_counter() - t0)   # play() draws the light bodies: not free
    assert w.timeline.playing
    assert 333 - spent_ms - 5 <= left <= 340        # due at the next frame, not a short fixed tick
    qtbot.waitUntil(lambda: w.timeline.frame >= 1, timeout=20000)
    assert w.timeline._timer.isActive() and w.timeline._timer.remainingTime() <= 340
    w.timeline.pause()
    assert not w.timeline._timer.isActive()


def test_light_bodies_while_playing_full_detail_when_paused(make_window, qtbot):
    w = make_window()
    clip = sweep_clip(60)
    w.set_clip(clip)
    body = w.viewport.actors["retargeted"].body
    assert body.shown is body.full and body.light.mesh.n_cells < 0.6 * body.full.mesh.n_cells
    w.timeline.play()
    assert all(a.body.shown is a.body.light and not a.body.full.actor.GetVisibility()
               and a.body.light.actor.GetVisibility() for a in w.viewport.actors.values())
    qtbot.waitUntil(lambda: w.timeline.frame >= 3, timeout=20000)
    w.timeline.pause()
    # paused: every pane shows the full body, posed at the frame shown
    k = w.timeline.frame
    for role, a in w.viewport.actors.items():
        assert a.body.shown is a.body.full and a.body.full.actor.GetVisibility()
        assert not a.body.light.actor.GetVisibility()
        pose = w.viewport.poses[role]
        _, lo, hi = a.body.full.ranges[-1]
        j = a.body.full.ranges[-1][0]
        expect = a.body.full.local[lo:hi] @ pose.rotations[k, j].T + pose.positions[k, j] - a.offset
        assert np.allclose(a.body.full._xyz[lo:hi], expect, atol=1e-5)
    # a character put in while playing starts light
    w.timeline.play()
    w.set_target("Susan")
    assert w.viewport.actors["direct"].body.shown is w.viewport.actors["direct"].body.light
    w.timeline.pause()


def test_a_pane_showing_the_same_frame_is_not_posed_again(make_window, qtbot):
    w = make_window()
    w.set_clip(sweep_clip(20))
    qtbot.waitUntil(lambda: not w.runner.running, timeout=30000)
    vp = w.viewport
    vp.set_frame(5)
    stamps = {r: a.body.full.mesh.GetPoints().GetMTime() for r, a in vp.actors.items()}
    vp.set_frame(5)
    assert {r: a.body.full.mesh.GetPoints().GetMTime() for r, a in vp.actors.items()} == stamps
    vp.set_frame(6)
    assert all(a.body.full.mesh.GetPoints().GetMTime() > stamps[r] for r, a in vp.actors.items())
    # a one-frame motion in one pane holds its frame: only the others move
    vp.set_motion("direct", w.clip.dof[:1])
    vp.set_frame(7)
    held = vp.actors["direct"].body.full.mesh.GetPoints().GetMTime()
    vp.set_frame(8)
    assert vp.actors["direct"].body.full.mesh.GetPoints().GetMTime() == held
    assert vp.actors["source"].body.full.mesh.GetPoints().GetMTime() > held


def test_pair_labels_keep_their_text_until_it_changes(make_window, qtbot):
    w = make_window()
    w.set_clip(sweep_clip(20))
    vp = w.viewport
    a = vp.actors["source"]
    pairs = [("key", "r_carpal_distal_phalanx_2_tip", "r_eye_pt", "fixed"),
             ("secondary", "r_distal_phalanx_2_pad_pt", "r_eye_pt", None)]
    vp.set_frame(3, pairs)
    labels = a._labels.GetPointData().GetAbstractArray("labels")
    assert [labels.GetValue(i) for i in range(2)] == ["fixed", "2nd " + a._distance_text(*pairs[1][1:3])]
    vp.set_frame(3, pairs)                                  # same frame, same texts: the same array
    assert a._labels.GetPointData().GetAbstractArray("labels") is labels
    vp.set_frame(15, pairs)                                 # the hand moved: a new distance
    assert a._labels.GetPointData().GetAbstractArray("labels").GetValue(1) == \
        "2nd " + a._distance_text(*pairs[1][1:3])
    mids = np.array(a._labels.points)
    ends = a.points[[POINT_INDEX[n] for n in pairs[0][1:3]]]
    assert np.allclose(mids[0], ends.mean(axis=0) + [0.0, 0.03, 0.0])
    assert np.allclose(np.array(a._lines.points)[:2], ends)
    vp.set_frame(15, [])
    assert not a.pair_actor.GetVisibility() and not a.label_actor.GetVisibility()


def test_pane_titles_are_handed_to_vtk_only_when_changed(make_window, qtbot):
    w = make_window()
    vp = w.viewport
    vp.set_title("direct", "Lisa: direct copy")
    assert vp.title("direct") == "Lisa: direct copy"
    t = vp.titles[1].actor
    stamp = t.GetMTime()
    vp.set_title("direct", "Lisa: direct copy")
    assert t.GetMTime() == stamp


def test_diagnostics_follow_playback_and_show_the_exact_frame_on_pause(make_window, qtbot, lib, open_word):
    w = make_window()
    w.set_library(lib)
    open_word(w, "EYE")
    qtbot.waitUntil(lambda: w.result is not None, timeout=30000)
    w.timeline.play()
    qtbot.waitUntil(lambda: w.timeline.frame >= 8, timeout=20000)
    qtbot.waitUntil(lambda: "Frame: 1\n" not in w.diagnostics.frame_text() + "\n", timeout=20000)
    w.timeline.pause()
    assert w.diagnostics.frame_text().startswith(f"Frame: {w.timeline.frame + 1}\n")


def test_root_motion_moves_the_characters_and_the_camera_follows(make_window, qtbot):
    w = make_window()
    clip = walking_clip()
    w.set_clip(clip)
    qtbot.waitUntil(lambda: not w.runner.running, timeout=30000)
    vp = w.viewport
    assert vp.root_motion and w.actions_by_name["root_motion"].isChecked()
    vp.set_camera("front")
    src = vp.actors["source"]
    fixed = forward(src.character, clip.dof).points
    vp.set_frame(0)
    focal0 = np.asarray(vp.plotter.renderers[0].camera.focal_point)
    vp.set_frame(clip.n_frames - 1)
    moved = apply_root(clip.root, fixed, src.character.offsets[0])[-1] - src.offset
    assert np.allclose(src.points, moved, atol=1e-9)
    assert not np.allclose(src.points, fixed[-1] - src.offset, atol=1e-3)   # it walked and turned
    focal1 = np.asarray(vp.plotter.renderers[0].camera.focal_point)
    assert np.allclose(focal1 - focal0, clip.root[-1, :3] - clip.root[0, :3], atol=1e-9)
    # the retargeted pane carries the root motion too (scaled by the hip heights)
    ret = vp.actors["retargeted"]
    if w.result is not None:
        assert w.result.clip.root is not None
        assert not np.allclose(ret.points, forward(ret.character, w.result.clip.dof).points[-1] - ret.offset,
                               atol=1e-3)
    # View > Root motion off pins the pelvis, and the camera comes back
    w.actions_by_name["root_motion"].setChecked(False)
    assert np.allclose(src.points, fixed[-1] - src.offset, atol=1e-9)
    assert np.allclose(np.asarray(vp.plotter.renderers[0].camera.focal_point), focal0, atol=1e-9)
    w.actions_by_name["root_motion"].setChecked(True)
    assert np.allclose(src.points, moved, atol=1e-9)


@pytest.mark.skipif(not shutil.which("xvfb-run") or not sys.platform.startswith("linux"),
                    reason="needs xvfb-run (Linux)")
def test_window_at_scale_2_fits_a_2560x1600_screen(tmp_path):
    script = tmp_path / "scale2.py"
    script.write_text(SCALE_2_SCRIPT)
    env = dict(os.environ, QT_SCALE_FACTOR="2", QT_API="pyside6", QT_QPA_PLATFORM="xcb",
               PYTHONPATH=os.pathsep.join([str(ROOT), str(ROOT / "tests")]))
    env.pop("DISPLAY", None)
    run = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 2560x1600x24", sys.executable, str(script),
                          str(tmp_path / "scale2.png")], env=env, capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    r = json.loads(run.stdout.strip().splitlines()[-1])
    assert r["dpr"] == 2.0 and r["avail"][2:] == [1280, 800]     # 2560x1600 device pixels
    ax, ay, aw, ah = r["avail"]
    fx, fy, fw, fh = r["frame"]
    assert ax <= fx and ay <= fy and fx + fw <= ax + aw and fy + fh <= ay + ah
    assert all(r["visible"].values()), r["visible"]
    vw, vh = r["viewport"]
    assert vw >= 600 and vh >= 300                                  # panes big enough to use
    assert r["render_size"] == [2 * vw, 2 * vh]                    # drawn in device pixels: crisp
    assert r["drawn_share"] > 0.05


SCALE_2_SCRIPT = '''
import json, sys, tempfile, time
from PySide6.QtCore import QSettings
from PySide6.QtWidgets import QApplication
QSettings.setPath(QSettings.IniFormat, QSettings.UserScope, tempfile.mkdtemp())
qapp = QApplication(["scale2"])
from app.main_window import MainWindow
from conftest import sweep_clip
from test_gui_playback import viewport_pixels

w = MainWindow(load_bundled=False)
w.show()
for _ in range(30):
    qapp.processEvents(); time.sleep(0.01)
w.set_clip(sweep_clip(12))
w.viewport.render_now()
qapp.processEvents()
avail, fg = w.screen().availableGeometry(), w.frameGeometry()
screen_rect = w.screen().geometry()
def on_screen(widget):
    g = widget.rect().translated(widget.mapToGlobal(widget.rect().topLeft()))
    return widget.isVisible() and screen_rect.contains(g)
vp = w.viewport.plotter
print(json.dumps({"avail": [avail.x(), avail.y(), avail.width(), avail.height()],
                  "frame": [fg.x(), fg.y(), fg.width(), fg.height()],
                  "dpr": w.devicePixelRatioF(), "render_size": list(vp.render_window.GetSize()),
                  "viewport": [vp.width(), vp.height()],
                  "visible": {"viewport": on_screen(vp), "timeline": on_screen(w.timeline),
                              "status bar": on_screen(w.statusBar()), "library": on_screen(w.browser)},
                  "drawn_share": viewport_pixels(w) / (vp.width() * vp.height() * 4)}))
w.close()
'''


def test_qopengl_fallback_draws_the_characters_too(make_window, qtbot, monkeypatch):
    """Where VTK cannot draw into a native window (Wayland) -- or when asked -- the
    viewport is pyvistaqt's QOpenGLWidget interactor, and works the same."""
    from pyvistaqt import QtInteractor
    from app.native_view import WIDGET_ENV
    monkeypatch.setenv(WIDGET_ENV, "qopengl")
    w = make_window()
    assert isinstance(w.viewport.plotter, QtInteractor)
    w.set_clip(walking_clip(12))
    w.viewport.set_frame(11)
    assert viewport_pixels(w) > 0.05 * w.viewport.plotter.width() * w.viewport.plotter.height()
