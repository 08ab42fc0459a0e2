"""Polhemus FASTRAK emulator: commands, status, output lists, binary/ASCII records.

Stations sit on body segments (a :class:`TrackerRig`); their poses come from
the motion by forward kinematics on Joe.  Power-on state (inferred from the
manual's defaults): ASCII output, inches, output list ``2,4,1`` on every
station, continuous mode off.  Commands: ``C c P F f U u S``, ``O<st>,...\\r``,
``l<st>\\r``, ``H<st>,...\\r`` (accepted, ignored), Ctrl-Y (reinitialise).
"""

from __future__ import annotations

import numpy as np

from ..model.characters import get_character
from ..model.transforms import euler_from_matrix, matrix_from_rotvec, quaternion_from_matrix
from .armmodel import TrackerRig, default_assignment
from .emulator import Emulator
from .fastrak import STATUS_LENGTH, FastrakFormat, encode_record


class FastrakEmulator(Emulator):
    """An emulated FASTRAK with ``stations`` (1..4) sensors on ``side``'s arm."""

    device = "fastrak"

    def __init__(self, stations: int = 3, side: str = "r", rig: TrackerRig | None = None,
                 character="Joe", **kwargs):
        super().__init__(**kwargs)
        if not 1 <= stations <= 4:
            raise ValueError("a FASTRAK has 1..4 stations")
        self.stations = list(range(1, stations + 1))
        self.rig = rig or TrackerRig.default(default_assignment(self.stations, side))
        self.character = get_character(character)
        self._buf = bytearray()
        self.reset_device()

    def reset_device(self) -> None:
        super().reset_device()
        self.fmt = FastrakFormat(binary=False, units="inch",
                                 items={st: (2, 4, 1) for st in self.stations})
        self._buf = bytearray()

    def poses_at(self, t: float) -> dict:
        """{station: (position in the device unit, rotation)} at motion time ``t``."""
        poses = self.rig.sensor_poses(self.character, self.motion.dof_at(t))
        out = {}
        for st, (p, R) in poses.items():
            p = self.noisy(p[0], self.faults.position_noise_mm / 1000.0) / self.fmt.scale
            R = R[0]
            if self.faults.noise_deg > 0:
                R = R @ matrix_from_rotvec(self.rng.normal(0, np.radians(self.faults.noise_deg), 3))
            out[st] = (p, R)
        return out

    def frame(self, t: float) -> bytes:
        poses = sorted(self.poses_at(t).items())
        R = np.array([R for _, (_, R) in poses])
        q = quaternion_from_matrix(R)
        e = np.degrees(euler_from_matrix(R, "ZYX"))
        out = bytearray()
        for k, (st, (p, _)) in enumerate(poses):
            out += encode_record(self.fmt, st, p, quaternion=q[k], euler=e[k])
        return bytes(out)

    def handle(self, data: bytes) -> None:
        self._buf += data
        buf = self._buf
        while buf:
            c = buf[:1]
            if c in (b"O", b"l", b"H"):
                end = buf.find(b"\r")
                if end < 0:
                    if len(buf) > 64:
                        del buf[:]
                    return
                self._line(bytes(buf[:end]).decode("ascii", "replace"))
                del buf[:end + 1]
                continue
            del buf[:1]
            if c == b"C":
                self.start_stream()
            elif c == b"c":
                self.streaming = False
            elif c == b"P":
                self.send(self.frame(self.motion_time()), frame=True)
            elif c in (b"F", b"f"):
                self.fmt = FastrakFormat(c == b"f", self.fmt.units, self.fmt.items)
            elif c in (b"U", b"u"):
                self.fmt = FastrakFormat(self.fmt.binary, "inch" if c == b"U" else "cm", self.fmt.items)
            elif c == b"S":
                self.send(self.status_record())
            elif c == b"\x19":
                self.reset_device()

    def status_record(self) -> bytes:
        """55 bytes: ``2``, station, ``S``, flags, BIT error, blanks, version, system id, CR LF."""
        flags = b"%3X" % ((0x01 if self.fmt.binary else 0) | (0x08 if self.fmt.units == "cm" else 0))
        rec = (b"2" + b"1" + b"S" + flags + b"  0" + b" " * 6 + b"  3.0 "
               + b"SignRetarget FASTRAK emulator".ljust(32) + b"\r\n")
        assert len(rec) == STATUS_LENGTH
        return rec

    def _line(self, text: str) -> None:
        cmd, body = text[:1], text[1:]
        if cmd == "l":
            st = body.strip() or "1"
            flags = "".join("1" if i in self.stations else "0" for i in range(1, 5))
            self.send(f"2{st[:1]}l{flags}\r\n".encode())
        elif cmd == "O":
            parts = [p.strip() for p in body.split(",")]
            try:
                st, items = int(parts[0]), tuple(int(p) for p in parts[1:] if p)
                items_map = dict(self.fmt.items)
                if st in items_map:
                    items_map[st] = items
                    self.fmt = FastrakFormat(self.fmt.binary, self.fmt.units, items_map)
            except ValueError:
                pass  # the device ignores a malformed list (inferred)

    def describe(self) -> dict:
        d = super().describe()
        d.update(stations=self.stations, assignment={str(k): v for k, v in self.rig.assignment.items()})
        return d
