"""Base of the device emulators: a thread serving one device protocol on a pty.

The emulator reads commands from the master side of a :class:`PtyPort`,
answers them like the device and, while streaming, writes one frame of
records every ``1/rate`` seconds, computed from a :class:`Motion` at the
time since the stream first started.  :class:`Faults` damages the output the
way real lines fail: noise on the values, dropped bytes, garbage bytes, a
wrong baud rate (the line's baud, as the driver set it, differs from the
device's: every byte comes out garbled) and a disconnect (the pty is closed
and a new one published under the same link, or the device stops answering).
"""

from __future__ import annotations

import os
import select
import threading
import time
from dataclasses import asdict, dataclass

import numpy as np

from .motion import Motion, SyntheticMotion
from .pty import PtyPort


@dataclass
class Faults:
    """Line and device faults.

    ``noise_deg`` Gaussian noise (sd, degrees) on angles; ``position_noise_mm``
    on tracker positions; ``drop`` probability that an output byte is lost;
    ``garbage`` probability that a frame is preceded by 1..8 random bytes;
    ``baud`` the device's baud switch (None: whatever the driver sets);
    ``wrong_baud`` garble everything as if the bauds differed;
    ``disconnect_at`` seconds into the stream, ``disconnect_for`` seconds,
    ``disconnect_mode`` ``"reopen"`` (hang up, new pty behind the link) or
    ``"silent"`` (stop answering, then come back reset).
    """

    noise_deg: float = 0.0
    position_noise_mm: float = 0.0
    drop: float = 0.0
    garbage: float = 0.0
    baud: int | None = None
    wrong_baud: bool = False
    disconnect_at: float | None = None
    disconnect_for: float = 1.0
    disconnect_mode: str = "reopen"

    def __post_init__(self):
        for k in ("noise_deg", "position_noise_mm", "disconnect_for"):
            if not np.isfinite(getattr(self, k)) or getattr(self, k) < 0:
                raise ValueError(f"{k} must be a non-negative number")
        for k in ("drop", "garbage"):
            if not 0.0 <= getattr(self, k) <= 1.0:
                raise ValueError(f"{k} is a probability in [0, 1]")
        if self.disconnect_mode not in ("reopen", "silent"):
            raise ValueError("disconnect_mode is 'reopen' or 'silent'")

    def to_dict(self) -> dict:
        return asdict(self)


class Emulator(threading.Thread):
    """One emulated device on a pty; subclasses implement the protocol.

    Parameters
    ----------
    motion : Motion
        What the performer does (default: synthetic motion after 1 s at rest).
    rate : float
        Frames per second while streaming.
    faults : Faults
    link : str, optional
        Stable symlink for the port (survives a "reopen" disconnect).
    seed : int
    log_writes : bool
        Keep ``write_log``: ``time.monotonic_ns()`` after each frame's last byte
        was written (for the latency benchmark).
    epoch : float, optional
        ``time.monotonic()`` at which motion time 0 is; shared between
        emulators to show one performance.  Default: the first stream start.
    """

    device = "base"
    default_baud = 115200

    def __init__(self, motion: Motion | None = None, rate: float = 100.0,
                 faults: Faults | None = None, link: str | None = None, seed: int = 0,
                 log_writes: bool = False, epoch: float | None = None):
        super().__init__(name=f"emulator-{self.device}", daemon=True)
        if not (np.isfinite(rate) and 0 < rate <= 1000):
            raise ValueError("rate must lie in (0, 1000] Hz")
        self.motion = motion or SyntheticMotion(lead=1.0)
        self.rate = float(rate)
        self.faults = faults or Faults()
        self.rng = np.random.default_rng(seed)
        self.pty = PtyPort(link)
        self.log_writes = log_writes
        self.write_log: list[int] = []
        self.epoch = epoch
        self.frames_sent = 0
        self.frames_overflowed = 0
        self.disconnects = 0
        self.streaming = False
        self._next = 0.0
        self._halt = threading.Event()
        self._lock = threading.Lock()
        self._down_until = 0.0
        self._silent_until = 0.0
        self._disconnect_done = False
        self._reset_pending = False

    # -- public ----------------------------------------------------------------------
    @property
    def port(self) -> str:
        """What a driver opens (the link, else the pty slave path)."""
        return self.pty.port

    def stop(self, timeout: float = 2.0) -> None:
        """Stop the thread and hang up."""
        self._halt.set()
        if self.is_alive():
            self.join(timeout)
        self.pty.close(unlink=True)

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc):
        self.stop()

    def disconnect(self, seconds: float, mode: str = "reopen") -> None:
        """Fail now: hang up (``reopen``) or go silent (``silent``) for ``seconds``."""
        with self._lock:
            self.disconnects += 1
            self.streaming = False
            if mode == "reopen":
                self.pty.close()
                self._down_until = time.monotonic() + seconds
            else:
                self._silent_until = time.monotonic() + seconds
                self._reset_pending = True

    def motion_time(self) -> float:
        return 0.0 if self.epoch is None else time.monotonic() - self.epoch

    # -- subclass hooks --------------------------------------------------------------
    def handle(self, data: bytes) -> None:
        """Process command bytes from the driver."""
        raise NotImplementedError

    def frame(self, t: float) -> bytes:
        """The bytes of one streamed frame at motion time ``t``."""
        raise NotImplementedError

    def reset_device(self) -> None:
        """Power-on state (after a disconnect)."""
        self.streaming = False

    # -- helpers for subclasses -------------------------------------------------------------
    def start_stream(self) -> None:
        if self.epoch is None:
            self.epoch = time.monotonic()
        self.streaming = True
        self._next = time.monotonic()

    def send(self, data: bytes, frame: bool = False) -> None:
        """Write ``data`` through the fault model."""
        if not data or not self.pty.is_open:
            return
        f = self.faults
        line = self.pty.baud()
        if f.wrong_baud or (f.baud is not None and line is not None and line != f.baud):
            keep = self.rng.random(len(data)) < 0.8
            data = bytes(self.rng.integers(0, 256, int(keep.sum()), dtype=np.uint8))
        if f.drop > 0:
            keep = self.rng.random(len(data)) >= f.drop
            data = bytes(np.frombuffer(data, np.uint8)[keep])
        if frame and f.garbage > 0 and self.rng.random() < f.garbage:
            junk = self.rng.integers(0, 256, int(self.rng.integers(1, 9)), dtype=np.uint8)
            data = bytes(junk) + data
        try:
            os.write(self.pty.master, data)
        except BlockingIOError:
            self.frames_overflowed += frame
            return
        except OSError:
            return
        if frame:
            self.frames_sent += 1
            if self.log_writes:
                self.write_log.append(time.monotonic_ns())

    def noisy(self, values: np.ndarray, sd: float) -> np.ndarray:
        return values + self.rng.normal(0.0, sd, np.shape(values)) if sd > 0 else values

    # -- thread ----------------------------------------------------------------------------------
    def run(self) -> None:
        while not self._halt.is_set():
            period = 1.0 / self.rate
            now = time.monotonic()
            with self._lock:
                if not self.pty.is_open:
                    if now >= self._down_until:
                        self.pty.open()
                        self.reset_device()
                    else:
                        time.sleep(min(0.02, self._down_until - now))
                        continue
                self._maybe_disconnect()
            if not self.pty.is_open:
                continue
            wait = max(0.0, self._next - now) if self.streaming else 0.05
            try:
                r, _, _ = select.select([self.pty.master], [], [], min(wait, 0.05))
            except (OSError, ValueError):
                continue
            with self._lock:
                if not self.pty.is_open:
                    continue
                silent = time.monotonic() < self._silent_until
                if not silent and self._reset_pending:
                    self._reset_pending = False
                    self.reset_device()
                if r:
                    try:
                        data = os.read(self.pty.master, 4096)
                    except (BlockingIOError, OSError):
                        data = b""
                    if data and not silent:
                        self.handle(data)
                if silent:
                    continue
                now = time.monotonic()
                if self.streaming and now >= self._next:
                    self.send(self.frame(self.motion_time()), frame=True)
                    self._next += period
                    if now - self._next > 5 * period:   # fell behind: do not burst
                        self._next = now + period

    def _maybe_disconnect(self) -> None:
        f = self.faults
        if (f.disconnect_at is None or self._disconnect_done or self.epoch is None
                or self.motion_time() < f.disconnect_at):
            return
        self._disconnect_done = True
        self.disconnects += 1
        self.streaming = False
        if f.disconnect_mode == "reopen":
            self.pty.close()
            self._down_until = time.monotonic() + f.disconnect_for
        else:
            self._silent_until = time.monotonic() + f.disconnect_for
            self._reset_pending = True

    def describe(self) -> dict:
        return {"device": self.device, "port": self.port, "pty": self.pty.slave_path,
                "rate_hz": self.rate, "faults": self.faults.to_dict(),
                "motion": self.motion.describe()}
