"""The window fits 1280x720 and 1366x768 (issue 24.2): with every panel open, alone and
together, after View > Reset layout, and with a layout saved on a larger screen, the window
stays inside the screen; the Review panel's buttons are on screen and the Cleanup preview
plot is not a sliver.  Each screen is a real X server of that size (its own Xvfb, as the
scale-2 test of test_gui_pane_titles.py), the window started as a user starts it."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.gui,
              pytest.mark.skipif(not shutil.which("xvfb-run") or not sys.platform.startswith("linux"),
                                 reason="needs xvfb-run (Linux)")]
ROOT = Path(__file__).resolve().parents[1]

SCRIPT = r'''
import json, sys, time
from PySide6.QtCore import QSettings
from PySide6.QtWidgets import QApplication
mode, folder = sys.argv[1], sys.argv[2]
QSettings.setPath(QSettings.IniFormat, QSettings.UserScope, folder)
qapp = QApplication(["fit"])
from app import layout, window_state
from app.main_window import MainWindow


def settle(w, timeout=10.0):
    """Run the events until the window's geometry has stopped changing (the layout is done)."""
    end, last, same = time.monotonic() + timeout, None, 0
    while time.monotonic() < end and same < 5:
        qapp.processEvents()
        g = (w.frameGeometry().getRect(), tuple(d.isVisible() for d in layout.docks(w)))
        same = same + 1 if g == last else 0
        last = g
        time.sleep(0.01)


def inside(w, avail):
    g = w.frameGeometry()
    return [g.x(), g.y(), g.width(), g.height()], avail.contains(g.adjusted(1, 1, -1, -1))


w = MainWindow(load_bundled=False)
if mode == "big":                      # a user on a large screen: a large window, Review open, saved
    w.show(); settle(w)
    w.review.dock.show(); w.resize(1850, 1150); w.move(40, 30); settle(w)
    window_state.save(w)
    print(json.dumps({"saved": inside(w, layout.available_geometry(w))[0]}))
    w.close(); sys.exit(0)
w.show(); settle(w)
avail = layout.available_geometry(w)
out = {"screen": [avail.width(), avail.height()], "checks": {}}
out["checks"]["start"] = inside(w, avail)
if mode == "fresh":
    every = layout.docks(w)
    for d in every:                                   # each panel alone
        for o in every:
            o.setVisible(o is d)
        d.raise_(); settle(w)
        out["checks"]["alone " + d.objectName()] = inside(w, avail)
    for d in every:                                   # all together
        d.show()
    settle(w)
    out["checks"]["together"] = inside(w, avail)
    w.actions_by_name["reset_layout"].trigger(); settle(w)
    out["checks"]["reset layout"] = inside(w, avail)
    w.review.dock.show(); w.review.dock.raise_(); settle(w)
    b = w.review.panel.findChild(type(w.review.panel.save_button).__mro__[1], "status_needs-work")
    r = b.rect().translated(b.mapToGlobal(b.rect().topLeft()) - b.rect().topLeft())
    view = w.review.dock.widget()
    view = view.viewport() if hasattr(view, "viewport") else w.review.dock
    seen = view.rect().translated(view.mapToGlobal(view.rect().topLeft()) - view.rect().topLeft())
    out["needs_work_visible"] = avail.contains(r) and seen.contains(r)
    w.editing.cleanup_dock.show(); w.editing.cleanup_dock.raise_(); settle(w)
    p = w.editing.cleanup.plot
    out["cleanup_plot"] = [p.width(), p.height()]
    out["checks"]["cleanup shown"] = inside(w, avail)
print(json.dumps(out))
w.close()
'''


def run(tmp_path, mode, folder, screen):
    script = tmp_path / "fit.py"
    script.write_text(SCRIPT)
    env = dict(os.environ, QT_API="pyside6", QT_QPA_PLATFORM="xcb",
               PYTHONPATH=os.pathsep.join([str(ROOT), str(ROOT / "tests")]))
    env.pop("DISPLAY", None)
    env.pop("QT_SCALE_FACTOR", None)
    r = subprocess.run(["xvfb-run", "-a", "-s", f"-screen 0 {screen[0]}x{screen[1]}x24", sys.executable,
                        str(script), mode, str(folder)], env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("screen", [(1280, 720), (1366, 768)])
def test_every_panel_alone_together_and_reset_layout_fit_the_screen(tmp_path, screen):
    r = run(tmp_path, "fresh", tmp_path / "settings", screen)
    assert r["screen"] == list(screen)
    off = {k: g for k, (g, ok) in r["checks"].items() if not ok}
    assert not off, f"off the {screen} screen: {off}"
    assert len(r["checks"]) >= 12                         # start, 9 panels alone, together, reset
    assert r["needs_work_visible"]
    w, h = r["cleanup_plot"]
    assert w >= 200 and h >= 100, r["cleanup_plot"]      # a plot, not a sliver


def test_a_layout_saved_on_a_larger_screen_starts_on_a_1280x720_screen(tmp_path):
    folder = tmp_path / "settings"
    saved = run(tmp_path, "big", folder, (1920, 1200))["saved"]
    assert saved[2] > 1280 and saved[3] > 720             # saved larger than the small screen
    r = run(tmp_path, "saved", folder, (1280, 720))
    (g, ok), = r["checks"].values()
    assert ok, f"starts off the 1280x720 screen at {g}"
