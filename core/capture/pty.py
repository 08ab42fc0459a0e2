"""A pseudo-terminal pair that looks like a serial port to a driver.

The emulator reads and writes the master side; the driver opens the slave path
(or a stable symlink to it) with pyserial like any serial port.  The slave fd
is kept open here too, so a driver may close and reopen the port; closing this
object hangs the line up, which a driver sees as a disconnect.
"""

from __future__ import annotations

import os
import termios
import tty

_BAUDS = {getattr(termios, f"B{b}"): b for b in
          (1200, 2400, 4800, 9600, 19200, 38400, 57600, 115200, 230400)
          if hasattr(termios, f"B{b}")}


class PtyPort:
    """One pty pair, optionally published under a stable symlink ``link``.

    Attributes
    ----------
    master : int
        File descriptor of the master side (non-blocking).
    slave_path : str
        ``/dev/pts/N``.
    port : str
        What a driver should open: ``link`` when given, else ``slave_path``.
    """

    def __init__(self, link: str | None = None):
        self.link = link
        self.master = -1
        self._slave = -1
        self.slave_path = ""
        self.open()

    def open(self) -> None:
        """Create a fresh pty pair and point the link at it (atomically)."""
        m, s = os.openpty()
        tty.setraw(m)
        tty.setraw(s)
        os.set_blocking(m, False)
        self.master, self._slave, self.slave_path = m, s, os.ttyname(s)
        if self.link:
            tmp = f"{self.link}.{os.getpid()}.tmp"
            try:
                os.unlink(tmp)
            except FileNotFoundError:
                pass
            os.symlink(self.slave_path, tmp)
            os.replace(tmp, self.link)

    @property
    def port(self) -> str:
        return self.link or self.slave_path

    @property
    def is_open(self) -> bool:
        return self.master >= 0

    def baud(self) -> int | None:
        """The baud rate the driver set on the line (None if unknown)."""
        try:
            return _BAUDS.get(termios.tcgetattr(self._slave)[4])
        except (termios.error, OSError):
            return None

    def close(self, unlink: bool = False) -> None:
        """Hang up: close both sides (the driver's next read fails)."""
        for fd in (self.master, self._slave):
            if fd >= 0:
                try:
                    os.close(fd)
                except OSError:
                    pass
        self.master = self._slave = -1
        if unlink and self.link:
            try:
                os.unlink(self.link)
            except FileNotFoundError:
                pass
