"""The editing controller: one :class:`core.editing.Document` for the clip on show.

Every change goes through the document's command stack; after each one the
three panes show the edited motion at once (source and direct copy), the
retargeting restarts after a short pause in the editing, the title shows the
modified marker and an autosave to the recovery folder is due within
``AUTOSAVE_MS``.  Once the clip has a retargeting, each edit is retargeted
at once in the updater's worker thread (:mod:`.updater`), only on the frames it
can change (:mod:`core.retarget.incremental`); the retargeted pane takes the
result of the newest edit, older ones are dropped.  Without one (no result
yet, other sensitive points) the whole clip is retargeted in the window's
worker right after the panes are drawn; the next edit cancels it at its next
step.
"""

from __future__ import annotations

import logging
import os
import threading
from pathlib import Path

from PySide6.QtCore import QObject, QStandardPaths, Qt, QTimer, Signal, Slot
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QDockWidget, QFileDialog, QInputDialog, QMenu, QMessageBox

from core.editing import open_document, recovery
from core.editing.save import (export_bvh, needs_own_copy, own_copy_path, retargeted_name,
                               save_clip, save_retargeted, save_to_library)
from core.io.userdata import edits_dir, protected_reason
from core.model.library import load_library
from core.retarget import direct
from core.session import RESULT_INCREMENTAL

from ..batch_job import engine_available

from .updater import Base, RetargetUpdater, points_key

AUTOSAVE_MS = int(os.environ.get("SIGNRETARGET_AUTOSAVE_MS", "3000"))
#: the retargeting of an edit starts this long after it, once the panes have been drawn
#: (the viewport renders at most every 15 ms); a later edit restarts the wait
RETARGET_AFTER_MS = 20
#: an edit with an incremental retargeting is drawn with its result, or after this
#: long at the latest (the viewport holds its render)
HOLD_MS = 50

#: name -> (menu, text, shortcut, method)
ACTIONS = [
    ("save", "file", "&Save", QKeySequence.Save, "save"),
    ("save_as", "file", "Save &as...", QKeySequence.SaveAs, "save_as"),
    ("save_word", "file", "Save to library as &new word...", None, "save_as_word"),
    ("save_retargeted", "file", "Save re&targeted version...", "Ctrl+Alt+S", "save_retargeted"),
    ("export_bvh", "file", "Export &BVH...", "Ctrl+Shift+E", "export_bvh_dialog"),
    ("export_rig", "file", "Export on &rig...", None, "export_on_rig_dialog"),
    ("undo", "edit", "&Undo", QKeySequence.Undo, "undo"),
    ("redo", "edit", "&Redo", QKeySequence.Redo, "redo"),
]


log = logging.getLogger("signretarget")


class Background(QObject):
    """Runs a function in a daemon thread and calls ``callback(result)`` on the GUI thread
    (the result is the exception when it raised); nothing arrives once this is deleted."""

    _done = Signal(object, object)

    def __init__(self, parent):
        super().__init__(parent)
        self._done.connect(self._deliver, Qt.QueuedConnection)

    def run(self, fn, callback, name: str = "background") -> threading.Thread:
        def work():
            try:
                r = fn()
            except BaseException as e:   # noqa: BLE001 -- handed to the callback
                r = e
            try:
                self._done.emit(callback, r)
            except RuntimeError:         # the window (and this object) went meanwhile
                pass
        t = threading.Thread(target=work, daemon=True, name=name)
        t.start()
        return t

    @Slot(object, object)
    def _deliver(self, callback, result) -> None:
        callback(result)


def recovery_dir() -> Path:
    """Where autosaves go: ``$SIGNRETARGET_RECOVERY_DIR`` or the app data folder's ``recovery``."""
    env = os.environ.get(recovery.ENV)
    if env:
        return Path(env)
    return Path(QStandardPaths.writableLocation(QStandardPaths.AppDataLocation)) / "recovery"


class EditingController(QObject):
    """Editing state of a :class:`app.main_window.MainWindow`.

    Signals: ``documentChanged()`` when another document opens, ``edited(object)``
    after every do, undo or redo (the command), ``retargeted(object)`` when the
    panes take an edit's incremental result (the :class:`.updater.Job`), just
    before they are drawn.
    """

    documentChanged = Signal()
    edited = Signal(object)
    retargeted = Signal(object)
    #: the recovery folder was read at start (the :class:`core.editing.recovery.Scan`)
    recoveryScanned = Signal(object)
    #: a recovery was restored (True) or could not be (False)
    recoveryDone = Signal(bool)

    def __init__(self, window):
        super().__init__(window)
        self.w, self.session = window, window.session
        self.doc = None
        self._incoming = None
        self._discard_agreed = False   # Discard answered for a word still being read
        self._rid = recovery.new_id()
        self._background = Background(self)
        self._autosave = QTimer(self, singleShot=True, interval=AUTOSAVE_MS)
        self._autosave.timeout.connect(self.autosave_now)
        self._retarget = QTimer(self, singleShot=True, interval=RETARGET_AFTER_MS)
        self._retarget.timeout.connect(self._start_retarget)
        self._base = None
        self.updater = RetargetUpdater(self)
        self.updater.done.connect(self._updated)
        self.updater.failed.connect(self._update_failed)
        window.runner.done.connect(self._retargeted_whole)
        self.actions = self._build_actions()
        from .rig_export import RigExport
        self.rig_export = RigExport(self)
        self.curves, self.curves_dock = self._curve_dock()
        self._panels()
        self._update_actions()
        self.session.clip_opened.connect(self._clip_opened)
        self.session.result_changed.connect(lambda *_: self._update_actions())   # Save retargeted

    # ---- menus ---------------------------------------------------------------
    def _build_actions(self) -> dict:
        bar = self.w.menuBar()
        file_menu = bar.actions()[0].menu()
        self.edit_menu = QMenu("&Edit", self.w)
        self.edit_menu.setObjectName("editMenu")
        bar.insertMenu(bar.actions()[1], self.edit_menu)
        before = self.w.actions_by_name.get("export_png")
        acts = {}
        for name, menu, text, key, method in ACTIONS:
            a = QAction(text, self.w, objectName=f"action_{name}")
            if key is not None:
                a.setShortcut(QKeySequence(key))
            a.triggered.connect(lambda _=False, m=method: getattr(self, m)())
            if menu == "file":
                file_menu.insertAction(before, a)
            else:
                self.edit_menu.addAction(a)
            self.w.addAction(a)
            acts[name] = a
        file_menu.insertSeparator(before)
        self.w.actions_by_name.update(acts)
        return acts

    def _curve_dock(self):
        """The curve editor as a dock at the bottom, tabbed with the diagnostics."""
        from .curve_editor import CurveEditor
        ed = CurveEditor(self, self.w)
        dock = QDockWidget("Curves", self.w, objectName="curvesDock")
        dock.setWidget(ed)
        self.w.addDockWidget(Qt.BottomDockWidgetArea, dock)
        diag = getattr(self.w, "diagnostics_dock", None)
        if diag is not None:
            self.w.tabifyDockWidget(diag, dock)
            diag.raise_()
        ed.seekRequested.connect(self.w.timeline.set_frame)
        self.w.timeline.frameChanged.connect(ed.set_frame)
        return ed, dock

    def _panels(self) -> None:
        """The pins panel (with its bars on the timeline), the sensitive-point editor and
        the cleanup panel, as docks tabbed with the curve editor."""
        from .cleanup_panel import CleanupPanel
        from .pins_panel import PinBars, PinsPanel
        from .points_editor import PointsEditor
        self.pin_bars = PinBars(self, self.w.timeline.slider)
        self.pins = PinsPanel(self, self.w)
        self.points = PointsEditor(self, self.w)
        self.pins_dock = self._tab("Pins", self.pins, "pinsDock")
        self.points_dock = self._tab("Sensitive points", self.points, "pointsDock")
        self.cleanup = CleanupPanel(self, self.w)
        self.cleanup_dock = self._tab("Cleanup", self.cleanup, "cleanupDock")
        self.w.diagnostics_dock.raise_()

    def _tab(self, title, widget, name) -> QDockWidget:
        dock = QDockWidget(title, self.w, objectName=name)
        dock.setWidget(widget)
        self.w.addDockWidget(Qt.BottomDockWidgetArea, dock)
        self.w.tabifyDockWidget(self.curves_dock, dock)
        return dock

    def _update_actions(self) -> None:
        d = self.doc
        st = d.stack if d is not None else None
        self.actions["undo"].setEnabled(bool(st and st.can_undo()))
        self.actions["redo"].setEnabled(bool(st and st.can_redo()))
        self.actions["undo"].setText("&Undo " + st.undo_text() if st and st.can_undo() else "&Undo")
        self.actions["redo"].setText("&Redo " + st.redo_text() if st and st.can_redo() else "&Redo")
        for n in ("save", "save_as", "save_word", "export_bvh", "export_rig"):
            self.actions[n].setEnabled(d is not None)
        self.actions["save_retargeted"].setEnabled(d is not None and self.session.result is not None)
        if d is not None:
            self.w.setWindowTitle(f"{d.title}[*] - SignRetarget")
            self.w.setWindowModified(d.modified)

    # ---- documents ---------------------------------------------------------------
    def _clip_opened(self, clip) -> None:
        """The session opened a new clip: make it the document."""
        self._drop_recovery()
        self._discard_agreed = False
        doc, self._incoming = self._incoming, None
        if doc is None:
            doc = open_document(clip.copy(), self.session.source, path=clip.path,
                                library=self.session.in_library())
        self.doc = doc
        self.session.set_document(doc)
        self._forget_base()
        self._points_shown = self._points_key()
        doc.stack.listeners.append(self._on_stack)
        self._update_actions()
        self.documentChanged.emit()

    def push(self, cmd):
        """Do ``cmd`` on the document (one undo step, or merged into a drag)."""
        return self.doc.stack.push(cmd)

    def undo(self) -> None:
        if self.doc is not None:
            self.doc.stack.undo()

    def redo(self) -> None:
        if self.doc is not None:
            self.doc.stack.redo()

    def _on_stack(self, cmd, kind) -> None:
        if kind != "clean":
            self._discard_agreed = False     # an edit after "Discard" is asked about again
            self._show_edit()
            if not self._autosave.isActive():
                self._autosave.start()
            self.edited.emit(cmd)
        self._update_actions()

    def _show_edit(self) -> None:
        """Show the edited motion now and start retargeting it."""
        w, s, clip = self.w, self.session, self.doc.clip
        s.edit_clip(clip.copy())     # a snapshot: the workers retarget it while editing goes on
        frame = w.timeline.frame
        resized = clip.n_frames != w.timeline.n_frames or clip.fps != w.timeline.fps
        if resized:
            w.timeline.blockSignals(True)
            w.timeline.set_clip(clip.n_frames, clip.fps)
            w.timeline.set_frame(min(frame, clip.n_frames - 1))
            w.timeline.blockSignals(False)
            w.runner.cancel()
            s.clear_result()
        if self._points_key() != self._points_shown:    # sensitive points moved: redraw, retarget with them
            self._points_shown = self._points_key()
            self._forget_base()
            s.set_source(self.doc.character)
            w.viewport.set_character("source", self.doc.character)
        w.viewport.set_motion("source", clip.dof, clip.root)
        if s.target is not None:
            d = direct(clip, s.target)
            w.viewport.set_motion("direct", d.dof, d.root)
            if s.result is None or s.result.clip.n_frames != clip.n_frames:
                w.viewport.set_motion("retargeted", d.dof, d.root)
        if not self._retarget_edit() or resized:    # (an incremental result shows the frame again)
            w.viewport.set_frame(w.timeline.frame)

    def _points_key(self):
        return points_key(self.doc.character)

    # ---- retargeting after an edit ------------------------------------------------
    def _retarget_edit(self) -> bool:
        """Retarget the edit: incrementally from the last retargeting of this clip,
        target and sensitive points (True), else the whole clip once the panes are drawn."""
        w, s, b = self.w, self.session, self._base
        if s.target is None or not engine_available():
            return False
        if b is None or b.target is not s.target or b.key != self._points_key():
            self._retarget.start()      # after the panes have rendered (the render timer runs first)
            return False
        self._retarget.stop()
        w.viewport.hold_render(HOLD_MS)
        self.updater.submit(b, s.clip)
        return True

    def _forget_base(self) -> None:
        self._base = None
        self.updater.reset()

    def _retargeted_whole(self, result) -> None:
        """The window's worker retargeted a whole clip: the base of the next edits."""
        clip, source, target = self.w.runner.job[:3]
        self._base = Base(clip, result, source, target, points_key(source))

    def _updated(self, job) -> None:
        """An edit's incremental result: the next base; on show if it is the newest."""
        if job.generation != self.updater.generation or job.base.target is not self.session.target:
            return
        b = job.base
        self._base = Base(job.clip, job.update.result, b.source, b.target, b.key)
        if job.serial == self.updater.serial:
            self.session.set_result(job.update.result, RESULT_INCREMENTAL)   # the panes show it
            self.retargeted.emit(job)
            self.w.viewport.render_now()         # the edit and its retargeting in one render

    def _update_failed(self, job, exc) -> None:
        """An incremental update failed: retarget the whole clip instead."""
        if job.generation == self.updater.generation and job.serial == self.updater.serial:
            self._forget_base()
            self._retarget.start()

    def _start_retarget(self) -> None:
        """Retarget the edited clip (with the document's sensitive points) in the
        background; the panes keep the previous result until the new one arrives."""
        w, s = self.w, self.session
        if s.clip is None or s.target is None or not engine_available():
            return
        w.viewport.set_title("retargeted", f"{s.target.name}: updating...")
        w.actions_by_name["cancel"].setEnabled(True)
        w.runner.start(s.clip, self.doc.character, s.target)

    # ---- saving ----------------------------------------------------------------------
    def save(self) -> bool:
        """Save where the document came from (Save As when it has no file).  A bundled or
        read-only word is never written: Save As opens in the user's data folder instead,
        with a new name."""
        if self.doc is None:
            return False
        if needs_own_copy(self.doc):
            self.w.statusBar().showMessage(
                f"{self.doc.title} is a bundled or read-only word, which is never overwritten: "
                "save your copy", 8000)
            return self.save_as()
        if not self.doc.path:
            return self.save_as()
        return self._saving(lambda: save_clip(self.doc))

    def save_start(self) -> str:
        """Where Save As starts: the document's file, or for a bundled or read-only word a
        new name in the user's data folder (created here, so that the dialog opens in it)."""
        d = self.doc
        if needs_own_copy(d):
            start = own_copy_path(d)
            try:
                start.parent.mkdir(parents=True, exist_ok=True)
            except OSError:
                pass
            return str(start)
        return d.path or (d.title + ".sgclip")

    def save_as(self, path=None) -> bool:
        if self.doc is None:
            return False
        if path is None:
            path, _ = QFileDialog.getSaveFileName(self.w, "Save clip as", self.save_start(),
                                                  "Clips (*.sgclip);;All files (*)")
            if not path:
                return False
        return self._saving(lambda: save_clip(self.doc, path))

    def save_as_word(self, gloss=None) -> bool:
        """Save into the open library as a new word named ``gloss`` (asked when None)."""
        if self.doc is None:
            return False
        if self.session.library is None:
            self.w.error_message("Open a library first (File > Open library).")
            return False
        why = protected_reason(self.session.library.folder / "library.json")
        if why:
            self.w.statusBar().showMessage(
                f"No word is added to this library ({why}): save your copy", 8000)
            return self.save_as()
        if gloss is None:
            gloss, ok = QInputDialog.getText(self.w, "Save as new word", "Gloss of the new word:",
                                             text=self.doc.clip.gloss + " 2")
            if not ok or not gloss.strip():
                return False
        return self._saving(lambda: save_to_library(self.doc, self.session.library.folder, gloss=gloss.strip()))

    def _saving(self, fn) -> bool:
        try:
            path = fn()
        except Exception as e:
            self.w.error(e)
            return False
        self._drop_recovery()
        if self.doc.library:
            self.session.set_library(load_library(self.doc.library))   # the browser and word cache follow
        self.session.set_clip_path(path)
        self._update_actions()
        self.w.statusBar().showMessage(f"Saved {path}", 5000)
        return True

    def save_retargeted(self, path=None) -> bool:
        """Save the retargeted clip on the current target."""
        r, t = self.session.result, self.session.target
        if r is None or t is None:
            self.w.error_message("Nothing retargeted yet: wait for the retargeting to finish.")
            return False
        if path is None:
            start = str(Path(self.doc.path).with_name(retargeted_name(self.doc, t.name))) \
                if self.doc.path else retargeted_name(self.doc, t.name)
            if protected_reason(start):    # never beside a bundled word: in the user's folder
                start = str(edits_dir() / Path(start).name)
                try:
                    edits_dir().mkdir(parents=True, exist_ok=True)
                except OSError:
                    pass
            path, _ = QFileDialog.getSaveFileName(self.w, "Save retargeted version", start,
                                                  "Clips (*.sgclip)")
            if not path:
                return False
        try:
            p = save_retargeted(r.clip, path)
        except Exception as e:
            self.w.error(e)
            return False
        self.w.statusBar().showMessage(f"Saved {p}", 5000)
        return True

    def bvh_choices(self) -> list:
        """(label, clip, character) for BVH export: the clip on its character, and on
        the target retargeted and copied directly."""
        d, s = self.doc, self.session
        out = [(f"{d.character.name} (this clip)", d.clip, d.character)]
        if s.target is not None:
            if s.result is not None and s.result.clip.n_frames == d.clip.n_frames:
                out.append((f"{s.target.name} retargeted", s.result.clip, s.target))
            out.append((f"{s.target.name} direct copy", direct(d.clip, s.target), s.target))
        return out

    def export_bvh_dialog(self) -> bool:
        if self.doc is None:
            return False
        choices = self.bvh_choices()
        label, ok = QInputDialog.getItem(self.w, "Export BVH", "Motion and character:",
                                         [c[0] for c in choices], 0, False)
        if not ok:
            return False
        path, _ = QFileDialog.getSaveFileName(self.w, "Export BVH", self.doc.title + ".bvh",
                                              "BVH (*.bvh)")
        return bool(path) and self.export_bvh(path, [c[0] for c in choices].index(label))

    def export_bvh(self, path, choice: int = 0) -> bool:
        _label, clip, ch = self.bvh_choices()[choice]
        try:
            p = export_bvh(clip, ch, path)
        except Exception as e:
            self.w.error(e)
            return False
        self.w.statusBar().showMessage(f"Exported {p}", 5000)
        return True

    def export_on_rig_dialog(self) -> bool:
        """File > Export on rig...: the word on the user's own BVH rig (:mod:`.rig_export`)."""
        return self.rig_export.ask()

    def confirm_discard(self, defer: bool = False) -> bool:
        """Before the document goes (another word, close, quit): ask to save changes.

        True when it may go (saved, discarded, or nothing to save).  ``defer``: the
        document goes only later (a word still to be read), so a Discard is carried out
        when the next document replaces this one, or by a later call; until then the
        edits and their recovery file stay, and :meth:`keep_edits` (the word could not be
        read) or any further edit takes the answer back.
        """
        if self.doc is None or not self.doc.modified:
            return True
        if not self._discard_agreed:
            answer = self._ask_save()
            if answer == QMessageBox.Save:
                return self.save()
            if answer != QMessageBox.Discard:
                return False
            self._discard_agreed = True
        if not defer:
            self._discard()
        return True

    def keep_edits(self) -> None:
        """The document stays after all (a word picked after "Discard" could not be read):
        its edits stay unsaved, as they were."""
        self._discard_agreed = False

    def _ask_save(self):
        box = QMessageBox(QMessageBox.Warning, "Save changes?",
                          f"Save the changes to {self.doc.title} before it is closed?",
                          QMessageBox.Save | QMessageBox.Discard | QMessageBox.Cancel, self.w)
        box.setObjectName("saveChangesBox")
        box.setDefaultButton(QMessageBox.Save)
        box.exec()
        return box.standardButton(box.clickedButton())

    def _discard(self) -> None:
        self._discard_agreed = False
        self._drop_recovery()
        self.doc.stack.set_clean()

    # ---- autosave and recovery ------------------------------------------------------
    def autosave_now(self) -> None:
        """Write the document to its recovery file if it has unsaved changes."""
        if self.doc is None or not self.doc.modified:
            return
        try:
            recovery.write(self.doc, recovery_dir(), self._rid)
        except Exception as e:   # a full disk must not stop the editing; say so
            self.w.statusBar().showMessage(f"Autosave failed: {e}", 8000)

    def _drop_recovery(self) -> None:
        self._autosave.stop()
        for ext in (".json", ".sgclip"):
            (recovery_dir() / (self._rid + ext)).unlink(missing_ok=True)
        self._rid = recovery.new_id()

    def offer_recovery(self) -> None:
        """At start: read the recovery folder in a thread (a damaged file, a FIFO or a
        slow disk never holds the window), then offer what a crashed session left."""
        folder = recovery_dir()
        self._background.run(lambda: recovery.scan(folder), self._scanned, "recovery-scan")

    def _scanned(self, found) -> None:
        if isinstance(found, BaseException):    # scan does not raise; said, never a crash
            log.warning("recovery folder %s could not be read: %s", recovery_dir(), found)
            found = recovery.Scan()
        for line in found.skipped:
            log.warning("recovery skipped: %s", line)
        self.recoveryScanned.emit(found)
        if found.found:
            self._offer(found)

    def _offer(self, scan) -> None:
        found = scan.found
        names = ", ".join(r.title[:80] for r in found[:5]) + (" ..." if len(found) > 5 else "")
        text = (f"SignRetarget did not close normally. Unsaved edits of {names} "
                "can be recovered.")
        if scan.skipped:
            n = len(scan.skipped)
            text += (f"\n\n{n} damaged recovery file{'s were' if n > 1 else ' was'} skipped "
                     "(details in the log).")
        box = QMessageBox(QMessageBox.Question, "Recover unsaved work?", text, parent=self.w)
        box.setObjectName("recoveryBox")
        rec_b = box.addButton("Recover", QMessageBox.AcceptRole)
        dis_b = box.addButton("Discard", QMessageBox.DestructiveRole)
        box.addButton("Later", QMessageBox.RejectRole)
        box.exec()
        if box.clickedButton() is dis_b:
            for r in found:
                recovery.discard(r)
            return
        if box.clickedButton() is not rec_b:
            return
        rec = found[0]
        self._background.run(lambda: recovery.restore(rec), lambda doc: self._restored(rec, doc),
                             "recovery-restore")

    def _restored(self, rec, doc) -> None:
        """The recovery read off the GUI thread: the document (or why not)."""
        ok = False
        if isinstance(doc, BaseException):
            self.w.error(doc)
        else:
            ok = self._apply_recovered(rec, doc)
        self.recoveryDone.emit(ok)

    def recover(self, rec) -> bool:
        """Restore ``rec`` now (the checks run first: a bad file is an error shown, the
        document untouched)."""
        try:
            doc = recovery.restore(rec)
        except Exception as e:
            self.w.error(e)
            return False
        return self._apply_recovered(rec, doc)

    def _apply_recovered(self, rec, doc) -> bool:
        if not self.confirm_discard():
            return False
        self._incoming = doc
        self.w.set_clip(doc.clip.copy(), doc.character)
        recovery.discard(rec)
        self.autosave_now()
        self.w.statusBar().showMessage(f"Recovered unsaved edits of {doc.title}", 8000)
        return True

    def shutdown(self) -> None:
        """The window closes after the user agreed: no recovery is left behind."""
        self._retarget.stop()      # its timer must not reach the closed viewport
        self._autosave.stop()
        self._drop_recovery()
        self.updater.stop()
        self.rig_export.cancel()
