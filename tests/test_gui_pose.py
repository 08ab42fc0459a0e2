"""Pose mode in the real viewport (pytest-qt under Xvfb): clicks at the screen projection of
a bone pick its joint, Up/Down nudge it, a drag rotates it, a fingertip drag moves the hand
by IK, Ctrl+Z undoes, and "Pick on body" places a sensitive point where the body is clicked."""

import numpy as np
import pytest
from PySide6.QtCore import QEvent, QPoint, QPointF, Qt
from PySide6.QtGui import QMouseEvent
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication

from app.editing import pose_pick
from core.model.character import POINT_INDEX, POINT_NAMES, point_label
from core.model.kinematics import forward
from core.model.skeleton import JOINT_INDEX, JOINT_NAMES, dof

from conftest import sweep_clip

pytestmark = pytest.mark.gui
FRAME = 15
EL = dof("r_elbow_flexion")
TIP = POINT_INDEX["r_carpal_distal_phalanx_2_tip"]


def rooted_clip():
    """The sweep with root motion: 8 cm to the side, 4 cm forward, turned 20 degrees."""
    c = sweep_clip(30)
    c.root = np.zeros((30, 6))
    c.root[:, 0], c.root[:, 2], c.root[:, 4] = 0.08, 0.04, np.radians(20.0)
    return c


@pytest.fixture(params=["plain"])
def win(editing_window, tmp_path, qtbot, request, open_file):
    w = editing_window
    w.resize(1500, 900)
    (rooted_clip() if request.param == "rooted" else sweep_clip(30)).save(tmp_path / "sweep.sgclip")
    open_file(w, tmp_path / "sweep.sgclip")
    w.timeline.set_frame(FRAME)
    w.editing.pose.action.trigger()                    # Edit > Pose mode (P)
    w.viewport.render_now()
    return w


def pose_now(w):
    return forward(w.editing.doc.character, w.editing.doc.clip.dof[FRAME][None])


def screen_of(w, world):
    """Plotter-widget pixels of a point of the character's world frame (renderer's
    world-to-display transform)."""
    w.viewport.render_now()
    x, y = pose_pick.qt_xy(w.viewport, pose_pick.to_drawn(w.viewport, pose_now(w).points[0], world))
    return QPoint(round(x), round(y))


def bone_middle(w, joint, child):
    P = pose_now(w).positions[0]
    return 0.5 * (P[JOINT_INDEX[joint]] + P[JOINT_INDEX[child]])


def move(widget, p, mods=Qt.NoModifier, buttons=Qt.LeftButton):
    ev = QMouseEvent(QEvent.MouseMove, QPointF(p), QPointF(widget.mapToGlobal(p)),
                     Qt.NoButton, buttons, mods)
    QApplication.sendEvent(widget, ev)


def drag(widget, a, b, steps=8, mods=Qt.NoModifier):
    QTest.mousePress(widget, Qt.LeftButton, mods, a)
    for k in range(1, steps + 1):
        move(widget, a + (b - a) * (k / steps), mods)
        QTest.qWait(5)
    QTest.mouseRelease(widget, Qt.LeftButton, mods, b)


@pytest.mark.parametrize("win", ["plain", "rooted"], indirect=True)
def test_click_picks_the_joint_under_the_cursor(win):
    pm, plotter = win.editing.pose, win.viewport.plotter
    for joint, child, expect in (("r_elbow", "r_wrist", "r_elbow"), ("vc7", "skullbase", "vl1")):
        QTest.mouseClick(plotter, Qt.LeftButton, Qt.NoModifier, screen_of(win, bone_middle(win, joint, child)))
        assert pm.joint == expect
    assert pm.panel.joint == "vl1" and set(pm.panel.spins) == {dof("chest_flexion"), dof("chest_rotation"),
                                                               dof("chest_bend")}
    assert not win.isWindowModified()                  # a click selects, it changes nothing
    top = pose_now(win).points[0, POINT_INDEX["skull_vertex_pt"]] + [0.0, 0.3, 0.0]
    QTest.mouseClick(plotter, Qt.LeftButton, Qt.NoModifier, screen_of(win, top))   # above the head: camera
    assert pm.joint == "vl1"


def test_arrow_keys_nudge_within_limits_and_undo(win, qtbot):
    pm, plotter = win.editing.pose, win.viewport.plotter
    QTest.mouseClick(plotter, Qt.LeftButton, Qt.NoModifier, screen_of(win, bone_middle(win, "r_elbow", "r_wrist")))
    assert pm.joint == "r_elbow" and pm.col == EL
    doc = win.editing.doc
    q0 = doc.clip.dof.copy()
    win.activateWindow()
    qtbot.waitUntil(win.isActiveWindow, timeout=20000)     # window shortcuts need the active window
    plotter.setFocus()
    qtbot.keyClick(plotter, Qt.Key_Up)
    assert doc.clip.dof[FRAME, EL] == pytest.approx(q0[FRAME, EL] + np.radians(1.0))
    for _ in range(3):
        qtbot.keyClick(plotter, Qt.Key_Up, Qt.ShiftModifier)
    assert doc.clip.dof[FRAME, EL] == pytest.approx(q0[FRAME, EL] + np.radians(31.0))
    assert pm.panel.spins[EL].value() == pytest.approx(np.degrees(doc.clip.dof[FRAME, EL]), abs=0.05)
    for _ in range(20):
        qtbot.keyClick(plotter, Qt.Key_Up, Qt.ShiftModifier)
    assert doc.clip.dof[FRAME, EL] == doc.limits[EL, 1]          # clamped at 150 degrees
    assert doc.stack.index == 1 and win.isWindowModified()        # one series, one undo step
    qtbot.keyClick(plotter, Qt.Key_Z, Qt.ControlModifier)
    assert np.array_equal(doc.clip.dof, q0) and not win.isWindowModified()


def test_typed_value_is_keyed_and_clamped(win):
    pm = win.editing.pose
    pm.select("r_elbow")
    spin = pm.panel.spins[EL]
    assert (spin.minimum(), spin.maximum()) == (0.0, 150.0)
    spin.setValue(42.0)
    assert win.editing.doc.clip.dof[FRAME, EL] == pytest.approx(np.radians(42.0))
    assert win.editing.doc.stack.undo_text() == "Set right elbow flexion"


def test_drag_on_the_forearm_rotates_the_elbow_as_one_undo_step(win):
    plotter, doc = win.viewport.plotter, win.editing.doc
    q0 = doc.clip.dof.copy()
    a = screen_of(win, bone_middle(win, "r_elbow", "r_wrist"))
    drag(plotter, a, a + QPoint(-40, 0))
    assert win.editing.pose.joint == "r_elbow"
    assert doc.clip.dof[FRAME, EL] == pytest.approx(q0[FRAME, EL] - np.radians(20.0))
    assert doc.stack.index == 1
    win.actions_by_name["undo"].trigger()
    assert np.array_equal(doc.clip.dof, q0)


@pytest.mark.parametrize("win", ["plain", "rooted"], indirect=True)
def test_fingertip_drag_moves_the_hand_by_ik_and_ctrl_z_undoes(win, qtbot):
    plotter, doc, vp = win.viewport.plotter, win.editing.doc, win.viewport
    q0 = doc.clip.dof.copy()
    P = pose_now(win)
    grab = 0.5 * (P.positions[0, JOINT_INDEX["r_index3"]] + P.points[0, TIP])
    a = screen_of(win, grab)
    start = pose_now(win).points[0, TIP]
    drag(plotter, a, a + QPoint(40, 20))
    end = pose_now(win).points[0, TIP]
    assert doc.stack.index == 1 and doc.stack.undo_text().startswith("Drag right index fingertip")
    # the fingertip followed the mouse in the view plane: 40 px right, 20 px down on screen
    pts = pose_now(win).points[0]
    sx, sy = pose_pick.qt_xy(vp, pose_pick.to_drawn(vp, pts, start))
    ex, ey = pose_pick.qt_xy(vp, pose_pick.to_drawn(vp, pts, end))
    assert (ex - sx, ey - sy) == (pytest.approx(40, abs=1.5), pytest.approx(20, abs=1.5))
    n = np.asarray(vp.plotter.renderers[0].GetActiveCamera().GetDirectionOfProjection())
    R, _, _ = pose_pick.drawn_frame(vp, pts)
    assert abs(np.dot(R @ (end - start), n)) < 1e-3               # in the view plane
    lim = doc.limits
    assert np.all(doc.clip.dof[FRAME] >= lim[:, 0]) and np.all(doc.clip.dof[FRAME] <= lim[:, 1])
    win.activateWindow()
    qtbot.waitUntil(win.isActiveWindow, timeout=20000)
    qtbot.keyClick(plotter, Qt.Key_Z, Qt.ControlModifier)
    assert np.array_equal(doc.clip.dof, q0)


def test_pick_on_body_places_the_selected_sensitive_point(win):
    ed, pm = win.editing.points, win.editing.pose
    pm.action.trigger()                                 # works with pose mode off too
    name = "r_back_of_hand_pt"                          # on the wrist: moved onto the forearm
    ed.table.setCurrentCell(POINT_NAMES.index(name), 0)
    button = ed.findChild(type(pm.pick_button), "pickOnBody")
    button.click()
    assert pm.point_to_pick == name
    click = screen_of(win, bone_middle(win, "r_elbow", "r_wrist"))
    QTest.mouseClick(win.viewport.plotter, Qt.LeftButton, Qt.NoModifier, click)
    doc, k = win.editing.doc, POINT_INDEX[name]
    assert pm.point_to_pick is None and not button.isChecked()
    assert JOINT_NAMES[doc.character.point_joint[k]] == "r_elbow"
    P = pose_now(win)
    placed = P.points[0, k]
    x, y = pose_pick.qt_xy(win.viewport, pose_pick.to_drawn(win.viewport, P.points[0], placed))
    assert (x, y) == (pytest.approx(click.x(), abs=1.5), pytest.approx(click.y(), abs=1.5))  # under the cursor
    e, w = P.positions[0, JOINT_INDEX["r_elbow"]], P.positions[0, JOINT_INDEX["r_wrist"]]
    t = np.clip(np.dot(placed - e, w - e) / np.dot(w - e, w - e), 0, 1)
    assert 0.01 < np.linalg.norm(e + t * (w - e) - placed) < 0.06   # on the forearm's surface
    assert doc.stack.undo_text() == f"Pick {point_label(name)} on the body"
    row = POINT_NAMES.index(name)
    assert ed.table.item(row, 2).text() == "r_elbow"            # the table shows it
    assert win.viewport.actors["source"].character is doc.character   # redrawn with the moved point
    win.actions_by_name["undo"].trigger()
    assert JOINT_NAMES[doc.character.point_joint[k]] != "r_elbow"


def test_blend_fades_a_nudge_into_the_frames_around(win, qtbot):
    pm, doc = win.editing.pose, win.editing.doc
    pm.select("r_elbow")
    pm.panel.blend.setValue(5)
    q0 = doc.clip.dof.copy()
    win.actions_by_name["pose_up10"].trigger()
    d = np.degrees(doc.clip.dof[:, EL] - q0[:, EL])
    assert d[FRAME] == pytest.approx(10.0)
    assert 0 < d[FRAME - 5] < d[FRAME - 1] < 10 and np.all(d[FRAME + 6:] == 0) and np.all(d[:FRAME - 5] == 0)
    assert doc.stack._done[-1].frames == (FRAME - 5, FRAME + 5)


def test_selected_joint_is_tinted_and_untinted(win):
    pm = win.editing.pose
    body = win.viewport.actors["source"].body
    rgb0 = np.asarray(body.mesh.point_data["rgb"]).copy()
    pm.select("r_elbow")
    (_j, a, b), = [r for r in body.ranges if JOINT_NAMES[r[0]] == "r_elbow"]
    rgb = np.asarray(body.mesh.point_data["rgb"])
    assert np.all(rgb[a:b] == (255, 140, 0))
    assert np.array_equal(np.delete(rgb, np.s_[a:b], 0), np.delete(rgb0, np.s_[a:b], 0))
    pm.action.trigger()                                  # pose mode off: nothing selected
    assert pm.joint is None and np.array_equal(np.asarray(body.mesh.point_data["rgb"]), rgb0)


def test_pose_mode_without_a_clip_does_nothing(editing_window):
    w = editing_window
    w.editing.pose.action.trigger()
    w.viewport.render_now()
    p = w.viewport.plotter
    QTest.mouseClick(p, Qt.LeftButton, Qt.NoModifier, QPoint(p.width() // 6, p.height() // 2))
    w.editing.pose.select("r_elbow")
    assert w.editing.pose.joint is None and w.editing.doc is None


def test_hover_says_what_a_drag_would_do(win):
    a = screen_of(win, bone_middle(win, "r_elbow", "r_wrist"))
    move(win.viewport.plotter, a, buttons=Qt.NoButton)
    assert win.statusBar().currentMessage().startswith("right elbow: click to select, drag to turn it")
    assert win.editing.pose.joint is None                 # hovering selects nothing


def test_drag_out_of_reach_shows_the_target_and_says_so(win, qtbot):
    plotter, doc, pm = win.viewport.plotter, win.editing.doc, win.editing.pose
    P = pose_now(win)
    a = screen_of(win, 0.5 * (P.positions[0, JOINT_INDEX["r_index3"]] + P.points[0, TIP]))
    QTest.mousePress(plotter, Qt.LeftButton, Qt.NoModifier, a)
    move(plotter, a + QPoint(400, 0))
    assert pm.target_marker.actor.GetVisibility()
    assert win.statusBar().currentMessage().startswith("Out of reach within the joint limits")
    QTest.mouseRelease(plotter, Qt.LeftButton, Qt.NoModifier, a + QPoint(400, 0))
    assert not pm.target_marker.actor.GetVisibility()
    q = doc.clip.dof[FRAME]
    assert doc.stack.index == 1 and np.all(q >= doc.limits[:, 0]) and np.all(q <= doc.limits[:, 1])


def test_no_pick_while_the_pane_shows_another_pose(win):
    """A live capture pose drawn over the clip: clicks turn the camera, nothing is edited."""
    pm, vp = win.editing.pose, win.viewport
    a = screen_of(win, bone_middle(win, "r_elbow", "r_wrist"))
    vp.show_pose("source", np.zeros(win.editing.doc.clip.dof.shape[1]))
    vp.render_now()
    assert not pose_pick.shows_motion(vp, pose_now(win).points[0])
    drag(vp.plotter, a, a + QPoint(-40, 0))
    assert pm.joint is None and win.editing.doc.stack.index == 0


def test_reset_joint_puts_the_opened_values_back(win):
    pm, doc = win.editing.pose, win.editing.doc
    q0 = doc.clip.dof.copy()
    pm.select("r_elbow")
    win.actions_by_name["pose_up10"].trigger()
    pm.select("r_shoulder")
    win.actions_by_name["pose_down10"].trigger()
    pm.select("r_elbow")
    pm.panel.reset.click()
    assert np.array_equal(doc.clip.dof[:, EL], q0[:, EL])
    assert not np.array_equal(doc.clip.dof, q0)                  # the shoulder keeps its edit
    assert win.actions_by_name["undo"].text() == "&Undo Reset right elbow"


def test_pose_bench_measures_each_stage(qtbot, tmp_path, monkeypatch):
    from tools import bench_pose as pose_bench
    monkeypatch.setenv("SIGNRETARGET_RECOVERY_DIR", str(tmp_path / "recovery"))
    res = pose_bench.summary(pose_bench.run(QApplication.instance(), 2))
    assert set(res) == {"pick", "drag_point", "push", "render"}
    assert all(d["wall"]["p95"] >= d["wall"]["p50"] > 0 for d in res.values())
