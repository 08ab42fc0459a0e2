"""Files in and out of the window: File > Open (clip, BVH, library folder), drops, the
recent files, Export viewport as PNG, the batch dialog.

:class:`FileController` reads a file in the word controller's worker
(:mod:`app.file_open`), then shows it through ``window.set_clip`` or opens its library;
what it writes (PNG captions, the batch's library) it reads from the window's session.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QObject
from PySide6.QtWidgets import QFileDialog

from core.model.characters import STANDARD, get_character

from . import export_png, settings
from .batch_dialog import BatchDialog
from .file_open import FileRequest, dropped_path, imported_message, read_file


class FileController(QObject):
    """Opening and exporting files for ``window``."""

    def __init__(self, window):
        super().__init__(window)
        self.w, self.session = window, window.session
        self.batch = None

    # ---- opening ------------------------------------------------------------------
    def open_path(self, path, first_word: bool = False) -> bool:
        """Open a clip (``.sgclip``), a BVH file or a library folder (``first_word``: and
        then its first word): read and made ready in a worker (:mod:`app.file_open`) with
        progress and Cancel, while what is open stays usable; then shown in one step, or
        its error shown in the error dialog.  Unsaved edits are offered for saving first
        (a Discard takes effect when the new clip appears).  False if the user kept the
        edits (nothing is read); True when the file is being read."""
        w, words = self.w, self.w.word_control
        request = FileRequest.of(path, first_word)
        replaces_clip = request.kind != "library"
        words.drop_opening(keep_answer=replaces_clip)
        if replaces_clip and not w.editing.confirm_discard(defer=True):
            return False
        words.opener.start(request, read_file, request, self.session.target, progress=True)
        w.statusBar().showMessage(f"Opening {request.name}...")
        w.open_progress.begin()
        return True

    def file_read(self, request, opened) -> None:
        """A file requested by :meth:`open_path` was read: show it, remember it."""
        w = self.w
        if opened.library is not None:
            w.set_library(opened.library)
            if request.first_word and len(opened.library):
                w.browser.select(opened.library.entries[0].gloss)
        elif not w.set_clip(opened.clip, opened.character, shown=opened.shown):
            return
        elif request.kind == "bvh":
            w.statusBar().showMessage(imported_message(request.name, opened), 8000)
        settings.add_recent(str(request.path))

    def open_file_dialog(self):
        path, _ = QFileDialog.getOpenFileName(self.w, "Open clip or BVH file", "",
                                              "Clips and BVH (*.sgclip *.bvh);;All files (*)")
        if path:
            self.open_path(path)

    def open_library_dialog(self):
        d = QFileDialog.getExistingDirectory(self.w, "Open sign library folder")
        if d:
            self.open_path(d)

    def drag_enter(self, event):
        if dropped_path(event.mimeData()) is not None:
            event.acceptProposedAction()

    def drop(self, event):
        """A file or folder dropped on the window opens as with File > Open."""
        path = dropped_path(event.mimeData())
        if path is not None:
            event.acceptProposedAction()
            self.open_path(path)

    def fill_recent_menu(self):
        m = self.w.recent_menu
        m.clear()
        files = settings.recent_files()
        for p in files:
            a = m.addAction(p)
            a.triggered.connect(lambda _=False, p=p: self.open_path(p))
        if not files:
            m.addAction("(none)").setEnabled(False)

    # ---- exporting ------------------------------------------------------------------
    def export_png_dialog(self):
        """Ask for a file (default ``word-target-frame.png``) and save the viewport there."""
        s = self.session
        gloss = s.clip.gloss if s.clip is not None else ""
        name = export_png.default_name(gloss, s.target.name if s.target else "", self.w.timeline.frame)
        folder = settings.value("png_folder", str(Path.home()), str)
        path, _ = QFileDialog.getSaveFileName(self.w, "Export viewport", str(Path(folder) / name),
                                              "PNG images (*.png)")
        if path:
            settings.settings().setValue("png_folder", str(Path(path).parent))
            self.export_png(path)

    def caption(self) -> str:
        """The caption of an exported image: word, characters, frame, key-pair distances."""
        s, w = self.session, self.w
        c = s.clip
        if c is None:
            return ""
        return export_png.caption_text(c.gloss, c.meaning, s.source.name,
                                       s.target.name if s.target else "-", w.timeline.frame,
                                       c.n_frames, c.fps, w.diagnostics.frame_relations,
                                       w.diagnostics.names)

    def export_png(self, path, caption: bool | None = None) -> None:
        """Save the viewport as PNG (``caption``: add the caption strip; default: the
        *Caption on exported images* setting)."""
        w = self.w
        path = str(path) if str(path).lower().endswith(".png") else str(path) + ".png"
        if caption is None:
            caption = w.actions_by_name["png_caption"].isChecked()
        try:
            export_png.save_png(w.viewport.grab_image(), path, self.caption() if caption else "")
        except Exception as e:
            w.error(e)
            return
        w.statusBar().showMessage(f"Saved {path}", 5000)

    def open_batch_dialog(self):
        lib = self.session.library
        if lib is None or not len(lib):
            self.w.error_message("Open a library with words first (File > Open library).")
            return
        out = settings.value("batch_out", str(Path.home() / "signretarget-batch"), str)
        self.batch = BatchDialog(lib, get_character(lib.character or STANDARD), out, self.w)
        self.batch.batchFinished.connect(
            lambda state: settings.settings().setValue("batch_out", self.batch.out_edit.text()))
        self.batch.openResult.connect(self.open_batch_result)
        self.batch.open()

    def open_batch_result(self, folder) -> None:
        """Open a library the batch wrote, on its first word."""
        self.open_path(folder, first_word=True)

    def shutdown(self) -> None:
        if self.batch is not None:
            self.batch.done(0)
