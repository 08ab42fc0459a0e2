"""Motion clips: per-frame DOF values with gloss, meaning and provenance.

File format ``signretarget-clip`` version 1 (``*.sgclip``, JSON text,
documented in ``docs/formats.md``).  Angles are stored in degrees, one list per
frame in the order of ``dof_names``; inside the engine they are radians.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from .. import io
from ..io.atomic import write_json_atomic
from .skeleton import DOF_INDEX, DOF_NAMES, N_DOF
from ..version import software

FORMAT = "signretarget-clip"
VERSION = 1
EXTENSION = ".sgclip"
CONTACT_CLASSES = ("hand-head", "hand-hand", "hand-body", "finger-finger", "near-miss", "none")
WHAT = "clip file"
#: clip files larger than this are refused before reading (about 30 minutes at 120 fps)
MAX_CLIP_BYTES = 256 * 1024 * 1024


@dataclass
class ContactPin:
    """A contact the user asks the retargeting to keep.

    "Right index fingertip on chin, frames 12-30": sensitive points ``a`` and
    ``b`` (names from :data:`core.model.character.POINT_NAMES`) are held at the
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
            "provenance": {**self.provenance, "software": software()},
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
        """Build a clip from a decoded ``signretarget-clip`` document.

        The document is validated against ``core/io/schemas/clip.schema.json``
        first, then the rules a schema cannot state are checked here; any problem
        is a one-line :class:`FormatError` naming the field.
        """
        io.check(d, "clip", path, WHAT)
        names, arr = d["dof_names"], np.array(d["frames"], dtype=np.float64)
        unknown = [n for n in names if n not in DOF_INDEX]
        if unknown:
            io.fail(path, WHAT, "dof_names", f"unknown DOF {unknown[0]!r} in dof_names")
        if arr.shape[1] != len(names):
            io.fail(path, WHAT, "frames", f"each frame must hold {len(names)} values "
                                          f"(one per DOF name), not {arr.shape[1]}")
        if "n_frames" in d and d["n_frames"] != arr.shape[0]:   # issue 27.10
            io.fail(path, WHAT, "n_frames", f"says {d['n_frames']} frames but the file holds "
                                            f"{arr.shape[0]}")
        dof = np.zeros((arr.shape[0], N_DOF))
        for c, n in enumerate(names):
            dof[:, DOF_INDEX[n]] = np.radians(arr[:, c])
        return cls(dof=dof, fps=float(d["fps"]), gloss=d.get("gloss", ""),
                   meaning=d.get("meaning", ""), contact_class=d.get("contact_class", "none"),
                   character=character_reference(d.get("character", "Joe"), path),
                   provenance=dict(d.get("provenance") or {"kind": "unknown"}),
                   extra=dict(d.get("extra") or {}),
                   pins=_pins(d.get("pins") or [], arr.shape[0], path),
                   root=_root(d.get("root"), arr.shape[0], path),
                   path=str(path or ""))

    def save(self, path) -> None:
        d = self.to_dict()
        write_json_atomic(path, d, indent=None)
        self.provenance, self.path = d["provenance"], str(path)

    def copy(self, **changes) -> "Clip":
        import copy as _copy
        c = _copy.deepcopy(self)
        for k, v in changes.items():
            setattr(c, k, v)
        return c


#: file names that make a clip's ``character`` a path rather than a name
CHARACTER_SUFFIXES = (".character.json", ".bvh")


def character_reference(ref: str, path=None, what: str = WHAT) -> str:
    """The character a clip file names, checked before anything opens it.

    A bundled name, or any other plain name, is kept as it is.  A path (it ends
    in ``.character.json`` or ``.bvh``, or holds a folder separator) is checked
    with :func:`core.io.contained_file`: a relative path is taken from the clip's
    folder and must stay inside it (symlinks followed) and is returned as an
    absolute path; an absolute path may point anywhere (``convert`` records the
    file the user named).  Either must be a regular file when it exists, never a
    device, FIFO or folder.  ``path`` is the file that names the character
    (a clip, or a BVH file with our header); ``what`` names it in messages.
    """
    looks_like_path = ref.lower().endswith(CHARACTER_SUFFIXES) or "/" in ref or os.sep in ref
    if path is None or not looks_like_path:
        return ref
    base = Path(path).parent
    roots = None if os.path.isabs(ref) else [base]
    return str(io.contained_file(ref, base, roots, path, what, "character"))


def _pins(items, n, path) -> list:
    from .character import POINT_INDEX
    pins = []
    for k, p in enumerate(items):
        for key in ("a", "b"):
            if p[key] not in POINT_INDEX:
                io.fail(path, WHAT, f"pins[{k}].{key}", f"unknown sensitive point {p[key]!r}")
        if not p["start"] <= p["end"] < n:
            io.fail(path, WHAT, f"pins[{k}]", f"frames {p['start']}..{p['end']} must be in "
                                               f"order and inside the clip (0..{n - 1})")
        pins.append(ContactPin.from_dict(p))
    return pins


def _root(rows, n, path):
    if rows is None:
        return None
    r = np.array(rows, dtype=np.float64).reshape(-1, 6)
    if r.shape[0] != n:
        io.fail(path, WHAT, "root", f"must hold one row per frame ({n}), not {r.shape[0]}")
    r[:, 3:] = np.radians(r[:, 3:])
    return r


def read_json(path, what: str, schema=None):
    """Read a JSON file through :func:`core.io.load_json` (bounded, strict, one-line errors)."""
    return io.load_json(path, what, schema=schema)


def load_clip(path) -> Clip:
    """Load a clip file; raises FormatError with a one-line message."""
    return Clip.from_dict(io.load_json(path, WHAT, max_bytes=MAX_CLIP_BYTES), path)
