"""Opening words and files without blocking the GUI thread.

A word read ahead (:mod:`app.word_cache`) opens from memory at once.  Any other word
is read, validated and its character's body prepared in a worker thread
(:meth:`app.word_cache.WordCache.load`); a file (File > Open, the recent files, the
command line) is read, validated and prepared in the same way by
:func:`app.file_open.read_file`, with progress.  The window then shows the whole word
or file in one step on the GUI thread (``MainWindow.set_clip``).  Until then what was
open before stays on show and usable, so nothing ever shows half a word.  The
latest request wins: a request made while another is still being read replaces it,
and the earlier one's late result (or error) is dropped; a job with progress is also
stopped at its next progress report (:class:`core.errors.Cancelled`).
"""

from __future__ import annotations

import threading
import time

from PySide6.QtCore import QObject, QThreadPool, Signal
from superqt.utils import create_worker

from core.errors import Cancelled

#: progress is passed on to the GUI thread when it moved by at least this much
PROGRESS_STEP = 0.01
#: worker threads: a request dropped while its job runs on to its next progress report
#: (or, for a word, to its end) must not make the next request wait
THREADS = 4


class WordOpener(QObject):
    """Reads words of a library, and files, for the window, one request at a time.

    Parameters
    ----------
    cache : app.word_cache.WordCache
        The words read ahead; a word read here is kept there too.

    Signals (on the GUI thread): ``opened(request, result)`` -- for a word (an
    :class:`core.model.library.Entry`) a copy of its :class:`core.model.clip.Clip` --
    ``failed(request, exception)`` when it cannot be read (the exception's first line
    is the message for the user), ``progressed(request, fraction)`` (0..1) while a job
    started with progress runs.
    """

    opened = Signal(object, object)
    failed = Signal(object, object)
    progressed = Signal(object, float)

    def __init__(self, cache, parent=None):
        super().__init__(parent)
        self.cache = cache
        self.pool = QThreadPool(self)
        self.pool.setMaxThreadCount(max(THREADS, self.pool.maxThreadCount()))
        self._worker = None
        self._request = None
        self._stop = threading.Event()
        self._live = set()   # started, not finished: kept referenced until they end

    @property
    def pending(self):
        """The request being read (an entry, or a file request), or ``None``."""
        return self._request

    def request(self, library, entry) -> bool:
        """Open ``entry`` of ``library``: True if it opened at once (read ahead), False if it
        is being read (``opened`` or ``failed`` follows unless another request comes first)."""
        self.cancel()
        clip = self.cache.get(library, entry)
        if clip is not None:
            self.opened.emit(entry, clip)
            return True
        self.start(entry, self.cache.load, library, entry)
        return False

    def start(self, request, job, *args, progress: bool = False) -> None:
        """Run ``job(*args)`` in a worker for ``request`` (any object naming it); with
        ``progress``, as ``job(*args, progress=callback)``: the callback passes the
        fraction done on as ``progressed`` and raises :class:`core.errors.Cancelled` once
        this request is no longer the current one."""
        self.cancel()
        stop = threading.Event()
        kwargs = {"progress": self._reporter(request, stop)} if progress else {}
        w = create_worker(job, *args, **kwargs, _ignore_errors=True, _start_thread=False)
        w.returned.connect(lambda result, w=w: self._done(w) and self.opened.emit(request, result))
        w.errored.connect(lambda exc, w=w: self._done(w) and self.failed.emit(request, exc))
        w.finished.connect(lambda w=w: self._live.discard(w))
        self._worker, self._request, self._stop = w, request, stop
        self._live.add(w)
        self.pool.start(w)

    def _reporter(self, request, stop):
        last = [-1.0]

        def progress(fraction: float) -> None:   # runs in the worker thread
            if stop.is_set():
                raise Cancelled()
            if fraction - last[0] >= PROGRESS_STEP:
                last[0] = fraction
                self.progressed.emit(request, float(fraction))
        return progress

    def cancel(self) -> bool:
        """Forget the request being read (its result will be dropped, a job with progress
        stops at its next report); True if there was one."""
        pending = self._worker is not None
        self._stop.set()
        self._worker = self._request = None
        return pending

    def shutdown(self, msecs: int = 5000) -> bool:
        """Forget the request and wait up to ``msecs`` for the reading to end."""
        self.cancel()
        return self.pool.waitForDone(msecs)

    def _done(self, w) -> bool:
        """Whether ``w`` is the current request (then it is over)."""
        if w is not self._worker:
            return False
        self._worker = self._request = None
        return True


def wait_opened(qapp, window, timeout_s: float = 30.0) -> None:
    """Run ``qapp``'s events until ``window`` has nothing being read (for scripts and
    benchmarks that drive the window); TimeoutError if it still has after ``timeout_s``
    (a script must not go on with the previous word on show)."""
    t_end = time.perf_counter() + timeout_s
    while window.opening() and time.perf_counter() < t_end:
        qapp.processEvents()
        time.sleep(0.005)
    if window.opening():
        raise TimeoutError(f"{window.opening()} was still being read after {timeout_s:g} s")
