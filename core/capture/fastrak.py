"""Polhemus FASTRAK (up to 4 stations): wire format, incremental parser and driver.

Wire format (``capture-devices.md``): case-sensitive ASCII commands -- ``C``
continuous on, ``c`` off, ``P`` one record per active station, ``F`` ASCII /
``f`` binary output, ``U`` inches / ``u`` centimetres, ``O<st>,i1,...\\r``
output list, ``S`` status (55 bytes), ``l1\\r`` active stations.  A record is
``0``, the station ``'1'..'4'``, a status byte (space or ``A``..``F``), then the
listed items: 0 space, 1 CR LF, 2 position x/y/z, 4 azimuth/elevation/roll,
11 quaternion w/x/y/z.  Binary items are little-endian float32; ASCII
positions and angles are ``%7.2f``, quaternion components ``Sx.xxxx``.
"""

from __future__ import annotations

import re
import struct
import time
from dataclasses import dataclass, field

import numpy as np

from .ports import DeviceError, SerialDevice
from .records import INCH, TrackerRecord
from .stats import StreamStats

BAUD = 115200
STATUS_CHARS = b" ABCDEF"
BINARY_SIZE = {0: 1, 1: 2, 2: 12, 4: 12, 11: 16}
ASCII_SIZE = {0: 1, 1: 2, 2: 21, 4: 21, 11: 28}
STATUS_LENGTH = 55
MAX_POSITION = 400.0          # inches or cm: far beyond any FASTRAK range
QUAT_TOL = {True: 0.01, False: 0.002}
_NUM = re.compile(rb"^ *-?\d{1,4}\.\d\d$")
_QUAT = re.compile(rb"^[ +-]\d\.\d{4}$")


@dataclass
class FastrakFormat:
    """Output configuration: binary or ASCII, units, and the item list per station."""

    binary: bool = True
    units: str = "cm"
    items: dict = field(default_factory=lambda: {1: (2, 11, 1)})

    def __post_init__(self):
        if self.units not in ("cm", "inch"):
            raise ValueError("FASTRAK units are 'cm' or 'inch'")
        for st, items in self.items.items():
            if st not in (1, 2, 3, 4):
                raise ValueError(f"FASTRAK stations are 1..4, not {st}")
            bad = [i for i in items if i not in BINARY_SIZE]
            if bad:
                raise ValueError(f"unsupported FASTRAK output item {bad[0]}")
            if not (2 in items and (4 in items or 11 in items)):
                raise ValueError("the output list needs a position (2) and an orientation (4 or 11)")

    def length(self, station: int) -> int:
        size = BINARY_SIZE if self.binary else ASCII_SIZE
        return 3 + sum(size[i] for i in self.items[station])

    @property
    def scale(self) -> float:
        """Metres per device length unit."""
        return 0.01 if self.units == "cm" else INCH


def encode_record(fmt: FastrakFormat, station: int, position, quaternion=None, euler=None,
                  status: bytes = b" ") -> bytes:
    """One record in ``fmt`` (position in the device unit, angles in degrees)."""
    out = bytearray(b"0" + str(station).encode() + status)
    for item in fmt.items[station]:
        if item == 0:
            out += b" "
        elif item == 1:
            out += b"\r\n"
        else:
            vals = {2: position, 4: euler, 11: quaternion}[item]
            if fmt.binary:
                out += struct.pack("<%df" % len(vals), *vals)
            elif item == 11:
                out += b"".join(("%+.4f" % v).replace("+", " ").encode() for v in vals)
            else:
                out += b"".join(("%7.2f" % v).encode()[:7] for v in vals)
    return bytes(out)


class FastrakParser:
    """Incremental parser: ``feed(bytes) -> [TrackerRecord]``; never raises.

    A candidate starts with ``0``, an active station and a valid status byte;
    it is accepted only when every item parses, the fixed items (space,
    CR LF) are in place, numbers are finite and in range, and a quaternion has
    unit norm.  Otherwise the parser moves on one byte and counts the damage.
    """

    def __init__(self, fmt: FastrakFormat):
        self.fmt = fmt
        self.stats = StreamStats()
        self._buf = bytearray()
        self._lost = False
        self._stations = {ord(str(s)) for s in fmt.items}
        self._maxlen = max(fmt.length(s) for s in fmt.items)

    def reset(self) -> None:
        self._buf.clear()

    def feed(self, data: bytes) -> list[TrackerRecord]:
        self.stats.bytes += len(data)
        buf = self._buf
        buf += data
        out = []
        while len(buf) >= 3:
            if buf[0] != 0x30 or buf[1] not in self._stations or buf[2] not in STATUS_CHARS:
                self._skip(1)
                continue
            st = buf[1] - 0x30
            n = self.fmt.length(st)
            if len(buf) < n:
                break
            rec, reason = self._decode(st, bytes(buf[:n]))
            if rec is None:
                self.stats.reject(reason)
                self._skip(1)
                continue
            del buf[:n]
            self.stats.records += 1
            if self._lost:
                self.stats.resyncs += 1
                self._lost = False
            out.append(rec)
        return out

    def _skip(self, n: int) -> None:
        del self._buf[:n]
        self.stats.skipped_bytes += n
        self._lost = True

    def _decode(self, st: int, rec: bytes):
        fmt = self.fmt
        pos = 3
        vals = {}
        for item in fmt.items[st]:
            size = (BINARY_SIZE if fmt.binary else ASCII_SIZE)[item]
            chunk = rec[pos:pos + size]
            pos += size
            if item == 0:
                if chunk != b" ":
                    return None, "space item missing"
                continue
            if item == 1:
                if chunk != b"\r\n":
                    return None, "CR LF missing"
                continue
            if fmt.binary:
                v = np.array(struct.unpack("<%df" % (size // 4), chunk), dtype=np.float64)
            else:
                w = 7
                fields = [chunk[i:i + w] for i in range(0, size, w)]
                pat = _QUAT if item == 11 else _NUM
                if not all(pat.match(f) for f in fields):
                    return None, "malformed ASCII number"
                v = np.array([float(f) for f in fields])
            if not np.all(np.isfinite(v)):
                return None, "non-finite value"
            vals[item] = v
        p = vals[2]
        if np.any(np.abs(p) > MAX_POSITION):
            return None, "position out of range"
        q = vals.get(11)
        if q is not None and abs(np.linalg.norm(q) - 1.0) > QUAT_TOL[fmt.binary]:
            return None, "quaternion not unit"
        e = vals.get(4)
        if e is not None and (np.any(np.abs(e) > 180.0) or abs(e[1]) > 90.0):
            return None, "angle out of range"
        return TrackerRecord(station=st, position=p * fmt.scale, quaternion=q, euler=e,
                             status=chr(rec[2])), ""


class Fastrak(SerialDevice):
    """Driver for a Polhemus FASTRAK on a serial port (path or pyserial URL).

    Parameters
    ----------
    port : str
    baud : int
    binary : bool
        Binary (``f``) or ASCII (``F``) records.
    units : {"cm", "inch"}
    orientation : {"quaternion", "euler"}
        Output item 11 or 4.
    crlf : bool
        End every record with item 1 (CR LF) -- a strong framing check; without
        it the list is the manual's typical ``2,11,0``.
    """

    kind = "tracker"
    name = "fastrak"

    STREAM_ON = b'C'
    STREAM_OFF = b'c'

    def __init__(self, port: str, baud: int = BAUD, binary: bool = True, units: str = "cm",
                 orientation: str = "quaternion", crlf: bool = True, reply_timeout: float = 0.5, attempts: int = 3):
        if orientation not in ("quaternion", "euler"):
            raise ValueError("orientation is 'quaternion' or 'euler'")
        self.port, self.baud, self.binary, self.units = port, baud, binary, units
        self.orientation, self.crlf, self.reply_timeout = orientation, crlf, reply_timeout
        self.attempts = max(1, int(attempts))
        self.serial = None
        self.parser: FastrakParser | None = None
        self.info: dict = {}
        self.streaming = False

    def items(self) -> tuple:
        o = 11 if self.orientation == "quaternion" else 4
        if self.binary:
            return (2, o, 1) if self.crlf else (2, o, 0)
        return (2, 0, o, 1)

    def _handshake(self) -> dict:
        """Opening dialogue: stop output, read the status and the active stations, set
        the output format.  A damaged reply raises DeviceError (:meth:`SerialDevice.open`
        retries).
        """
        self._write(b"c")
        time.sleep(0.02)
        self.serial.reset_input_buffer()
        self._write(b"S")
        status = self._read_line(STATUS_LENGTH, "S")
        if len(status) != STATUS_LENGTH or status[:1] != b"2" or status[2:3] != b"S":
            raise DeviceError(f"fastrak on {self.port}: garbled status record {status[:12]!r} "
                              f"(wrong baud rate?)")
        bit = status[6:9].strip()
        if bit not in (b"", b"0"):
            raise DeviceError(f"fastrak on {self.port}: built-in test error {bit.decode('ascii', 'replace')}")
        self._write(b"l1\r")
        line = self._read_line(64, "l1").replace(b" ", b"")
        m = re.match(rb"^2\dl([01]{4})\r\n$", line)
        if not m:
            raise DeviceError(f"fastrak on {self.port}: garbled station list {line!r}")
        stations = [i + 1 for i, f in enumerate(m.group(1).decode()) if f == "1"]
        if not stations:
            raise DeviceError(f"fastrak on {self.port}: no active station")
        for st in stations:
            self._write(b"O%d,%s\r" % (st, b",".join(b"%d" % i for i in self.items())))
        self._write(b"f" if self.binary else b"F")
        self._write(b"u" if self.units == "cm" else b"U")
        fmt = FastrakFormat(self.binary, self.units, {st: self.items() for st in stations})
        self.parser = FastrakParser(fmt)
        self.info = {"device": self.name, "port": self.port, "baud": self.baud,
                     "stations": stations, "binary": self.binary, "units": self.units,
                     "items": list(self.items()),
                     "system": status[21:53].decode("ascii", "replace").strip()}
        return self.info

    def poll(self) -> list[TrackerRecord]:
        """One record for every active station (``P``)."""
        self.parser.reset()
        self._write(b"P")
        want = len(self.parser.fmt.items)
        got: list[TrackerRecord] = []
        deadline = time.monotonic() + self.reply_timeout
        while len(got) < want and time.monotonic() < deadline:
            got += self.read()
        if len(got) < want:
            raise DeviceError(f"fastrak on {self.port}: no answer to P")
        return got

    def _read_line(self, limit: int, what: str) -> bytes:
        deadline = time.monotonic() + self.reply_timeout
        out = bytearray()
        while time.monotonic() < deadline and len(out) < limit:
            out += self.serial.read(1)
            if out.endswith(b"\r\n"):
                return bytes(out)
        if not out:
            raise DeviceError(f"fastrak on {self.port}: no answer to {what} at {self.baud} baud "
                              f"(switched off or wrong baud rate?)")
        return bytes(out)
