"""Characters: rest offsets, joint limits, sensitive points and body shape.

A character file is JSON (``*.character.json``), format
``signretarget-character`` version 2 (version 1, without ``extra_points``, is
still read), documented in ``docs/formats.md``.
All lengths in metres, limits in degrees.  See :mod:`core.model.skeleton` for the
joint tree and DOF conventions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import io
from ..io.atomic import write_json_atomic
from ..errors import FormatError
from .skeleton import DIGITS, DOF_INDEX, DOF_NAMES, DOFS, JOINT_INDEX, JOINT_NAMES, N_DOF
from ..version import software

FORMAT = "signretarget-character"
#: the version written; version 1 files (no ``extra_points``) are read as well
VERSION = 2
WHAT = "character file"
#: character files larger than this are refused before reading
MAX_CHARACTER_BYTES = 16 * 1024 * 1024
#: user points a character file may hold (the schema's ``extra_points`` ``maxItems``)
MAX_EXTRA_POINTS = 200

#: Head sensitive points: name -> (label, region)
HEAD_POINTS = {
    "skull_vertex_pt": ("top of the head", "top"),
    "glabella_pt": ("forehead", "forehead"),
    "l_eye_pt": ("left eye", "eye"),
    "r_eye_pt": ("right eye", "eye"),
    "l_tragion_pt": ("left ear", "ear"),
    "r_tragion_pt": ("right ear", "ear"),
    "pronasale_pt": ("nose tip", "nose"),
    "stomion_pt": ("mouth", "mouth"),
    "menton_pt": ("chin", "chin"),
    "l_cheek_pt": ("left cheek", "cheek"),
    "r_cheek_pt": ("right cheek", "cheek"),
}


def _hand_point_labels():
    out = {}
    for k, d in enumerate(DIGITS, start=1):
        out[f"carpal_distal_phalanx_{k}_tip"] = (f"{d} fingertip", "fingertip")
    for k, d in enumerate(DIGITS, start=1):
        out[f"distal_phalanx_{k}_pad_pt"] = (f"{d} finger pad", "pad")
    for k, d in enumerate(DIGITS, start=1):
        out[f"metacarpal_phalanx_{k}_pt"] = (f"{d} knuckle", "knuckle")
    out.update({
        "palm_centre_pt": ("palm centre", "palm"),
        "back_of_hand_pt": ("back of the hand", "back"),
        "thenar_pt": ("thenar (thumb ball)", "palm"),
        "hypothenar_pt": ("hypothenar (little-finger edge)", "palm"),
        "palmar_wrist_pt": ("palmar wrist", "wrist"),
        "radial_styloid_pt": ("radial styloid (thumb side of the wrist)", "wrist"),
        "ulnar_styloid_pt": ("ulnar styloid (little-finger side of the wrist)", "wrist"),
    })
    return out


#: Hand sensitive points without the side prefix: name -> (label, region)
HAND_POINTS = _hand_point_labels()
assert len(HAND_POINTS) == 22 and len(HEAD_POINTS) == 11

#: Canonical order of all 55 sensitive points: head, left hand, right hand
POINT_NAMES = (tuple(HEAD_POINTS)
               + tuple("l_" + n for n in HAND_POINTS)
               + tuple("r_" + n for n in HAND_POINTS))
POINT_INDEX = {n: i for i, n in enumerate(POINT_NAMES)}
HEAD_SET = np.arange(0, 11)
HAND_SET = {"l": np.arange(11, 33), "r": np.arange(33, 55)}


def point_label(name: str) -> str:
    """Human-readable label of a sensitive point, e.g. 'right index fingertip'; a user
    point (not one of the 55) is labelled by its name."""
    if name in HEAD_POINTS:
        return HEAD_POINTS[name][0]
    if name not in POINT_INDEX:
        return name
    side, rest = name.split("_", 1)
    return ("left " if side == "l" else "right ") + HAND_POINTS[rest][0]


def point_region(name: str) -> str:
    """The region of a sensitive point (``user`` for a user point)."""
    if name in HEAD_POINTS:
        return HEAD_POINTS[name][1]
    if name not in POINT_INDEX:
        return "user"
    return HAND_POINTS[name.split("_", 1)[1]][1]


@dataclass
class ExtraPoint:
    """A user point fixed to a joint, beside the 55 sensitive points.

    ``offset`` is in the joint's frame, metres.
    """

    name: str
    joint: str
    offset: tuple

    def to_dict(self) -> dict:
        return {"joint": self.joint, "offset": [float(v) for v in self.offset]}


@dataclass
class Character:
    """A character on the project skeleton.

    Attributes
    ----------
    offsets : (n_joints, 3) rest offset of each joint from its parent (root: world position), m
    limits : (n_dof, 2) joint limits in radians
    point_joint : (55,) joint index each sensitive point is fixed to (55 + K in the
        retargeting's copies that hold K pinned user points,
        :func:`core.retarget.pins.with_pin_points`)
    point_offset : (55, 3) point position in that joint's frame, m (likewise)
    body : dict of shape parameters for drawing (see docs/formats.md)
    extra_points : list of :class:`ExtraPoint`, the user's points beside the 55
    """

    name: str
    offsets: np.ndarray
    limits: np.ndarray
    point_joint: np.ndarray
    point_offset: np.ndarray
    body: dict = field(default_factory=dict)
    description: str = ""
    measures: dict = field(default_factory=dict)
    source: str = ""  # path or "bundled"
    provenance: dict = field(default_factory=dict)  # who made the file; "software" is set on save
    extra_points: list = field(default_factory=list)

    # ---- derived measures -------------------------------------------------
    def segment_length(self, joint: str) -> float:
        """Length of the offset of ``joint`` from its parent."""
        return float(np.linalg.norm(self.offsets[JOINT_INDEX[joint]]))

    def upper_arm(self, side="l") -> float:
        return self.segment_length(f"{side}_elbow")

    def forearm(self, side="l") -> float:
        return self.segment_length(f"{side}_wrist")

    def hand_length(self, side="l") -> float:
        """Wrist to middle fingertip at rest."""
        from .kinematics import rest_points
        pts = rest_points(self)
        w = self.rest_joint_positions()[JOINT_INDEX[f"{side}_wrist"]]
        return float(np.linalg.norm(pts[POINT_INDEX[f"{side}_carpal_distal_phalanx_3_tip"]] - w))

    def rest_joint_positions(self) -> np.ndarray:
        """World joint positions in the rest pose (frames are world-aligned at rest)."""
        from .skeleton import PARENT
        pos = np.zeros_like(self.offsets)
        for j, p in enumerate(PARENT):
            pos[j] = self.offsets[j] + (pos[p] if p >= 0 else 0.0)
        return pos

    def key_measures(self) -> dict:
        """The measures that tell characters apart (metres), for listings."""
        from .kinematics import rest_points
        pts = rest_points(self)
        pos = self.rest_joint_positions()
        top = pts[POINT_INDEX["skull_vertex_pt"]][1]
        sh = pos[JOINT_INDEX["l_shoulder"]] - pos[JOINT_INDEX["r_shoulder"]]
        chin = pts[POINT_INDEX["menton_pt"]][1]
        return {
            "stature": round(float(top), 4),
            "head_height": round(float(top - chin), 4),
            "shoulder_width": round(float(np.linalg.norm(sh)), 4),
            "upper_arm": round(self.upper_arm(), 4),
            "forearm": round(self.forearm(), 4),
            "hand": round(self.hand_length(), 4),
            "arm_span_ratio": round(float((self.upper_arm() + self.forearm() + self.hand_length()) / top), 4),
        }

    # ---- serialisation ----------------------------------------------------
    def to_dict(self) -> dict:
        pts = {}
        for i, n in enumerate(POINT_NAMES):
            pts[n] = {"joint": JOINT_NAMES[int(self.point_joint[i])],
                      "offset": [round(float(v), 6) for v in self.point_offset[i]],
                      "label": point_label(n)}
        return {
            "format": FORMAT,
            "version": VERSION,
            "name": self.name,
            "description": self.description,
            "units": {"length": "metre", "angle": "degree"},
            "measures": self.measures or self.key_measures(),
            "joints": {j: {"offset": [round(float(v), 6) for v in self.offsets[i]]}
                       for i, j in enumerate(JOINT_NAMES)},
            "limits": {d: [round(math.degrees(float(self.limits[i, 0])), 6),
                           round(math.degrees(float(self.limits[i, 1])), 6)]
                       for i, d in enumerate(DOF_NAMES)},
            "sensitive_points": pts,
            "extra_points": [{"name": p.name, "joint": p.joint,
                              "offset": [round(float(v), 6) for v in p.offset]}
                             for p in self.extra_points],
            "body": self.body,
            "provenance": {**self.provenance, "software": software()},
        }

    @classmethod
    def from_dict(cls, d: dict, path=None) -> "Character":
        """Build a character from a decoded ``signretarget-character`` document.

        Validated against ``core/io/schemas/character.schema.json`` first (types,
        ranges, finiteness); the names of joints, DOF and points and the rest-pose
        rules are checked here and by :meth:`validate`.
        """
        io.check(d, "character", path, WHAT)
        joints, pts = d["joints"], d["sensitive_points"]
        _known(path, "joints", joints, JOINT_NAMES, "joint")
        _known(path, "sensitive_points", pts, POINT_NAMES, "sensitive point")
        _known(path, "limits", d.get("limits") or {}, DOF_NAMES, "DOF", required=False)
        offsets = np.array([joints[j]["offset"] for j in JOINT_NAMES], dtype=np.float64)
        limits = default_limits()
        for dname, lim in (d.get("limits") or {}).items():
            if lim[0] > lim[1]:
                io.fail(path, WHAT, f"limits.{dname}", f"must be [min, max] degrees with "
                                                      f"min <= max, got {lim!r}")
            limits[DOF_INDEX[dname]] = np.radians(lim)
        for n in POINT_NAMES:
            if pts[n]["joint"] not in JOINT_INDEX:
                io.fail(path, WHAT, f"sensitive_points.{n}.joint",
                        f"sensitive point {n!r} is fixed to unknown joint {pts[n]['joint']!r}")
        pj = np.array([JOINT_INDEX[pts[n]["joint"]] for n in POINT_NAMES], dtype=np.int64)
        po = np.array([pts[n]["offset"] for n in POINT_NAMES], dtype=np.float64)
        ch = cls(name=d["name"], offsets=offsets, limits=limits, point_joint=pj,
                 point_offset=po, body=d["body"], description=d.get("description", ""),
                 measures=dict(d.get("measures") or {}), source=str(path or ""),
                 provenance=dict(d.get("provenance") or {}),
                 extra_points=_extra_points(path, d.get("extra_points") or []))
        ch.validate(path)
        return ch

    def validate(self, path=None) -> None:
        """Raise FormatError when the character cannot be animated sensibly."""
        if not np.all(np.isfinite(self.offsets)) or not np.all(np.isfinite(self.point_offset)):
            raise FormatError("character has non-finite offsets", path)
        for side in ("l", "r"):
            for seg in ("elbow", "wrist"):
                off = self.offsets[JOINT_INDEX[f"{side}_{seg}"]]
                L = float(np.linalg.norm(off))
                if L < 1e-3:
                    raise FormatError(f"character has a zero-length {side}_{seg} segment", path)
                if abs(off[0]) > 1e-6 * L or abs(off[2]) > 1e-6 * L or off[1] >= 0:
                    raise FormatError(f"joints.{side}_{seg}.offset must point straight down "
                                      "(0, -length, 0) in the rest pose", path)
        for k in ("head", "palm"):
            if k not in self.body:
                raise FormatError(f"character file is missing the field body.{k!r}", path)
        for where, v in _body_sizes(self.body):   # issue 25.4: no palm of no positive size
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise FormatError(f"body.{where} must be a positive length in metres, got {v!r}",
                                  path)

    def save(self, path) -> None:
        write_json_atomic(path, self.to_dict())

    def copy(self, **changes) -> "Character":
        import copy as _copy
        c = _copy.deepcopy(self)
        for k, v in changes.items():
            setattr(c, k, v)
        return c


def _body_sizes(body: dict):
    """(field path, value) of every size of the body volumes that must be positive."""
    head = body.get("head") or {}
    for k, r in enumerate(head.get("radii", ()) if isinstance(head, dict) else ()):
        yield f"head.radii[{k}]", r
    for k in ("neck_radius", "upper_arm_radius", "forearm_radius", "wrist_radius"):
        if k in body:
            yield k, body[k]
    for group in ("torso", "finger_radius", "distal_length"):
        for k, v in (body.get(group) or {}).items():
            yield f"{group}.{k}", v
    palm = body.get("palm") or {}
    for k in ("length", "width", "thickness"):
        yield f"palm.{k}", palm.get(k)


def _extra_points(path, items) -> list:
    """The ``extra_points`` of a character file: new, distinct names on known joints."""
    out, seen = [], set(POINT_NAMES)
    for k, it in enumerate(items):
        name = it["name"].strip()
        if name in seen:
            io.fail(path, WHAT, f"extra_points[{k}].name",
                    f"{name!r} is already a sensitive point or another extra point")
        if it["joint"] not in JOINT_INDEX:
            io.fail(path, WHAT, f"extra_points[{k}].joint",
                    f"extra point {name!r} is fixed to unknown joint {it['joint']!r}")
        seen.add(name)
        out.append(ExtraPoint(name, it["joint"], tuple(float(v) for v in it["offset"])))
    return out


def _known(path, field, obj: dict, names, kind: str, required: bool = True) -> None:
    """Every key of ``obj`` is one of ``names`` (and, if ``required``, all are there)."""
    extra = [k for k in obj if k not in set(names)]
    if extra:
        io.fail(path, WHAT, field, f"unknown {kind} {extra[0]!r}")
    if required:
        missing = [n for n in names if n not in obj]
        if missing:
            io.fail(path, WHAT, field, f"missing the {kind} {missing[0]!r}")


def load_character(path) -> Character:
    """Load a character file; raises FormatError with a one-line message."""
    return Character.from_dict(io.load_json(path, WHAT, max_bytes=MAX_CHARACTER_BYTES), path)


def hand_points_mask(character, side: str) -> np.ndarray:
    """(55,) bool: the sensitive points fixed in the wrist or finger frames of ``side``
    (the hand proper: not the forearm-attached styloids)."""
    from .skeleton import DIGITS
    js = {JOINT_INDEX[f"{side}_wrist"]} | {JOINT_INDEX[f"{side}_{d}{k}"] for d in DIGITS for k in (1, 2, 3)}
    return np.isin(character.point_joint, sorted(js))


def head_ellipsoid(character, pose):
    """The head ellipsoid of a posed character: centres (N, 3), rotations (N, 3, 3), radii (3,)."""
    sk = JOINT_INDEX["skullbase"]
    R = pose.rotations[:, sk]
    c = pose.positions[:, sk] + R @ np.asarray(character.body["head"]["centre"], dtype=np.float64)
    return c, R, np.asarray(character.body["head"]["radii"], dtype=np.float64)


def ellipsoid_depth(x, radii) -> np.ndarray:
    """How deep points ``x`` (..., 3), in the ellipsoid's own frame, lie inside it
    (metres along the ray from the centre; 0 outside)."""
    s = np.sqrt(np.sum((x / radii) ** 2, -1))
    r = np.sqrt(np.sum(x * x, -1))
    return np.where(s < 1.0, r * (1.0 / np.maximum(s, 1e-9) - 1.0), 0.0)


def default_limits() -> np.ndarray:
    return np.array([np.radians(x.default_limits) for x in DOFS])


assert N_DOF == len(DOFS)
