"""A dedicated QThread per capture device, used as the session's ``thread_factory``."""

from __future__ import annotations

from PySide6.QtCore import QThread


class DeviceThread(QThread):
    """Runs one :class:`core.capture.session.DeviceReader` loop (``target``) in its own QThread.

    Offers the ``start()`` / ``join(timeout)`` pair the core session expects.
    The loop reads with short timeouts and checks the session's halt flag, so
    ``join`` returns promptly after :meth:`CaptureSession.stop`.
    """

    def __init__(self, target, name: str = "capture", parent=None):
        super().__init__(parent)
        self._target = target
        self.setObjectName(name)

    def run(self) -> None:
        self._target()

    def join(self, timeout: float | None = None) -> bool:
        return self.wait(-1 if timeout is None else int(timeout * 1000))
