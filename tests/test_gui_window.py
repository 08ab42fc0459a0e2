"""Issue 14, the window as a signer uses it: truthful diagnostics, layout, library, batch,
PNG export and capture (pytest-qt under Xvfb, the real engine and real files)."""

from pathlib import Path

import numpy as np
import pytest
from PySide6.QtCore import QRect, Qt
from PySide6.QtGui import QImage
from PySide6.QtWidgets import QApplication

from app.batch_dialog import BatchDialog
from app.capture.panel import with_extension
from app.error_dialog import open_error_boxes
from core.model.character import POINT_INDEX
from core.model.characters import get_character
from core.model.clip import load_clip
from core.model.kinematics import forward
from core.model.library import write_library

from conftest import sweep_clip, wait_open

pytestmark = pytest.mark.gui


def open_retargeted(w, qtbot, lib, gloss):
    w.set_library(lib)
    wait_open(qtbot, w, gloss)
    qtbot.waitUntil(lambda: w.result is not None, timeout=30000)


# ---- 1. truthful diagnostics --------------------------------------------------------
def test_clap_frame_1_diagnostics_are_the_distances_of_that_frame(make_window, qtbot, lib, joe):
    w = make_window()
    w.set_target("Lisa")
    open_retargeted(w, qtbot, lib, "CLAP")
    w.timeline.set_frame(0)
    rels = w.diagnostics.frame_relations
    assert rels, "CLAP frame 1 has the hand-hand relation"
    r = rels[0]
    a, b = r["key"][0]
    P = forward(joe, w.clip.dof[:1]).points[0]
    d_joe = float(np.linalg.norm(P[POINT_INDEX[a]] - P[POINT_INDEX[b]]))
    assert r["distances"]["key"]["source"] == pytest.approx(d_joe, abs=1e-9)
    Q = forward(get_character("Lisa"), w.result.clip.dof[:1]).points[0]
    d_ret = float(np.linalg.norm(Q[POINT_INDEX[a]] - Q[POINT_INDEX[b]]))
    assert r["distances"]["key"]["retargeted"] == pytest.approx(d_ret, abs=1e-9)
    text = w.diagnostics.frame_text()
    assert f"d1 on Joe, this frame: {100 * d_joe:.1f} cm" in text
    if abs(r["d1"] - d_joe) > 1e-6:       # the ramp borrowed the pair of a later frame: say so
        assert r["held"] is not None and "held from" in text


def test_library_selection_follows_the_open_word(make_window, qtbot, small_library):
    w = make_window()
    w.set_library(small_library)
    w.word_control.open_entry(small_library.entries[2])
    qtbot.waitUntil(lambda: w.clip is not None and w.clip.gloss == small_library.entries[2].gloss,
                    timeout=20000)
    assert w.browser.tree.currentItem().text(0) == small_library.entries[2].gloss
    w.set_clip(sweep_clip(5, gloss="ELSEWHERE"))
    assert w.browser.tree.selectedItems() == []


# ---- 3. layout --------------------------------------------------------------------
def test_window_fits_a_1280x720_screen_and_stays_usable(make_window, qtbot):
    from app import layout
    w = make_window()
    screen = QRect(0, 0, 1280, 720)
    layout.fit_to_screen(w, screen)
    qtbot.wait(50)
    QApplication.processEvents()
    assert screen.contains(w.frameGeometry().adjusted(1, 1, -1, -1)) or \
        (w.width() <= 1280 and w.height() <= 720)
    status = w.statusBar().geometry()
    assert status.bottom() <= w.height() and status.height() > 0
    vp = w.viewport.geometry()
    assert vp.width() >= 600 and vp.height() >= 250          # three panes still readable
    assert w.diagnostics_dock.height() >= 120 and w.library_dock.width() >= 200


def test_closed_dock_comes_back_from_the_view_menu_and_reset_layout(make_window, qtbot):
    w = make_window()
    if w.capture_dock is None:
        pytest.skip("capture panel not installed")
    w.capture_dock.close()
    w.diagnostics_dock.setFloating(True)
    assert not w.capture_dock.isVisible()
    assert w.panels_menu.menuAction() in w.menu("View").actions()
    assert w.actions_by_name["reset_layout"] in w.menu("View").actions()
    w.panels_menu.aboutToShow.emit()
    toggles = {a.text(): a for a in w.panels_menu.actions()}
    assert {"Library", "Capture", "Diagnostics"} <= set(toggles)
    toggles["Capture"].trigger()
    assert w.capture_dock.isVisible() or not w.capture_dock.isHidden()
    w.capture_dock.close()
    w.actions_by_name["reset_layout"].trigger()
    assert not w.capture_dock.isHidden() and not w.diagnostics_dock.isFloating()
    assert w.dockWidgetArea(w.diagnostics_dock) == Qt.BottomDockWidgetArea
    assert w.dockWidgetArea(w.capture_dock) == Qt.LeftDockWidgetArea


# ---- 4. library and batch -------------------------------------------------------
def test_enter_and_down_in_the_search_reach_the_only_match(make_window, qtbot, small_library):
    w = make_window()
    w.set_library(small_library)
    qtbot.keyClicks(w.browser.search, "fig")
    assert w.browser.visible_glosses() == ["FIGHT"]
    qtbot.keyClick(w.browser.search, Qt.Key_Down)
    assert w.browser.tree.currentItem().text(0) == "FIGHT"
    with qtbot.waitSignal(w.browser.entryActivated, timeout=20000) as sig:
        qtbot.keyClick(w.browser.search, Qt.Key_Return)
    assert sig.args[0].gloss == "FIGHT"
    qtbot.waitUntil(lambda: w.clip is not None and w.clip.gloss == "FIGHT", timeout=20000)


def test_batch_over_an_existing_library_asks_then_writes_a_new_version(qtbot, small_library, tmp_path):
    out = tmp_path / "out"
    old = write_library(out / "test-signs-susan", [sweep_clip(5, gloss="OLD")], name="old")
    dlg = BatchDialog(small_library, get_character("Joe"), str(out))
    qtbot.addWidget(dlg)
    for i in range(dlg.targets.count()):
        it = dlg.targets.item(i)
        it.setCheckState(Qt.Checked if it.text() == "Susan" else Qt.Unchecked)
    dlg.method.setCurrentIndex(dlg.method.findData("direct"))
    dlg.start()
    box = dlg.overwrite_box
    assert box is not None and dlg.state == "idle" and "already exist" in box.text()
    new = next(b for b in box.buttons() if b.text() == "New version")
    with qtbot.waitSignal(dlg.batchFinished, timeout=30000) as sig:
        new.click()
    assert sig.args == ["done"]
    assert dlg.written == [Path(f"{out}-2") / "test-signs-susan"]
    from core.model.library import load_library
    assert load_library(old.folder).glosses() == ["OLD"]          # the old one is untouched
    assert dlg.open_button.isEnabled()
    with qtbot.waitSignal(dlg.openResult, timeout=20000) as opened:
        dlg.open_button.click()
    assert opened.args == [dlg.written[0]]


def test_a_batch_library_says_it_is_retargeted_and_on_which_character(make_window, qtbot, small_library,
                                                                      tmp_path):
    from app.batch_job import batch_steps
    gen = batch_steps(small_library, get_character("Joe"), [get_character("Susan")], tmp_path, "direct")
    written = None
    while written is None:
        try:
            next(gen)
        except StopIteration as stop:
            written = stop.value
    w = make_window()
    w.files.open_batch_result(written[0])
    qtbot.waitUntil(lambda: w.clip is not None, timeout=30000)      # the library, then its first word
    assert "on Susan, retargeted from Joe" in w.browser.title.text()
    assert w.source.name == "Susan"
    assert w.viewport.title("source") == "Susan: retargeted from Joe"


# ---- 5. PNG export ------------------------------------------------------------------
def test_png_export_is_named_word_target_frame_with_a_caption(make_window, qtbot, small_library, tmp_path):
    from app.export_png import default_name
    w = make_window()
    w.set_target("Lisa")
    open_retargeted(w, qtbot, small_library, "EYE")
    w.timeline.set_frame(6)
    assert default_name(w.clip.gloss, w.target.name, w.timeline.frame) == "eye-lisa-007.png"
    caption = w.files.caption()
    assert "EYE" in caption and "Joe -> Lisa" in caption and "frame 7/12" in caption
    plain, captioned = tmp_path / "plain.png", tmp_path / "captioned"
    w.files.export_png(plain, caption=False)
    w.files.export_png(captioned, caption=True)
    a, b = QImage(str(plain)), QImage(str(captioned) + ".png")
    assert a.width() == b.width() and b.height() > a.height() + 10


# ---- 6. capture -----------------------------------------------------------------------
def test_named_take_saves_with_its_extension_on_the_standard_character(make_window, qtbot, tmp_path):
    w = make_window()
    panel = w.capture_panel
    if panel is None:
        pytest.skip("capture panel not installed")
    w.set_target("Lisa")
    from app.demo_clip import demo_clip
    w.set_clip(demo_clip(40), get_character("Susan"))          # the last clip is on another character
    qtbot.waitUntil(lambda: not w.runner.running, timeout=20000)
    panel.demo.setChecked(True)
    try:
        panel.connect_devices()
        qtbot.waitUntil(lambda: panel.session is not None, timeout=20000)
        qtbot.waitUntil(lambda: w._live, timeout=20000)
        assert w.viewport.actors["source"].character.name == "Joe"
        assert not any(w.viewport.actors[r].pairs for r in ("source", "direct", "retargeted"))
        assert "Live capture" in w.diagnostics.status.text() and w.diagnostics.frame_relations == []
        panel.gloss_edit.setText("MYSIGN")
        panel.meaning_edit.setText("my sign")
        panel.start_recording()
        qtbot.waitUntil(lambda: "frames" in panel.clock_label.text(), timeout=20000)
        qtbot.wait(600)
        assert panel.clock_label.text().startswith("\u25cf 00:0")
        take = panel.stop_recording()
        assert take.gloss == "MYSIGN" and take.meaning == "my sign" and take.character == "Joe"
        assert panel.save_take(tmp_path / "mytake")
    finally:
        panel.shutdown()
    saved = load_clip(tmp_path / "mytake.sgclip")
    assert saved.gloss == "MYSIGN" and saved.character == "Joe"
    assert with_extension("x.SGCLIP") == "x.SGCLIP" and with_extension("a.txt") == "a.txt.sgclip"


# ---- 2. the contact in view ------------------------------------------------------------
def display_xy(renderer, p):
    renderer.SetWorldPoint(*p, 1.0)
    renderer.WorldToDisplay()
    return np.array(renderer.GetDisplayPoint()[:2])


def inside_pane(renderer, xy, size):
    x0, y0, x1, y1 = renderer.GetViewport()
    w, h = size
    return x0 * w <= xy[0] <= x1 * w and y0 * h <= xy[1] <= y1 * h


def test_follow_contact_frames_both_key_points_in_every_pane(make_window, qtbot, lib):
    w = make_window()
    w.resize(1400, 850)
    w.set_target("Lisa")
    open_retargeted(w, qtbot, lib, "EYE")
    frames = [i for i, r in enumerate(w.result.diagnostics["relations"]) if r]
    w.actions_by_name["follow_contact"].setChecked(True)
    assert w.viewport.follow == "contact"
    vp = w.viewport
    size = vp.plotter.render_window.GetSize()
    for f in (frames[0], frames[len(frames) // 2], frames[-1]):
        w.timeline.set_frame(f)
        vp.render_now()
        for col, role in enumerate(("source", "direct", "retargeted")):
            a = vp.actors[role]
            keys = [(p, q) for kind, p, q, _ in a.pairs if kind == "key"]
            assert keys, f"frame {f}: {role} has its key pair"
            ren = vp.plotter.renderers[col]
            for p, q in keys:
                for name in (p, q):
                    xy = display_xy(ren, a.points[POINT_INDEX[name]])
                    assert inside_pane(ren, xy, size), (f, role, name, xy, ren.GetViewport())
    # at the contact the framing is close: the head fills much of the pane, not 40 px
    w.timeline.set_frame(frames[len(frames) // 2])
    vp.render_now()
    a = vp.actors["source"]
    ren = vp.plotter.renderers[0]
    top, chin = (display_xy(ren, a.points[POINT_INDEX[n]]) for n in ("skull_vertex_pt", "menton_pt"))
    assert top[1] - chin[1] > 0.3 * size[1]
    w.actions_by_name["follow_contact"].setChecked(False)
    assert w.viewport.follow is None


def test_face_and_hands_views_and_direct_copy_offset_label(make_window, qtbot, lib):
    w = make_window()
    w.set_target("Lisa")
    open_retargeted(w, qtbot, lib, "EYE")
    frames = [i for i, r in enumerate(w.result.diagnostics["relations"]) if r]
    w.timeline.set_frame(frames[len(frames) // 2])
    vp = w.viewport
    size = vp.plotter.render_window.GetSize()
    for action, names in (("cam_face", ("l_eye_pt", "r_eye_pt", "menton_pt")),
                          ("cam_hands", ("r_carpal_distal_phalanx_2_tip", "r_palm_centre_pt"))):
        w.actions_by_name[action].trigger()
        vp.render_now()
        for col, role in enumerate(("source", "direct", "retargeted")):
            ren = vp.plotter.renderers[col]
            for n in names:
                assert inside_pane(ren, display_xy(ren, vp.actors[role].points[POINT_INDEX[n]]), size)
    direct, source = vp.actors["direct"], vp.actors["source"]
    kind, p, q, _ = direct.pairs[0]
    d, d0 = 100 * direct.pair_distance(p, q), 100 * source.pair_distance(p, q)
    assert direct._distance_text(p, q) == f"{d:.1f} cm, {d - d0:+.1f}"
    labels = direct._labels.GetPointData().GetAbstractArray("labels")
    assert labels.GetValue(0) == f"{d:.1f} cm, {d - d0:+.1f}"


def test_wheel_zooms_toward_the_cursor(make_window, qtbot, small_library, open_word):
    from app.viewport import zoom_toward
    w = make_window()
    w.set_library(small_library)
    open_word(w, "EYE")
    vp = w.viewport
    vp.render_now()
    ren = vp.plotter.renderers[0]
    x0, y0, x1, y1 = ren.GetViewport()
    W, H = vp.plotter.render_window.GetSize()
    cursor = (int((x0 + 0.8 * (x1 - x0)) * W), int((y0 + 0.7 * (y1 - y0)) * H))
    cam = ren.GetActiveCamera()
    focal = np.array(cam.GetFocalPoint())
    ren.SetWorldPoint(*focal, 1.0)
    ren.WorldToDisplay()
    ren.SetDisplayPoint(cursor[0], cursor[1], ren.GetDisplayPoint()[2])
    ren.DisplayToWorld()
    under = np.array(ren.GetWorldPoint()[:3]) / ren.GetWorldPoint()[3]
    d0 = cam.GetDistance()
    zoom_toward(ren, *cursor, 1.5)
    assert cam.GetDistance() == pytest.approx(d0 / 1.5, rel=1e-6)
    assert np.abs(display_xy(ren, under) - cursor).max() < 2.0       # still under the cursor
    vp.iren_wheel = vp.plotter.iren.interactor
    vp.iren_wheel.SetEventPosition(*cursor)
    d1 = cam.GetDistance()
    vp.iren_wheel.InvokeEvent("MouseWheelForwardEvent")
    assert cam.GetDistance() < d1


# ---- 7. explain the numbers ------------------------------------------------------------
def test_tooltips_explain_g_its_terms_distances_flags_and_contact_classes(make_window, qtbot, lib):
    w = make_window()
    w.set_target("Lisa")
    open_retargeted(w, qtbot, lib, "EYE")
    frames = [i for i, r in enumerate(w.result.diagnostics["relations"]) if r]
    w.timeline.set_frame(frames[len(frames) // 2])
    tips = {}

    def walk(it):
        tips[it.text(0).strip()] = it.toolTip(0)
        for k in range(it.childCount()):
            walk(it.child(k))
    for k in range(w.diagnostics.frame_tree.topLevelItemCount()):
        walk(w.diagnostics.frame_tree.topLevelItem(k))
    assert "alpha 0.8" in tips["G"] and "orientation" in tips["alpha term"]
    assert "swivel" in tips["gamma term"] and tips["beta term"]
    assert "forward kinematics" in tips["d1 on Joe, this frame"] and tips["d2 on Joe, this frame"]
    assert "unreachable" in tips["Flags"] and "limit clamped" in tips["Flags"]
    row = next(i for i in range(w.browser.tree.topLevelItemCount())
               if w.browser.tree.topLevelItem(i).text(0) == "EYE")
    assert "head" in w.browser.tree.topLevelItem(row).toolTip(2)
    panel = w.capture_panel
    if panel is not None:
        assert "rest pose" in panel.align_button.toolTip() and ".sgclip" in panel.save_button.toolTip()
    assert w.actions_by_name["follow_contact"].toolTip() != "Follow the contact (F)"
    w.actions_by_name["looking_at"].trigger()
    box = w._looking_at_box
    assert box.isVisible() and "key pair" in box.text() and "Direct copy" in box.text()
    box.done(0)


# ---- 8. smoothness -----------------------------------------------------------------------
def test_a_frame_moves_vertices_in_place_one_actor_per_character(make_window, qtbot, small_library, open_word):
    w = make_window()
    qtbot.waitUntil(w.prewarmed, timeout=30000)            # bundled bodies prepared off the GUI thread
    from app.character_actor import _CACHE
    assert len(_CACHE) >= 6
    w.set_library(small_library)
    open_word(w, "EYE")
    a = w.viewport.actors["source"]
    # one draw call for the whole body: the full skin, or the light one while playing
    assert a.actors == [a.body.full.actor, a.body.light.actor] and a.body.actor is a.body.full.actor
    assert [x.GetVisibility() for x in a.actors] == [True, False]
    mesh = a.body.mesh
    vtk_points, n_cells = mesh.GetPoints().GetData(), mesh.GetNumberOfCells()
    before = np.array(a.body.full._xyz)
    w.timeline.set_frame(8)
    assert mesh.GetPoints().GetData() is vtk_points and mesh.GetNumberOfCells() == n_cells
    assert np.abs(np.array(a.body.full._xyz) - before).max() > 0.01      # the arm moved, in place
    # the hand's vertices sit where forward kinematics puts the wrist
    from core.model.skeleton import JOINT_INDEX
    j = JOINT_INDEX["r_wrist"]
    _, lo, hi = next(r for r in a.body.ranges if r[0] == j)
    pose = forward(a.character, w.clip.dof[8:9])
    expect = a.body.full.local[lo:hi] @ pose.rotations[0, j].T + pose.positions[0, j] - a.offset
    assert np.allclose(a.body.full._xyz[lo:hi], expect, atol=1e-5)


def test_bench_playback_runs_and_reports_every_number(tmp_path):
    import json
    from tools import bench_playback
    out = tmp_path / "bench.json"
    assert bench_playback.main(["--seconds", "0.3", "--words", "2", "--targets", "1", "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    for k in ("window_up_s", "playback_frames_per_s_three_characters", "longest_gui_stall_ms_open_word",
              "longest_gui_stall_ms_change_target", "longest_gui_stall_ms_batch_while_playing",
              "gui_thread_cpu_ms_per_shown_frame_playing", "frames_skipped_playing",
              "longest_gui_stall_ms_open_bvh"):
        assert isinstance(d[k], (int, float)) and d[k] >= 0
    assert d["batch_playing"]["state"] == "done"
    assert 0 < d["gui_thread_cpu_ms_per_shown_frame_playing"] <= d["cpu_ms_per_shown_frame_playing"]


def test_bench_playback_peer_runs_another_checkout_in_the_same_run(tmp_path):
    import json
    from pathlib import Path
    from tools import bench_playback
    out = tmp_path / "bench.json"
    root = Path(__file__).resolve().parents[1]
    assert bench_playback.main(["--seconds", "0.2", "--words", "1", "--targets", "1", "--json", str(out),
                                "--peer", str(root)]) == 0
    d = json.loads(out.read_text())
    assert d["peer"]["widget"] == d["widget"] and "peer" not in d["peer"]
    assert set(d["ratios_to_peer"]) == set(bench_playback.RATIOS)
    for k, r in d["ratios_to_peer"].items():
        assert r == round(d[k] / d["peer"][k], 2)


def test_a_target_file_is_loaded_off_the_gui_thread(make_window, qtbot, tmp_path):
    import threading
    from app import character_actor
    w = make_window()
    f = tmp_path / "Tall.character.json"
    get_character("Jali").copy(name="Tall").save(f)
    threads = []
    real = character_actor.prepared_body

    def spy(character):
        threads.append(threading.current_thread() is threading.main_thread())
        return real(character)
    character_actor.prepared_body = spy
    try:
        w.target_picker.targetChosen.emit(str(f))
        assert w.target.name != "Tall"                           # not yet: it loads in a worker
        qtbot.waitUntil(lambda: w.target.name == "Tall", timeout=20000)
    finally:
        character_actor.prepared_body = real
    assert threads and threads[0] is False                       # the body was built off the GUI thread
    assert w.viewport.actors["retargeted"].character is w.target
    w.target_picker.targetChosen.emit(str(tmp_path / "missing.character.json"))
    qtbot.waitUntil(lambda: bool(open_error_boxes()), timeout=20000)
    assert "no such file" in open_error_boxes()[-1].text() and w.target.name == "Tall"


@pytest.mark.parametrize("fails", [False, True])
def test_a_later_choice_wins_over_a_target_file_still_loading(make_window, qtbot, tmp_path,
                                                              monkeypatch, fails):
    """Picking a bundled target while a target file still loads: the user's later choice
    stays, and the superseded load's result -- or its error -- is dropped, not shown."""
    import threading
    from app import main_window
    from core.errors import FormatError
    w = make_window()
    qtbot.waitUntil(w.prewarmed, timeout=60000)
    f = tmp_path / "Tall.character.json"
    get_character("Jali").copy(name="Tall").save(f)
    gate, real = threading.Event(), main_window.load_prepared

    def held(spec):
        gate.wait(20)
        if fails:
            raise FormatError(f"{spec}: broken on purpose")
        return real(spec)
    monkeypatch.setattr(main_window, "load_prepared", held)
    w.target_picker.targetChosen.emit(str(f))
    worker = w._loading_target
    ended = []
    worker.finished.connect(lambda: ended.append(True))
    w.target_picker.targetChosen.emit("Lisa")                    # the later choice
    assert w.target.name == "Lisa"
    gate.set()
    qtbot.waitUntil(lambda: bool(ended), timeout=20000)          # its result was delivered first
    assert w.target.name == "Lisa" and w.target_picker.current_spec() == "Lisa"
    assert open_error_boxes() == []
