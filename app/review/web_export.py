"""*Review > Export study for the web...*: a blind study as a self-contained web folder.

A thin layer over :mod:`core.review.web`: choose the study (a study file or a
session file of it), the remote reviewers and the folder; the stimuli are
computed off the GUI thread, then rendered off screen with
:func:`app.review.web_render.render_steps` one frame per event-loop turn
(VTK is not rendered from a worker thread), with progress and *Cancel*
(nothing is left behind).  The key file goes beside the study file.

:func:`install_web_export` is the one call that adds the action to the Review
menu (after *Export study to ELAN...*).
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QTimer
from PySide6.QtGui import QAction
from PySide6.QtWidgets import QFileDialog, QInputDialog, QMessageBox, QProgressDialog

from core.review.session import EXTENSION

TEXT = "Export study for the &web..."


def install_web_export(controller) -> QAction:
    """Add *Export study for the web...* to ``controller``'s Review menu (a ReviewController)."""
    w = controller.window
    a = QAction(TEXT, w, objectName="action_review_export_web")
    a.triggered.connect(lambda _=False: export_web_dialog(controller))
    items = controller.menu.actions()
    after = controller.actions.get("review_export_study_eaf")
    k = items.index(after) + 1 if after in items else len(items)
    if k < len(items):
        controller.menu.insertAction(items[k], a)
    else:
        controller.menu.addAction(a)
    w.addAction(a)
    controller.actions["review_export_web"] = a
    return a


def export_web_dialog(controller):
    w = controller.window
    study, _ = QFileDialog.getOpenFileName(w, "The study to export for the web", "",
                                           f"Study or session files (*.json *{EXTENSION});;All files (*)")
    if not study:
        return None
    who, ok = QInputDialog.getText(w, "Export study for the web",
                                   "Remote reviewers' ids (A,B,...), or their number:", text="10")
    if not ok or not who.strip():
        return None
    out = QFileDialog.getExistingDirectory(w, "A new, empty folder for the web study (or an earlier export)")
    if not out:
        return None
    return export_web(controller, study, who, out, on_done=lambda r: show_key_note(w, r))


def export_web(controller, study_path, reviewers, out, size=None, fps=None, on_done=None):
    """Export the study of ``study_path`` to ``out``.  Returns a dict that gets the rendering
    ``timer`` and progress ``dialog`` once the trials are prepared (None on a bad input, shown as
    an error); ``on_done(summary)`` is called when the folder is complete."""
    from core.review import web
    from core.review.stimuli import prepare, study_library

    from .web_render import render_steps
    w = controller.window
    try:
        study = web.load_study(study_path)
        ids = web.parse_reviewers(reviewers)
        lib = study_library(study, controller._same_library(study))
    except Exception as e:  # noqa: BLE001 -- one line for any unusable input
        w.error(e)
        return None
    state = {}

    def rendered(clips):
        steps = web.export_steps(study, out, ids, web.key_path(study_path), library=lib,
                                 size=size or web.SIZE, fps=fps, render=render_steps, clips=clips)
        dlg = QProgressDialog("Rendering the videos...", "Cancel", 0, 0, w)
        dlg.setWindowTitle("Export study for the web")
        dlg.setMinimumDuration(0)
        timer = QTimer(controller)
        state.update(timer=timer, dialog=dlg)

        def step():
            try:
                done, total, _msg = next(steps)
                dlg.setMaximum(total)
                dlg.setValue(done)
                if dlg.wasCanceled():
                    timer.stop()
                    steps.close()    # removes the half-made folder
            except StopIteration as stop:
                timer.stop()
                dlg.close()
                r = stop.value
                w.statusBar().showMessage(f"Wrote {r['folder']}: {r['trials']} videos for "
                                          f"{len(r['reviewers'])} reviewers; key {r['key']}", 12000)
                if on_done is not None:
                    on_done(r)
            except Exception as e:  # noqa: BLE001 -- a rendering or encoder failure is shown, not raised
                timer.stop()
                dlg.close()
                w.error(e)
        timer.timeout.connect(step)
        timer.start(0)
    controller._job(prepare, (lib, study), rendered, "Preparing the study's trials...")
    return state


def show_key_note(parent, summary) -> None:
    QMessageBox.information(parent, "Export study for the web",
                            f"{summary['folder']} is ready: open index.html or put the folder on a web site.\n\n"
                            f"Keep {Path(summary['key']).name} (beside the study file): it says which video is "
                            "which trial, and review-import-web needs it. Do not give it to the reviewers.")
