"""5DT Data Glove 5 emulator: ``A`` / ``G`` / ``C`` / ``D`` on a pty.

Finger curls come from the motion through the 5-sensor model of
:mod:`core.capture.handmodel` and the inverse calibration (bytes 0..255).
Pitch and roll are the hand's tilt: the elevation of the hand's long axis and
the tilt of the palm across it, from forward kinematics on Joe, as
``(angle + 90) * 255 / 180`` (inferred: the reference gives the scale only).
Any command ends a stream (inferred); unknown commands are ignored.
"""

from __future__ import annotations

import numpy as np

from ..model.characters import get_character
from .armmodel import chain_forward
from .dt5 import ACK, INFO_LENGTH, encode_packet
from .emulator import Emulator
from .handmodel import GloveCalibration, forward_matrix


class DataGlove5Emulator(Emulator):
    """An emulated 5DT Data Glove 5 (wired, 19200 baud by default on the real unit).

    Parameters
    ----------
    side : {"r", "l"}
    calibration : GloveCalibration, optional
        The performer's 5-sensor calibration (default ranges if omitted).
    trailer : int or None
        Append this tenth byte to every packet (``0x55``; ``0x40``/``0x01``).
    """

    device = "5dt"
    default_baud = 19200

    def __init__(self, side: str = "r", calibration: GloveCalibration | None = None,
                 trailer: int | None = None, **kwargs):
        super().__init__(**kwargs)
        self.side, self.trailer = side, trailer
        self.calibration = calibration or GloveCalibration(5, side=side)
        if self.calibration.n_sensors != 5:
            raise ValueError("a 5DT Data Glove 5 has 5 sensors")
        self.F = forward_matrix(5, side)
        self.character = get_character("Joe")

    def raw_at(self, t: float) -> np.ndarray:
        """Sensor bytes of the performer's hand at motion time ``t``."""
        angles = self.F @ np.degrees(self.motion.dof_at(t))
        return self.calibration.raw(self.noisy(angles, self.faults.noise_deg))

    def tilt_at(self, t: float) -> tuple[int, int]:
        """Pitch and roll bytes of the hand at motion time ``t``."""
        rot, _ = chain_forward(self.character, self.motion.dof_at(t), [f"{self.side}_wrist"])
        W = rot[f"{self.side}_wrist"][0]
        axis, across = W @ [0.0, -1.0, 0.0], W @ [0.0, 0.0, 1.0]
        pitch = np.degrees(np.arcsin(np.clip(axis[1], -1, 1)))
        roll = np.degrees(np.arcsin(np.clip(across[1], -1, 1)))
        return tuple(int(np.clip(np.rint((a + 90.0) * 255.0 / 180.0), 0, 255)) for a in (pitch, roll))

    def packet(self, t: float) -> bytes:
        return encode_packet(self.raw_at(t), *self.tilt_at(t), trailer=self.trailer)

    def frame(self, t: float) -> bytes:
        return self.packet(t)

    def info_block(self) -> bytes:
        b = bytearray(INFO_LENGTH)
        b[0:4] = b"BR" + bytes([2, 0])
        b[4] = 1 if self.side == "r" else 0
        b[5] = 0x10                          # pitch and roll available (VRPN tests bit 4)
        b[16:16 + 15] = b"DG5 emulator".ljust(15, b"\0")
        return bytes(b)

    def handle(self, data: bytes) -> None:
        for c in data:
            self.streaming = False
            if c == ord("A"):
                self.send(bytes([ACK]))
            elif c == ord("G"):
                self.send(self.info_block())
            elif c == ord("C"):
                self.send(self.packet(self.motion_time()), frame=True)
            elif c == ord("D"):
                self.start_stream()

    def describe(self) -> dict:
        d = super().describe()
        d.update(side=self.side, trailer=self.trailer, calibration=self.calibration.to_dict())
        return d
