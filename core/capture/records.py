"""Decoded tracker samples shared by the tracker drivers."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.transforms import matrix_from_euler, matrix_from_quaternion

INCH = 0.0254  # metres


def matrix_from_zyx_degrees(azimuth, elevation, roll) -> np.ndarray:
    """Polhemus/Ascension Euler angles (degrees) to a sensor-to-transmitter rotation.

    ``R = Rz(azimuth) @ Ry(elevation) @ Rx(roll)`` in the transmitter frame.
    """
    return matrix_from_euler(np.radians([azimuth, elevation, roll]), "ZYX")


@dataclass
class TrackerRecord:
    """One sensor sample in the transmitter frame.

    ``station`` is the sensor number (1-based); ``position`` metres;
    ``quaternion`` (w, x, y, z) or ``euler`` (azimuth, elevation, roll in
    degrees) -- whichever the device sent -- mapping sensor to transmitter;
    ``t_ns`` the host arrival time (``time.monotonic_ns``).
    """

    station: int
    position: np.ndarray
    quaternion: np.ndarray | None = None
    euler: np.ndarray | None = None
    status: str = " "
    t_ns: int = 0

    @property
    def rotation(self) -> np.ndarray:
        """Sensor-to-transmitter rotation matrix (3, 3)."""
        if self.quaternion is not None:
            return matrix_from_quaternion(self.quaternion)
        if self.euler is not None:
            return matrix_from_zyx_degrees(*self.euler)
        return np.eye(3)
