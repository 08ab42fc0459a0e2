"""The open library and the clip on show: opening a library's words and showing a clip.

:class:`WordController` owns the words read ahead (:class:`app.word_cache.WordCache`) and
the reader of words and files (:class:`app.word_open.WordOpener`); it puts what opens into
the window's session (:meth:`core.session.Session.open_clip`, ``set_library``) and keeps
the cache and the library browser on the session's library (``library_changed``), so
anyone who changes the library -- a save into it, a batch -- only tells the session.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QObject

from core.errors import FormatError
from core.model.characters import STANDARD, get_character
from core.model.library import Entry, bundled_library, load_library

from . import settings
from .batch_job import engine_available
from .live_view import source_title
from .word_cache import WordCache
from .word_open import WordOpener


class WordController(QObject):
    """Library, words and the clip on show of ``window``."""

    def __init__(self, window):
        super().__init__(window)
        self.w, self.session = window, window.session
        self.words = WordCache()        # the library's words read ahead off the GUI thread
        self.opener = WordOpener(self.words, self)   # words not read ahead, and files: in a worker
        self.opener.opened.connect(self._opened)
        self.opener.failed.connect(self._open_failed)
        self.opener.progressed.connect(self._open_progressed)
        self._hint = ""
        self.session.library_changed.connect(self._library_changed)

    # ---- library ------------------------------------------------------------------
    def open_bundled_library(self, engine_missing: str) -> None:
        """Open the last library used, else the bundled one (an empty one is fine)."""
        w, s = self.w, self.session
        last = settings.value("library", "", str)
        try:
            self.set_library(load_library(last) if last and Path(last).exists() else bundled_library())
        except FormatError:
            self.set_library(None, "The bundled sign library is not installed yet. "
                                   "Open a clip or BVH file with File > Open.")
        if s.library is not None and len(s.library) and s.clip is None:
            word = settings.value("word", "", str)
            try:
                w.browser.select(word or s.library.entries[0].gloss)
            except KeyError:
                w.browser.select(s.library.entries[0].gloss)
        if not engine_available():
            w.statusBar().showMessage(engine_missing, 10000)

    def set_library(self, library, hint: str = "") -> None:
        """Open ``library`` (``hint``: what the browser says when there is none)."""
        self.drop_opening()
        self._hint = hint
        self.session.set_library(library)
        if library is not None:
            self.w.statusBar().showMessage(f"Library {library.name}: {len(library)} words", 5000)

    def _library_changed(self, library) -> None:
        hint, self._hint = self._hint, ""
        self.words.set_library(library)
        self.w.browser.set_library(library, hint)

    # ---- opening words ----------------------------------------------------------------
    def open_entry(self, entry) -> None:
        """Open a word of the current library: at once when it was read ahead, else read
        in a worker (:mod:`app.word_open`) while the word on show stays usable.  Unsaved
        edits of the word on show are offered for saving first."""
        w = self.w
        pending = self.opener.pending
        if isinstance(pending, Entry) and pending.gloss == entry.gloss:
            return
        self.drop_opening(keep_answer=True)
        if not w.editing.confirm_discard(defer=True):
            w.browser.mark_open(w.browser.open_gloss)
            return
        if not self.opener.request(self.session.library, entry):
            w.statusBar().showMessage(f"Opening {entry.gloss}...")
            w.open_progress.begin()

    def opening(self) -> str:
        """The word or file being read for opening (its gloss or file name), or "" (none)."""
        pending = self.opener.pending
        if pending is None:
            return ""
        return pending.gloss if isinstance(pending, Entry) else pending.name

    def drop_opening(self, keep_answer: bool = False) -> None:
        """Forget the word or file being read, if any (and its "Opening..." message and
        progress); a "Discard" given for it is taken back unless ``keep_answer``
        (another word or clip replaces it)."""
        if self.opener.cancel():
            self._end_opening()
            if not keep_answer:
                self.w.editing.keep_edits()

    def _end_opening(self) -> None:
        self.w.statusBar().clearMessage()
        self.w.open_progress.end()

    def cancel_open(self) -> None:
        """Stop reading the word or file asked for: what is on show stays as it was (and
        stays selected in the library)."""
        self.drop_opening()
        self.w.browser.mark_open(self.w.browser.open_gloss)

    def _opened(self, request, result) -> None:
        self._end_opening()
        if isinstance(request, Entry):
            self._word_read(request, result)
        else:
            self.w.files.file_read(request, result)

    def _open_failed(self, request, exc) -> None:
        """A word or file could not be read: say so; what is on show stays (a word, selected)."""
        self._end_opening()
        self.w.editing.keep_edits()
        self.w.browser.mark_open(self.w.browser.open_gloss)
        self.w.error(exc)

    def _open_progressed(self, request, fraction: float) -> None:
        if request is self.opener.pending:
            self.w.open_progress.set_fraction(fraction)

    def _word_read(self, entry, clip) -> None:
        """A word requested by :meth:`open_entry` was read: show it."""
        self.set_clip(clip, gloss=entry.gloss)
        if self.session.library is not None:
            self.words.prioritise(self.words.neighbours(self.session.library.entries, entry))

    # ---- the clip on show ---------------------------------------------------------------
    def set_clip(self, clip, source=None, gloss: str = "", shown=None) -> bool:
        """Show ``clip`` on its character (``source``: a Character, e.g. from a BVH file);
        False if the user kept the unsaved edits of the clip on show.

        ``gloss``: the library word it was opened from (selected in the library), if any.
        ``shown``: its poses made ready in a worker (:class:`app.file_open.Shown`).
        A word or file still being read for opening is dropped.
        """
        w = self.w
        self.drop_opening()
        if not w.editing.confirm_discard():
            w.browser.mark_open(w.browser.open_gloss)
            return False
        w.retargeting.cancel_retarget()
        if source is None:
            try:
                source = get_character(clip.character or STANDARD)
            except Exception:
                source = get_character(STANDARD)
                w.statusBar().showMessage(f"Unknown character {clip.character!r}; playing on {STANDARD}", 8000)
        w.live.reset()
        if source is not w.viewport.actors["source"].character:
            w.viewport.set_character("source", source)
        w.viewport.set_title("source", source_title(clip, source))
        w.viewport.set_motion("source", clip.dof, clip.root, poses=shown.source if shown else None)
        w.setWindowTitle(f"{clip.gloss or Path(clip.path).stem or 'clip'} - SignRetarget")
        w.browser.mark_open(gloss)
        w.timeline.set_clip(clip.n_frames, clip.fps)
        self.session.open_clip(clip, source, gloss)    # the editing makes it its document
        w.retargeting.start_retarget(shown)
        w.clipOpened.emit(clip)
        return True

    def shutdown(self) -> None:
        self.words.stop()
        return self.opener.shutdown(5000)
