"""Ascension Flock of Birds emulator: one-byte commands, 7-bit words, group mode.

Birds (addresses 1..N) sit on body segments like the FASTRAK stations.
Supported: ``B`` point, ``@`` stream, ``G`` sleep, ``F`` run, ``Y`` and ``]``
record formats (``V W \\`` are accepted and answered with ``Y``, inferred),
``L hh ss`` hemisphere (accepted), ``O`` examine (0x0F model id, 10 bytes;
0x10 error code, 1 byte; 0x24 flock status, one byte per bird, bit 7 =
running -- layout inferred), ``P 0x32 N`` auto-configure, ``P 0x23 v`` group
mode, and the ``0xF0 + address`` prefix.  RTS reset is a no-op on a pty.
"""

from __future__ import annotations

import numpy as np

from ..model.characters import get_character
from ..model.transforms import euler_from_matrix, matrix_from_rotvec, quaternion_from_matrix
from .armmodel import TrackerRig, default_assignment
from .emulator import Emulator
from .flock import (ANGLE_SCALE, CHANGE_AUTOCONFIG, CHANGE_GROUP, EXAMINE_ERROR, EXAMINE_MODEL,
                    EXAMINE_STATUS, MODEL_ID_LENGTH, POSITION_SCALE, QUAT_SCALE, encode_words,
                    to_word)
from .records import INCH


class FlockEmulator(Emulator):
    """An emulated flock of ``birds`` (1..4 here) on ``side``'s arm."""

    device = "flock"

    def __init__(self, birds: int = 3, side: str = "r", rig: TrackerRig | None = None,
                 character="Joe", conjugate: bool = False, **kwargs):
        super().__init__(**kwargs)
        if not 1 <= birds <= 4:
            raise ValueError("the emulator models 1..4 birds")
        self.birds = list(range(1, birds + 1))
        self.rig = rig or TrackerRig.default(default_assignment(self.birds, side))
        self.character = get_character(character)
        self.conjugate = conjugate
        self._buf = bytearray()
        self.reset_device()

    def reset_device(self) -> None:
        super().reset_device()
        self.group = False
        self.configured = 1
        self.formats = {b: "angles" for b in self.birds}
        self.running = True
        self._buf = bytearray()

    def frame(self, t: float) -> bytes:
        poses = self.rig.sensor_poses(self.character, self.motion.dof_at(t))
        birds = self.birds[:self.configured] if self.group else self.birds[:1]
        R = np.array([poses[b][1][0] for b in birds])
        if self.faults.noise_deg > 0:
            R = R @ matrix_from_rotvec(self.rng.normal(0, np.radians(self.faults.noise_deg), (len(birds), 3)))
        q = quaternion_from_matrix(R)
        if self.conjugate:
            q = q * np.array([1.0, -1.0, -1.0, -1.0])
        e = np.degrees(euler_from_matrix(R, "ZYX"))
        out = bytearray()
        for k, b in enumerate(birds):
            p = self.noisy(poses[b][0][0], self.faults.position_noise_mm / 1000.0) / INCH
            words = [to_word(v, POSITION_SCALE) for v in p]
            if self.formats[b] == "quaternion":
                words += [to_word(v, QUAT_SCALE) for v in q[k]]
            else:
                words += [to_word(v, ANGLE_SCALE) for v in e[k]]
            out += encode_words(words, b if self.group else None)
        return bytes(out)

    def handle(self, data: bytes) -> None:
        self._buf += data
        buf = self._buf
        while buf:
            n = self._command(bytes(buf))
            if n == 0:
                return
            del buf[:n]

    def _command(self, b: bytes) -> int:
        addr = None
        i = 0
        if 0xF1 <= b[0] <= 0xFE:
            if len(b) < 2:
                return 0
            addr, i = b[0] - 0xF0, 1
        c = b[i:i + 1]
        if c == b"B":
            self.streaming = False
            if self.running:
                self.send(self.frame(self.motion_time()), frame=True)
        elif c == b"@":
            if self.running:
                self.start_stream()
        elif c == b"G":
            self.running, self.streaming = False, False
        elif c == b"F":
            self.running = True
        elif c in (b"Y", b"]", b"V", b"W", b"\\"):
            fmt = "quaternion" if c == b"]" else "angles"
            for bird in ([addr] if addr else self.birds):
                if bird in self.formats:
                    self.formats[bird] = fmt
        elif c == b"L":
            if len(b) < i + 3:
                return 0
            return i + 3
        elif c == b"O":
            if len(b) < i + 2:
                return 0
            self._examine(b[i + 1])
            return i + 2
        elif c == b"P":
            if len(b) < i + 3:
                return 0
            param, value = b[i + 1], b[i + 2]
            if param == CHANGE_AUTOCONFIG:
                self.configured = max(1, min(value, len(self.birds)))
            elif param == CHANGE_GROUP:
                self.group = bool(value)
            return i + 3
        return i + 1

    def _examine(self, param: int) -> None:
        if param == EXAMINE_MODEL:
            self.send(b"6DFOB".ljust(MODEL_ID_LENGTH))
        elif param == EXAMINE_ERROR:
            self.send(b"\x00")
        elif param == EXAMINE_STATUS:
            self.send(bytes(0x80 | 0x01 if k < self.configured else 0x00 for k in range(self.configured)))
        else:
            self.send(b"\x00\x00")

    def describe(self) -> dict:
        d = super().describe()
        d.update(birds=self.birds, assignment={str(k): v for k, v in self.rig.assignment.items()})
        return d
