"""Words of the open library read ahead in a background thread (Qt-free).

Opening a word used to read and validate its ``.sgclip`` file on the GUI thread.
:class:`WordCache` reads the library's words in a low-priority daemon thread -- the
neighbours of the word just opened first, then the others in list order, up to
:data:`MAX_WORDS` -- and prepares the body of each word's character
(:func:`app.character_actor.load_prepared`), so a word picked in the library opens
from memory.  A cached clip is used only while its file is unchanged (same size and
modification time).  A word not read yet is read by :meth:`WordCache.load` in the
window's opening worker (:mod:`app.word_open`), which keeps it here too.
"""

from __future__ import annotations

import os
import threading
from collections import OrderedDict, deque
from pathlib import Path

from core.model.characters import STANDARD

from .character_actor import load_prepared
from .worker_priority import lower_this_thread

MAX_WORDS = 256    # clips kept (a 3,000-word library is read ahead in part)
NEIGHBOURS = 3     # words either side of the one opened that are read first


def _stamp(path) -> tuple:
    st = os.stat(path)
    return str(path), st.st_mtime_ns, st.st_size


def _same_folder(a, b) -> bool:
    return a is not None and b is not None and Path(a.folder) == Path(b.folder)


class WordCache:
    """Clips of one library read ahead off the GUI thread; see the module docstring."""

    def __init__(self):
        self._lock = threading.Lock()
        self._clips: OrderedDict = OrderedDict()   # stamp -> Clip
        self._queue: deque = deque()
        self._library = None
        self._wake = threading.Event()
        self._thread = None
        self._reading = False   # a reading thread runs or is starting (under the lock)

    def set_library(self, library) -> None:
        """Read ahead the words of ``library`` (``None``: stop).  The same library read
        again (after a save into it) keeps the clips whose files are unchanged."""
        with self._lock:
            if not _same_folder(library, self._library):
                self._clips.clear()
            self._library = library
            self._queue = deque(library.entries[:MAX_WORDS] if library is not None else ())
            start = library is not None and not self._reading
            self._reading = self._reading or start
        if start:   # decided under the lock: a reading thread about to exit has said so
            self._thread = threading.Thread(target=self._run, daemon=True, name="read-words")
            self._thread.start()
        self._wake.set()

    def prioritise(self, entries) -> None:
        """Read these entries (of the current library) next."""
        with self._lock:
            for e in reversed(list(entries)):
                self._queue.appendleft(e)
        self._wake.set()

    def neighbours(self, entries, entry) -> list:
        """The :data:`NEIGHBOURS` entries either side of ``entry`` in ``entries``."""
        try:
            k = entries.index(entry)
        except ValueError:
            return []
        return entries[k + 1:k + 1 + NEIGHBOURS] + entries[max(k - NEIGHBOURS, 0):k][::-1]

    def get(self, library, entry):
        """A copy of ``entry``'s clip if it was read ahead and its file is unchanged, else None."""
        try:
            stamp = _stamp(library.clip_path(entry))
        except Exception:  # noqa: BLE001 - the caller loads it and reports the error
            return None
        with self._lock:
            clip = self._clips.get(stamp) if library is self._library else None
        return clip.copy() if clip is not None else None

    def stop(self) -> None:
        self.set_library(None)

    # ---- the reading thread -----------------------------------------------------
    def _next(self):
        with self._lock:
            while self._queue:
                e = self._queue.popleft()
                if self._library is not None:
                    return self._library, e
        return None, None

    def _run(self) -> None:
        lower_this_thread()
        while True:
            library, entry = self._next()
            if library is None:
                self._wake.wait(1.0)
                self._wake.clear()
                with self._lock:
                    if self._library is None and not self._queue:
                        self._reading = False
                        return
                continue
            self._read(library, entry)

    def _read(self, library, entry) -> None:
        try:
            stamp = _stamp(library.clip_path(entry))
            with self._lock:
                known = stamp in self._clips
            if not known:
                self.load(library, entry)
        except Exception:  # noqa: BLE001 - a broken word is reported when it is opened
            return

    def load(self, library, entry):
        """Read and validate ``entry``'s clip, prepare its character's body, keep the clip
        (while ``library`` is the open one) and return a copy of it.

        Thread-safe; raises what :meth:`core.model.library.Library.load` raises.  A
        character that cannot be loaded is left to the caller (the window plays the clip
        on the standard character and says so).
        """
        try:
            stamp = _stamp(library.clip_path(entry))
        except OSError:   # a missing file: the load says so in its own words
            stamp = None
        clip = library.load(entry)
        try:
            load_prepared(clip.character or STANDARD)
        except Exception:  # noqa: BLE001 - see the docstring
            pass
        with self._lock:
            if library is self._library and stamp is not None:
                self._clips[stamp] = clip
                while len(self._clips) > MAX_WORDS:
                    self._clips.popitem(last=False)
        return clip.copy()
