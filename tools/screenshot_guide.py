"""Retake the user guide's screenshots from the real application.

Usage (from the checkout; a display is needed, e.g. on a headless machine)::

    xvfb-run -a -s "-screen 0 1600x1000x24" python tools/screenshot_guide.py [OUT_DIR] [SHOT ...]

Writes ``docs/guide/images/<shot>.png`` (default folder) for every shot in
:data:`SHOTS`, or only the named ones.  Each shot opens a fresh main window on the
bundled library with settings in a temporary folder (the user's are not touched),
brings it to the state the guide describes and grabs the window or a dialog.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import app  # noqa: E402,F401  (selects PySide6 for qtpy)
from app.native_view import grab_window  # noqa: E402
from tools.screenshot_window import show_closest_contact  # noqa: E402
from app.word_open import wait_opened  # noqa: E402

SIZE = (1600, 1000)


def settle(qapp, seconds: float = 0.3) -> None:
    """Let the window lay out and paint for ``seconds``."""
    t_end = time.perf_counter() + seconds
    while time.perf_counter() < t_end:
        qapp.processEvents()
        time.sleep(0.01)


def open_word(qapp, w, word: str = "EYE", target: str = "Lisa") -> int:
    """Open ``word`` on ``target``, wait for retargeting, go to its closest contact; the frame."""
    w.set_target(target)
    w.browser.select(word)
    wait_opened(qapp, w)
    frame = show_closest_contact(qapp, w, timeout=60)
    settle(qapp)
    return frame


def grab(qapp, widget, path: Path) -> None:
    settle(qapp)
    if hasattr(widget, "viewport"):
        widget.viewport.render_now()
        qapp.processEvents()
    if not grab_window(widget).save(str(path)):   # with the native 3D views painted in
        raise RuntimeError(f"could not save {path}")


def shot_main_window(qapp, w, path):
    """The window on EYE, Lisa, at the contact frame."""
    open_word(qapp, w)
    grab(qapp, w, path)


def shot_markers(qapp, w, path):
    """Two panes, sensitive-point markers on, signer's view."""
    open_word(qapp, w)
    w.actions_by_name["two_panes"].setChecked(True)
    w.actions_by_name["markers"].setChecked(True)
    w.actions_by_name["cam_signer"].trigger()
    grab(qapp, w, path)


def shot_hands(qapp, w, path):
    """A hand-hand word (FIGHT) on the child YuXin."""
    open_word(qapp, w, "FIGHT", "YuXin")
    grab(qapp, w, path)


def shot_batch_dialog(qapp, w, path):
    """File > Batch retarget library..."""
    open_word(qapp, w)
    w.open_batch_dialog()
    settle(qapp)
    grab(qapp, w._batch, path)
    w._batch.done(0)


def shot_capture(qapp, w, path):
    """The capture panel with the demo emulators connected."""
    if w.capture_dock is None:
        raise RuntimeError("the capture panel is not installed")
    w.capture_dock.raise_()
    panel = w.capture_panel
    panel.demo.setChecked(True)
    panel.connect_devices()
    t_end = time.perf_counter() + 20
    while panel.connect_button.text() == "Connect" and time.perf_counter() < t_end:
        qapp.processEvents()
        time.sleep(0.02)
    settle(qapp, 2.0)
    grab(qapp, w, path)
    panel.disconnect_devices()
    settle(qapp, 0.5)


def shot_editing(qapp, w, path):
    """The curve editor: ``tools.screenshot_editing`` (EYE on Lisa, an elbow key dragged)."""
    from tools import screenshot_editing as screenshot
    if screenshot.main([str(path)]) != 0:
        raise RuntimeError("the editing screenshot failed")


def shot_review(qapp, w, path):
    """The review tools: ``tools.screenshot_review`` writes review-trial.png,
    review-panel.png and review-results.png next to ``path``."""
    from tools import screenshot_review as take_screenshots
    if take_screenshots.main([str(path.parent)]) != 0:
        raise RuntimeError("the review screenshots failed")


def shot_guide(qapp, w, path):
    """Help > User guide."""
    from app import help
    g = help.show_guide(w)
    g.resize(1100, 700)
    grab(qapp, g, path)
    g.done(0)


def shot_about(qapp, w, path):
    """Help > About SignRetarget."""
    from app import help
    box = help.show_about(w)
    grab(qapp, box, path)
    box.done(0)


SHOTS = {name[5:].replace("_", "-"): f for name, f in dict(globals()).items() if name.startswith("shot_")}


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    out = Path(argv[0]) if argv else ROOT / "docs" / "guide" / "images"
    names = argv[1:] or list(SHOTS)
    from PySide6.QtCore import QSettings
    from PySide6.QtWidgets import QApplication
    from app.main_window import MainWindow
    from core.model.library import bundled_library
    qapp = QApplication.instance() or QApplication(["signretarget"])
    out.mkdir(parents=True, exist_ok=True)
    failed = 0
    for name in names:
        QSettings.setPath(QSettings.IniFormat, QSettings.UserScope, tempfile.mkdtemp(prefix="srguide-"))
        w = MainWindow(load_bundled=False)
        w.resize(*SIZE)
        w.show()
        w.set_library(bundled_library())
        settle(qapp)
        try:
            SHOTS[name](qapp, w, out / f"{name}.png")
            print(f"shot {name}")
        except Exception as e:  # one failed shot does not stop the others
            print(f"{name}: failed: {type(e).__name__}: {e}", file=sys.stderr)
            failed += 1
        finally:
            w.close()
            settle(qapp, 0.1)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
