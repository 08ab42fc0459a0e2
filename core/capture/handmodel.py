"""Glove sensors <-> hand DOF, per-performer calibration and the guided procedure.

Sensor-to-DOF mapping (CyberGlove order, ``capture-devices.md``; ``s`` is the
glove's side, angles in degrees, signs as in :mod:`core.model.skeleton`):

=====  ========================  ==============================================
idx    sensor                    DOF
=====  ========================  ==============================================
0      thumb roll (rotation)     ``s_thumb1_roll``
1      thumb MCP                 ``s_thumb2_flexion``
2      thumb IP                  ``s_thumb3_flexion``
3      thumb-index abduction     ``s_thumb1_abduction``
4-6    index MCP, PIP, DIP       ``s_index1_flexion``, ``s_index2_flexion``, ``s_index3_flexion``
7-9    middle MCP, PIP, DIP      ``s_middle1/2/3_flexion``
10     middle-index abduction    ``s_index1_abduction - s_middle1_abduction``
11-13  ring MCP, PIP, DIP        ``s_ring1/2/3_flexion``
14     ring-middle abduction     ``s_ring1_abduction + s_middle1_abduction``
15-17  little MCP, PIP, DIP      ``s_pinky1/2/3_flexion``
18     little-ring abduction     ``s_pinky1_abduction - s_ring1_abduction``
19     palm arch                 (no DOF in the skeleton; recorded raw only)
20     wrist pitch (flexion)     ``s_wrist_flexion``
21     wrist yaw (deviation)     ``s_wrist_deviation``
=====  ========================  ==============================================

The glove measures spreads between neighbouring fingers, so the middle
finger is the reference: reconstruction sets ``middle1_abduction = 0``,
``index = s10``, ``ring = s14``, ``pinky = s14 + s18``.  Not measured (left at
0): ``thumb1_flexion``, ``middle1_abduction`` and the axial rolls of the four
fingers.  An 18-sensor glove has no DIP sensors (idx 6, 9, 13, 17 above);
each DIP is derived as 2/3 of its PIP.

A 5DT Data Glove 5 has one flexure sensor per digit (thumb, index, middle,
ring, little) that sees the digit's whole curl.  Its calibrated angle is the
sum of the digit's flexions (thumb: joints 2 and 3; fingers: 1, 2 and 3),
split back in the proportions of a fist (thumb 40:60, fingers 90:100:66.7):
a synergy, so only curls of that shape come back unchanged.

Calibration: ``angle = offset + gain * (raw - zero) / scale`` degrees, per
sensor; ``zero, scale = 1, 254`` on a CyberGlove (bytes 1..254), ``0, 255`` on
a 5DT (bytes 0..255).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..io.atomic import write_json_atomic
from ..model.clip import now_iso, read_json
from ..errors import FormatError
from ..model.skeleton import DOF_INDEX, N_DOF

# name, [(dof suffix, coefficient)], default range (lo, hi) in degrees
SENSORS_22 = (
    ("thumb_roll", [("thumb1_roll", 1)], (-10, 60)),
    ("thumb_mcp", [("thumb2_flexion", 1)], (-10, 50)),
    ("thumb_ip", [("thumb3_flexion", 1)], (-20, 80)),
    ("thumb_index_abduction", [("thumb1_abduction", 1)], (0, 70)),
    ("index_mcp", [("index1_flexion", 1)], (-45, 90)),
    ("index_pip", [("index2_flexion", 1)], (0, 110)),
    ("index_dip", [("index3_flexion", 1)], (0, 90)),
    ("middle_mcp", [("middle1_flexion", 1)], (-45, 90)),
    ("middle_pip", [("middle2_flexion", 1)], (0, 110)),
    ("middle_dip", [("middle3_flexion", 1)], (0, 90)),
    ("middle_index_abduction", [("index1_abduction", 1), ("middle1_abduction", -1)], (-25, 35)),
    ("ring_mcp", [("ring1_flexion", 1)], (-45, 90)),
    ("ring_pip", [("ring2_flexion", 1)], (0, 110)),
    ("ring_dip", [("ring3_flexion", 1)], (0, 90)),
    ("ring_middle_abduction", [("ring1_abduction", 1), ("middle1_abduction", 1)], (-25, 35)),
    ("little_mcp", [("pinky1_flexion", 1)], (-45, 90)),
    ("little_pip", [("pinky2_flexion", 1)], (0, 110)),
    ("little_dip", [("pinky3_flexion", 1)], (0, 90)),
    ("little_ring_abduction", [("pinky1_abduction", 1), ("ring1_abduction", -1)], (-30, 40)),
    ("palm_arch", [], (0, 60)),
    ("wrist_pitch", [("wrist_flexion", 1)], (-70, 80)),
    ("wrist_yaw", [("wrist_deviation", 1)], (-30, 20)),
)
DIP_SENSORS = ("index_dip", "middle_dip", "ring_dip", "little_dip")
SENSORS_18 = tuple(s for s in SENSORS_22 if s[0] not in DIP_SENSORS)
#: 5DT Data Glove 5: (digit prefix, [(joint, weight in a fist)])
SYNERGY_5 = (("thumb", [("thumb2_flexion", 40.0), ("thumb3_flexion", 60.0)]),
             ("index", [("index1_flexion", 90.0), ("index2_flexion", 100.0), ("index3_flexion", 66.666667)]),
             ("middle", [("middle1_flexion", 90.0), ("middle2_flexion", 100.0), ("middle3_flexion", 66.666667)]),
             ("ring", [("ring1_flexion", 90.0), ("ring2_flexion", 100.0), ("ring3_flexion", 66.666667)]),
             ("little", [("pinky1_flexion", 90.0), ("pinky2_flexion", 100.0), ("pinky3_flexion", 66.666667)]))
SENSORS_5 = tuple((f"{name}_curl", [(j, 1) for j, _ in joints], (0, sum(w for _, w in joints)))
                  for name, joints in SYNERGY_5)
#: raw byte conventions: (min, max, zero, scale)
RAW_CODES = {22: (1, 254, 1, 254), 18: (1, 254, 1, 254), 5: (0, 255, 0, 255)}
WRIST_DOFS = ("wrist_flexion", "wrist_deviation")
DIP_FROM_PIP = 2.0 / 3.0


def sensor_table(n_sensors: int):
    """The sensor rows of an 18- or 22-sensor glove."""
    if n_sensors == 22:
        return SENSORS_22
    if n_sensors == 18:
        return SENSORS_18
    if n_sensors == 5:
        return SENSORS_5
    raise ValueError(f"a glove has 5, 18 or 22 sensors, not {n_sensors}")


def sensor_names(n_sensors: int) -> list[str]:
    return [s[0] for s in sensor_table(n_sensors)]


def forward_matrix(n_sensors: int, side: str) -> np.ndarray:
    """(n_sensors, 70): sensor angles (deg) = F @ DOF (deg), the emulator's model."""
    F = np.zeros((n_sensors, N_DOF))
    for r, (_, terms, _) in enumerate(sensor_table(n_sensors)):
        for suffix, c in terms:
            F[r, DOF_INDEX[f"{side}_{suffix}"]] = c
    return F


def reconstruction_matrix(n_sensors: int, side: str, wrist: bool = True) -> np.ndarray:
    """(70, n_sensors): DOF (deg) = G @ sensor angles (deg); see the module table.

    ``wrist=False`` leaves the wrist DOF to the tracker.
    """
    if n_sensors == 5:
        G = np.zeros((N_DOF, 5))
        for r, (_, joints) in enumerate(SYNERGY_5):
            total = sum(w for _, w in joints)
            for j, w in joints:
                G[DOF_INDEX[f"{side}_{j}"], r] = w / total
        return G
    names = sensor_names(n_sensors)
    col = {n: i for i, n in enumerate(names)}
    G = np.zeros((N_DOF, n_sensors))
    for r, (name, terms, _) in enumerate(sensor_table(n_sensors)):
        if len(terms) == 1:
            G[DOF_INDEX[f"{side}_{terms[0][0]}"], r] = 1.0
    G[DOF_INDEX[f"{side}_index1_abduction"], col["middle_index_abduction"]] = 1.0
    G[DOF_INDEX[f"{side}_ring1_abduction"], col["ring_middle_abduction"]] = 1.0
    G[DOF_INDEX[f"{side}_pinky1_abduction"], col["little_ring_abduction"]] = 1.0
    G[DOF_INDEX[f"{side}_pinky1_abduction"], col["ring_middle_abduction"]] = 1.0
    if n_sensors == 18:
        for dg, pip in (("index", "index_pip"), ("middle", "middle_pip"),
                        ("ring", "ring_pip"), ("pinky", "little_pip")):
            G[DOF_INDEX[f"{side}_{dg}3_flexion"], col[pip]] = DIP_FROM_PIP
    if not wrist:
        for w in WRIST_DOFS:
            G[DOF_INDEX[f"{side}_{w}"]] = 0.0
    return G


def glove_dofs(n_sensors: int, side: str, wrist: bool = True) -> list[int]:
    """Indices of the DOF a glove sets (measured or derived)."""
    G = reconstruction_matrix(n_sensors, side, wrist)
    return [i for i in range(N_DOF) if np.any(G[i])]


@dataclass
class GloveCalibration:
    """Per-sensor gain and offset (degrees) of one performer's glove.

    ``angle = offset + gain * (raw - zero) / scale`` with the glove's raw byte
    convention (:data:`RAW_CODES`: CyberGlove 1..254, 5DT 0..255).
    """

    n_sensors: int = 22
    gain: np.ndarray = None
    offset: np.ndarray = None
    performer: str = ""
    side: str = "r"
    created: str = field(default_factory=now_iso)
    method: str = "default"
    residual_deg: list | None = None

    def __post_init__(self):
        table = sensor_table(self.n_sensors)
        if self.gain is None:
            self.gain = np.array([hi - lo for _, _, (lo, hi) in table], dtype=np.float64)
        if self.offset is None:
            self.offset = np.array([lo for _, _, (lo, _) in table], dtype=np.float64)
        self.raw_min, self.raw_max, self.raw_zero, self.raw_scale = RAW_CODES[self.n_sensors]
        self.gain = np.asarray(self.gain, dtype=np.float64).reshape(self.n_sensors)
        self.offset = np.asarray(self.offset, dtype=np.float64).reshape(self.n_sensors)
        if self.side not in ("l", "r"):
            raise ValueError("side is 'l' or 'r'")
        if not (np.all(np.isfinite(self.gain)) and np.all(np.isfinite(self.offset))):
            raise ValueError("calibration gains and offsets must be finite")
        if np.any(np.abs(self.gain) < 1e-6):
            raise ValueError("a calibration gain is zero")

    @property
    def resolution_deg(self) -> np.ndarray:
        """Degrees per raw step, per sensor."""
        return np.abs(self.gain) / self.raw_scale

    def normalised(self, raw) -> np.ndarray:
        """Raw bytes scaled to the calibration's unit range, ``(raw - zero) / scale``."""
        return (np.asarray(raw, dtype=np.float64) - self.raw_zero) / self.raw_scale

    def angles(self, raw) -> np.ndarray:
        """Sensor angles (deg) from raw bytes (..., n_sensors)."""
        return self.offset + self.gain * self.normalised(raw)

    def raw(self, angles) -> np.ndarray:
        """Inverse: raw bytes (uint8) for sensor angles (deg), quantised and clipped."""
        n = (np.asarray(angles, dtype=np.float64) - self.offset) / self.gain
        return np.clip(np.rint(self.raw_zero + self.raw_scale * n), self.raw_min,
                       self.raw_max).astype(np.uint8)

    def to_dict(self) -> dict:
        return {"format": "signretarget-glove-calibration", "version": 1,
                "performer": self.performer, "side": self.side, "created": self.created,
                "method": self.method, "n_sensors": self.n_sensors,
                "sensors": sensor_names(self.n_sensors),
                "gain_deg": [round(float(v), 6) for v in self.gain],
                "offset_deg": [round(float(v), 6) for v in self.offset],
                "residual_deg": self.residual_deg}

    @classmethod
    def from_dict(cls, d, path=None) -> "GloveCalibration":
        if not isinstance(d, dict) or d.get("format") != "signretarget-glove-calibration":
            raise FormatError("not a glove calibration file", path)
        try:
            n = int(d["n_sensors"])
            c = cls(n_sensors=n, gain=d["gain_deg"], offset=d["offset_deg"],
                    performer=str(d.get("performer", "")), side=str(d.get("side", "r")),
                    created=str(d.get("created", "")), method=str(d.get("method", "")),
                    residual_deg=d.get("residual_deg"))
        except (KeyError, TypeError, ValueError) as e:
            raise FormatError(f"bad glove calibration: {e}", path) from None
        return c

    def save(self, path) -> None:
        write_json_atomic(path, self.to_dict())


def load_glove_calibration(path) -> GloveCalibration:
    return GloveCalibration.from_dict(read_json(path, "glove calibration"), path)


def performer_file(folder, performer: str, side: str) -> Path:
    """``<folder>/<performer>.<side>.glove.json`` (the name made file-safe)."""
    safe = re.sub(r"[^A-Za-z0-9_.-]+", "_", performer.strip()) or "performer"
    return Path(folder) / f"{safe}.{side}.glove.json"


# -- guided calibration ------------------------------------------------------------------
# (name, instruction, hand DOF in degrees by suffix; unspecified = 0)
REFERENCE_POSES = (
    ("flat", "Hand flat, fingers straight and together, thumb alongside, wrist straight.", {}),
    ("fist", "Make a fist, thumb wrapped over the fingers.",
     {**{f"{d}1_flexion": 90 for d in ("index", "middle", "ring", "pinky")},
      **{f"{d}2_flexion": 100 for d in ("index", "middle", "ring", "pinky")},
      **{f"{d}3_flexion": 66.666667 for d in ("index", "middle", "ring", "pinky")},
      "thumb1_roll": 40, "thumb1_abduction": 10, "thumb2_flexion": 40, "thumb3_flexion": 60}),
    ("spread", "Hand flat, fingers and thumb spread as far as comfortable.",
     {"index1_abduction": 15, "ring1_abduction": 15, "pinky1_abduction": 25,
      "thumb1_abduction": 60}),
    ("wrist_flexed", "Hand flat, bend the wrist palm-ward about 60 degrees.",
     {"wrist_flexion": 60}),
    ("wrist_radial", "Hand flat, tilt the wrist toward the thumb about 15 degrees.",
     {"wrist_deviation": 15}),
)


def reference_pose_dof(name: str, side: str) -> np.ndarray:
    """DOF (70,) radians of a reference pose on one side."""
    for n, _, dofs in REFERENCE_POSES:
        if n == name:
            d = np.zeros(N_DOF)
            for k, v in dofs.items():
                d[DOF_INDEX[f"{side}_{k}"]] = math.radians(v)
            return d
    raise KeyError(f"unknown reference pose {name!r}")


class GuidedCalibration:
    """Collect raw samples per reference pose, then fit gain and offset per sensor.

    Use: for each ``(name, instruction)`` in :attr:`steps`, show the
    instruction, let the performer hold the pose and :meth:`add` the raw
    records; then :meth:`fit`.  A sensor without two clearly different
    readings keeps its default range and is named in ``unfitted``.
    """

    MIN_SPREAD = 8  # raw steps between the extreme poses

    def __init__(self, n_sensors: int, side: str, performer: str = ""):
        self.n_sensors, self.side, self.performer = n_sensors, side, performer
        self.steps = [(n, text) for n, text, _ in REFERENCE_POSES]
        self.samples: dict[str, np.ndarray] = {}
        self.unfitted: list[str] = []

    def add(self, pose: str, raw) -> None:
        raw = np.asarray(raw, dtype=np.float64).reshape(-1, self.n_sensors)
        if not raw.size:
            raise ValueError(f"no samples for pose {pose!r}")
        reference_pose_dof(pose, self.side)  # validates the name
        self.samples[pose] = raw

    def missing(self) -> list[str]:
        return [n for n, _ in self.steps if n not in self.samples]

    def fit(self) -> GloveCalibration:
        if len(self.samples) < 2:
            raise ValueError("calibration needs at least two reference poses")
        F = forward_matrix(self.n_sensors, self.side)
        default = GloveCalibration(self.n_sensors, side=self.side)
        gain, offset = default.gain.copy(), default.offset.copy()
        names = sensor_names(self.n_sensors)
        means = {p: r.mean(axis=0) for p, r in self.samples.items()}
        targets = {p: F @ np.degrees(reference_pose_dof(p, self.side)) for p in self.samples}
        residual = [None] * self.n_sensors
        self.unfitted = []
        for k in range(self.n_sensors):
            x = np.array([default.normalised(means[p])[k] for p in self.samples])
            y = np.array([targets[p][k] for p in self.samples])
            if np.ptp(y) < 1e-6 or np.ptp(x) * default.raw_scale < self.MIN_SPREAD:
                self.unfitted.append(names[k])
                continue
            A = np.stack([np.ones_like(x), x], axis=1)
            (o, g), *_ = np.linalg.lstsq(A, y, rcond=None)
            offset[k], gain[k] = o, g
            residual[k] = round(float(np.sqrt(np.mean((A @ [o, g] - y) ** 2))), 4)
        return GloveCalibration(self.n_sensors, gain, offset, performer=self.performer,
                                side=self.side, method="guided: " + ", ".join(self.samples),
                                residual_deg=residual)


class GloveReconstructor:
    """Raw glove records -> hand DOF (radians) of one side, through a calibration.

    ``indices`` are the DOF set (measured or derived); ``wrist=False`` leaves
    the wrist to a tracker with a hand sensor.
    """

    def __init__(self, calibration: GloveCalibration, side: str, wrist: bool = True):
        G = reconstruction_matrix(calibration.n_sensors, side, wrist)
        self.calibration, self.side = calibration, side
        self.indices = [i for i in range(N_DOF) if np.any(G[i])]
        self._G = np.radians(G[self.indices])

    def __call__(self, raw) -> np.ndarray:
        """Values for :attr:`indices` from raw bytes (n_sensors,)."""
        return self._G @ self.calibration.angles(raw)

    def tolerance(self) -> np.ndarray:
        """Worst-case quantisation error (radians) per DOF in :attr:`indices`."""
        return np.abs(self._G) @ (self.calibration.resolution_deg / 2.0)
