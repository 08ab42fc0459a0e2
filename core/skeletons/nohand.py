"""Arms that end at the forearm: no wrist or hand joint (issue 22, Build 4).

Some rigs stop the arm at the forearm: its End Site marks the wrist (bvhTools'
``test3.bvh``, a Blender export: ``upper_arm.L`` -> ``forearm.L`` -> End Site as
long as a forearm).  Such a hand has no rotation of its own in the file.  The
import adds a wrist joint there, in memory only: a child of the forearm at its
End Site, without channels (so it turns with the forearm: our wrist DOF stay at
rest), named ``"<forearm> End Site"``; the mapping's wrist is that joint.  The
hand has no tips, so its fingers stay at rest with the template's hand, scaled by
the stature (as a hand without fingers, :func:`core.skeletons.character.third_party_character`).
The added joint comes last in the joint list, so every index of the file's own
joints is unchanged and a clip written on such a rig (:mod:`.rig`) writes the
file's own joints only.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..formats.bvh import reader as B

#: a leaf at the end of an arm whose End Site is at least this fraction of its own bone
#: (the upper arm) is a forearm, the chain has no hand joint
FOREARM_TIP = 0.85
#: ... or at least this fraction, when its own bone is also :data:`UPPER_OVER_BEFORE`
#: times the bone before it or longer.  A forearm is 0.146 statures, the upper arm 0.186
#: (Winter): a forearm's End Site is 0.79 of the bone before it, but so long is a hand's
#: End Site at the fingertip (Xsens: 0.108 / 0.146 = 0.74 of the forearm).  What tells
#: them apart is the bone before: an upper arm is longer than the bone before it (a
#: clavicle, the chest's offset), a forearm is shorter than its upper arm
FOREARM_TIP_LOW = 0.6
UPPER_OVER_BEFORE = 1.15
#: the name of the wrist joint added at a forearm's End Site
SUFFIX = " End Site"


def _bone_before(bvh: B.Bvh, i: int) -> float:
    """Length of the last non-zero bone above joint ``i``'s own (0 at the root)."""
    p = bvh.joints[i].parent
    while p >= 0:
        n = float(np.linalg.norm(bvh.joints[p].offset))
        if n > 1e-9:
            return n
        p = bvh.joints[p].parent
    return 0.0


def is_forearm_end(bvh: B.Bvh, i: int, kids=None) -> bool:
    """Joint ``i`` is a leaf whose End Site is as long as a forearm: at least
    :data:`FOREARM_TIP` of its own bone, or :data:`FOREARM_TIP_LOW` of it where that bone
    is an upper arm's (:data:`UPPER_OVER_BEFORE` times the bone before it)."""
    j = bvh.joints[i]
    has_kids = bool(kids[i]) if kids is not None else bool(bvh.children(i))
    if has_kids or j.end_site is None:
        return False
    bone = float(np.linalg.norm(j.offset))
    end = float(np.linalg.norm(j.end_site))
    if bone < 1e-9:
        return False
    return end >= FOREARM_TIP * bone or (
        end >= FOREARM_TIP_LOW * bone and bone >= UPPER_OVER_BEFORE * _bone_before(bvh, i))


def forearm_ends(bvh: B.Bvh, joints: dict) -> dict:
    """Side -> index of the mapped forearm (``{s}_elbow``) that ends the arm, for each
    side whose wrist is not mapped and whose elbow joint is a forearm end."""
    where = {n: i for i, n in enumerate(bvh.names)}
    out = {}
    for s in "lr":
        e = joints.get(f"{s}_elbow")
        if f"{s}_wrist" in joints or e not in where:
            continue
        if is_forearm_end(bvh, where[e]):
            out[s] = where[e]
    return out


def wrist_name(forearm: str, names) -> str:
    """The added wrist joint's name (unique among ``names``)."""
    n = forearm + SUFFIX
    while n in names:
        n += "_"
    return n


def with_wrists(bvh: B.Bvh, ends: dict) -> tuple:
    """(``bvh`` with a channel-less wrist joint at each forearm's End Site -- the
    forearm's End Site moved onto it -- side -> the added joint's name).  ``bvh`` itself
    is not changed."""
    joints = [replace(j, offset=j.offset.copy(),
                      end_site=None if j.end_site is None else j.end_site.copy())
              for j in bvh.joints]
    names, added = set(bvh.names), {}
    for s, i in sorted(ends.items(), key=lambda t: t[1]):
        f = joints[i]
        nm = wrist_name(f.name, names)
        names.add(nm)
        joints.append(B.BvhJoint(nm, i, f.end_site.copy(), (), None, f.line))
        joints[i] = replace(f, end_site=None)
        added[s] = nm
    return replace(bvh, joints=joints, notes=list(bvh.notes)), added


def is_added_wrist(bvh: B.Bvh, i: int) -> bool:
    """Joint ``i`` is a wrist :func:`with_wrists` added (no channels, no End Site, no
    children, named after its parent forearm)."""
    j = bvh.joints[i]
    return (not j.channels and j.end_site is None and j.parent >= 0
            and j.name.startswith(bvh.joints[j.parent].name + SUFFIX)
            and not bvh.children(i))


def note(sides) -> str:
    """``info``'s note for the arms without a hand joint."""
    sides = sorted(sides)
    if len(sides) == 2:
        return ("no hand joints: the hands follow the forearms, fingers at rest (the wrists "
                "sit at the forearms' End Sites)")
    w = "left" if sides[0] == "l" else "right"
    return (f"no {w} hand joint: the {w} hand follows the forearm, fingers at rest (the "
            "wrist sits at the forearm's End Site)")
