"""Retargeting of one clip off the GUI thread (superqt worker around ``retarget_steps``)."""

from __future__ import annotations

from PySide6.QtCore import QObject, QThreadPool, Signal
from superqt.utils import create_worker

from core.retarget import retarget_steps

from .viewport import motion
from .worker_priority import in_background


def retarget_and_pose(clip, source, target, settings=None):
    """:func:`core.retarget.retarget_steps`, then the poses of the result on ``target``
    (:func:`app.viewport.motion`: the forward kinematics of a long clip takes seconds, so
    not on the GUI thread).  Yields ``(done, total)``; returns ``(result, poses)``."""
    result = yield from retarget_steps(clip, source, target, settings)
    return result, motion(target, result.clip.dof, result.clip.root)


class RetargetRunner(QObject):
    """Runs :func:`core.retarget.retarget_steps` in a worker thread, one clip at a time,
    at a lower CPU priority than the GUI (:mod:`app.worker_priority`).

    Signals (delivered on the GUI thread): ``progress(float)`` in 0..1,
    ``done(RetargetResult)`` (its poses on the target, computed in the worker, are
    :meth:`poses_of` it), ``failed(Exception)`` (an ``ImportError`` means the
    engine is not installed) and ``stopped()`` after any of those or a cancel.
    Starting a new clip cancels the one running; a cancelled worker's late
    results are dropped.  The workers run on a thread pool of their own, so the
    threads they lower to background priority never go back to Qt's global pool
    (an unprivileged process cannot raise a thread's priority again).
    """

    progress = Signal(float)
    done = Signal(object)
    failed = Signal(object)
    stopped = Signal()

    def __init__(self, parent=None):
        super().__init__(parent)
        self.worker = None
        self._poses = (None, None)    # the last result done and its app.viewport.Motion
        self.job = (None, None, None, None)     # (clip, source, target, settings) of the last start
        self.pool = QThreadPool(self)
        self._live = set()   # started, not finished: kept referenced until they end

    @property
    def running(self) -> bool:
        return self.worker is not None

    def start(self, clip, source, target, settings=None) -> None:
        self.cancel()
        self.job = (clip, source, target, settings)
        w = create_worker(in_background(retarget_and_pose), clip, source, target, settings,
                          _ignore_errors=True, _start_thread=False)
        w.yielded.connect(lambda item, w=w: self._is(w) and self.progress.emit(
            item[0] / item[1] if item[1] else 0.0))
        w.returned.connect(lambda out, w=w: self._is(w) and self._done(*out))
        w.errored.connect(lambda exc, w=w: self._is(w) and self.failed.emit(exc))
        w.finished.connect(lambda w=w: self._finish(w))
        self.worker = w
        self._live.add(w)
        w.finished.connect(lambda w=w: self._live.discard(w))
        self.pool.start(w)

    def cancel(self) -> bool:
        """Stop the running worker at its next progress step; True if one was running."""
        w, self.worker = self.worker, None
        if w is None:
            return False
        w.quit()
        self.stopped.emit()
        return True

    def shutdown(self, msecs: int = 5000) -> bool:
        """Cancel and wait up to ``msecs`` for the workers to end; False if one is still in a step."""
        self.cancel()
        for w in list(self._live):
            w.quit()
        return self.pool.waitForDone(msecs)

    def _done(self, result, poses) -> None:
        self._poses = (result, poses)
        self.done.emit(result)

    def poses_of(self, result):
        """The poses (:class:`app.viewport.Motion`) the worker computed for ``result``;
        None for any other result (an edit's incremental one)."""
        return self._poses[1] if self._poses[0] is result else None

    def _is(self, w) -> bool:
        return w is self.worker

    def _finish(self, w):
        if self._is(w):
            self.worker = None
            self.stopped.emit()
