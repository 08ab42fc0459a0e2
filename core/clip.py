"""Motion clips: per-frame DOF values with gloss, meaning and provenance.

File format ``signretarget-clip`` version 1 (``*.sgclip``, JSON text,
documented in ``docs/formats.md``).  Angles are stored in degrees, one list per
frame in the order of ``dof_names``; inside the engine they are radians.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from .atomic import write_json_atomic
from .errors import FormatError
from .skeleton import DOF_INDEX, DOF_NAMES, N_DOF

FORMAT = "signretarget-clip"
VERSION = 1
EXTENSION = ".sgclip"
CONTACT_CLASSES = ("hand-head", "hand-hand", "near-miss", "none")


@dataclass
class ContactPin:
    """A contact the user asks the retargeting to keep.

    "Right index fingertip on chin, frames 12-30": sensitive points ``a`` and
    ``b`` (names from :data:`core.character.POINT_NAMES`) are held at the
    distance they have on the source character over frames ``start`` to
    ``end`` (inclusive, 0-based), as a constraint of weight ``weight`` beside
    the automatic key and secondary pairs.  ``name`` is free text for the user.
    """

    a: str
    b: str
    start: int
    end: int
    weight: float = 1.0
    name: str = ""

    def to_dict(self) -> dict:
        return {"a": self.a, "b": self.b, "start": int(self.start), "end": int(self.end),
                "weight": float(self.weight), "name": self.name}

    @classmethod
    def from_dict(cls, d: dict) -> "ContactPin":
        return cls(a=str(d["a"]), b=str(d["b"]), start=int(d["start"]), end=int(d["end"]),
                   weight=float(d.get("weight", 1.0)), name=str(d.get("name", "")))


def now_iso() -> str:
    return datetime.now(timezone.utc).replace(microsecond=0).isoformat()


@dataclass
class Clip:
    """A motion clip on the project skeleton.

    ``dof`` is (N frames, n_dof) in radians.  ``provenance`` is a dict with at
    least ``kind`` (``captured``, ``authored``, ``edited``, ``retargeted``,
    ``imported``) and, for derived clips, ``from`` (the source clip), ``source``
    and ``target`` character names and ``settings``.
    """

    dof: np.ndarray
    fps: float = 30.0
    gloss: str = ""
    meaning: str = ""
    contact_class: str = "none"
    character: str = "Joe"
    provenance: dict = field(default_factory=lambda: {"kind": "authored"})
    extra: dict = field(default_factory=dict)
    pins: list = field(default_factory=list)   # list of ContactPin
    root: np.ndarray | None = None              # (N, 6) root motion, see below
    path: str = ""

    def __post_init__(self):
        self.dof = np.asarray(self.dof, dtype=np.float64)
        if self.dof.ndim != 2 or self.dof.shape[1] != N_DOF:
            raise ValueError(f"Expected DOF array of shape (N, {N_DOF}), got {self.dof.shape}")
        if self.root is not None:
            self.root = np.asarray(self.root, dtype=np.float64)
            if self.root.shape != (self.dof.shape[0], 6):
                raise ValueError(f"Expected root array of shape ({self.dof.shape[0]}, 6), got {self.root.shape}")
        if not (isinstance(self.fps, (int, float)) and math.isfinite(self.fps) and self.fps > 0):
            raise ValueError(f"fps must be a positive number, got {self.fps!r}")

    @property
    def n_frames(self) -> int:
        return int(self.dof.shape[0])

    @property
    def duration(self) -> float:
        return self.n_frames / self.fps

    def to_dict(self) -> dict:
        frames = [[round(float(math.degrees(v)), 9) for v in row] for row in self.dof]
        d = {
            "format": FORMAT,
            "version": VERSION,
            "gloss": self.gloss,
            "meaning": self.meaning,
            "contact_class": self.contact_class,
            "character": self.character,
            "fps": self.fps,
            "n_frames": self.n_frames,
            "provenance": self.provenance,
            "extra": self.extra,
            "angle_unit": "degree",
            "dof_names": list(DOF_NAMES),
            "frames": frames,
        }
        if self.pins:   # written only when present, so files without pins stay as they were
            d["pins"] = [p.to_dict() for p in self.pins]
        if self.root is not None:   # likewise root motion: metres, then degrees
            d["root"] = [[round(float(v), 9) for v in row[:3]]
                         + [round(float(math.degrees(v)), 9) for v in row[3:]] for row in self.root]
        return d

    @classmethod
    def from_dict(cls, d: dict, path=None) -> "Clip":
        if not isinstance(d, dict) or d.get("format") != FORMAT:
            fmt = d.get("format") if isinstance(d, dict) else None
            raise FormatError(f"not a clip file (format is {fmt!r}, expected {FORMAT!r})", path)
        if not isinstance(d.get("version"), int) or d["version"] > VERSION:
            raise FormatError(f"unsupported clip version {d.get('version')!r}", path)
        for key in ("fps", "dof_names", "frames"):
            if key not in d:
                raise FormatError(f"clip file is missing the field {key!r}", path)
        names = d["dof_names"]
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise FormatError("'dof_names' must be a list of names", path)
        unknown = [n for n in names if n not in DOF_INDEX]
        if unknown:
            raise FormatError(f"unknown DOF {unknown[0]!r} in dof_names", path)
        frames = d["frames"]
        if not isinstance(frames, list) or not frames:
            raise FormatError("clip has no frames", path)
        try:
            arr = np.array(frames, dtype=np.float64)
        except (TypeError, ValueError):
            raise FormatError("frames must be lists of numbers of equal length", path) from None
        if arr.ndim != 2 or arr.shape[1] != len(names):
            raise FormatError(f"each frame must hold {len(names)} values (one per DOF name)", path)
        bad = np.argwhere(~np.isfinite(arr))
        if bad.size:
            f, c = bad[0]
            raise FormatError(f"frame {f} holds a non-finite value for {names[c]!r}", path)
        fps = d["fps"]
        if not isinstance(fps, (int, float)) or isinstance(fps, bool) or not math.isfinite(fps) or fps <= 0:
            raise FormatError(f"fps must be a positive number, got {fps!r}", path)
        dof = np.zeros((arr.shape[0], N_DOF))
        for c, n in enumerate(names):
            dof[:, DOF_INDEX[n]] = np.radians(arr[:, c])
        cc = d.get("contact_class", "none")
        return cls(dof=dof, fps=float(fps), gloss=str(d.get("gloss", "")),
                   meaning=str(d.get("meaning", "")), contact_class=str(cc),
                   character=str(d.get("character", "Joe")),
                   provenance=dict(d.get("provenance") or {"kind": "unknown"}),
                   extra=dict(d.get("extra") or {}),
                   pins=[ContactPin.from_dict(p) for p in (d.get("pins") or [])],
                   root=_root_from_list(d.get("root"), arr.shape[0], path),
                   path=str(path or ""))

    def save(self, path) -> None:
        write_json_atomic(path, self.to_dict(), indent=None)
        self.path = str(path)

    def copy(self, **changes) -> "Clip":
        import copy as _copy
        c = _copy.deepcopy(self)
        for k, v in changes.items():
            setattr(c, k, v)
        return c


def _root_from_list(rows, n, path):
    if rows is None:
        return None
    try:
        r = np.array(rows, dtype=np.float64)
    except (TypeError, ValueError):
        raise FormatError("'root' must be a list of [tx, ty, tz, rx, ry, rz] rows", path) from None
    if r.shape != (n, 6) or not np.isfinite(r).all():
        raise FormatError(f"'root' must hold {n} finite rows of 6 numbers", path)
    r[:, 3:] = np.radians(r[:, 3:])
    return r


def read_json(path, what: str):
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise FormatError(f"cannot read {what}: {e.strerror or e}", path) from None
    except UnicodeDecodeError:
        raise FormatError(f"{what} is not UTF-8 text", path) from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise FormatError(f"invalid JSON: {e.msg}", path, e.lineno) from None


def load_clip(path) -> Clip:
    """Load a clip file; raises FormatError with a one-line message."""
    return Clip.from_dict(read_json(path, "clip file"), path)
