"""Opening serial ports by path or pyserial URL, and device errors.

A port is a path (``/dev/ttyUSB0``, ``/dev/pts/7``, a symlink made by an
emulator) or any pyserial URL (``socket://host:4000``, ``spy:///dev/ttyUSB0``,
``loop://``).  ``serial.tools.list_ports`` does not list pseudo terminals, so a
typed path must always be accepted; :func:`list_ports` only offers suggestions.
"""

from __future__ import annotations

import errno
import time

import serial

from ..errors import SignRetargetError


class DeviceError(SignRetargetError):
    """A device that cannot be opened, does not answer or answers nonsense (one line)."""


def open_port(port: str, baud: int, timeout: float = 0.05) -> serial.SerialBase:
    """Open ``port`` (path or URL) at ``baud`` 8N1 without flow control.

    Parameters
    ----------
    port : str
        Path or pyserial URL.
    baud : int
        Bits per second.
    timeout : float
        Read timeout in seconds (short, so reader threads can stop quickly).

    Raises
    ------
    DeviceError
        The port does not exist or cannot be opened; the message names it.
    """
    if not port:
        raise DeviceError("no serial port given")
    try:
        if "://" in port:
            s = serial.serial_for_url(port, baudrate=baud, timeout=timeout,
                                      write_timeout=1.0, do_not_open=True)
        else:
            s = serial.Serial(baudrate=baud, timeout=timeout, write_timeout=1.0)
            s.port = port
        s.bytesize, s.parity, s.stopbits = 8, serial.PARITY_NONE, serial.STOPBITS_ONE
        s.xonxoff = s.rtscts = s.dsrdtr = False
        s.open()
        return s
    except (serial.SerialException, OSError, ValueError) as e:
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise DeviceError(f"cannot open serial port {port}: {msg}") from None


def pulse_rts(s: serial.SerialBase, seconds: float = 0.05) -> bool:
    """Pulse RTS (the Flock of Birds reset line); False where the port has no RTS (a pty)."""
    try:
        s.rts = True
        time.sleep(seconds)
        s.rts = False
        return True
    except (OSError, serial.SerialException) as e:
        if getattr(e, "errno", None) in (errno.ENOTTY, errno.EINVAL, None):
            return False
        raise


def list_ports() -> list[str]:
    """Serial ports the system lists (pseudo terminals are never among them)."""
    try:
        from serial.tools import list_ports as lp
        return [p.device for p in lp.comports()]
    except Exception:  # noqa: BLE001 - a port listing must never break the caller
        return []


def drain(s: serial.SerialBase, quiet: float = 0.03, limit: float = 0.5) -> int:
    """Discard input until the line has been quiet for ``quiet`` seconds (at most ``limit``).

    Used after a stop command: records already on their way must not be cut
    in half by a plain buffer reset.  Returns the bytes discarded.
    """
    end = time.monotonic() + limit
    last = time.monotonic()
    n = 0
    old = s.timeout
    s.timeout = quiet / 3
    try:
        while time.monotonic() < end and time.monotonic() - last < quiet:
            got = s.read(max(1, s.in_waiting))
            if got:
                n += len(got)
                last = time.monotonic()
    finally:
        s.timeout = old
    return n


class SerialDevice:
    """What every driver shares: writing commands, starting and stopping the
    stream, and closing the port without raising when it is already gone.

    A driver sets ``serial``, ``streaming`` and ``parser`` and the class
    attributes ``STREAM_ON`` / ``STREAM_OFF`` (or overrides :meth:`stop_command`).
    """

    STREAM_ON = b""
    STREAM_OFF = b""
    FLUSH_ON_SILENCE = False   # the parser completes a record only when the line goes quiet

    def open(self) -> dict:
        """Open ``self.port`` at ``self.baud`` and run the device's opening dialogue
        (``_handshake``), retrying ``self.attempts`` times; returns the device info.
        Raises DeviceError when the device does not answer; the port is then closed."""
        self.close()
        self.serial = open_port(self.port, self.baud)
        for attempt in range(self.attempts):
            try:
                return self._handshake()
            except DeviceError:
                if attempt == self.attempts - 1:
                    self.close()
                    raise
            except BaseException:
                self.close()
                raise
        raise AssertionError("unreachable")  # pragma: no cover

    def stop_command(self) -> bytes:
        return self.STREAM_OFF

    def close(self) -> None:
        if self.serial is not None:
            try:
                if self.streaming:
                    self.serial.write(self.stop_command())
            except Exception:  # noqa: BLE001 - the port may already be gone
                pass
            try:
                self.serial.close()
            except Exception:  # noqa: BLE001
                pass
        self.serial = None
        self.streaming = False

    def start_stream(self) -> None:
        self.parser.reset()
        self._write(self.STREAM_ON)
        self.streaming = True

    def stop_stream(self) -> None:
        self._write(self.stop_command())
        self.streaming = False
        drain(self.serial)
        self.parser.reset()

    def read(self) -> list:
        """Records completed by the bytes waiting now (blocks at most the read timeout),
        stamped with the monotonic clock (``t_ns``) at their arrival."""
        s = self.serial
        data = s.read(max(1, s.in_waiting))
        if not data:
            return self.parser.flush() if self.FLUSH_ON_SILENCE else []
        t = time.monotonic_ns()
        recs = self.parser.feed(data)
        if self.FLUSH_ON_SILENCE and not s.in_waiting:
            recs += self.parser.flush()
        for r in recs:
            r.t_ns = t
        return recs

    def _write(self, data: bytes) -> None:
        self.serial.write(data)
        self.serial.flush()
