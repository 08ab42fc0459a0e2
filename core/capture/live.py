"""Live retargeting of captured poses onto one or more target characters.

A :class:`LiveRetarget` thread takes the newest live pose whenever it is free
(older poses are skipped, never queued: the picture stays current however
slow the engine is) and runs the engine's frame-at-a-time
``core.retarget.stream.StreamRetargeter`` for every target, keeping each
target's elbow coherent from frame to frame.  Without the engine it copies
the angles (the paper's "direct" baseline) and says so in :attr:`engine`.
"""

from __future__ import annotations

import threading
import time

import numpy as np


class LiveRetarget(threading.Thread):
    """Retarget the newest offered pose onto each target; results go to ``on_result``.

    Parameters
    ----------
    targets : list of str
        Character names or files (see :func:`core.model.characters.get_character`).
    on_result : callable(target, pose, dof, t_done_ns)
        Called from this thread with the offered pose (a ``LivePose``), the
        retargeted DOF (70,) radians and the monotonic time it was done.
    source : str
        The captured character (Joe).
    """

    def __init__(self, targets, on_result, source: str = "Joe", fps: float = 100.0):
        super().__init__(daemon=True, name="live-retarget")
        self.targets = list(targets)
        self.on_result = on_result
        try:
            from ..retarget.stream import StreamRetargeter
            self.engines = {t: StreamRetargeter(source, t, fps=fps) for t in self.targets}
            self.engine = "core.retarget.stream.StreamRetargeter"
        except ImportError as e:
            self.engines = {}
            self.engine = f"direct copy (retargeting engine unavailable: {e})"
        self.offered = 0
        self.done = 0
        self.errors = 0
        self.last_error = ""
        self._pending = None
        self._halt = False
        self._cond = threading.Condition()

    def offer(self, pose) -> None:
        """Hand over the newest pose (any thread); replaces one not yet taken."""
        with self._cond:
            self._pending = pose
            self.offered += 1
            self._cond.notify()

    def stop(self, timeout: float = 5.0) -> None:
        with self._cond:
            self._halt = True
            self._cond.notify()
        if self.is_alive():
            self.join(timeout)

    def run(self) -> None:
        while True:
            with self._cond:
                while self._pending is None and not self._halt:
                    self._cond.wait(0.1)
                if self._halt:
                    return
                pose, self._pending = self._pending, None
            for t in self.targets:
                try:
                    eng = self.engines.get(t)
                    q = eng.step(pose.dof) if eng is not None else np.array(pose.dof)
                except Exception as e:  # noqa: BLE001 - one bad frame must not end live retargeting
                    self.errors += 1
                    self.last_error = f"{type(e).__name__}: {e}"
                    continue
                self.on_result(t, pose, q, time.monotonic_ns())
            self.done += 1
