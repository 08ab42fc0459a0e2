"""Retargeting after an edit, off the GUI thread, of only the frames the edit changed.

:class:`RetargetUpdater` keeps one worker thread.  Each edit submits the edited
clip with the *base* it starts from -- a clip, its RetargetResult and the
characters -- and the worker runs :func:`core.retarget.incremental.retarget_update`
on the frames that differ between the two.  Edits that arrive while the worker
is busy are coalesced: only the newest waits, the ones in between are skipped
(the newest one's difference covers them).  Results come back on the GUI thread
through ``done``; the controller drops those of an edit that is no longer the
newest from the panes but keeps them as the next base.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field

from PySide6.QtCore import QObject, Signal

from core.retarget.incremental import edited_frames, retarget_update


@dataclass
class Base:
    """A clip and its retargeting: what the next edit's update starts from.
    ``key`` identifies the source's sensitive points (an edit of them needs a full retarget)."""

    clip: object
    result: object
    source: object
    target: object
    key: bytes


def points_key(character) -> bytes:
    """Bytes that change whenever a character's sensitive points move, or a user point
    (``extra_points``) is added, moved or removed."""
    return character.point_joint.tobytes() + character.point_offset.tobytes() + \
        repr(character.extra_points).encode()


@dataclass
class Job:
    """One submitted edit; the worker fills ``update`` (an
    :class:`core.retarget.incremental.Update`) and ``cpu_s`` (its thread CPU time, s)."""

    serial: int
    generation: int
    base: Base
    clip: object
    update: object = None
    cpu_s: float = 0.0
    submitted: float = field(default_factory=time.perf_counter)


class RetargetUpdater(QObject):
    """One worker thread retargeting the newest edit incrementally.

    Signals (on the GUI thread): ``done(Job)``, ``failed(Job, Exception)``.
    ``serial`` is the newest job's number, ``generation`` grows at each
    :meth:`reset` (a new document, target or set of sensitive points): jobs of an
    older generation are stale.
    """

    done = Signal(object)
    failed = Signal(object, object)

    def __init__(self, parent=None):
        super().__init__(parent)
        self.serial = 0
        self.generation = 0
        self._cond = threading.Condition()
        self._pending: Job | None = None
        self._stopping = False
        self._context = (None, None)    # ((source, target, key), Context): reused from edit to edit
        self._thread = threading.Thread(target=self._loop, name="retarget-update", daemon=True)
        self._thread.start()

    def submit(self, base: Base, clip) -> Job:
        """Retarget ``clip`` (an edit of ``base.clip``) from ``base``; replaces a job
        that has not started yet."""
        self.serial += 1
        job = Job(self.serial, self.generation, base, clip)
        with self._cond:
            self._pending = job
            self._cond.notify()
        return job

    def reset(self) -> None:
        """Make every submitted job stale."""
        self.generation += 1
        with self._cond:
            self._pending = None

    def stop(self) -> None:
        """End the worker thread (waits for the running job)."""
        with self._cond:
            self._stopping, self._pending = True, None
            self._cond.notify()
        self._thread.join(timeout=10.0)

    def _loop(self) -> None:
        while True:
            with self._cond:
                while self._pending is None and not self._stopping:
                    self._cond.wait()
                if self._stopping:
                    return
                job, self._pending = self._pending, None
            self._run(job)

    def _context_of(self, b: Base):
        """The engine's per-(source, target, settings) context, kept while they stay."""
        from core.retarget.api import RetargetSettings
        from core.retarget.arms import Context
        key, ctx = self._context
        if key is None or key[0] is not b.source or key[1] is not b.target or key[2] != b.key:
            ctx = Context(b.source, b.target, RetargetSettings())
            self._context = ((b.source, b.target, b.key), ctx)
        return ctx

    def _run(self, job: Job) -> None:
        t0 = time.thread_time()
        b = job.base
        try:
            try:
                frames = edited_frames(b.clip, job.clip)
            except ValueError:      # not frame by frame (frame count, pins): the whole clip
                frames = (0, job.clip.n_frames - 1)
            job.update = retarget_update(b.result, job.clip, b.source, b.target, frames,
                                         context=self._context_of(b))
        except Exception as exc:   # noqa: BLE001 -- reported on the GUI thread
            job.cpu_s = time.thread_time() - t0
            self.failed.emit(job, exc)
            return
        job.cpu_s = time.thread_time() - t0
        self.done.emit(job)
