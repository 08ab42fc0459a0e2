"""Save a screenshot of the main window for the docs:
``python -m tools.screenshot_window [PNG] [WORD] [VIEW]``.

Opens the bundled library (or the synthetic demo clip when none is installed),
plays ``WORD`` (default EYE) up to the frame of closest hand-head contact, sets
the camera ``VIEW`` (default ``contact``: follow the contact; any preset of
:meth:`app.viewport.Viewport.set_camera`) and grabs the whole window.  Needs a display: ``xvfb-run -a -s "-screen 0 1600x1000x24"``.
"""

from __future__ import annotations

import sys
import tempfile
import time

import app  # noqa: F401  (selects PySide6 for qtpy)


def show_closest_contact(qapp, w, timeout: float) -> int:
    """Wait (at most ``timeout`` s) for ``w``'s retargeting, then show the frame of its
    closest key pair; returns that frame (0 when nothing was retargeted)."""
    t_end = time.perf_counter() + timeout
    while w.runner.running and time.perf_counter() < t_end:
        qapp.processEvents()
        time.sleep(0.01)
    frame = 0
    if w.result is not None:
        rel = w.result.diagnostics.get("relations") or []
        d1 = [min((r["d1"] for r in f), default=9.0) for f in rel]
        frame = int(min(range(len(d1)), key=d1.__getitem__)) if d1 else 0
    w.timeline.set_frame(frame)
    return frame


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    out = argv[0] if argv else "docs/screenshot.png"
    word = argv[1] if len(argv) > 1 else "EYE"
    view = argv[2] if len(argv) > 2 else "contact"
    from PySide6.QtCore import QSettings
    from PySide6.QtWidgets import QApplication
    QSettings.setPath(QSettings.IniFormat, QSettings.UserScope, tempfile.mkdtemp(prefix="srshot-"))
    qapp = QApplication.instance() or QApplication(["screenshot"])
    from app.demo_clip import demo_clip
    from app.main_window import MainWindow
    from app.word_open import wait_opened
    from tools.screenshot_editing import save_png
    w = MainWindow(load_bundled=True)
    w.resize(1600, 1000)
    w.show()
    for _ in range(20):
        qapp.processEvents()
        time.sleep(0.02)
    try:
        w.browser.select(word)
        wait_opened(qapp, w)
    except KeyError:
        w.set_clip(demo_clip())
    show_closest_contact(qapp, w, timeout=30)
    w.viewport.set_camera(view)
    for _ in range(10):
        qapp.processEvents()
        time.sleep(0.02)
    ok = save_png(qapp, w, out)
    w.close()
    return 0 if ok else 1


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
