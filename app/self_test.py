"""``signretarget --self-test [PNG]``: open the window, retarget a word, render a frame, exit.

A release check of an installed or frozen build: it opens the main window on the
bundled characters and library, loads the word EYE, retargets it onto Lisa with
the paper's method in the window's background worker, shows the frame of closest
hand-head contact and renders the viewport to a PNG with its caption (default: a
temporary file).  It prints one line per stage and exits 0, or prints ``self-test failed: STAGE:
REASON`` on one line and exits 1.  The user's settings are not read or written.
Needs a display (``xvfb-run -a -s "-screen 0 1600x1000x24"`` on a headless machine).
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import app  # noqa: F401  (selects PySide6 for qtpy)

WORD, TARGET = "EYE", "Lisa"
#: the retargeted key pair of EYE must land this close, metres (the engine reaches ~0)
MAX_KEY_ERROR = 0.005
TIMEOUT_S = 120.0


class SelfTestError(Exception):
    """A failed stage of the self-test (its message is the one-line reason)."""


def _wait(qapp, condition, timeout_s: float, what: str) -> float:
    """Process events until ``condition()``; seconds waited, SelfTestError after the timeout."""
    t0 = time.perf_counter()
    while not condition():
        if time.perf_counter() - t0 > timeout_s:
            raise SelfTestError(f"{what} did not finish within {timeout_s:.0f} s")
        qapp.processEvents()
        time.sleep(0.01)
    return time.perf_counter() - t0


def _open_window(qapp):
    from .main_window import MainWindow
    w = MainWindow(load_bundled=False)
    w.resize(1600, 1000)
    w.show()
    _wait(qapp, w.isVisible, 10, "showing the window")
    return w


def _load_word(qapp, w):
    from core.model.library import bundled_library
    lib = bundled_library()
    w.set_library(lib)
    w.set_target(TARGET)
    w.browser.select(WORD)
    _wait(qapp, lambda: not w.opening(), TIMEOUT_S, f"opening {WORD}")
    if w.clip is None or w.clip.gloss != WORD:
        raise SelfTestError(f"the word {WORD} did not open from the bundled library ({len(lib)} words)")
    return f"library {lib.name!r}: {len(lib)} words; {WORD} opened ({w.clip.n_frames} frames)"


def _retarget(qapp, w):
    seconds = _wait(qapp, lambda: not w.runner.running, TIMEOUT_S, "retargeting")
    if w.result is None:
        raise SelfTestError(f"retargeting {WORD} onto {TARGET} gave no result: "
                            + (w.diagnostics.status.text() or "no message"))
    rel = w.result.diagnostics.get("relations") or []
    d1 = [min((r["d1"] for r in f), default=float("inf")) for f in rel]
    if not d1 or min(d1) == float("inf"):
        raise SelfTestError(f"no hand-head relation found in {WORD}")
    frame = min(range(len(d1)), key=d1.__getitem__)
    if d1[frame] > MAX_KEY_ERROR:
        raise SelfTestError(f"key pair {1000 * d1[frame]:.1f} mm apart on {TARGET} "
                            f"(at most {1000 * MAX_KEY_ERROR:.0f} mm expected)")
    return frame, f"retargeted onto {TARGET} in {seconds:.1f} s; contact frame {frame}: " \
                  f"key pair {1000 * d1[frame]:.2f} mm apart"


def _render(qapp, w, frame: int, png: Path) -> str:
    from PySide6.QtGui import QImage
    from .export_png import save_png
    w.timeline.set_frame(frame)
    qapp.processEvents()
    save_png(w.viewport.grab_image(), png, w.files.caption())
    img = QImage(str(png))
    if img.isNull():
        raise SelfTestError(f"the viewport was not saved as a PNG ({png})")
    colours = {img.pixel(x, y) for x in range(0, img.width(), 7) for y in range(0, img.height(), 7)}
    if len(colours) < 50:
        raise SelfTestError(f"the rendered frame is blank ({len(colours)} colours in {png})")
    return f"frame {frame} rendered to {png} ({img.width()}x{img.height()}, {len(colours)} colours sampled)"


def run(argv=None) -> int:
    """Run the self-test; ``argv``: optional PNG path.  Returns the exit status."""
    argv = list(argv or [])
    png = Path(argv[0]) if argv else Path(tempfile.mkdtemp(prefix="signretarget-selftest-")) / "frame.png"
    stage = "starting Qt"
    w = None
    try:
        from PySide6.QtCore import QSettings
        from PySide6.QtWidgets import QApplication
        from core.version import software
        QSettings.setPath(QSettings.IniFormat, QSettings.UserScope, tempfile.mkdtemp(prefix="srselftest-"))
        qapp = QApplication.instance() or QApplication(["signretarget"])
        print(f"self-test: {software()}, Qt on platform {qapp.platformName()}", flush=True)
        stage = "opening the main window"
        w = _open_window(qapp)
        stage = "loading a word"
        print("self-test: " + _load_word(qapp, w), flush=True)
        stage = "retargeting"
        frame, line = _retarget(qapp, w)
        print("self-test: " + line, flush=True)
        stage = "rendering"
        print("self-test: " + _render(qapp, w, frame, png), flush=True)
    except Exception as e:  # every failure becomes the one-line reason
        from .error_dialog import one_line
        print(f"self-test failed: {stage}: {one_line(e)}", file=sys.stderr, flush=True)
        return 1
    finally:
        if w is not None:
            w.close()
    print("self-test passed", flush=True)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(run(sys.argv[1:]))
