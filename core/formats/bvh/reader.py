"""BVH reading, writing and forward kinematics (raw, file-shaped layer).

Two layers, as in bvhio: this module holds :class:`Bvh`, a container shaped
like the file (joints with names, parents, offsets, channel lists and end
sites; a frames array of raw channel values; the frame time) and the functions
on it (parse, format, world forward kinematics, unit inference, description).
What the joints *mean* -- the joint-name mappings, building a character,
converting motion to the project's 70 DOF -- lives in :mod:`core.formats.bvh.mapping`
and :mod:`core.formats.bvh.convert`.

Conventions (see ``docs/bvh.md``):

* lengths stay in the file's unit inside :class:`Bvh`; :func:`resolve_units`
  says which unit that is (given, declared by our header, or inferred from
  the rest-pose height) and the metre scale;
* angles are degrees in the file and in ``Bvh.frames``;
* local transform of a joint = ``T(t) R``, where ``t`` is its OFFSET with the
  components it has position channels for REPLACED by them (as Blender, bvhio
  and MotionBuilder read them: per-frame bone lengths), and
  ``R`` is the product of the rotation channels in the order listed
  (intrinsic), ``R = R_c1(a1) R_c2(a2) R_c3(a3)``; column vectors, the rest
  pose (the OFFSETs, every rotation zero) has every joint frame aligned with
  the world;
* joint names may contain ``:`` and spaces; channel order can differ per joint.

Parse errors raise :class:`core.errors.FormatError` naming the file and line.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ... import io
from ...io.atomic import write_text_atomic
from ...io.progress import EVERY, report
from ...errors import FormatError
from ...model.transforms import matrix_from_axis_index

ROTATION_CHANNELS = {"Xrotation": 0, "Yrotation": 1, "Zrotation": 2}
POSITION_CHANNELS = {"Xposition": 0, "Yposition": 1, "Zposition": 2}

#: metres per file unit; ``cmu``: the CMU motion-capture database's unit (its ASF files
#: say ``length 0.45``: 1 unit = 1/0.45 inch = 5.644 cm), kept by its BVH conversions
UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "inch": 0.0254, "cmu": 0.0254 / 0.45}
UNIT_WORDS = {"m": "metres", "cm": "centimetres", "mm": "millimetres", "inch": "inches",
              "cmu": "CMU units (1/0.45 inch = 5.644 cm)"}

#: joint names only the CMU database's skeleton has (its BVH conversions: cgspeed,
#: amc2bvh, Daz-friendly): with them an inch-sized figure is read in :data:`UNITS` ``cmu``
CMU_NAMES = ("lhipjoint", "rhipjoint", "lowerback", "lfingers", "rfingers", "lthumb", "rthumb",
             "leftfingerbase", "rightfingerbase")

#: an adult read in the inferred unit outside this range (metres) is implausible: the
#: reason says so and :mod:`core.formats.bvh.plausibility` warns
PLAUSIBLE_ADULT_M = (1.0, 2.3)


def units_value(text) -> str:
    """``--units`` argument: ``auto``, a unit name of :data:`UNITS`, or a factor (metres per
    file unit, a positive number); raises ValueError otherwise (argparse's ``type``)."""
    t = str(text).strip()
    if t == "auto" or t in UNITS:
        return t
    try:
        v = float(t)
    except ValueError:
        raise ValueError(f"unknown unit {t!r}") from None
    if not (math.isfinite(v) and 0 < v <= 1000):
        raise ValueError(f"unit factor {t!r} must be a positive number of metres per unit")
    return t


def unit_scale(units) -> float:
    """Metres per file unit of a unit name or factor (see :func:`units_value`)."""
    if units in UNITS:
        return UNITS[units]
    try:
        v = float(units)
    except (TypeError, ValueError):
        raise FormatError(f"unknown unit {units!r} (choose from {', '.join(UNITS)} or give "
                          f"metres per unit as a number)") from None
    if not (math.isfinite(v) and v > 0):
        raise FormatError(f"unit factor {units!r} must be a positive number of metres per unit")
    return v


def is_cmu_layout(names) -> bool:
    """Whether the joint names are the CMU database's (see :data:`CMU_NAMES`)."""
    low = {n.lower().split(":")[-1] for n in names}
    return sum(n in low for n in CMU_NAMES) >= 2


def infer_from_height(h: float, how: str, names=()) -> tuple:
    """(unit, reason) for an estimated stature ``h`` in file units, following
    :data:`UNIT_RULE`; a CMU-layout figure of inch size is read in CMU units; a figure
    whose size is implausible for an adult (:data:`PLAUSIBLE_ADULT_M`) says so."""
    lo = 0.0
    for upper, unit in UNIT_RULE:
        if h < upper:
            rng = f"[{lo:g}, {upper:g})"
            why = (f"estimated height {h:.4g} ({how}) lies in {rng}, read as "
                   f"{UNIT_WORDS[unit]} ({h * UNITS[unit]:.3g} m)")
            if unit == "inch" and is_cmu_layout(names):
                unit = "cmu"
                why += (f"; the joint names are the CMU database's, whose unit is 1/0.45 inch: "
                        f"read as {UNIT_WORDS[unit]} ({h * UNITS[unit]:.3g} m)")
            m = h * UNITS[unit]
            if not PLAUSIBLE_ADULT_M[0] <= m <= PLAUSIBLE_ADULT_M[1]:
                why += (f"; implausible for an adult ({m:.2f} m): check the unit and give "
                        f"--units (a name or metres per unit)")
            return unit, why
        lo = upper
    raise FormatError(f"cannot infer the length unit: the estimated height is {h!r}")

#: Unit inference from the estimated stature H in file units (see
#: :meth:`Bvh.stature`): the first row with ``H < upper`` wins.  People are
#: about 0.85-2.2 m tall, so a metre reading below 3 is metres, 3-85 inches,
#: 85-400 centimetres, above that millimetres.
UNIT_RULE = ((3.0, "m"), (85.0, "inch"), (400.0, "cm"), (math.inf, "mm"))

#: head top above the hip joint centre as a fraction of stature (Winter: the
#: hip is at 0.530 of stature); used for skeletons without legs
VERTEX_ABOVE_HIP = 0.47

#: Our one-line header rides on the HIERARCHY line as a comment:
#: ``HIERARCHY # signretarget {json}``
HEADER_TAG = "signretarget"

#: Limits of what the reader accepts (see docs/bvh.md and docs/formats.md)
MAX_BVH_BYTES = 1024 * 1024 * 1024   # refused before reading
MAX_JOINTS = 10_000
#: joints x frames read at most: the world pose of every joint and frame is held in memory
#: (about 200 bytes each), so 10,000 channel-less joints must not multiply a long take
MAX_JOINT_FRAMES = 20_000_000
MAX_VALUE = 1e7                       # |OFFSET| and |channel value|, file units or degrees
MIN_FRAME_TIME, MAX_FRAME_TIME = 1e-5, 3600.0   # seconds (100 kHz .. 1 frame an hour)

_COUNT = re.compile(r"[0-9]{1,15}")   # ASCII digits only: 'Frames: ²' is refused
_NONFINITE = re.compile(r"[-+]?(?:nan|inf|infinity)", re.IGNORECASE)
_NUMBER = re.compile(r"[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]{1,4})?")

#: Fields of our header (written by core.formats.bvh.convert.bvh_from_clip)
HEADER_SCHEMA = {
    "type": "object",
    "properties": {
        "format": {"type": "string", "maxLength": 64},
        "version": {"type": "integer", "minimum": 1, "maximum": 1000},
        "units": {"enum": list(UNITS)},
        "gloss": {"type": "string", "maxLength": 200},
        "meaning": {"type": "string", "maxLength": 2000},
        "contact_class": {"enum": ["hand-head", "hand-hand", "near-miss", "none"]},
        "character": {"type": "string", "minLength": 1, "maxLength": 255},
        "fps": {"type": "number", "exclusiveMinimum": 0, "maximum": 100000},
    },
}


@dataclass
class BvhJoint:
    """One ROOT/JOINT block as written in the file.

    Attributes
    ----------
    name : joint name (may contain ``:``)
    parent : index of the parent joint, -1 for the root
    offset : (3,) OFFSET in file units
    channels : channel names in file order
    end_site : (3,) OFFSET of the End Site in file units, or None
    line : line number of the ROOT/JOINT keyword (1-based, 0 if built in memory)
    """

    name: str
    parent: int
    offset: np.ndarray
    channels: tuple = ()
    end_site: np.ndarray | None = None
    line: int = 0


@dataclass
class BvhPose:
    """World-space result of :meth:`Bvh.world` for N frames (file units unless scaled).

    ``end_positions[:, e]`` is the End Site of joint ``end_joint[e]``.
    """

    rotations: np.ndarray      # (N, J, 3, 3)
    positions: np.ndarray      # (N, J, 3)
    end_positions: np.ndarray  # (N, E, 3)
    end_joint: np.ndarray      # (E,)


@dataclass
class Bvh:
    """A BVH file as read: hierarchy, raw frames (file units, degrees) and frame time."""

    joints: list
    frames: np.ndarray
    frame_time: float
    header: dict | None = None
    path: str = ""
    motion_line: int = 0   # line number of the first frame
    #: what the reader read otherwise than written (a root written as JOINT, ...), one
    #: line each; ``info`` prints them
    notes: list = field(default_factory=list)

    # ---- structure ---------------------------------------------------------
    @property
    def names(self) -> list:
        return [j.name for j in self.joints]

    @property
    def n_frames(self) -> int:
        return int(self.frames.shape[0])

    @property
    def n_channels(self) -> int:
        return sum(len(j.channels) for j in self.joints)

    @property
    def fps(self) -> float:
        return 1.0 / self.frame_time

    def index(self, name: str) -> int:
        for i, j in enumerate(self.joints):
            if j.name == name:
                return i
        raise KeyError(f"no joint named {name!r}")

    def columns(self) -> list:
        """First column of each joint's channels in ``frames``."""
        cols, c = [], 0
        for j in self.joints:
            cols.append(c)
            c += len(j.channels)
        return cols

    def channel(self, joint: int, name: str) -> np.ndarray:
        """Values of one channel of one joint for all frames (zeros if absent)."""
        j = self.joints[joint]
        if name not in j.channels:
            return np.zeros(self.n_frames)
        return self.frames[:, self.columns()[joint] + j.channels.index(name)]

    def children(self, joint: int) -> list:
        return [i for i, j in enumerate(self.joints) if j.parent == joint]

    # ---- kinematics --------------------------------------------------------
    def rest_positions(self) -> np.ndarray:
        """World joint positions with every channel zero, (J, 3), file units."""
        pos = np.zeros((len(self.joints), 3))
        for i, j in enumerate(self.joints):
            pos[i] = j.offset + (pos[j.parent] if j.parent >= 0 else 0.0)
        return pos

    def rest_end_sites(self) -> tuple:
        """(end joint indices (E,), world End Site positions at rest (E, 3))."""
        pos = self.rest_positions()
        idx = [i for i, j in enumerate(self.joints) if j.end_site is not None]
        pts = np.array([pos[i] + self.joints[i].end_site for i in idx]).reshape(-1, 3)
        return np.array(idx, dtype=np.int64), pts

    def local_rotations(self) -> np.ndarray:
        """Local rotation of every joint for every frame, (N, J, 3, 3)."""
        n = self.n_frames
        out = np.empty((n, len(self.joints), 3, 3))
        cols = self.columns()
        for i, j in enumerate(self.joints):
            R = np.broadcast_to(np.eye(3), (n, 3, 3))
            for k, ch in enumerate(j.channels):
                ax = ROTATION_CHANNELS.get(ch)
                if ax is not None:
                    R = R @ matrix_from_axis_index(ax, np.radians(self.frames[:, cols[i] + k]))
            out[:, i] = R
        return out

    def has_positions(self, joint: int) -> bool:
        """Whether a joint has any position channel."""
        return any(c in POSITION_CHANNELS for c in self.joints[joint].channels)

    def local_translations(self, add: tuple = ()) -> np.ndarray:
        """Local translation of every joint, (N, J, 3), as Blender, bvhio and MotionBuilder
        read it: a joint's position channels REPLACE the matching components of its
        OFFSET (per-frame bone lengths); joints without them keep the OFFSET.

        ``add``: joint indices read the other way, OFFSET + channels (a rig whose root
        OFFSET holds the height and whose channels are a displacement from it, see
        :func:`core.skeletons.rig.root_convention`).
        """
        n = self.n_frames
        out = np.empty((n, len(self.joints), 3))
        cols = self.columns()
        for i, j in enumerate(self.joints):
            out[:, i] = j.offset
            for k, ch in enumerate(j.channels):
                ax = POSITION_CHANNELS.get(ch)
                if ax is not None:
                    if i in add:
                        out[:, i, ax] += self.frames[:, cols[i] + k]
                    else:
                        out[:, i, ax] = self.frames[:, cols[i] + k]
        return out

    def bone_lengths(self) -> np.ndarray:
        """Per-frame length of every joint's bone (its local translation), (N, J), file units."""
        return np.linalg.norm(self.local_translations(), axis=2)

    def stretching_bones(self, limit: float = 0.05) -> list:
        """[(joint name, smallest length, largest length)] of the bones whose length varies
        over the clip by more than ``limit`` of their median (position channels on non-root
        joints: stretchy bones); file units."""
        out = []
        if self.n_frames == 0:
            return out
        L = self.bone_lengths()
        for i, j in enumerate(self.joints):
            if j.parent < 0 or not self.has_positions(i):
                continue
            med = float(np.median(L[:, i]))
            lo, hi = float(L[:, i].min()), float(L[:, i].max())
            if hi - lo > limit * max(med, 1e-9) and hi > 1e-9:
                out.append((j.name, lo, hi))
        return out

    def world(self, scale: float = 1.0, add: tuple = ()) -> BvhPose:
        """Vectorised world FK of the raw skeleton for all frames.

        Positions (joints and end sites) are multiplied by ``scale`` (use
        :func:`resolve_units` to get metres); position channels replace the offsets
        (``add``: see :meth:`local_translations`).
        """
        local = self.local_rotations()
        trans = self.local_translations(add) * scale
        n, J = local.shape[:2]
        rot = np.empty_like(local)
        pos = np.empty((n, J, 3))
        for i, j in enumerate(self.joints):
            p = j.parent
            if p < 0:
                rot[:, i] = local[:, i]
                pos[:, i] = trans[:, i]
            else:
                rot[:, i] = rot[:, p] @ local[:, i]
                pos[:, i] = pos[:, p] + np.einsum("nab,nb->na", rot[:, p], trans[:, i])
        idx = np.array([i for i, j in enumerate(self.joints) if j.end_site is not None],
                       dtype=np.int64)
        if idx.size:
            ends = np.stack([self.joints[i].end_site for i in idx]) * scale
            end_pos = pos[:, idx] + np.einsum("neab,eb->nea", rot[:, idx], ends)
        else:
            end_pos = np.empty((n, 0, 3))
        return BvhPose(rot, pos, end_pos, idx)

    # ---- description -------------------------------------------------------
    def stature(self) -> tuple:
        """(estimated standing height in file units, how it was estimated).

        From the rest pose (every channel zero), joints and end sites: with
        legs (the lowest point is below the root by more than half the
        root-to-top distance) the vertical extent; without legs (an upper
        body, arms hanging or not) the top's height above the root divided
        by :data:`VERTEX_ABOVE_HIP`, the root being taken as the hip.
        """
        pos = self.rest_positions()
        _, ends = self.rest_end_sites()
        y = np.concatenate([pos[:, 1], ends[:, 1]])
        top, low, root = float(y.max()), float(y.min()), float(pos[0, 1])
        if root - low > 0.5 * (top - root):
            return top - low, "vertical extent of the rest pose"
        return ((top - root) / VERTEX_ABOVE_HIP,
                f"no legs: top above the root / {VERTEX_ABOVE_HIP}")

    def describe(self, units: str | None = None) -> dict:
        """What ``signretarget info`` prints for a BVH file."""
        from .mapping import skeleton_kind
        unit, scale, source, why = resolve_units(self, units)
        kind = skeleton_kind(self.names)
        out = {
            "kind": "bvh",
            "path": self.path,
            "skeleton": kind,
            "joints": len(self.joints),
            "end_sites": int(sum(1 for j in self.joints if j.end_site is not None)),
            "channels": self.n_channels,
            "frames": self.n_frames,
            "fps": round(self.fps, 6),
            "duration_s": round(self.n_frames * self.frame_time, 3),
            "units": unit,
            "units_source": source,
            "units_reason": why,
            "height_m": round(self.stature()[0] * scale, 4),
            "height_rule": self.stature()[1],
            "root": self.joints[0].name if self.joints else None,
        }
        if self.header:
            out["header"] = self.header
        return out


# ---- units ------------------------------------------------------------------
def infer_units(bvh: Bvh) -> tuple:
    """(unit, reason) from the estimated stature (:func:`infer_from_height`)."""
    h, how = bvh.stature()
    try:
        return infer_from_height(h, how, bvh.names)
    except FormatError as e:
        raise FormatError(e.message, bvh.path or None,
                          (bvh.joints[0].line if bvh.joints else 0) or None) from None


def resolve_units(bvh: Bvh, units: str | None = None) -> tuple:
    """(unit, metres per unit, source, reason).

    ``source`` is ``"given"`` (the caller's ``units``), ``"header"`` (our own
    header declares it) or ``"inferred"`` (:func:`infer_units`).
    """
    if units not in (None, "auto"):
        scale = unit_scale(units)
        words = UNIT_WORDS.get(units, f"{scale:g} m per unit")
        return units, scale, "given", f"set by the user to {words}"
    hu = (bvh.header or {}).get("units")
    if hu in UNITS:
        return hu, UNITS[hu], "header", f"declared as {UNIT_WORDS[hu]} in the signretarget header"
    unit, why = infer_units(bvh)
    return unit, UNITS[unit], "inferred", why


# ---- parsing ----------------------------------------------------------------
class _Lines:
    """Tokenised lines with 1-based numbers; '#' starts a comment."""

    def __init__(self, text: str, path):
        self.path = path
        self.lines = text.splitlines()
        self.i = 0          # index of the next line
        self.comment = {}   # line number -> comment text

    def left(self) -> int:
        """Number of lines not read yet (an upper bound on the records left)."""
        return len(self.lines) - self.i

    def error(self, msg, line=None):
        return FormatError(msg, self.path, line if line is not None else max(self.i, 1))

    def next(self, what: str):
        """(line number, tokens) of the next non-blank line, or raise 'truncated'."""
        while self.i < len(self.lines):
            raw = self.lines[self.i]
            self.i += 1
            toks = raw.split()
            for k, t in enumerate(toks):
                if t.startswith("#"):
                    self.comment[self.i] = " ".join(toks[k:])[1:].strip()
                    toks = toks[:k]
                    break
            if toks:
                return self.i, toks
        raise FormatError(f"file ends early (truncated?): expected {what}", self.path,
                          len(self.lines) + 1 if self.lines else 1)


def _numbers(lines: _Lines, toks, n, what, ln):
    if len(toks) != n:
        raise lines.error(f"{what} needs {n} numbers, got {len(toks)}", ln)
    bad = next((t for t in toks if not (_NUMBER.fullmatch(t) or _NONFINITE.fullmatch(t))), None)
    if bad is not None:
        raise lines.error(f"{what} holds {bad!r}, not a number", ln)
    v = np.array([float(t) for t in toks])
    if not np.all(np.isfinite(v)):
        raise lines.error(f"{what} holds a non-finite value", ln)
    if not np.all(np.abs(v) <= MAX_VALUE):
        raise lines.error(f"{what} holds a value beyond ±{MAX_VALUE:g} file units", ln)
    return v


def _is_float(t) -> bool:
    try:
        float(t)
        return True
    except ValueError:
        return False


def _joint_head(lines: _Lines, name: str, parent: int, line: int, joints: list) -> None:
    """Read ``{``, OFFSET and CHANNELS of a ROOT/JOINT and append the joint."""
    if len(joints) >= MAX_JOINTS:
        raise lines.error(f"more than {MAX_JOINTS} joints", line)
    ln, toks = lines.next(f"'{{' opening joint {name!r}")
    if toks != ["{"]:
        raise lines.error(f"expected '{{' after joint {name!r}, got {' '.join(toks)!r}", ln)
    ln, toks = lines.next(f"OFFSET of joint {name!r}")
    if toks[0] != "OFFSET":
        raise lines.error(f"expected OFFSET in joint {name!r}, got {toks[0]!r}", ln)
    offset = _numbers(lines, toks[1:], 3, f"OFFSET of joint {name!r}", ln)
    ln, toks = lines.next(f"CHANNELS of joint {name!r}")
    if toks[0] != "CHANNELS":
        raise lines.error(f"expected CHANNELS in joint {name!r}, got {toks[0]!r}", ln)
    if len(toks) < 2 or not _COUNT.fullmatch(toks[1]):
        raise lines.error(f"CHANNELS of joint {name!r} must start with a channel count", ln)
    count, chans = int(toks[1]), tuple(toks[2:])
    if len(chans) != count:
        raise lines.error(f"wrong channel count: joint {name!r} declares {count} CHANNELS "
                          f"but lists {len(chans)}", ln)
    for c in chans:
        if c not in ROTATION_CHANNELS and c not in POSITION_CHANNELS:
            raise lines.error(f"unknown channel {c!r} in joint {name!r} (expected "
                              f"X/Y/Zposition or X/Y/Zrotation)", ln)
    if len(set(chans)) != len(chans):
        raise lines.error(f"joint {name!r} lists a channel twice", ln)
    joints.append(BvhJoint(name, parent, offset, chans, None, line))


def _end_site(lines: _Lines, joint: BvhJoint, ln: int) -> None:
    if joint.end_site is not None:
        raise lines.error(f"joint {joint.name!r} has two End Sites", ln)
    l2, t2 = lines.next("'{' opening End Site")
    if t2 != ["{"]:
        raise lines.error(f"expected '{{' after End Site, got {' '.join(t2)!r}", l2)
    l2, t2 = lines.next("OFFSET of End Site")
    if t2[0] != "OFFSET":
        raise lines.error(f"expected OFFSET in End Site, got {t2[0]!r}", l2)
    joint.end_site = _numbers(lines, t2[1:], 3, f"End Site OFFSET of {joint.name!r}", l2)
    l2, t2 = lines.next("'}' closing End Site")
    if t2 != ["}"]:
        raise lines.error(f"missing '}}' closing the End Site of {joint.name!r}, "
                          f"got {' '.join(t2)!r}", l2)


def _parse_hierarchy(lines: _Lines, name: str, line: int) -> list:
    """The joints of the ROOT block starting at ``line``, depth-first.

    Iterative (an explicit stack of open joints), so any nesting depth up to
    :data:`MAX_JOINTS` parses without recursion.
    """
    joints: list = []
    _joint_head(lines, name, -1, line, joints)
    open_ = [0]
    while open_:
        me = joints[open_[-1]]
        ln, toks = lines.next(f"'}}' closing joint {me.name!r} (opened at line {me.line})")
        key = toks[0]
        if key == "JOINT":
            child = " ".join(toks[1:])
            if not child:
                raise lines.error("JOINT without a name", ln)
            if child.endswith(" {") or child == "{":
                raise lines.error(f"put '{{' on its own line after JOINT {child[:-2]!r}", ln)
            _joint_head(lines, child, open_[-1], ln, joints)
            open_.append(len(joints) - 1)
        elif key == "End":
            _end_site(lines, me, ln)
        elif key == "}":
            if len(toks) > 1:
                raise lines.error(f"unexpected {' '.join(toks[1:])!r} after '}}'", ln)
            open_.pop()
        elif key == "MOTION":
            raise lines.error(f"missing '}}': joint {me.name!r} (line {me.line}) is not closed "
                              f"before MOTION", ln)
        else:
            raise lines.error(f"unexpected {key!r} in joint {me.name!r} (expected JOINT, "
                              f"End Site or '}}')", ln)
    return joints


def _header(lines: _Lines, ln: int):
    """Our one-line JSON header on the HIERARCHY line, validated, or None."""
    c = lines.comment.get(ln, "")
    if not c.startswith(HEADER_TAG + " "):
        return None
    try:
        header = io.parse_json(c[len(HEADER_TAG) + 1:], lines.path, "signretarget header")
    except FormatError as e:
        raise lines.error(f"unreadable signretarget header (not JSON): {e.message}", ln) from None
    if not isinstance(header, dict):
        raise lines.error("signretarget header must be a JSON object", ln)
    io.check(header, HEADER_SCHEMA, lines.path, "signretarget header", ln)
    if "character" in header and lines.path:
        from ...model.clip import character_reference
        try:
            header["character"] = character_reference(header["character"], lines.path,
                                                      "signretarget header")
        except FormatError as e:
            raise lines.error(e.message, ln) from None
    return header


def _motion_header(lines: _Lines) -> tuple:
    """(declared frame count, frame time in seconds) from the two MOTION lines."""
    ln, toks = lines.next("Frames:")
    if toks[0] != "Frames:" or len(toks) != 2 or not _COUNT.fullmatch(toks[1]):
        raise lines.error(f"expected 'Frames: N', got {' '.join(toks)!r}", ln)
    n_frames = int(toks[1])
    ln, toks = lines.next("Frame Time:")
    if toks[:2] != ["Frame", "Time:"] or len(toks) != 3:
        raise lines.error(f"expected 'Frame Time: seconds', got {' '.join(toks)!r}", ln)
    try:
        ft = float(toks[2]) if _NUMBER.fullmatch(toks[2]) else math.nan
    except ValueError:
        ft = math.nan
    if not (math.isfinite(ft) and MIN_FRAME_TIME <= ft <= MAX_FRAME_TIME):
        raise lines.error(f"Frame Time must be a number of seconds from {MIN_FRAME_TIME:g} to "
                          f"{MAX_FRAME_TIME:g}, got {toks[2]!r}", ln)
    return n_frames, ft


def _motion(lines: _Lines, joints: list, n_frames: int, progress=None) -> tuple:
    """(frames (N, channels), line of the first frame); ``progress(fraction)`` is called
    every :data:`core.io.progress.EVERY` frames.

    Storage is sized by the lines the file really has left, never by the
    declared count alone, so ``Frames: 1000000000000`` allocates nothing big.
    """
    n_ch = sum(len(j.channels) for j in joints)
    frames = np.empty((min(n_frames, lines.left()), n_ch))
    first = 0
    for f in range(n_frames):
        if f % EVERY == 0:
            report(progress, f / n_frames)
        try:
            ln, toks = lines.next(f"frame {f + 1} of {n_frames}")
        except FormatError as e:
            raise FormatError(f"Frames mismatch: the file says Frames: {n_frames} but ends "
                              f"after {f} motion lines (truncated?)", lines.path, e.line) from None
        first = first or ln
        if len(toks) != n_ch:
            raise lines.error(f"wrong number of values on frame {f + 1}: got {len(toks)}, "
                              f"expected {n_ch} (the CHANNELS of all joints)", ln)
        try:
            frames[f] = np.array(toks, dtype=np.float64)
        except (ValueError, OverflowError):
            bad = next((t for t in toks if not _is_float(t)), toks[0])
            raise lines.error(f"frame {f + 1} holds {bad!r}, not a number", ln) from None
        ok = np.abs(frames[f]) <= MAX_VALUE
        if not ok.all():
            k = int(np.argmax(~ok))
            jn, cn = _column_name(joints, k)
            what = "non-finite" if not np.isfinite(frames[f, k]) else "out-of-range"
            raise lines.error(f"{what} value {toks[k]!r} on frame {f + 1} "
                              f"(joint {jn!r}, {cn})", ln)
    return frames, first


def parse_bvh(text: str, path=None, progress=None) -> Bvh:
    """Parse BVH text; raises FormatError with the file and line on any defect.

    ``progress``: called now and then with the fraction of the frames read (0..1), see
    :mod:`core.io.progress`; what it raises (:class:`core.errors.Cancelled`) propagates.
    """
    if not text.strip():
        raise FormatError("empty file, not a BVH file", path, 1)
    lines = _Lines(text, path)
    ln, toks = lines.next("HIERARCHY")
    if toks[0] != "HIERARCHY":
        raise lines.error(f"not a BVH file: expected HIERARCHY, got {toks[0]!r}", ln)
    header = _header(lines, ln)
    ln, toks = lines.next("ROOT")
    notes = []
    if toks[0] == "JOINT" and len(toks) >= 2:
        # alinen/bvh-python's t-pose.bvh; Blender's importer reads ROOT and JOINT alike
        notes.append(f"line {ln}: the root is written as 'JOINT {' '.join(toks[1:])}', read "
                     "as ROOT (as Blender does)")
    elif toks[0] != "ROOT" or len(toks) < 2:
        raise lines.error(f"expected ROOT and a joint name, got {' '.join(toks)!r}", ln)
    joints = _parse_hierarchy(lines, " ".join(toks[1:]), ln)
    joints = _site_joints_as_end_sites(joints, notes)
    seen = {}
    for j in joints:
        if j.name in seen:
            raise lines.error(f"joint name {j.name!r} used twice (lines {seen[j.name]} "
                              f"and {j.line})", j.line)
        seen[j.name] = j.line
    ln, toks = lines.next("MOTION")
    if toks == ["}"]:
        raise lines.error("unexpected '}' after the root joint was closed (extra brace)", ln)
    if toks != ["MOTION"]:
        raise lines.error(f"expected MOTION, got {' '.join(toks)!r}", ln)
    n_frames, ft = _motion_header(lines)
    have = min(n_frames, lines.left())
    if len(joints) * have > MAX_JOINT_FRAMES:
        raise lines.error(f"too much motion to read: {len(joints)} joints x {have} frames is over "
                          f"{MAX_JOINT_FRAMES:,} joint-frames")
    frames, first = _motion(lines, joints, n_frames, progress)
    try:
        ln, toks = lines.next("end of file")
    except FormatError:
        pass
    else:
        raise lines.error(f"Frames mismatch: more motion lines than 'Frames: {n_frames}'", ln)
    return Bvh(joints=joints, frames=frames, frame_time=ft, header=header,
               path=str(path or ""), motion_line=first, notes=notes)


def _site_joints_as_end_sites(joints: list, notes: list) -> list:
    """Leaf joints named ``Site`` without channels, each the only one under its parent
    and the parent without an End Site, become the parent's End Site: what the writer
    meant by ``JOINT Site { OFFSET ..  CHANNELS 0 }`` (alinen/bvh-python's t-pose.bvh,
    13 of them; they hold no motion).  Anything else stays a joint."""
    kids = {}
    for i, j in enumerate(joints):
        kids.setdefault(j.parent, []).append(i)
    site = [i for i, j in enumerate(joints)
            if j.name == "Site" and j.parent >= 0 and not j.channels and i not in kids
            and j.end_site is None and joints[j.parent].end_site is None
            and sum(joints[k].name == "Site" for k in kids[j.parent]) == 1]
    if not site:
        return joints
    drop = set(site)
    new_index, out = {}, []
    for i, j in enumerate(joints):
        if i in drop:
            out[new_index[j.parent]].end_site = j.offset.copy()
            continue
        new_index[i] = len(out)
        j.parent = new_index[j.parent] if j.parent >= 0 else -1
        out.append(j)
    lines = ", ".join(str(joints[i].line) for i in site[:3]) + (", ..." if len(site) > 3 else "")
    notes.append(f"{len(site)} leaf joint{'s' if len(site) > 1 else ''} 'JOINT Site' without "
                 f"channels (line {lines}) read as End Site{'s' if len(site) > 1 else ''}")
    return out


def _column_name(joints, k):
    for j in joints:
        if k < len(j.channels):
            return j.name, j.channels[k]
        k -= len(j.channels)
    return "?", "?"


def read_bvh(path, progress=None) -> Bvh:
    """Read a BVH file; raises FormatError (one line, file and line number).

    ``progress``: see :func:`parse_bvh`.
    """
    path = Path(path)
    data = io.read_bytes(path, "BVH file", MAX_BVH_BYTES)
    if b"\x00" in data:
        raise FormatError("not a BVH text file (binary data)", path, 1)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        text = data.decode("latin-1")
    return parse_bvh(text, path, progress)


# ---- writing ----------------------------------------------------------------
def _fmt(v: float, digits: int) -> str:
    s = f"{v:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if s in ("", "-0", "-") else s


def format_bvh(bvh: Bvh, digits: int = 8) -> str:
    """BVH text for ``bvh`` (tabs, LF newlines, ``digits`` decimals, trailing zeros cut)."""
    if not bvh.joints or bvh.joints[0].parent != -1:
        raise ValueError("a BVH needs a root joint first")
    out = []
    head = "HIERARCHY"
    if bvh.header:
        head += f" # {HEADER_TAG} " + json.dumps(bvh.header, ensure_ascii=True,
                                                 separators=(", ", ": "))
    out.append(head)
    kids = {i: [] for i in range(len(bvh.joints))}
    for i, j in enumerate(bvh.joints):
        if j.parent >= 0:
            kids[j.parent].append(i)
    order = _hierarchy_lines(bvh, kids, digits, out)
    if order != list(range(len(bvh.joints))):
        raise ValueError("joints must be listed depth-first (parents before their children)")
    out += ["MOTION", f"Frames: {bvh.n_frames}", f"Frame Time: {bvh.frame_time:.10g}"]
    for row in bvh.frames:
        out.append(" ".join(_fmt(v, digits) for v in row))
    return "\n".join(out) + "\n"


def _hierarchy_lines(bvh: Bvh, kids: dict, digits: int, out: list) -> list:
    """Append the ROOT block to ``out`` (iteratively: any depth); returns the visit order."""
    order, stack = [], [(0, 0, False)]
    while stack:
        i, depth, closing = stack.pop()
        j, t = bvh.joints[i], "\t" * depth
        if closing:
            if j.end_site is not None:
                out.extend([f"{t}\tEnd Site", f"{t}\t{{",
                            f"{t}\t\tOFFSET " + " ".join(_fmt(v, digits) for v in j.end_site),
                            f"{t}\t}}"])
            out.append(t + "}")
            continue
        order.append(i)
        out.append(f"{t}{'ROOT' if j.parent < 0 else 'JOINT'} {j.name}")
        out.append(t + "{")
        out.append(f"{t}\tOFFSET " + " ".join(_fmt(v, digits) for v in j.offset))
        out.append(f"{t}\tCHANNELS {len(j.channels)}" + "".join(" " + c for c in j.channels))
        stack.append((i, depth, True))
        stack.extend((k, depth + 1, False) for k in reversed(kids[i]))
    return order


def write_bvh(path, bvh: Bvh, digits: int = 8) -> None:
    """Write ``bvh`` atomically (temporary file, fsync, rename)."""
    if not np.all(np.isfinite(bvh.frames)):
        raise ValueError("BVH frames hold non-finite values")
    write_text_atomic(path, format_bvh(bvh, digits))
