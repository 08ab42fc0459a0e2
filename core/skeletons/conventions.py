"""Name tables of skeleton conventions (data files) and matching them to a BVH's joints.

One JSON file per convention in ``conventions/`` (package data)::

    {"name": "mixamo", "title": "Mixamo", "priority": 10, "source": "...",
     "usual_rest": "T-pose, Y up, faces +Z, centimetres",
     "body": {"HumanoidRoot": ["Hips"], "vl1": ["Spine1"], ...},
     "side": {"shoulder": ["LeftArm"], "thumb1": ["LeftHandThumb1"], ...},
     "known": {"clavicle": ["LeftShoulder"], "legs": [...], ...}}

``body`` maps a role (a project joint or a landmark: ``head_top``, ``jaw``)
to the names that can hold it, the preferred first; ``side`` does the same for
the left side, written with the convention's real left-side names (the right
side is found through the same normalised key, see :mod:`.names`); ``known``
lists the other joints of the convention by what they are (they are reported,
and their rotation folds into the next mapped joint).  A user adds a
convention by dropping another file next to these (or in a folder passed to
:func:`load_tables`).

A convention applies when it names every joint of :data:`REQUIRED_BY_NAME`; among
those that apply, the one that explains most of the file's joints wins (ties:
more roles found, then lower ``priority``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

from ..errors import FormatError
from ..model.skeleton import JOINT_NAMES
from .names import HERE, keys, strip_namespace, stem

#: roles a mapping must fill for the motion to be imported at all
REQUIRED = ("HumanoidRoot", "vl1", "skullbase", "l_shoulder", "l_elbow", "l_wrist",
            "r_shoulder", "r_elbow", "r_wrist")
#: roles a name table must name to apply (the chest pivot ``vl1`` is the joint both upper
#: arms hang from when the names do not say it, see :func:`core.skeletons.structure.upper_chest`)
REQUIRED_BY_NAME = tuple(r for r in REQUIRED if r != "vl1")
#: landmarks besides our joints
LANDMARKS = ("head_top", "jaw", "l_eye", "r_eye")
ROLES = tuple(JOINT_NAMES) + LANDMARKS


@dataclass(frozen=True)
class Table:
    """One convention's name table, normalised (see module docstring)."""

    name: str
    title: str
    priority: int
    source: str
    usual_rest: str
    roles: dict          # role -> tuple of keys (side, stem), preferred first
    known: dict          # key -> category
    path: str = ""


@dataclass
class Mapping:
    """Our joints (and landmarks) assigned to a BVH's joints.

    Attributes
    ----------
    kind : convention name (``mixamo``, ``unreal``, ...), ``project``,
        ``structure`` (found from the tree alone) or ``unknown``
    title : human-readable name of the convention
    joints : role -> BVH joint name, exactly as in the file
    how : role -> how it was found (``"names"``, ``"structure"``, ``"mapping file"``)
    notes : messages on what could not be found (``"no head joint found"``)
    known : BVH joint name -> what the convention says it is (``"clavicle"``)
    """

    kind: str
    title: str
    joints: dict
    how: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
    known: dict = field(default_factory=dict)

    @property
    def chest_pivot(self) -> str:
        return self.joints["vl1"]

    @property
    def head_top(self):
        return self.joints.get("head_top")

    def has_fingers(self, side: str) -> bool:
        return all(f"{side}_{d}{k}" in self.joints
                   for d in ("thumb", "index", "middle", "ring", "pinky") for k in (1, 2, 3))

    def missing(self) -> list:
        return [r for r in REQUIRED if r not in self.joints]

    def to_dict(self) -> dict:
        """The mapping file written by ``info --write-mapping``."""
        return {"format": "signretarget-mapping", "version": 1, "convention": self.kind,
                "joints": {r: self.joints.get(r) for r in ROLES}}


def _side_key(entry: str):
    k = keys(entry)[0]
    if k[0] != "l":
        raise ValueError(f"side entry {entry!r} is not a left-side name")
    return k[1]


def _table(d: dict, path: str) -> Table:
    roles = {}
    for role, names in d.get("body", {}).items():
        roles[role] = tuple((None, stem(strip_namespace(n))) for n in names)
    for role, names in d.get("side", {}).items():
        st = [_side_key(n) for n in names]
        for s in "lr":
            roles[f"{s}_{role}"] = tuple((s, x) for x in st)
    known = {}
    for cat, names in d.get("known", {}).items():
        for n in names:
            for s, x in keys(n):
                known[(s, x)] = cat
                if s == "l":
                    known[("r", x)] = cat
    bad = [r for r in roles if r not in ROLES]
    if bad:
        raise ValueError(f"unknown role {bad[0]!r}")
    return Table(d["name"], d.get("title", d["name"]), int(d.get("priority", 100)),
                 d.get("source", ""), d.get("usual_rest", ""), roles, known, path)


def load_tables(folder=None) -> list:
    """All convention tables of ``folder`` (default: the bundled ones), by priority."""
    return list(_load(str(folder or HERE)))


@lru_cache(maxsize=8)
def _load(folder: str) -> tuple:
    out = []
    for p in sorted(Path(folder).glob("*.json")):
        if p.name.startswith("_"):
            continue
        try:
            out.append(_table(json.loads(p.read_text(encoding="utf-8")), str(p)))
        except (ValueError, KeyError, TypeError) as e:
            raise FormatError(f"bad convention table: {e}", p) from None
    return tuple(sorted(out, key=lambda t: t.priority))


class NameIndex:
    """The file's joints by normalised key: key -> [(rank, joint index)], best first."""

    def __init__(self, names):
        self.names = list(names)
        self.by_key = {}
        self.keys = [keys(n) for n in self.names]   # computed once, not once per table
        for i, n in enumerate(self.names):
            for rank, k in enumerate(self.keys[i]):
                self.by_key.setdefault(k, []).append((rank, i))
        for v in self.by_key.values():
            v.sort()

    def find(self, wanted, used) -> int | None:
        for k in wanted:
            for _, i in self.by_key.get(k, ()):
                if i not in used:
                    return i
        return None


def match(table: Table, index: NameIndex) -> tuple:
    """(role -> joint index, joint index -> known category, number of joints explained)."""
    found, used = {}, set()
    for role in ROLES:
        wanted = table.roles.get(role)
        if not wanted:
            continue
        i = index.find(wanted, used)
        if i is not None:
            found[role] = i
            used.add(i)
    known = {}
    for i, n in enumerate(index.names):
        if i in used:
            continue
        cat = next((table.known[k] for k in index.keys[i] if k in table.known), None)
        if cat is not None:
            known[i] = cat
    return found, known, len(used) + len(known)


def by_names(names, tables=None):
    """The best-matching convention's :class:`Mapping`, or None when none names every
    joint of :data:`REQUIRED`; and the list of (title, score, missing) tried."""
    index = NameIndex(names)
    best, tried = None, []
    for t in tables or load_tables():
        if t.name == "project":
            continue
        found, known, score = match(t, index)
        missing = [r for r in REQUIRED_BY_NAME if r not in found]
        tried.append((t.title, score, missing))
        if missing:
            continue
        rank = (score, len(found), -t.priority)
        if best is None or rank > best[0]:
            best = (rank, t, found, known)
    if best is None:
        return None, tried
    _, t, found, known = best
    m = Mapping(t.name, t.title, {r: index.names[i] for r, i in found.items()},
                how={r: "names" for r in found},
                known={index.names[i]: c for i, c in known.items()})
    return m, tried
