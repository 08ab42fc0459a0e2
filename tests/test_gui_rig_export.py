"""File > Export on rig...: the open word written on a real third-party rig (pytest-qt
under Xvfb), the same as ``signretarget retarget --target RIG.bvh --layout rig``."""

import numpy as np
import pytest

from core.cli import main
from core.formats.bvh import reader as B
from core.io.resources import library_dir

from conftest import THIRD_PARTY_BVH

RIG = THIRD_PARTY_BVH / "test_freebvh.bvh"     # a Mixamo rig, 54 joints
pytestmark = [pytest.mark.gui,
              pytest.mark.skipif(not RIG.exists(), reason="the shared third-party BVH files are absent")]


@pytest.fixture
def win(editing_window, qtbot, lib, open_word):
    w = editing_window
    w.set_library(lib)
    open_word(w, "CHIN")
    qtbot.waitUntil(lambda: w.editing.doc is not None, timeout=20000)
    return w


def _export(win, qtbot, out, retarget=True):
    rx = win.editing.rig_export
    with qtbot.waitSignal(rx.exported, timeout=120000) as sig:
        assert rx.start(RIG, out, retarget=retarget)
    return sig.args


def test_export_on_rig_matches_the_cli(win, qtbot, tmp_path):
    assert win.actions_by_name["export_rig"].isEnabled()
    path, notes = _export(win, qtbot, tmp_path / "chin")          # .bvh added
    assert path == tmp_path / "chin.bvh" and notes == []
    from app import settings
    assert settings.value("export/rig", "") == str(RIG)            # the next dialog starts there
    rig, got = B.read_bvh(RIG), B.read_bvh(path)
    assert [j.name for j in got.joints] == [j.name for j in rig.joints]
    assert [j.channels for j in got.joints] == [j.channels for j in rig.joints]
    assert got.n_frames == win.editing.doc.clip.n_frames
    assert main(["retarget", str(library_dir() / "chin.sgclip"), "--target", str(RIG),
                 "-o", str(tmp_path / "cli.bvh"), "--layout", "rig"]) == 0
    assert np.allclose(got.frames, B.read_bvh(tmp_path / "cli.bvh").frames, atol=1e-4)


def test_export_on_rig_after_an_edit_direct_copy_and_cancel(win, qtbot, tmp_path):
    from core.editing import SetKeys
    from core.model.skeleton import dof
    ed = win.editing
    el = dof("r_elbow_flexion")
    ed.push(SetKeys(ed.doc, range(ed.doc.clip.n_frames), [el],
                    (ed.doc.clip.dof[:, el] - 0.3)[:, None]))
    edited, _ = _export(win, qtbot, tmp_path / "edited.bvh")
    plain, _ = _export(win, qtbot, tmp_path / "direct.bvh", retarget=False)
    a, b = B.read_bvh(edited).frames, B.read_bvh(plain).frames
    assert a.shape == b.shape and not np.allclose(a, b)            # retargeted != direct copy
    rx = ed.rig_export
    with qtbot.waitSignal(rx.finished, timeout=60000):
        rx.start(RIG, tmp_path / "cancelled.bvh")
        rx.cancel()
    assert not rx.running and not (tmp_path / "cancelled.bvh").exists()


def test_export_on_a_bad_rig_is_one_line(win, qtbot, tmp_path):
    from app.error_dialog import open_error_boxes
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n")
    rx = win.editing.rig_export
    with qtbot.waitSignal(rx.failed, timeout=60000) as sig:
        rx.start(bad, tmp_path / "x.bvh")
    assert "bad.bvh" in str(sig.args[0]) and "\n" not in str(sig.args[0])
    assert not (tmp_path / "x.bvh").exists()
    qtbot.waitUntil(lambda: bool(open_error_boxes()), timeout=20000)


def test_export_on_the_target_rig_reuses_only_a_result_of_the_word_as_it_is(win, qtbot):
    """With the rig as the window's target, its finished result is written as it is;
    after an edit (the result not yet redone) the export retargets afresh."""
    from core.editing import SetKeys
    from core.model.skeleton import dof
    w, ed = win, win.editing
    w.set_target(str(RIG))
    qtbot.waitUntil(lambda: w.result is not None and not w.runner.running
                    and w.target_picker.current_spec() == str(RIG), timeout=120000)
    assert ed.rig_export._motion(RIG, True) is w.result.clip
    assert ed.rig_export._motion(RIG, False) is None                # direct copy asked
    el = dof("r_elbow_flexion")
    ed.push(SetKeys(ed.doc, [3], [el], [[ed.doc.clip.dof[3, el] - 0.3]]))
    assert ed.rig_export._motion(RIG, True) is None                 # stale: made before the edit


def test_a_displacement_rig_asks_how_to_write_the_root(win, qtbot, tmp_path):
    """A rig that keeps its height in OFFSET gets the warning and the root's choice
    (default: the rig's own way); 'absolute' writes what the CLI's --root-convention
    absolute writes, the hips at the rig's height as bvhio reads them."""
    from app.editing import rig_export as mod
    from test_bvh_semantics import _synthetic_rigs, bvhio_positions
    from core.skeletons.model import import_skeleton
    from core.skeletons.rig import root_convention
    disp = _synthetic_rigs(tmp_path)["displacement"][0]
    asked, answer = [], {}

    class Dialogs:
        @staticmethod
        def getItem(parent, title, label, items, current, editable):
            asked.append((label, list(items), current))
            pick = answer.get(label.split("\n")[-1], items[current])
            return (pick, pick is not None)

        @staticmethod
        def getOpenFileName(*a):
            return str(disp), ""

        @staticmethod
        def getSaveFileName(*a):
            return str(tmp_path / "asked.bvh"), ""

    with pytest.MonkeyPatch.context() as mp:   # not the window's own patches
        mp.setattr(mod, "QInputDialog", Dialogs)
        mp.setattr(mod, "QFileDialog", Dialogs)
        rx = win.editing.rig_export
        assert rx.ask_root(RIG) == "auto" and asked == []      # a Mixamo rig: nothing to ask
        answer["Root position:"] = mod.ROOT_CHOICES[1][0]
        assert rx.ask_root(disp) == "absolute"
        label, items, current = asked[-1]
        assert label.startswith("This rig keeps its height in OFFSET, Blender and bvhio show its "
                                "own take 0.") and "m low." in label
        assert current == 0 and items == [c for c, _ in mod.ROOT_CHOICES]   # default: auto
        answer["Root position:"] = None                          # cancelled: no export
        assert rx.ask_root(disp) is None
        started = []
        mp.setattr(rx, "start", lambda *a, **k: started.append((a, k)) or True)
        answer["Root position:"] = mod.ROOT_CHOICES[1][0]
        assert rx.ask()
        assert started == [((str(disp), str(tmp_path / "asked.bvh")),
                            {"retarget": True, "root_convention": "absolute"})]
    with qtbot.waitSignal(rx.exported, timeout=120000) as sig:
        assert rx.start(disp, tmp_path / "abs.bvh", root_convention="absolute")
    path = sig.args[0]
    assert main(["retarget", str(library_dir() / "chin.sgclip"), "--target", str(disp),
                 "-o", str(tmp_path / "cli.bvh"), "--root-convention", "absolute"]) == 0
    assert np.allclose(B.read_bvh(path).frames, B.read_bvh(tmp_path / "cli.bvh").frames,
                       atol=1e-4)
    b = B.read_bvh(disp)
    sk = import_skeleton(b)
    conv = root_convention(b, sk)
    names, theirs = bvhio_positions(path, [0])
    hips = float(theirs[0, names.index(b.names[conv["mover"]])] @ (sk.axes.C[1] * sk.scale))
    assert abs(hips - conv["hips_height_m"]) < 0.02, (hips, conv["hips_height_m"])
