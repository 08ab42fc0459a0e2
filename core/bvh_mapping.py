"""Joint-name mappings from third-party BVH skeletons to the project skeleton.

A mapping names, for each project joint (see :mod:`core.skeleton`), the BVH
joint whose *world rotation* drives it, plus a few landmarks used to measure
the skeleton (chest pivot, top of the head).  Names are compared after
dropping a namespace prefix up to the last ``:`` (``mixamorig:Hips`` ->
``Hips``) and ignoring case.  Project joints without a source (the fingers of
a MocapBank skeleton, ``vc7``) keep zero DOF.  Tables: ``docs/bvh.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

from .skeleton import DIGITS, JOINT_NAMES

SIDE_WORDS = {"l": "Left", "r": "Right"}


@dataclass(frozen=True)
class Mapping:
    """A joint-name mapping.

    Attributes
    ----------
    kind : ``"project"``, ``"mixamo"`` or ``"mocapbank"``
    joints : project joint -> BVH joint (bare name, without namespace)
    chest_pivot : BVH joint whose rest position becomes ``vl1``'s (the spine's
        rotation is spread over several BVH joints; we pivot it at the middle)
    head_top : BVH joint at the top of the head, or None (then the head
        joint's End Site is used)
    """

    kind: str
    joints: dict
    chest_pivot: str
    head_top: str | None = None

    @property
    def has_fingers(self) -> bool:
        return "l_index1" in self.joints


def _mixamo() -> Mapping:
    j = {"HumanoidRoot": "Hips", "vl1": "Spine2", "vc7": "Neck", "skullbase": "Head"}
    for s, w in SIDE_WORDS.items():
        j[f"{s}_shoulder"] = f"{w}Arm"
        j[f"{s}_elbow"] = f"{w}ForeArm"
        j[f"{s}_wrist"] = f"{w}Hand"
        for d in DIGITS:
            for k in (1, 2, 3):
                j[f"{s}_{d}{k}"] = f"{w}Hand{d.capitalize()}{k}"
    return Mapping("mixamo", j, chest_pivot="Spine1", head_top="HeadTop_End")


def _mocapbank() -> Mapping:
    j = {"HumanoidRoot": "Hips", "vl1": "Chest2", "vc7": "Neck", "skullbase": "Head"}
    for s, w in SIDE_WORDS.items():
        j[f"{s}_shoulder"] = f"{w}Shoulder"
        j[f"{s}_elbow"] = f"{w}Elbow"
        j[f"{s}_wrist"] = f"{w}Wrist"
    return Mapping("mocapbank", j, chest_pivot="Chest2")


def _project() -> Mapping:
    return Mapping("project", {n: n for n in JOINT_NAMES}, chest_pivot="vl1")


MAPPINGS = {"project": _project(), "mixamo": _mixamo(), "mocapbank": _mocapbank()}

#: joints a skeleton must have for a mapping to apply (fingers are optional)
REQUIRED = ("HumanoidRoot", "vl1", "skullbase", "l_shoulder", "l_elbow", "l_wrist",
            "r_shoulder", "r_elbow", "r_wrist")


def bare(name: str) -> str:
    """Joint name without namespace prefix, lower case: ``mixamorig:Hips`` -> ``hips``."""
    return name.rsplit(":", 1)[-1].strip().lower()


def skeleton_kind(names) -> str:
    """``project``, ``mixamo``, ``mocapbank`` or ``unknown`` for a list of BVH joint names."""
    have = {bare(n) for n in names}
    if "humanoidroot" in have:
        return "project"
    for kind in ("mixamo", "mocapbank"):
        m = MAPPINGS[kind]
        if all(m.joints[j].lower() in have for j in REQUIRED) and m.chest_pivot.lower() in have:
            return kind
    return "unknown"


def resolve(mapping: Mapping, names) -> dict:
    """Project joint -> index into ``names`` for the mapped joints present in the file."""
    where = {bare(n): i for i, n in enumerate(names)}
    return {ours: where[theirs.lower()] for ours, theirs in mapping.joints.items()
            if theirs.lower() in where}


def find(names, joint: str) -> int | None:
    """Index of a BVH joint by bare name, or None."""
    for i, n in enumerate(names):
        if bare(n) == joint.lower():
            return i
    return None
