"""5DT Data Glove 5 (serial): wire format, incremental parser and driver.

Wire format (``capture-devices.md``, VRPN ``vrpn_Analog_5dt``): 19200 8N1.
``A`` initialises (the glove answers ``55``), ``G`` returns 32 info bytes
(``B R``, version major, minor, byte 4 bit 0 right hand, the name from byte
16), ``C`` one packet, ``D`` streams packets.  A packet is 9 bytes: ``80``,
thumb, index, middle, ring, little (0..255, /255), pitch, roll (x 180/255
degrees), a checksum whose algorithm is not documented (VRPN does not check
it); some units append a tenth byte (``55``, or a capability byte ``40``/``01``
on wireless units).  No stop command is documented; the driver sends ``A``
(inferred: a re-initialised glove is not streaming).

Framing: sensor bytes may take any value, ``80`` included, so the header alone
cannot find a packet after damage.  The parser accepts a packet only when the
next packet's header (or the idle line, :meth:`DataGlove5Parser.flush`)
follows exactly, and the trailer byte where configured.  ``checksum=True``
also checks the byte sum of bytes 1..7 (the emulator's choice, *inferred*:
leave it off for a real glove until its algorithm is known).
"""

from __future__ import annotations

import time

import numpy as np

from .cyberglove import GloveRecord
from .ports import DeviceError, SerialDevice
from .stats import StreamStats

BAUD = 19200
HEADER = 0x80
ACK = 0x55
INFO_LENGTH = 32
TRAILERS = (0x55, 0x40, 0x01)
TILT_SCALE = 180.0 / 255.0


def checksum(packet: bytes) -> int:
    """Byte sum of the sensor and tilt bytes (1..7), modulo 256 (inferred algorithm)."""
    return sum(packet[1:8]) & 0xFF


def encode_packet(raw, pitch: int, roll: int, trailer: int | None = None) -> bytes:
    """One packet: header, 5 sensor bytes, pitch and roll bytes, checksum, [trailer]."""
    body = bytes([HEADER, *[int(v) & 0xFF for v in raw], int(pitch) & 0xFF, int(roll) & 0xFF])
    out = body + bytes([checksum(body)])
    return out + (bytes([trailer]) if trailer is not None else b"")


class DataGlove5Parser:
    """Incremental parser: ``feed(bytes) -> [GloveRecord]``; never raises.

    Records carry ``raw`` (5 sensor bytes) and ``tilt`` (pitch, roll degrees).
    A packet is accepted when the next packet's header follows it (or, from
    :meth:`flush`, the line is idle) and, where configured, its trailer byte is
    valid; with ``checksum`` its byte sum must match *and* so must the next
    packet's (the next two after damage): a damaged stream offers many shifted
    candidates, and one in 256 passes a single 8-bit sum.  So each packet waits
    for the next one (two after damage).
    """

    def __init__(self, trailer: bool = False, checksum: bool = False):
        self.trailer, self.check = trailer, checksum
        self.length = 9 + (1 if trailer else 0)
        self.stats = StreamStats()
        self._buf = bytearray()
        self._lost = False

    def reset(self) -> None:
        self._buf.clear()
        self._lost = False

    def feed(self, data: bytes) -> list[GloveRecord]:
        self.stats.bytes += len(data)
        self._buf += data
        out: list[GloveRecord] = []
        n, buf = self.length, self._buf
        while len(buf) > n:
            if buf[0] != HEADER:
                self._skip()
                continue
            if buf[n] != HEADER:
                self.stats.reject("no header after packet")
                self._skip()
                continue
            problem = self._problem(bytes(buf[:n]))
            if problem is None and self.check:
                k = 2 if self._lost else 1   # packets that must follow and pass too
                if len(buf) < (k + 1) * n + (k - 1):
                    break   # wait for them
                if any(buf[j * n] != HEADER or self._problem(bytes(buf[j * n:(j + 1) * n]))
                       for j in range(1, k + 1)):
                    problem = "next packet not valid"
            if problem:
                self.stats.reject(problem)
                self._skip()
                continue
            self._accept(bytes(buf[:n]), out)
            del buf[:n]
        return out

    def flush(self) -> list[GloveRecord]:
        """Release a last complete packet when the line is idle.

        With the checksum, not right after damage: then a packet needs the next
        one to confirm it.
        """
        out: list[GloveRecord] = []
        p = bytes(self._buf)
        if (len(p) == self.length and p[0] == HEADER and not (self.check and self._lost)
                and self._problem(p) is None):
            self._accept(p, out)
            self._buf.clear()
        return out

    def _skip(self) -> None:
        del self._buf[:1]
        self.stats.skipped_bytes += 1
        self._lost = True

    def _problem(self, p: bytes) -> str | None:
        """Why the packet ``p`` (starting at a header) is refused, or None."""
        if self.trailer and p[9] not in TRAILERS:
            return "bad trailer byte"
        if self.check and p[8] != checksum(p):
            return "checksum"
        return None

    def _accept(self, p: bytes, out: list) -> None:
        self.stats.records += 1
        if self._lost:
            self.stats.resyncs += 1
            self._lost = False
        out.append(GloveRecord(raw=np.frombuffer(p, np.uint8, 5, 1).copy(),
                               tilt=(p[6] * TILT_SCALE, p[7] * TILT_SCALE)))


class DataGlove5(SerialDevice):
    """Driver for a 5DT Data Glove 5 on a serial port (path or pyserial URL).

    Parameters
    ----------
    port : str
    baud : int
        19200 (wired; the wireless glove at 9600 only transmits and is not supported).
    trailer : bool
        Packets carry a tenth byte (``55``, ``40`` or ``01``).
    checksum : bool
        Check the (inferred) byte-sum checksum.
    """

    kind = "glove"
    name = "5dt"

    STREAM_ON = b'D'
    STREAM_OFF = b'A'
    FLUSH_ON_SILENCE = True   # a record's end shows only when the line goes quiet

    def __init__(self, port: str, baud: int = BAUD, trailer: bool = False, checksum: bool = False,
                 reply_timeout: float = 0.5, attempts: int = 3):
        self.port, self.baud, self.trailer, self.checksum = port, baud, trailer, checksum
        self.reply_timeout = reply_timeout
        self.attempts = max(1, int(attempts))
        self.serial = None
        self.parser: DataGlove5Parser | None = None
        self.info: dict = {}
        self.streaming = False

    def _handshake(self) -> dict:
        """Opening dialogue: initialise (``A``), read the info block (``G``).

        A damaged reply or a silent glove raise DeviceError (:meth:`SerialDevice.open` retries).
        """
        self.serial.reset_input_buffer()
        self._write(b"A")
        ack = self._read(1, "A")
        if ack != bytes([ACK]):
            raise DeviceError(f"5dt on {self.port}: answered {ack!r} to A, not 0x55 (wrong baud rate?)")
        time.sleep(0.01)
        self.serial.reset_input_buffer()
        self._write(b"G")
        info = self._read(INFO_LENGTH, "G")
        if info[:2] != b"BR":
            raise DeviceError(f"5dt on {self.port}: garbled info block {info[:8]!r}")
        self.parser = DataGlove5Parser(self.trailer, self.checksum)
        self.info = {"device": self.name, "port": self.port, "baud": self.baud, "sensors": 5,
                     "right_hand": bool(info[4] & 1), "version": f"{info[2]}.{info[3]}",
                     "name": info[16:].split(b"\0")[0].decode("ascii", "replace").strip(),
                     "trailer": self.trailer, "checksum_checked": self.checksum}
        return self.info

    def poll(self) -> GloveRecord:
        """One packet (``C``)."""
        self.parser.reset()
        self._write(b"C")
        deadline = time.monotonic() + self.reply_timeout
        while time.monotonic() < deadline:
            recs = self.read()
            if recs:
                return recs[0]
        raise DeviceError(f"5dt on {self.port}: no answer to a poll")

    def _read(self, n: int, what: str) -> bytes:
        deadline = time.monotonic() + self.reply_timeout
        out = bytearray()
        while len(out) < n and time.monotonic() < deadline:
            out += self.serial.read(n - len(out))
        if len(out) < n:
            raise DeviceError(f"5dt on {self.port}: no answer to {what} at {self.baud} baud "
                              f"(switched off or wrong baud rate?)")
        return bytes(out)
