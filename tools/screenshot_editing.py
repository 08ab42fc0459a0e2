"""Screenshots of the editing docks for the docs:
``python -m tools.screenshot_editing [--cleanup] [PNG]``.

Opens EYE from the bundled library on Lisa, plots three right-arm curves in the
curve editor with a range selected, drags the elbow key at frame 20 up by 15
degrees (one command, like a mouse drag) and grabs the window.  With
``--cleanup`` it opens the raw capture of BLESS instead and shows the Cleanup
panel previewing fill gaps, despike and a 4 Hz low-pass on a right-hand finger.
Needs a display: ``xvfb-run -a -s "-screen 0 1600x1000x24"``.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time

import numpy as np

import app  # noqa: F401  (selects PySide6 for qtpy)


def spin(qapp, seconds):
    t_end = time.perf_counter() + seconds
    while time.perf_counter() < t_end:
        qapp.processEvents()
        time.sleep(0.01)


def save_png(qapp, w, out) -> bool:
    """Render the window ``w``'s 3D views now and save the window to ``out`` (PNG),
    printing "saved OUT" or "could not save OUT"; whether it was saved."""
    w.viewport.render_now()
    qapp.processEvents()
    from app.native_view import grab_window   # Qt alone cannot read the native 3D view
    ok = grab_window(w).save(out)
    print(("saved " if ok else "could not save ") + out)
    return ok


def scripted_app(name: str):
    """The QApplication of a scripted picture or benchmark, its settings and recovery
    files in temporary folders (the user's own are never touched)."""
    os.environ.setdefault("SIGNRETARGET_RECOVERY_DIR", tempfile.mkdtemp(prefix="srscript-rec-"))
    from PySide6.QtCore import QSettings
    from PySide6.QtWidgets import QApplication
    QSettings.setPath(QSettings.IniFormat, QSettings.UserScope, tempfile.mkdtemp(prefix="srscript-"))
    return QApplication.instance() or QApplication([name])


def wait_retargeted(qapp, w, timeout=30.0):
    """Let the window retarget its word (at most ``timeout`` seconds)."""
    t_end = time.perf_counter() + timeout
    while (w.result is None or w.runner.running) and time.perf_counter() < t_end:
        qapp.processEvents()
        time.sleep(0.01)


def scripted_window(qapp, word=None):
    """The main window at 1600x1000 with Lisa as the target; with ``word``, that word
    of the bundled library opened and retargeted."""
    from core.model.library import bundled_library
    from app.main_window import MainWindow
    from app.word_open import wait_opened
    w = MainWindow(load_bundled=False)
    w.resize(1600, 1000)
    w.show()
    w.set_target("Lisa")
    if word is not None:
        w.set_library(bundled_library())
        w.browser.select(word)
        wait_opened(qapp, w)
        wait_retargeted(qapp, w)
    return w


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    cleanup = "--cleanup" in argv
    argv = [a for a in argv if a != "--cleanup"]
    out = argv[0] if argv else ("docs/editing-cleanup.png" if cleanup else "docs/editing.png")
    qapp = scripted_app("screenshot")
    from core.model.library import bundled_library
    w = scripted_window(qapp)
    ed = w.editing
    if cleanup:
        _show_cleanup(w, qapp)
    else:
        _show_curves(w, qapp, bundled_library())
    spin(qapp, 0.5)
    wait_retargeted(qapp, w)
    w.timeline.set_frame(20)
    spin(qapp, 0.3)
    ok = save_png(qapp, w, out)
    ed.doc.stack.set_clean()
    w.close()
    return 0 if ok else 1


def _show_curves(w, qapp, library) -> None:
    from PySide6.QtCore import Qt
    from core.editing import SetKeys
    from core.model.skeleton import dof
    from app.word_open import wait_opened
    w.set_library(library)
    w.browser.select("EYE")
    wait_opened(qapp, w)
    ed = w.editing
    ed.curves_dock.raise_()
    w.resizeDocks([ed.curves_dock], [380], Qt.Vertical)
    for name in ("r_shoulder_flexion", "r_shoulder_abduction", "r_index1_flexion", "r_elbow_flexion"):
        ed.curves.show_dof(dof(name))
    ed.curves.set_range(14, 26)
    el = dof("r_elbow_flexion")
    ed.push(SetKeys(ed.doc, [20], [el], [ed.doc.clip.dof[20, el] + np.radians(15.0)]))
    w.timeline.set_frame(20)


def _show_cleanup(w, qapp) -> None:
    from PySide6.QtCore import Qt
    from core.io.resources import library_dir
    from core.model.skeleton import dof
    from app.word_open import wait_opened
    w.open_path(library_dir() / "raw" / "bless.sgclip")
    wait_opened(qapp, w)
    ed = w.editing
    ed.cleanup_dock.raise_()
    w.resizeDocks([ed.cleanup_dock], [400], Qt.Vertical)
    p = ed.cleanup
    for step in ("fill_gaps", "despike"):
        p.set_step(step)
    p.set_step("lowpass", hz=4.0)
    p.dof.setCurrentIndex(dof("r_ring2_flexion"))
    t_end = time.perf_counter() + 20
    while not p.wait_idle() and time.perf_counter() < t_end:
        qapp.processEvents()
        time.sleep(0.01)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
