"""Ascension Flock of Birds: wire format, incremental parser and driver.

Wire format (``capture-devices.md``): one-byte commands -- ``B`` point (one
record, also stops a stream), ``@`` stream, ``Y`` position+angles, ``]``
position+quaternion records, ``O n`` examine, ``P n ...`` change a value
(``P 0x32 N`` auto-configure N birds, ``P 0x23 1`` group mode), an address
prefix ``0xF0 + address``.  A record is a run of 16-bit words, low byte first,
7 data bits a byte; bit 7 is set on the first byte of a record only (the
phasing bit).  Group mode appends the bird's address byte.  Scales: position
x 36/32768 inches, angles x 180/32768 degrees, quaternion x 1/32768.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .ports import DeviceError, SerialDevice, pulse_rts
from .records import INCH, TrackerRecord
from .stats import StreamStats

BAUD = 115200
FORMATS = {"angles": (b"Y", 6), "quaternion": (b"]", 7)}
POSITION_SCALE = 36.0 / 32768.0    # inches per unit (the 36-inch range)
ANGLE_SCALE = 180.0 / 32768.0
QUAT_SCALE = 1.0 / 32768.0
MODEL_ID_LENGTH = 10
EXAMINE_MODEL, EXAMINE_ERROR, EXAMINE_STATUS = 0x0F, 0x10, 0x24
CHANGE_GROUP, CHANGE_AUTOCONFIG = 0x23, 0x32
QUAT_TOL = 0.01


def decode_word(b0: int, b1: int) -> int:
    """Signed 16-bit value of one word (low byte first, 7 data bits a byte)."""
    w = (((b1 << 8) | ((b0 & 0x7F) << 1)) << 1) & 0xFFFF
    return w - 0x10000 if w & 0x8000 else w


def encode_words(words, group_address: int | None = None) -> bytes:
    """A record from signed 16-bit words; the phasing bit on the first byte."""
    out = bytearray()
    for i, w in enumerate(words):
        w = int(w) & 0xFFFF
        out.append(((w >> 2) & 0x7F) | (0x80 if i == 0 else 0))
        out.append((w >> 9) & 0x7F)
    if group_address is not None:
        out.append(group_address & 0x7F)
    return bytes(out)


def to_word(value: float, scale: float) -> int:
    """Nearest representable word for ``value`` (the low two bits are not sent)."""
    w = int(round(value / scale / 4.0)) * 4
    return max(-32768, min(32764, w))


@dataclass(frozen=True)
class FlockFormat:
    """Record layout: ``angles`` or ``quaternion``; group mode adds the address byte."""

    record: str = "quaternion"
    group: bool = False
    birds: tuple = (1,)

    @property
    def words(self) -> int:
        return FORMATS[self.record][1]

    @property
    def length(self) -> int:
        return 2 * self.words + (1 if self.group else 0)


class FlockParser:
    """Incremental parser: ``feed(bytes) -> [TrackerRecord]``; never raises.

    Resynchronises on the phasing bit.  A complete record is held until the
    next phasing byte shows that no stray byte followed it (a byte inserted
    inside a record would otherwise shift every value silently); the driver
    calls :meth:`flush` when the line goes quiet to release the last one.
    """

    def __init__(self, fmt: FlockFormat, conjugate: bool = False):
        self.fmt, self.conjugate = fmt, conjugate
        self.stats = StreamStats()
        self._rec = bytearray()
        self._held: bytes | None = None
        self._lost = False

    def reset(self) -> None:
        self._rec.clear()
        self._held = None

    def feed(self, data: bytes) -> list[TrackerRecord]:
        self.stats.bytes += len(data)
        out: list[TrackerRecord] = []
        rec, n = self._rec, self.fmt.length
        for b in data:
            if b & 0x80:
                if rec:
                    self.stats.reject("short record")
                    self._lost = True
                    rec.clear()
                self._release(out)
                rec.append(b)
            elif rec:
                rec.append(b)
                if len(rec) == n:
                    self._held = bytes(rec)
                    rec.clear()
            else:
                self.stats.skipped_bytes += 1
                self._lost = True
                if self._held is not None:
                    self.stats.reject("stray bytes after record")
                    self._held = None
        return out

    def flush(self) -> list[TrackerRecord]:
        """Release a complete record waiting for confirmation (call when the line is idle)."""
        out: list[TrackerRecord] = []
        self._release(out)
        return out

    def _release(self, out: list) -> None:
        if self._held is None:
            return
        raw, self._held = self._held, None
        rec, reason = self._decode(raw)
        if rec is None:
            self.stats.reject(reason)
            self._lost = True
            return
        self.stats.records += 1
        if self._lost:
            self.stats.resyncs += 1
            self._lost = False
        out.append(rec)

    def _decode(self, raw: bytes):
        fmt = self.fmt
        w = np.array([decode_word(raw[2 * i], raw[2 * i + 1]) for i in range(fmt.words)],
                     dtype=np.float64)
        address = 1
        if fmt.group:
            address = raw[-1]
            if address not in fmt.birds:
                return None, "unknown bird address"
        pos = w[:3] * POSITION_SCALE * INCH
        if fmt.record == "angles":
            e = w[3:6] * ANGLE_SCALE
            if abs(e[1]) > 90.0 + ANGLE_SCALE * 4:
                return None, "angle out of range"
            return TrackerRecord(station=address, position=pos, euler=e), ""
        q = w[3:7] * QUAT_SCALE
        if abs(np.linalg.norm(q) - 1.0) > QUAT_TOL:
            return None, "quaternion not unit"
        if self.conjugate:
            q = q * np.array([1.0, -1.0, -1.0, -1.0])
        return TrackerRecord(station=address, position=pos, quaternion=q), ""


class Flock(SerialDevice):
    """Driver for an Ascension Flock of Birds (one or several birds) on a serial port.

    Parameters
    ----------
    port : str
    baud : int
    birds : int
        Number of birds (addresses 1..birds); more than one switches group mode on.
    record : {"quaternion", "angles"}
    conjugate : bool
        Conjugate the received quaternion (drivers disagree on its sense).
    """

    kind = "tracker"
    name = "flock"

    STREAM_ON = b'@'
    STREAM_OFF = b'B'
    FLUSH_ON_SILENCE = True   # a record's end shows only when the line goes quiet

    def __init__(self, port: str, baud: int = BAUD, birds: int = 1, record: str = "quaternion",
                 conjugate: bool = False, reply_timeout: float = 0.5, attempts: int = 3):
        if record not in FORMATS:
            raise ValueError(f"record is one of {sorted(FORMATS)}")
        if not 1 <= birds <= 14:
            raise ValueError("a flock has 1..14 birds")
        self.port, self.baud, self.birds, self.record = port, baud, birds, record
        self.conjugate, self.reply_timeout = conjugate, reply_timeout
        self.attempts = max(1, int(attempts))
        self.serial = None
        self.parser: FlockParser | None = None
        self.info: dict = {}
        self.streaming = False

    def _handshake(self) -> dict:
        """Opening dialogue: reset (RTS, where the port has it), check the model,
        configure the flock.  A damaged reply raises DeviceError
        (:meth:`SerialDevice.open` retries).
        """
        rts = pulse_rts(self.serial)
        self._write(b"B")   # point mode: stops a stream
        time.sleep(0.03)
        self.serial.reset_input_buffer()
        model = self._examine(EXAMINE_MODEL, MODEL_ID_LENGTH)
        if not model.isascii() or not model.strip():
            raise DeviceError(f"flock on {self.port}: garbled model id {model!r} (wrong baud rate?)")
        group = self.birds > 1
        if group:
            self._write(b"P" + bytes([CHANGE_AUTOCONFIG, self.birds]))
            time.sleep(0.02)
            self._write(b"P" + bytes([CHANGE_GROUP, 1]))
            status = self._examine(EXAMINE_STATUS, self.birds)
            missing = [i + 1 for i, s in enumerate(status) if not s & 0x80]
            if missing:
                raise DeviceError(f"flock on {self.port}: bird(s) {missing} not running")
        letter = FORMATS[self.record][0]
        for a in range(1, self.birds + 1):
            self._write((bytes([0xF0 + a]) if group else b"") + letter)
        err = self._examine(EXAMINE_ERROR, 1)
        if err[0] != 0:
            raise DeviceError(f"flock on {self.port}: error code {err[0]}")
        fmt = FlockFormat(self.record, group, tuple(range(1, self.birds + 1)))
        self.parser = FlockParser(fmt, self.conjugate)
        self.info = {"device": self.name, "port": self.port, "baud": self.baud,
                     "model": model.decode("ascii").strip(), "birds": self.birds,
                     "stations": list(range(1, self.birds + 1)), "record": self.record,
                     "group": group, "rts_reset": rts, "conjugate": self.conjugate}
        return self.info

    def _examine(self, param: int, n: int) -> bytes:
        self._write(b"O" + bytes([param]))
        deadline = time.monotonic() + self.reply_timeout
        out = bytearray()
        while len(out) < n and time.monotonic() < deadline:
            out += self.serial.read(n - len(out))
        if len(out) < n:
            raise DeviceError(f"flock on {self.port}: no answer to examine 0x{param:02X} at "
                              f"{self.baud} baud (switched off or wrong baud rate?)")
        return bytes(out)
