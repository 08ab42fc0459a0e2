"""CyberGlove I/II (18 or 22 sensors): wire format, incremental parser and driver.

Wire format (``capture-devices.md``): 115200 8N1.  Poll ``G`` or stream ``S``;
each record is the command letter, N sensor bytes (1..254, never 0), an
optional 5-byte timestamp (``D 1``), an optional status byte (``U 1``: bit0
glove plugged in, bit1 wrist switch, bit2 wrist light) and the terminator
``00``.  An error reply (``e s`` sampling too fast, ``e g`` glove unplugged,
``e ?`` unknown command, ``e n`` bad number) can stand in place of the data.
Streaming stops on ``03`` (Ctrl-C) or on the two bytes ``^c`` (sources
disagree; the driver sends the form chosen, the emulator accepts both).
Queries ``?X`` are answered ``? X value... 00``; set commands ``X v`` are
answered ``X 00``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .ports import DeviceError, SerialDevice
from .stats import StreamStats

BAUD = 115200
POLL, STREAM = b"G", b"S"
STOP_FORMS = {"ctrl-c": b"\x03", "caret-c": b"^c"}
ERROR_CODES = {ord("s"): "sampling too fast", ord("g"): "glove unplugged",
               ord("?"): "unknown command", ord("n"): "bad number"}
TIMESTAMP_BYTES = 5
STATUS_BITS = 0x07


@dataclass
class GloveRecord:
    """One decoded CyberGlove record.

    ``raw`` are the sensor bytes (1..254) in the device's sensor order;
    ``status`` the status byte or None; ``timestamp`` the 5 timestamp bytes
    (opaque, device clock) or None; ``t_ns`` the host's arrival time
    (``time.monotonic_ns``), set by the driver.  The 5DT glove uses the same
    record with ``tilt`` (pitch, roll in degrees).
    """

    raw: np.ndarray
    status: int | None = None
    timestamp: bytes | None = None
    t_ns: int = 0
    tilt: tuple | None = None


def record_length(n_sensors: int, status: bool, timestamp: bool) -> int:
    """Bytes in one record: letter, sensors, [timestamp], [status], terminator."""
    return 1 + n_sensors + (TIMESTAMP_BYTES if timestamp else 0) + (1 if status else 0) + 1


def encode_record(raw, letter: bytes = STREAM, status: int | None = None,
                  timestamp: bytes | None = None) -> bytes:
    """The bytes of one record (used by the emulator and the tests)."""
    raw = bytes(int(v) for v in raw)
    if any(v < 1 or v > 254 for v in raw):
        raise ValueError("CyberGlove sensor bytes must lie in 1..254")
    out = letter + raw
    if timestamp is not None:
        if len(timestamp) != TIMESTAMP_BYTES:
            raise ValueError("the timestamp is 5 bytes")
        out += timestamp
    if status is not None:
        out += bytes([status & 0xFF])
    return out + b"\x00"


class CyberGloveParser:
    """Incremental parser: ``feed(bytes) -> [GloveRecord]``; never raises.

    Sensor bytes are never 0, so after any damage the parser skips to the byte
    after the next ``00`` and expects a record letter there.  A candidate is
    accepted only with the terminator at its fixed position, every sensor byte
    in 1..254 and no undefined status bit; everything else is counted in
    :attr:`stats`.  The record has no checksum, and a ``00`` may also be a
    status byte (0) or a timestamp byte, so (see :meth:`_follows`) a record
    whose byte before the terminator is ``00`` must be followed by a record
    letter, and the first record after damage must be followed by a whole
    well-formed record; such a record is held until those bytes arrive
    (:meth:`flush` releases one on an idle line, for polls).  The price is
    that junk without a ``00`` also costs the record after it, and damage
    costs the record before the next good one.
    """

    def __init__(self, n_sensors: int = 22, status: bool = True, timestamp: bool = False):
        if n_sensors not in (18, 22):
            raise ValueError(f"a CyberGlove has 18 or 22 sensors, not {n_sensors}")
        self.n_sensors, self.status, self.timestamp = n_sensors, status, timestamp
        self.length = record_length(n_sensors, status, timestamp)
        self.stats = StreamStats()
        self.last_error: str | None = None
        self._buf = bytearray()
        self._lost = False        # between damage and the next good record
        self._at_boundary = True  # the next byte may start a record

    def reset(self) -> None:
        """Forget buffered bytes (after a stop command or a reconnect); keep the stats."""
        self._buf.clear()
        self._at_boundary, self._lost = True, False

    def feed(self, data: bytes) -> list[GloveRecord]:
        self.stats.bytes += len(data)
        self._buf += data
        out: list[GloveRecord] = []
        buf = self._buf
        while buf:
            if not self._at_boundary or buf[0] not in (POLL[0], STREAM[0]):
                z = buf.find(0)
                n = len(buf) if z < 0 else z + 1
                self.stats.skipped_bytes += n
                self._lost = True
                del buf[:n]
                self._at_boundary = z >= 0
                continue
            consumed = self._candidate(buf, out)
            if consumed == 0:
                break
            del buf[:consumed]
        return out

    def _candidate(self, buf: bytearray, out: list) -> int:
        """Bytes consumed by the record starting at buf[0]; 0 when more bytes are needed."""
        n, L = self.n_sensors, self.length
        head = bytes(buf[1:1 + n])
        z = head.find(0)
        if z >= 0:  # a 00 before all sensor bytes: an error reply or a short record
            body = head[:z]
            if len(body) == 2 and body[0] == ord("e") and body[1] in ERROR_CODES:
                self.stats.device_errors[ERROR_CODES[body[1]]] += 1
                self.last_error = ERROR_CODES[body[1]]
            else:
                self.stats.reject("short record")
                self._lost = True
            return 1 + z + 1
        if len(buf) < L:
            return 0
        rec = bytes(buf[:L])
        problem = self._problem(rec)
        if problem:
            self.stats.reject(problem)
            self._lost = True
            if problem == "no terminator":
                self._at_boundary = False
                return 1
            return L
        follow = self._follows(buf, L)
        if follow is None:
            return 0
        if not follow:
            self.stats.reject("unconfirmed after damage" if self._lost else "no record after")
            self._lost, self._at_boundary = True, False
            return 1
        self._accept(rec, out)
        return L

    def _problem(self, rec: bytes) -> str | None:
        """Why ``rec`` (one record's length, starting at a letter) is not a record, or None."""
        n = self.n_sensors
        if rec[-1] != 0:
            return "no terminator"
        if 0 in rec[1:1 + n]:
            return "short record"
        if 255 in rec[1:1 + n]:
            return "sensor value 255"
        if self.status and rec[-2] & ~STATUS_BITS:
            return "bad status byte"
        return None

    def _follows(self, buf: bytearray, L: int) -> bool | None:
        """Does what follows the record at buf[:L] confirm it?  None: not enough bytes yet.

        In step (no damage since the last good record): with a status byte or a
        timestamp, the byte before a record's terminator may be ``00``, so a
        record with one inserted byte would end on that ``00`` and pass; the next
        byte must therefore start a record or an error reply.  (Without either,
        that byte is a sensor byte, never ``00``, and nothing more is needed.)
        After damage, a ``00`` taken for a boundary may have been a status or
        timestamp byte, so the record must be followed by a whole well-formed
        record (or an error reply).
        """
        if not self._lost:
            if not (self.status or self.timestamp):
                return True
            if len(buf) < L + 1:
                return None
            return buf[L] in (POLL[0], STREAM[0], ord("e"))
        nxt = bytes(buf[L:2 * L])
        if nxt[:1] == b"e":
            if len(nxt) < 3:
                return None
            return nxt[1] in ERROR_CODES and nxt[2] == 0
        if len(nxt) < L:
            return None if not nxt or nxt[0] in (POLL[0], STREAM[0]) else False
        return nxt[0] in (POLL[0], STREAM[0]) and self._problem(nxt) is None

    def _accept(self, rec: bytes, out: list) -> None:
        n, pos = self.n_sensors, 1 + self.n_sensors
        raw = np.frombuffer(rec, dtype=np.uint8, count=n, offset=1).copy()
        ts = st = None
        if self.timestamp:
            ts = rec[pos:pos + TIMESTAMP_BYTES]
            pos += TIMESTAMP_BYTES
        if self.status:
            st = rec[pos]
        self.stats.records += 1
        if self._lost:
            self.stats.resyncs += 1
            self._lost = False
        out.append(GloveRecord(raw=raw, status=st, timestamp=ts))

    def flush(self) -> list[GloveRecord]:
        """Release a record held for confirmation when the line is idle (poll mode).

        Only a buffer that holds exactly one well-formed record, in step, is released.
        """
        out: list[GloveRecord] = []
        b = bytes(self._buf)
        if (not self._lost and self._at_boundary and len(b) == self.length
                and b[0] in (POLL[0], STREAM[0]) and self._problem(b) is None):
            self._accept(b, out)
            self._buf.clear()
        return out


class CyberGlove(SerialDevice):
    """Driver for a CyberGlove on a serial port (path or pyserial URL).

    Parameters
    ----------
    port : str
    baud : int
    status, timestamp : bool
        Ask for the status byte (``U 1``) and the timestamp (``D 1``) in records.
    stop : {"ctrl-c", "caret-c"}
        Which of the two documented stop forms to send.
    """

    kind = "glove"
    name = "cyberglove"

    STREAM_ON = STREAM
    FLUSH_ON_SILENCE = True   # a record held for the next byte is released when the line is quiet

    def stop_command(self) -> bytes:
        return STOP_FORMS[self.stop_form]

    def __init__(self, port: str, baud: int = BAUD, status: bool = True,
                 timestamp: bool = False, stop: str = "ctrl-c", reply_timeout: float = 0.5, attempts: int = 3):
        if stop not in STOP_FORMS:
            raise ValueError(f"stop must be one of {sorted(STOP_FORMS)}")
        self.port, self.baud = port, baud
        self.status, self.timestamp, self.stop_form = status, timestamp, stop
        self.reply_timeout = reply_timeout
        self.attempts = max(1, int(attempts))
        self.serial = None
        self.parser: CyberGloveParser | None = None
        self.info: dict = {}
        self.streaming = False

    # -- connection -----------------------------------------------------------------
    def _handshake(self) -> dict:
        """Opening dialogue: stop any stream, check the glove and configure the records.

        Returns the device info (sensors, right hand, version).  A damaged reply,
        a silent glove or one that is not ready raise DeviceError
        (:meth:`SerialDevice.open` retries).
        """
        self._write(STOP_FORMS[self.stop_form])
        time.sleep(0.02)
        self.serial.reset_input_buffer()
        n = self._query(b"S")
        if len(n) != 1 or n[0] not in (18, 22):
            raise DeviceError(f"cyberglove on {self.port}: unexpected sensor count {n!r}")
        ready = self._query(b"G")
        if not ready or ready[0] & 3 != 3:
            raise DeviceError(f"cyberglove on {self.port}: glove not ready "
                              f"(status {ready[0] if ready else None}; plugged in?)")
        right = self._query(b"R")
        version = self._query(b"V")
        self._set(b"U", 1 if self.status else 0)
        self._set(b"D", 1 if self.timestamp else 0)
        self.info = {"device": self.name, "port": self.port, "baud": self.baud,
                     "sensors": n[0], "right_hand": bool(right and right[0] == 1),
                     "version": version.decode("ascii", "replace").strip(),
                     "status_byte": self.status, "timestamp": self.timestamp}
        self.parser = CyberGloveParser(n[0], self.status, self.timestamp)
        return self.info

    # -- data -------------------------------------------------------------------
    def poll(self) -> GloveRecord:
        """One record in poll mode (``G``); raises DeviceError on an error reply or silence."""
        if self.streaming:
            raise DeviceError("cyberglove: cannot poll while streaming")
        self.parser.reset()
        errors = sum(self.parser.stats.device_errors.values())
        self._write(POLL)
        deadline = time.monotonic() + self.reply_timeout
        while time.monotonic() < deadline:
            recs = self.read()
            if recs:
                return recs[0]
            if sum(self.parser.stats.device_errors.values()) > errors:
                raise DeviceError(f"cyberglove on {self.port}: {self.parser.last_error}")
        raise DeviceError(f"cyberglove on {self.port}: no answer to a poll")

    # -- command helpers --------------------------------------------------------------
    def _read_until_zero(self, what: str) -> bytes:
        deadline = time.monotonic() + self.reply_timeout
        out = bytearray()
        while time.monotonic() < deadline:
            b = self.serial.read(1)
            if b:
                out += b
                if b == b"\x00":
                    return bytes(out)
        raise DeviceError(f"cyberglove on {self.port}: no answer to {what} at {self.baud} baud "
                          f"(not a CyberGlove, switched off or wrong baud rate?)")

    def _read_exact(self, n: int, what: str) -> bytes:
        deadline = time.monotonic() + self.reply_timeout
        out = bytearray()
        while len(out) < n and time.monotonic() < deadline:
            out += self.serial.read(n - len(out))
        if len(out) < n:
            raise DeviceError(f"cyberglove on {self.port}: no answer to {what} at {self.baud} baud "
                              f"(not a CyberGlove, switched off or wrong baud rate?)")
        return bytes(out)

    def _query(self, letter: bytes) -> bytes:
        """Value bytes of ``?X``: one byte for S, G, R and B, text up to 00 for V."""
        what = "?" + letter.decode()
        self._write(b"?" + letter)
        head = self._read_exact(2, what)
        if head != b"?" + letter:
            if head[:1] == b"e":
                rest = self._read_exact(1, what)
                code = ERROR_CODES.get(head[1], repr(head[1:]))
                raise DeviceError(f"cyberglove on {self.port}: error reply to {what}: {code}"
                                  + ("" if rest == b"\x00" else " (garbled)"))
            raise DeviceError(f"cyberglove on {self.port}: garbled answer {head!r} to {what} "
                              f"(wrong baud rate?)")
        if letter == b"V":
            return self._read_until_zero(what)[:-1]
        value = self._read_exact(2, what)
        if value[1] != 0:
            raise DeviceError(f"cyberglove on {self.port}: answer to {what} not terminated")
        return value[:1]

    def _set(self, letter: bytes, value: int) -> None:
        self._write(letter + bytes([value]))
        reply = self._read_until_zero(letter.decode())
        if not reply.endswith(letter + b"\x00"):
            raise DeviceError(f"cyberglove on {self.port}: {letter.decode()} {value} "
                              f"answered {reply!r}")
