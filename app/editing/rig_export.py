"""File > Export on rig...: the open word written on the user's own rig (a BVH skeleton).

The rig is picked as a BVH file; the word is retargeted onto the character built
from it and written on the rig's own skeleton (:mod:`core.editing.rig_export`,
the same as ``signretarget retarget --target RIG.bvh --layout rig``).  When the
rig is the window's current target and its retargeting is done, that result is
written as it is.  The last rig is remembered between runs (the next dialog
starts on it).  The retargeting and the write run in a worker thread with a
progress dialog whose *Cancel* stops it; the notes of the writer (channels the
rig lacks, a root translation it cannot hold) are shown afterwards.  A rig that keeps
its height in OFFSET (a displacement rig, which Blender and bvhio show too low) gets one
more question, defaulting to the rig's own way: how the root is written
(``--root-convention``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from PySide6.QtCore import QObject, Qt, Signal
from PySide6.QtWidgets import QFileDialog, QInputDialog, QMessageBox, QProgressDialog
from superqt.utils import create_worker

from core.editing.rig_export import export_on_rig_steps, same_file
from core.retarget import RetargetSettings

from .. import settings
from ..batch_job import engine_available

#: the settings key of the last rig exported on (the next dialog starts there)
RIG_KEY = "export/rig"
CHOICES = ("retargeted onto the rig", "direct copy of the joint angles")
#: the root's choices for a displacement rig: (label, --root-convention)
ROOT_CHOICES = (("auto: as the rig keeps it (height in OFFSET)", "auto"),
                ("absolute: stands in Blender, bvhio, MotionBuilder", "absolute"))


def rig_root_warning(rig) -> str | None:
    """The warning of a rig that keeps its height in OFFSET, else None (also for a rig
    that cannot be read: the export then fails with its own one-line message)."""
    from core.skeletons.rig import rig_displacement_warning
    try:
        return rig_displacement_warning(rig)
    except Exception:       # noqa: BLE001 -- the export reports it
        return None


class RigExport(QObject):
    """Runs exports on a rig for ``controller`` (an EditingController).

    Signals (GUI thread): ``exported(path, notes)``, ``failed(exception)``,
    ``finished()`` after either or a cancel.
    """

    exported = Signal(object, object)
    failed = Signal(object)
    finished = Signal()

    def __init__(self, controller):
        super().__init__(controller)
        self.c = controller
        self.worker = None
        self.dialog = None
        self.last_rig = str(settings.value(RIG_KEY, ""))

    @property
    def running(self) -> bool:
        return self.worker is not None

    def ask(self) -> bool:
        """The dialogs: the rig BVH, retargeted or direct copy, the output file; then start."""
        d, w = self.c.doc, self.c.w
        if d is None:
            return False
        rig, _ = QFileDialog.getOpenFileName(w, "Export on rig: choose the rig (BVH)",
                                             self.last_rig or str(Path(d.path).parent if d.path else ""),
                                             "BVH (*.bvh);;All files (*)")
        if not rig:
            return False
        how, ok = QInputDialog.getItem(w, "Export on rig", "Motion:", list(CHOICES), 0, False)
        if not ok:
            return False
        root = self.ask_root(rig)
        if root is None:
            return False
        out, _ = QFileDialog.getSaveFileName(w, "Export on rig", f"{d.title}.{Path(rig).stem}.bvh",
                                             "BVH (*.bvh)")
        return bool(out) and self.start(rig, out, retarget=how == CHOICES[0], root_convention=root)

    def ask_root(self, rig) -> str | None:
        """The root convention to write ``rig`` in: ``auto`` without asking unless the rig
        is a displacement rig, which gets the warning and the choice (default ``auto``);
        None when that question is cancelled."""
        warning = rig_root_warning(rig)
        if warning is None:
            return "auto"
        text = warning.split(";")[0]
        label, ok = QInputDialog.getItem(
            self.c.w, "Export on rig", f"{text[0].upper()}{text[1:]}.\nRoot position:",
            [c for c, _ in ROOT_CHOICES], 0, False)
        return dict(ROOT_CHOICES).get(label, "auto") if ok else None

    def _motion(self, rig, retarget):
        """The window's retargeted result when the rig is its target and the result was
        made from the word as it is now (no retargeting pending; its direct copy has the
        word's angles and pins), else None: the export then retargets afresh."""
        w, clip = self.c.w, self.c.doc.clip
        r = w.session.result
        if not retarget or r is None or r.direct is None or w.runner.running:
            return None
        if r.direct.dof.shape != clip.dof.shape or not np.array_equal(r.direct.dof, clip.dof) \
                or list(r.direct.pins) != list(clip.pins):
            return None
        return r.clip if same_file(w.target_picker.current_spec(), rig) else None

    def start(self, rig, path, retarget: bool = True, root_convention: str = "auto") -> bool:
        """Export the open word on ``rig`` (BVH path) to ``path`` in a worker thread
        (``root_convention``: as ``--root-convention``)."""
        d, w = self.c.doc, self.c.w
        if d is None:
            return False
        self.cancel()
        self.last_rig = str(rig)
        settings.settings().setValue(RIG_KEY, self.last_rig)
        method = "paper" if retarget and engine_available() else "direct"
        gen = export_on_rig_steps(d.clip.copy(), d.character, str(rig), path,
                                  motion=self._motion(rig, retarget),
                                  settings=RetargetSettings(method=method),
                                  root_convention=root_convention)
        wk = create_worker(lambda: (yield from gen), _ignore_errors=True, _start_thread=False)
        self.dialog = QProgressDialog(f"Exporting {d.title} on {Path(rig).name}...", "Cancel", 0, 1000, w)
        self.dialog.setObjectName("rigExportProgress")
        self.dialog.setWindowModality(Qt.WindowModal)
        self.dialog.setMinimumDuration(300)
        self.dialog.canceled.connect(self.cancel)
        wk.yielded.connect(lambda s, wk=wk: wk is self.worker and self.dialog.setValue(
            int(1000 * s[0] / s[1]) if s[1] else 0))
        wk.returned.connect(lambda r, wk=wk: wk is self.worker and self._done(*r))
        wk.errored.connect(lambda e, wk=wk: wk is self.worker and self._failed(e))
        wk.finished.connect(lambda wk=wk: wk is self.worker and self._stop())
        self.worker = wk
        wk.start()
        return True

    def cancel(self) -> None:
        """Stop the export at its next step (nothing is written then)."""
        wk, self.worker = self.worker, None
        if wk is not None:
            wk.quit()
            self.c.w.statusBar().showMessage("Export on rig cancelled", 5000)
            self._close_dialog()
            self.finished.emit()

    def _close_dialog(self) -> None:
        if self.dialog is not None:
            self.dialog.canceled.disconnect(self.cancel)
            self.dialog.close()
            self.dialog.deleteLater()
            self.dialog = None

    def _done(self, path, notes) -> None:
        w = self.c.w
        w.statusBar().showMessage(f"Exported {path} on the rig", 8000)
        if notes:
            box = QMessageBox(QMessageBox.Information, "Exported on rig",
                              f"Wrote {path}.\n\n" + "\n".join(f"- {n}" for n in notes),
                              QMessageBox.Ok, w)
            box.setObjectName("rigExportNotes")
            box.open()
        self.exported.emit(path, notes)

    def _failed(self, exc) -> None:
        self.c.w.error(exc)
        self.failed.emit(exc)

    def _stop(self) -> None:
        self.worker = None
        self._close_dialog()
        self.finished.emit()
