"""The import model: any BVH hierarchy as it is, a mapping onto our joints, axes and units.

:func:`import_skeleton` reads nothing new from the file: it takes the raw
:class:`core.formats.bvh.reader.Bvh` (every joint, its own offsets and channels), finds the
mapping (:func:`detect_mapping`: our own layout, else the name tables, else the
tree's structure, then an optional mapping file on top), the axes and the unit,
and keeps the rest pose in our axes and metres.  Joints the mapping does not
name stay in the tree: their rotations compose into the world rotation of the
next mapped joint below them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..formats.bvh import reader as B
from ..errors import FormatError
from ..model.skeleton import JOINT_INDEX, JOINT_NAMES, PARENT
from .axes import Axes, detect_axes, resolve_units
from .conventions import REQUIRED, ROLES, Mapping, by_names
from .rest_motion import (hips_rotation_problem, pelvis_from_geometry, rest_from_motion,
                          zero_pose_problem)
from .nohand import forearm_ends, is_added_wrist, note as no_hand_note, with_wrists
from .structure import Tree, by_structure, fingers_below, chest_pivot, upper_chest

MAPPING_FORMAT = "signretarget-mapping"


@dataclass
class ImportSkeleton:
    """A BVH skeleton ready for import (see module docstring).

    Attributes
    ----------
    bvh : the raw file
    mapping : the :class:`~core.skeletons.conventions.Mapping` used
    idx : role -> joint index in ``bvh.joints``
    axes : file -> our axes
    unit, scale, units_source, units_reason : as :func:`core.formats.bvh.reader.resolve_units`
    rest : (J, 3) rest joint positions, metres, our axes
    rest_source : which pose is the rest and why (the zero pose, or a frame of the motion
        when the zero pose is not a rest pose: :mod:`.rest_motion`); ``bvh`` is then the
        file re-based on that frame
    """

    bvh: B.Bvh
    mapping: Mapping
    idx: dict
    axes: Axes
    unit: str
    scale: float
    units_source: str
    units_reason: str
    rest: np.ndarray
    rest_source: str = "the zero pose (every channel 0)"

    @property
    def kind(self) -> str:
        return self.mapping.kind

    def to_ours(self, v) -> np.ndarray:
        """File vectors (..., 3) in file units -> our axes in metres."""
        return np.asarray(v, float) @ self.axes.C.T * self.scale

    def tip(self, b: int):
        """Rest vector (m, our axes) from joint ``b`` to its End Site, else to its first child."""
        j = self.bvh.joints[b]
        if j.end_site is not None:
            return self.to_ours(j.end_site)
        kids = self.bvh.children(b)
        return self.rest[kids[0]] - self.rest[b] if kids else None

    def world(self) -> B.BvhPose:
        """World FK of every frame in our axes and metres (rotations conjugated, so the
        rest pose stays the identity)."""
        w = self.bvh.world(self.scale)
        C = self.axes.C
        return B.BvhPose(C @ w.rotations @ C.T, w.positions @ C.T,
                         w.end_positions @ C.T, w.end_joint)


def _is_project(bvh: B.Bvh) -> bool:
    """Exactly our 40-joint tree with our rest pose (arm segments straight down)."""
    if set(bvh.names) != set(JOINT_NAMES) or len(bvh.names) != len(JOINT_NAMES):
        return False
    for j in bvh.joints:
        want = PARENT[JOINT_INDEX[j.name]]
        got = bvh.joints[j.parent].name if j.parent >= 0 else None
        if (JOINT_NAMES[want] if want >= 0 else None) != got:
            return False
    for s in "lr":
        for seg in ("elbow", "wrist"):
            o = bvh.joints[bvh.index(f"{s}_{seg}")].offset
            if abs(o[0]) + abs(o[2]) > 1e-6 * max(abs(o[1]), 1e-12) or o[1] >= 0:
                return False
    return True


def claims_project(bvh: B.Bvh) -> bool:
    """Our own header, or exactly our tree and rest pose."""
    return ((bvh.header or {}).get("format") == "signretarget-bvh"
            or ("HumanoidRoot" in bvh.names and _is_project(bvh)))


def detect_mapping(bvh: B.Bvh, override: dict | None = None) -> Mapping:
    """The mapping of a third-party skeleton: name tables, else structure; fingers a
    name table missed are looked for in the tree; ``override`` (role -> joint name or
    None) replaces any part."""
    m, tried = by_names(bvh.names)
    if m is None:
        m = by_structure(bvh)
        if tried:
            best = max(tried, key=lambda t: t[1])
            m.notes.insert(0, f"no name table applies (closest: {best[0]}, lacking "
                              f"{', '.join(best[2])}); mapped from the tree")
    if "vl1" not in m.joints:       # a table that does not name the chest: from the tree
        chest = chest_pivot(bvh, m.joints)
        if chest is None:
            up = upper_chest(bvh, m.joints)
            chest = bvh.names[up] if up is not None else None
        if chest is not None and chest not in m.joints.values():
            m.joints["vl1"] = chest
            m.how["vl1"] = "structure (the spine joint nearest our chest pivot, 64 % up to the shoulders)"
    tree = Tree(bvh)
    where = {n: i for i, n in enumerate(bvh.names)}
    for s in "lr":
        w = m.joints.get(f"{s}_wrist")
        if w is None or m.has_fingers(s):
            continue
        f = fingers_below(tree, where[w], s)
        if f and not any(k in m.joints for k in f):
            m.joints.update({r: bvh.names[i] for r, i in f.items()})
            m.how.update({r: "structure" for r in f})
        elif not any(k.startswith(f"{s}_") and k[2:-1] in
                     ("thumb", "index", "middle", "ring", "pinky") for k in m.joints):
            m.notes.append(f"no chain with five branches below the "
                           f"{'left' if s == 'l' else 'right'} arm: fingers are left at rest")
    if override:
        apply_override(bvh, m, override)
    return m


def apply_override(bvh: B.Bvh, m: Mapping, override: dict, source: str = "mapping file") -> None:
    """Put a mapping file's pairs (role -> joint name, or None: unmapped) over ``m``.  When
    the file gives every required role, the mapping is the file's: kind ``mapping file``,
    and the notes of the automatic mapping it replaced are dropped (what is still
    missing is noted again)."""
    for role, name in override.items():
        if name is None:
            m.joints.pop(role, None)
            m.how.pop(role, None)
        else:
            for r in [r for r, n in m.joints.items() if n == name and r != role]:
                if override.get(r) != name:      # a joint holds one role
                    m.joints.pop(r)
                    m.how.pop(r, None)
            m.joints[role] = name
            m.how[role] = "mapping file"
    given = {r for r, n in override.items() if n is not None}
    if all(r in given for r in REQUIRED):
        m.kind, m.title = "mapping file", f"from the {source} (every required joint given)"
        m.how = {r: "mapping file" if r in given else h for r, h in m.how.items()}
        m.notes = [f"no fingers mapped on the {'left' if s == 'l' else 'right'} arm: "
                   "fingers are left at rest" for s in "lr"
                   if not any(r.startswith(f"{s}_") and r[2:-1] in
                              ("thumb", "index", "middle", "ring", "pinky") for r in m.joints)]
    else:
        m.notes.append(f"{source} applied to {len(override)} joints "
                       f"({len(given)} mapped, {len(override) - len(given)} set to null)")


def read_mapping_file(path, names) -> dict:
    """Role -> BVH joint name (or None) from a mapping file; one-line errors."""
    from .. import io
    # types, format and version (schema core/io/schemas/mapping.schema.json; issue 27.1)
    d = io.load_json(path, "mapping file", schema="mapping")
    have = set(names)
    out = {}
    for role, name in d["joints"].items():
        if role not in ROLES:
            raise FormatError(f"unknown joint {role!r} in the mapping file (ours are "
                              "HumanoidRoot, vl1, vc7, skullbase, l_shoulder ... r_pinky3, "
                              "head_top, jaw, l_eye, r_eye)", path)
        if name is not None and name not in have:
            raise FormatError(f"the mapping file maps {role!r} to {name!r}, "
                              "which is not a joint of the BVH file", path)
        out[role] = name
    return out


def side_mapping(path):
    """``NAME.mapping.json`` next to ``NAME.bvh`` if it exists, else None."""
    if not path:
        return None
    p = Path(path)
    side = p.with_name(p.stem + ".mapping.json")
    return side if side.is_file() else None


def identity_mapping() -> dict:
    """The mapping file of our own layout (every joint onto itself)."""
    return {"format": MAPPING_FORMAT, "version": 1, "convention": "project",
            "joints": {r: r for r in JOINT_NAMES}}


def _require(bvh: B.Bvh, m: Mapping) -> None:
    missing = m.missing()
    if missing:
        why = "; ".join(m.notes) if m.notes else ""
        raise MappingError(f"cannot map this skeleton onto ours: no joint for "
                           f"{', '.join(missing)}" + (f" ({why})" if why else "")
                           + "; give a mapping file (signretarget info FILE --write-mapping M.json "
                           "writes one with every joint found and null for these: fill them in, "
                           "then --mapping M.json)", bvh.path, bvh.joints[0].line or None,
                           mapping=m)


class MappingError(FormatError):
    """The skeleton lacks a required role; ``mapping`` is what was found (for a template)."""

    def __init__(self, message, path=None, line=None, mapping=None):
        super().__init__(message, path, line)
        self.mapping = mapping


def mapping_template(bvh: B.Bvh, units=None, mapping=None) -> dict:
    """The mapping file ``info --write-mapping`` writes: every role with the joint found,
    ``null`` where none was (``missing`` lists the required ones to fill in)."""
    try:
        sk = import_skeleton(bvh, units, mapping)
        m = sk.mapping
    except MappingError as e:
        m = e.mapping
    d = m.to_dict()
    miss = m.missing()
    if miss:
        d["missing"] = miss
        d["about"] = ("fill in the joints listed in 'missing' (a joint name of the BVH file "
                      "for each), then pass this file with --mapping")
    return d


def _add_wrists(bvh: B.Bvh, m: Mapping) -> B.Bvh:
    """``bvh`` with a wrist joint at the End Site of each mapped forearm that ends its arm
    (no hand joint, :mod:`.nohand`), mapped as the wrist; ``m`` updated (its note says
    so).  ``bvh`` as it is when no arm ends at the forearm."""
    ends = forearm_ends(bvh, m.joints)
    if not ends or any(r not in m.joints for r in REQUIRED if not r.endswith("_wrist")):
        return bvh      # no body to add them to (mocapnet/axis.bvh: an axis gizmo, no head)
    bvh, added = with_wrists(bvh, ends)
    for s, nm in added.items():
        m.joints[f"{s}_wrist"] = nm
        m.how[f"{s}_wrist"] = "structure (the forearm's End Site: no hand joint)"
    m.notes = [n for n in m.notes if "whose End Site is as long as a forearm" not in n]
    m.notes.append(no_hand_note(added))
    return bvh


def import_skeleton(bvh: B.Bvh, units: str | None = None, mapping=None) -> ImportSkeleton:
    """The :class:`ImportSkeleton` of a third-party (non-project) BVH.

    ``mapping``: a mapping file path, or a dict role -> joint name (None: unmapped);
    default: the side file ``NAME.mapping.json`` next to ``NAME.bvh`` when there is one
    (:func:`side_mapping`), so a rig's mapping applies wherever the rig is used.
    """
    side = side_mapping(bvh.path) if mapping is None else None
    if side is not None:
        mapping = side
    override = mapping
    m = detect_mapping(bvh)
    bvh = _add_wrists(bvh, m)        # arms that end at the forearm (.nohand)
    if mapping is not None and not isinstance(mapping, dict):
        override = read_mapping_file(mapping, bvh.names)
    if override:
        apply_override(bvh, m, override, "mapping file" if isinstance(mapping, dict)
                       else f"mapping file {Path(mapping).name}")
        bvh = _add_wrists(bvh, m)    # a forearm the mapping file gives as the elbow
        where = {n: i for i, n in enumerate(bvh.names)}
        added = [s for s in "lr" if m.joints.get(f"{s}_wrist") in where
                 and is_added_wrist(bvh, where[m.joints[f"{s}_wrist"]])]
        if added and no_hand_note(added) not in m.notes:
            m.notes.append(no_hand_note(added))
    if side is not None:
        m.notes.append(f"mapping file {side.name} next to the BVH applied")
    _require(bvh, m)
    where = {n: i for i, n in enumerate(bvh.names)}
    idx = {r: where[n] for r, n in m.joints.items()}
    rest_source = "the zero pose (every channel 0)"
    why_not = zero_pose_problem(bvh, idx)
    if why_not is not None:
        if bvh.n_frames:
            bvh, t0, _ = rest_from_motion(bvh, idx)
            rest_source = (f"frame {t0} of the motion (upright, elbows bent, turned to face a file "
                           f"axis): the zero pose is not a rest pose ({why_not})")
        else:
            rest_source = f"the zero pose, though it is not a rest pose ({why_not}; no motion to take one from)"
        m.notes.append(f"rest pose taken from {rest_source}")
    pelvis = hips_rotation_problem(bvh, idx)
    if pelvis is not None:
        bvh = pelvis_from_geometry(bvh, idx, pelvis[1])
        m.notes.append(pelvis[0])
    raw = bvh.rest_positions()
    up = raw[idx["skullbase"]] - raw[idx["HumanoidRoot"]]
    left = raw[idx["l_shoulder"]] - raw[idx["r_shoulder"]]
    axes = detect_axes(up, left)
    rest_f = raw @ axes.C.T
    _, ends = bvh.rest_end_sites()
    unit, scale, src, why = resolve_units(bvh, units, rest_f, ends @ axes.C.T, idx["HumanoidRoot"])
    return ImportSkeleton(bvh, m, idx, axes, unit, scale, src, why, rest_f * scale, rest_source)


def mapping_report(sk: ImportSkeleton) -> dict:
    """What ``info`` says: every mapped pair, what was left unmapped and why."""
    m, bvh = sk.mapping, sk.bvh
    used = set(sk.idx.values())
    mapped = {r: {"joint": n, "found_by": m.how.get(r, "names")} for r, n in m.joints.items()}
    ours = {}
    for r in JOINT_NAMES:
        if r not in m.joints:
            ours[r] = ("no DOF: stays at rest" if r == "vc7" else
                       "the file has no such joint: stays at rest")
    theirs = {}
    below, above = _mapped_around(bvh, sk.idx)
    for i, n in enumerate(bvh.names):
        if i in used:
            continue
        theirs[n] = _why_unused(sk, n, below[i], above[i])
    return {"convention": m.kind, "title": m.title, "mapped": mapped,
            "ours_unmapped": ours, "theirs_unused": theirs, "notes": list(m.notes)}


def _mapped_around(bvh, idx: dict) -> tuple:
    """For every joint: (our name of the nearest mapped joint below it -- fewest steps
    down, then first in the file, as a breadth-first search finds it -- or None) and
    (whether a joint above it is mapped).  Linear in the number of joints (issue 25.3:
    a search per joint made a 5,000-deep chain take minutes)."""
    mapped_of = {v: k for k, v in idx.items()}
    n = len(bvh.joints)
    parent = [j.parent for j in bvh.joints]
    kids = [[] for _ in range(n)]
    for i, p in enumerate(parent):
        if 0 <= p < n:
            kids[p].append(i)
    order, todo = [], [i for i in range(n) if not (0 <= parent[i] < n)]
    while todo:   # parents before children, whatever the listing
        i = todo.pop()
        order.append(i)
        todo.extend(kids[i])
    best = [None] * n   # (steps, index) of the nearest mapped descendant
    for i in reversed(order):
        for c in kids[i]:
            cand = (1, c) if c in mapped_of else (
                None if best[c] is None else (best[c][0] + 1, best[c][1]))
            if cand is not None and (best[i] is None or cand < best[i]):
                best[i] = cand
    above = [False] * n
    for i in order:
        p = parent[i]
        if 0 <= p < n:
            above[i] = p in mapped_of or above[p]
    below = [None if b is None else mapped_of[b[1]] for b in best]
    return below, above


def _why_unused(sk: ImportSkeleton, name: str, below, above: bool) -> str:
    what = sk.mapping.known.get(name)
    lead = f"{what}: " if what else ""
    if below is not None and above:
        return f"{lead}between mapped joints, its rotation composes into the next one, {below}"
    return f"{lead}not used (no mapped joint below it)"


__all__ = ["ImportSkeleton", "import_skeleton", "detect_mapping", "read_mapping_file",
           "apply_override", "mapping_template", "MappingError",
           "mapping_report", "claims_project", "REQUIRED"]
