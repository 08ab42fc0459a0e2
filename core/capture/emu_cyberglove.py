"""CyberGlove emulator: the binary command set, poll and stream, on a pty.

The performer's hand comes from the motion through the glove model of
:mod:`core.capture.handmodel` and the inverse of a :class:`GloveCalibration`
(the emulated performer's), quantised to the 1..254 sensor bytes.
Commands: ``G`` poll, ``S`` stream, ``03`` or ``^c`` stop, ``?S ?G ?R ?V ?B``
queries, ``U D F`` set commands, ``T`` + 4 bytes (two ``>H`` period factors,
inferred), ``^I ^R``; lower-case ASCII commands ending in CR (``u 1``,
``t 1152 1``) set the same state.  Unknown commands are answered ``e ? 00``.
"""

from __future__ import annotations

import struct

import numpy as np

from .cyberglove import STOP_FORMS, encode_record
from .emulator import Emulator
from .handmodel import GloveCalibration, forward_matrix

BAUD_CODES = {115200: 1, 57600: 2, 38400: 3, 19200: 4, 9600: 5}
MAX_RATE = 150.0  # Hz; a faster sample period is answered "e s"
_CTRL_I, _CTRL_R = 0x09, 0x12


class CyberGloveEmulator(Emulator):
    """An emulated CyberGlove I/II.

    Parameters
    ----------
    n_sensors : {18, 22}
    side : {"r", "l"}
    calibration : GloveCalibration, optional
        The emulated performer's calibration (default ranges if omitted).
    plugged : bool
        False answers every poll and stream record with ``e g``.
    kwargs
        See :class:`Emulator`.
    """

    device = "cyberglove"

    def __init__(self, n_sensors: int = 22, side: str = "r",
                 calibration: GloveCalibration | None = None, plugged: bool = True, **kwargs):
        super().__init__(**kwargs)
        self.n_sensors, self.side, self.plugged = n_sensors, side, plugged
        self.calibration = calibration or GloveCalibration(n_sensors, side=side)
        if self.calibration.n_sensors != n_sensors:
            raise ValueError("calibration and glove differ in sensor count")
        self.F = forward_matrix(n_sensors, side)
        self._buf = bytearray()
        self.reset_device()

    def reset_device(self) -> None:
        super().reset_device()
        self.status_on = False
        self.timestamp_on = False
        self.filter_on = False
        self._buf = bytearray()

    # -- records ----------------------------------------------------------------------
    def raw_at(self, t: float) -> np.ndarray:
        """Sensor bytes of the performer's hand at motion time ``t``."""
        angles = self.F @ np.degrees(self.motion.dof_at(t))
        return self.calibration.raw(self.noisy(angles, self.faults.noise_deg))

    def record(self, letter: bytes, t: float) -> bytes:
        if not self.plugged:
            return letter + b"eg\x00"
        ts = None
        if self.timestamp_on:
            ts = (self.frames_sent & 0xFFFFFFFFFF).to_bytes(5, "big")
        return encode_record(self.raw_at(t), letter, 0x01 if self.status_on else None, ts)

    def frame(self, t: float) -> bytes:
        return self.record(b"S", t)

    # -- commands ----------------------------------------------------------------------
    def handle(self, data: bytes) -> None:
        self._buf += data
        buf = self._buf
        while buf:
            c = buf[0]
            if self.streaming:
                if c == STOP_FORMS["ctrl-c"][0]:
                    self.streaming = False
                    del buf[:1]
                elif buf[:2] == STOP_FORMS["caret-c"]:
                    self.streaming = False
                    del buf[:2]
                elif buf == b"^":
                    return
                else:
                    del buf[:1]   # a streaming glove ignores anything else
                continue
            n = self._command(bytes(buf))
            if n == 0:
                return
            del buf[:n]

    def _command(self, b: bytes) -> int:
        """Bytes consumed by the command at the start of ``b``; 0 if incomplete."""
        c = b[:1]
        if c == b"G":
            self.send(self.record(b"G", self.motion_time()), frame=True)
            return 1
        if c == b"S":
            self.start_stream()
            return 1
        if c in (b"\x03",):
            return 1
        if b[:2] == b"^c":
            return 2
        if c == b"^":
            return 0 if len(b) < 2 else 1
        if c == b"?":
            if len(b) < 2:
                return 0
            self._query(b[1:2])
            return 2
        if c in (b"U", b"D", b"F"):
            if len(b) < 2:
                return 0
            if b[1] not in (0, 1):
                self.send(b"en\x00")
                return 2
            attr = {b"U": "status_on", b"D": "timestamp_on", b"F": "filter_on"}[c]
            setattr(self, attr, bool(b[1]))
            self.send(c + b"\x00")
            return 2
        if c == b"T":
            if len(b) < 5:
                return 0
            p1, p2 = struct.unpack(">HH", b[1:5])
            self._set_period(p1, p2, b"T")
            return 5
        if b[0] in (_CTRL_I, _CTRL_R):
            self.reset_device()
            return 1
        if c.islower():
            end = b.find(b"\r")
            if end < 0:
                return 0 if len(b) < 64 else len(b)
            self._ascii(b[:end].decode("ascii", "replace").split())
            return end + 1
        self.send(b"e?\x00")
        return 1

    def _query(self, what: bytes) -> None:
        if what == b"S":
            value = bytes([self.n_sensors])
        elif what == b"G":
            value = bytes([3 if self.plugged else 1])
        elif what == b"R":
            value = bytes([1 if self.side == "r" else 0])
        elif what == b"V":
            value = b"SignRetarget CyberGlove emulator 1.0"
        elif what == b"B":
            value = bytes([BAUD_CODES.get(self.faults.baud or self.default_baud, 1)])
        else:
            self.send(b"e?\x00")
            return
        self.send(b"?" + what + value + b"\x00")

    def _set_period(self, p1: int, p2: int, echo: bytes) -> None:
        if p1 <= 0 or p2 <= 0:
            self.send(b"en\x00")
            return
        rate = 115200.0 / (p1 * p2)
        if rate > MAX_RATE:
            self.send(b"es\x00")
            return
        self.rate = rate
        self.send(echo + b"\x00")

    def _ascii(self, words: list[str]) -> None:
        if not words:
            return
        cmd, args = words[0], words[1:]
        try:
            vals = [int(a) for a in args]
        except ValueError:
            self.send(b"en\x00")
            return
        if cmd in ("u", "d", "f") and len(vals) == 1 and vals[0] in (0, 1):
            setattr(self, {"u": "status_on", "d": "timestamp_on", "f": "filter_on"}[cmd], bool(vals[0]))
            self.send(cmd.encode() + b"\x00")
        elif cmd == "t" and len(vals) == 2:
            self._set_period(vals[0], vals[1], b"t")
        else:
            self.send(b"e?\x00")

    def describe(self) -> dict:
        d = super().describe()
        d.update(sensors=self.n_sensors, side=self.side, calibration=self.calibration.to_dict())
        return d
