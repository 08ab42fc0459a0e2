"""Opening a word of the library without blocking the GUI thread.

A word read ahead (:mod:`app.word_cache`) opens from memory at once.  Any other word
is read, validated and its character's body prepared in a worker thread
(:meth:`app.word_cache.WordCache.load`); the window then shows the whole word in one
step on the GUI thread (``MainWindow.set_clip``).  Until then the word open before
stays on show and usable, so nothing ever shows half a word.  The latest request
wins: a word asked for while another is still being read replaces it, and the
earlier one's late result (or error) is dropped.
"""

from __future__ import annotations

import time

from PySide6.QtCore import QObject, QThreadPool, Signal
from superqt.utils import create_worker


class WordOpener(QObject):
    """Reads words of a library for the window, one request at a time.

    Parameters
    ----------
    cache : app.word_cache.WordCache
        The words read ahead; a word read here is kept there too.

    Signals (on the GUI thread): ``opened(entry, clip)`` with a copy of the word's
    :class:`core.model.clip.Clip`, ``failed(entry, exception)`` when its file cannot be
    read (the exception's first line is the message for the user).
    """

    opened = Signal(object, object)
    failed = Signal(object, object)

    def __init__(self, cache, parent=None):
        super().__init__(parent)
        self.cache = cache
        self.pool = QThreadPool(self)
        self._worker = None
        self._entry = None
        self._live = set()   # started, not finished: kept referenced until they end

    @property
    def pending(self):
        """The entry being read, or ``None``."""
        return self._entry

    def request(self, library, entry) -> bool:
        """Open ``entry`` of ``library``: True if it opened at once (read ahead), False if it
        is being read (``opened`` or ``failed`` follows unless another request comes first)."""
        self.cancel()
        clip = self.cache.get(library, entry)
        if clip is not None:
            self.opened.emit(entry, clip)
            return True
        w = create_worker(self.cache.load, library, entry, _ignore_errors=True, _start_thread=False)
        w.returned.connect(lambda clip, w=w: self._done(w) and self.opened.emit(entry, clip))
        w.errored.connect(lambda exc, w=w: self._done(w) and self.failed.emit(entry, exc))
        w.finished.connect(lambda w=w: self._live.discard(w))
        self._worker, self._entry = w, entry
        self._live.add(w)
        self.pool.start(w)
        return False

    def cancel(self) -> bool:
        """Forget the word being read (its result will be dropped); True if there was one."""
        pending = self._worker is not None
        self._worker = self._entry = None
        return pending

    def shutdown(self, msecs: int = 5000) -> bool:
        """Forget the request and wait up to ``msecs`` for the reading to end."""
        self.cancel()
        return self.pool.waitForDone(msecs)

    def _done(self, w) -> bool:
        """Whether ``w`` is the current request (then it is over)."""
        if w is not self._worker:
            return False
        self._worker = self._entry = None
        return True


def wait_opened(qapp, window, timeout_s: float = 30.0) -> None:
    """Run ``qapp``'s events until ``window`` has no word being read (for scripts and
    benchmarks that drive the window); TimeoutError if it still has one after
    ``timeout_s`` (a script must not go on with the previous word on show)."""
    t_end = time.perf_counter() + timeout_s
    while window.opening() and time.perf_counter() < t_end:
        qapp.processEvents()
        time.sleep(0.005)
    if window.opening():
        raise TimeoutError(f"{window.opening()} was still being read after {timeout_s:g} s")
