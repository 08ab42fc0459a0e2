"""Pane titles stay above the heads at 1600x1000, 1280x720 and at scale 2 on 2560x1600
(issue 14; the title is drawn at a fixed logical size and the framing leaves it room)."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from core.model.skeleton import JOINT_INDEX

pytestmark = pytest.mark.gui
ROOT = Path(__file__).resolve().parents[1]


def title_clearance(w) -> list:
    """Per pane: device pixels from the top of the head (its highest vertex, projected)
    up to the bottom of the pane's title; negative where the title covers the head."""
    vp = w.viewport
    vp.render_now()
    out = []
    for role, title in zip(("source", "direct", "retargeted"), vp.titles):
        a = vp.actors[role]
        ren = a.renderer
        _j, lo, hi = next(r for r in a.body.ranges if r[0] == JOINT_INDEX["skullbase"])
        xyz = np.asarray(a.body.mesh.points)[lo:hi]       # the full body, posed in place
        top = xyz[np.argmax(xyz[:, 1])]
        ren.SetWorldPoint(*top, 1.0)
        ren.WorldToDisplay()
        head_y = ren.GetDisplayPoint()[1]
        box = [0.0] * 4
        title.actor.GetBoundingBox(ren, box)       # relative to the title's anchor
        anchor_y = title.actor.GetPositionCoordinate().GetComputedDisplayValue(ren)[1]
        out.append(anchor_y + box[2] - head_y)
    return out


@pytest.mark.parametrize("size", [(1600, 1000), (1280, 720)])
def test_titles_stay_above_the_heads(make_window, qtbot, size):
    from app.demo_clip import demo_clip
    w = make_window()
    w.resize(*size)
    w.set_clip(demo_clip(20))
    qtbot.wait(50)
    w.viewport.set_title("direct", "Lisa: direct copy")
    clear = title_clearance(w)
    assert min(clear) > 0, clear
    assert w.viewport.title("direct") == "Lisa: direct copy"
    # a long title shrinks, and one too long for any size is cut short, inside its pane
    long_ = "a_long_bvh_skeleton_name: engine not available (direct copy)"
    w.viewport.set_title("direct", long_)
    w.viewport.set_title("retargeted", long_ * 3)
    for role, k in (("direct", 1), ("retargeted", 2)):
        t = w.viewport.titles[k]
        box = [0.0] * 4
        t.actor.GetBoundingBox(t.renderer, box)
        assert box[1] - box[0] <= t.renderer.GetSize()[0], role
        assert w.viewport.title(role) == (long_ if role == "direct" else long_ * 3)
    assert w.viewport.titles[2].actor.GetInput().endswith("...")


@pytest.mark.skipif(not shutil.which("xvfb-run") or not sys.platform.startswith("linux"),
                    reason="needs xvfb-run (Linux)")
def test_titles_stay_above_the_heads_at_scale_2(tmp_path):
    script = tmp_path / "titles2.py"
    script.write_text(SCALE_2_SCRIPT)
    env = dict(os.environ, QT_SCALE_FACTOR="2", QT_API="pyside6", QT_QPA_PLATFORM="xcb",
               PYTHONPATH=os.pathsep.join([str(ROOT), str(ROOT / "tests")]))
    env.pop("DISPLAY", None)
    run = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 2560x1600x24", sys.executable, str(script)],
                         env=env, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    r = json.loads(run.stdout.strip().splitlines()[-1])
    assert r["dpr"] == 2.0
    assert min(r["clearance"]) > 0, r
    # as tall in logical pixels as at scale 1 (14 device pixels there): twice the device pixels
    assert 24 <= r["title_height_device_px"] <= 34, r


SCALE_2_SCRIPT = '''
import json, tempfile, time
from PySide6.QtCore import QSettings
from PySide6.QtWidgets import QApplication
QSettings.setPath(QSettings.IniFormat, QSettings.UserScope, tempfile.mkdtemp())
qapp = QApplication(["titles2"])
from app.demo_clip import demo_clip
from app.main_window import MainWindow
from test_gui_pane_titles import title_clearance
w = MainWindow(load_bundled=False)
w.show()
for _ in range(30):
    qapp.processEvents(); time.sleep(0.01)
w.set_clip(demo_clip(20))
clear = title_clearance(w)
box = [0.0] * 4
w.viewport.titles[0].actor.GetBoundingBox(w.viewport.actors["source"].renderer, box)
print(json.dumps({"dpr": w.devicePixelRatio(), "clearance": clear, "title_height_device_px": box[3] - box[2]}))
w.close()
'''
