"""The viewport under Xvfb: characters are drawn, the hands move, panes and export work."""

import warnings

import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QApplication

from app.main_window import MainWindow
from app.viewport import BACKGROUND

pytestmark = pytest.mark.gui


@pytest.fixture
def window(qtbot, small_library):
    w = MainWindow(load_bundled=False)
    qtbot.addWidget(w)
    w.resize(1400, 800)
    w.show()
    qtbot.waitExposed(w, timeout=20000)
    w.set_library(small_library)
    yield w
    w.close()


def pane_images(w, n=3):
    img = w.viewport.grab_image()
    width = img.shape[1] // n
    return [img[:, k * width:(k + 1) * width] for k in range(n)]


def drawn_pixels(pane):
    bg = np.array(BACKGROUND) * 255
    diff = np.abs(pane.astype(float) - bg).sum(axis=2)
    return int((diff > 30).sum())


def test_word_plays_and_every_pane_shows_a_character(window, qtbot, open_word):
    open_word(window, "EYE")
    assert window.clip.gloss == "EYE"
    panes = pane_images(window)
    for k, pane in enumerate(panes):
        frac = drawn_pixels(pane) / (pane.shape[0] * pane.shape[1])
        assert frac > 0.03, f"pane {k} looks blank ({frac:.3%} drawn)"
    window.timeline.play()
    qtbot.waitUntil(lambda: window.timeline.frame >= 5, timeout=20000)
    window.timeline.pause()
    assert window.viewport.frame == window.timeline.frame


def test_retargeted_hand_moves_between_frames(window, qtbot, open_word):
    open_word(window, "EYE")
    qtbot.waitUntil(lambda: not window.runner.running, timeout=20000)
    window.timeline.first()
    first = pane_images(window)[2].astype(int)
    pts0 = window.viewport.actors["retargeted"].points.copy()
    window.timeline.last()
    last = pane_images(window)[2].astype(int)
    pts1 = window.viewport.actors["retargeted"].points
    changed = (np.abs(first - last).sum(axis=2) > 30).sum()
    assert changed > 500, f"only {changed} pixels changed in the retargeted pane"
    from core.model.character import POINT_INDEX
    tip = POINT_INDEX["r_carpal_distal_phalanx_2_tip"]
    assert np.linalg.norm(pts1[tip] - pts0[tip]) > 0.2
    # the left hand does not move in this clip
    ltip = POINT_INDEX["l_carpal_distal_phalanx_2_tip"]
    assert np.linalg.norm(pts1[ltip] - pts0[ltip]) < 1e-6


def test_two_panes_hides_the_direct_copy(window, qtbot, open_word):
    open_word(window, "FIGHT")
    window.actions_by_name["two_panes"].trigger()
    assert window.viewport.two_panes
    panes = pane_images(window, 2)
    assert all(drawn_pixels(p) > 2000 for p in panes)
    window.actions_by_name["two_panes"].trigger()
    assert not window.viewport.two_panes


def test_camera_presets_change_the_view_and_export_png(window, tmp_path, open_word):
    open_word(window, "EYE")
    front = window.viewport.grab_image()
    window.actions_by_name["cam_side"].trigger()
    side = window.viewport.grab_image()
    assert (np.abs(front.astype(int) - side.astype(int)).sum(axis=2) > 30).sum() > 1000
    window.actions_by_name["cam_signer"].trigger()
    pos = np.array(window.viewport.plotter.renderers[0].camera.position)
    assert pos[2] > 0.5 and pos[1] > 0  # in front, above the shoulders (head height)
    out = tmp_path / "view.png"
    window.files.export_png(out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_markers_and_pairs_follow_the_frame(window, qtbot, open_word):
    open_word(window, "EYE")
    window.actions_by_name["markers"].setChecked(True)
    a = window.viewport.actors["source"]
    assert a.markers.GetVisibility()
    window.timeline.set_frame(6)
    assert np.allclose(np.asarray(a._pts.points), a.points)
    a.set_pairs([("key", "r_carpal_distal_phalanx_2_tip", "pronasale_pt", None)])
    assert a.pair_actor.GetVisibility()
    d = a.pair_distance("r_carpal_distal_phalanx_2_tip", "pronasale_pt")
    assert d > 0


def test_shortcuts_drive_the_timeline(window, qtbot, open_word):
    open_word(window, "EYE")
    window.activateWindow()
    with warnings.catch_warnings():  # no window manager under Xvfb: activate by hand
        warnings.simplefilter("ignore", DeprecationWarning)
        QApplication.setActiveWindow(window)
    window.viewport.plotter.setFocus()
    qtbot.keyClick(window.viewport.plotter, Qt.Key_End)
    assert window.timeline.frame == window.clip.n_frames - 1
    target = window.viewport.plotter
    qtbot.keyClick(target, Qt.Key_Home)
    assert window.timeline.frame == 0
    qtbot.keyClick(target, Qt.Key_Right)
    assert window.timeline.frame == 1
    qtbot.keyClick(target, Qt.Key_Left)
    assert window.timeline.frame == 0
    qtbot.keyClick(target, Qt.Key_Space)
    assert window.timeline.playing
    qtbot.keyClick(target, Qt.Key_Space)
    assert not window.timeline.playing


def test_the_standard_pane_title_is_whole_at_the_first_show(make_window, qtbot):
    """Issue 24.7: the title was fitted while the render window still had its size before the
    show, and stayed cut short ("Standard:...") in a pane wide enough for it."""
    w = make_window()
    ren = w.viewport.plotter.renderers[0]
    qtbot.waitUntil(lambda: ren.GetSize()[0] > 150, timeout=20000)
    w.viewport.render_now()
    title = w.viewport.titles[0]
    assert title.text == "Standard: Joe"
    assert title.actor.GetInput() == "Standard: Joe", title.actor.GetInput()


def test_follow_contact_keeps_the_heads_of_a_clip_without_signing(make_window, qtbot):
    """Issue 24.7: with Follow contact on and no contact nor signing hand (a BVH file's
    hanging arms), the view framed the hanging hands and cut the heads off; the heads stay
    in every pane, below the titles."""
    from conftest import sweep_clip
    from test_gui_pane_titles import title_clearance
    from app.viewport import _signing
    w = make_window()
    w.resize(1280, 720)
    clip = sweep_clip(12, gloss="REST")
    clip.dof[:] = 0.0                                   # the rest pose: arms hanging
    w.set_clip(clip)
    w.viewport.set_follow("contact")
    w.timeline.set_frame(5)
    qtbot.wait(50)
    assert not any(_signing(a.points) for a in w.viewport.actors.values() if a is not None)
    clear = title_clearance(w)
    assert min(clear) > 0, clear
