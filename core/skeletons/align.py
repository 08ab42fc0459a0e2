"""Rest-pose alignment of an imported skeleton's bones onto ours (see ``docs/bvh.md``).

For each mapped joint a rotation ``A_j`` takes our rest bone direction onto the
file's (both in our axes): identity for the torso and head, the shortest arc
from the parent's aligned direction for arm and finger bones, and for the hand
its forearm's alignment turned by the hand's rest twist.  The import's target
world rotation of our joint is ``W_b A_j``; the rig writer inverts it.
"""

from __future__ import annotations

import numpy as np

from ..model.character import POINT_INDEX, Character
from ..model.skeleton import DIGITS, JOINT_INDEX, JOINT_NAMES, PARENT
from ..model.transforms import matrix_from_axis_angle, matrix_from_axis_index, normalize


def tip_point(joint: str):
    """Name of the sensitive point that becomes the End Site of a leaf joint."""
    if joint == "skullbase":
        return "skull_vertex_pt"
    if joint[-1] == "3" and joint[2:-1] in DIGITS:
        return f"{joint[0]}_carpal_distal_phalanx_{DIGITS.index(joint[2:-1]) + 1}_tip"
    return None


#: a file's tip nearer to the wrist than this fraction of our rest tip of that digit is a
#: stub, not a fingertip (see :func:`core.skeletons.character.place_tips`)
STUB = 0.75


def fingerless_tip(ch: Character, s, name: str) -> np.ndarray:
    """Our rest fingertip (from the wrist, our axes) that a fingerless hand's finger tip
    named ``name`` stands for: the index tip for a chain named index, else the middle tip."""
    k = 2 if "index" in name.lower() else 3
    cr = ch.rest_joint_positions()
    d3 = cr[JOINT_INDEX[f"{s}_{DIGITS[k - 1]}3"]]
    return d3 + ch.point_offset[POINT_INDEX[f"{s}_carpal_distal_phalanx_{k}_tip"]] - cr[JOINT_INDEX[f"{s}_wrist"]]


def hand_tips(sk, s) -> dict:
    """What a hand without mapped fingers has at its fingertips (rest, metres, our axes,
    from the wrist): ``{"finger": (vector, name), "thumb": (vector, name)}`` -- the End
    Sites and tip joints below the wrist (CMU's ``LeftHandIndex1``/``LThumb`` stubs, an
    Xsens wrist's own End Site, ``LeftHand_End``); the thumb's is the farthest under a
    joint named thumb, the finger's the farthest of the others.  Empty when none."""
    w = sk.idx.get(f"{s}_wrist")
    if w is None:
        return {}
    bvh = sk.bvh
    out = {}
    todo = [(w, False)]
    while todo:
        j, thumb = todo.pop()
        nm = bvh.names[j]
        thumb = thumb or "thumb" in nm.lower()
        kids = bvh.children(j)
        e = bvh.joints[j].end_site
        pts = []
        if e is not None:
            pts.append(sk.rest[j] + sk.to_ours(e))
        elif not kids and j != w:
            pts.append(sk.rest[j])
        for p in pts:
            v = p - sk.rest[w]
            key = "thumb" if thumb else "finger"
            if np.linalg.norm(v) > 1e-9 and (key not in out or np.linalg.norm(v) > np.linalg.norm(out[key][0])):
                out[key] = (v, nm)
        todo += [(k, thumb) for k in kids]
    return out


def min_rotation(u, d):
    """Rotations (..., 3, 3) taking unit vectors ``u`` onto unit vectors ``d`` by the shortest arc."""
    u, d = normalize(u), normalize(d)
    ax = np.cross(u, d)
    s = np.linalg.norm(ax, axis=-1)
    c = np.sum(u * d, axis=-1)
    # opposite vectors: any axis perpendicular to u
    perp = np.cross(u, np.where(np.abs(u[..., :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]))
    ax = np.where((s < 1e-12)[..., None], perp, ax)
    return matrix_from_axis_angle(normalize(ax), np.arctan2(s, c))


def _bone_children():
    """Project joint -> the joint that ends its bone (None: the joint's tip point)."""
    out = {}
    for s in "lr":
        out[f"{s}_shoulder"] = f"{s}_elbow"
        out[f"{s}_elbow"] = f"{s}_wrist"
        out[f"{s}_wrist"] = f"{s}_middle1"
        for d in DIGITS:
            out[f"{s}_{d}1"] = f"{s}_{d}2"
            out[f"{s}_{d}2"] = f"{s}_{d}3"
            out[f"{s}_{d}3"] = None
    return out


BONE_CHILD = _bone_children()


#: a rest hand twist within this of a quarter turn is taken as exactly that (palms down,
#: forward, in ... are conventions, not measurements)
TWIST_SNAP_DEG = 20.0


#: a rest elbow bent more than this (degrees) tells the upper arm's rest twist
BENT_ELBOW_DEG = 5.0


def arm_alignment(sk, s) -> tuple:
    """(upper arm, forearm) alignments of our straight-down arm onto the BVH's.

    The upper arm by the shortest arc, turned about itself so that a bent rest
    elbow bends the forearm forward, as ours flexes (when the rest elbow is bent
    more than BENT_ELBOW_DEG; a straight arm shows no twist); the forearm by the
    shortest arc from there.
    """
    pos, idx = sk.rest, sk.idx
    down = np.array([0.0, -1.0, 0.0])
    fore = pos[idx[f"{s}_wrist"]] - pos[idx[f"{s}_elbow"]]
    A = min_rotation(down, pos[idx[f"{s}_elbow"]] - pos[idx[f"{s}_shoulder"]])
    f = A.T @ normalize(fore)
    if np.degrees(np.arccos(np.clip(-f[1], -1.0, 1.0))) > BENT_ELBOW_DEG:
        A = A @ matrix_from_axis_index(1, float(np.arctan2(f[0], f[2])))
    return A, min_rotation(A @ down, fore) @ A


def forearm_alignment(sk, s) -> np.ndarray:
    """The forearm's alignment (see :func:`arm_alignment`)."""
    return arm_alignment(sk, s)[1]


def hand_twist(sk, s) -> float:
    """Rest twist (radians) of the BVH's hand about its forearm, from the across-palm axis
    (index to little-finger knuckle; 0: palms as ours would be after the arm's shortest
    arc, e.g. palms down in a T-pose), snapped to a quarter turn within TWIST_SNAP_DEG."""
    pos, idx = sk.rest, sk.idx
    a = forearm_alignment(sk, s).T @ (pos[idx[f"{s}_index1"]] - pos[idx[f"{s}_pinky1"]])
    th = float(np.arctan2(a[0], a[2]))
    q = np.radians(90.0) * round(th / np.radians(90.0))
    return q if abs(np.degrees(th - q)) <= TWIST_SNAP_DEG else th


def hand_alignment(ch: Character, sk, s) -> np.ndarray:
    """Rotation taking our rest hand frame onto the BVH's: the forearm's alignment, turned
    about the forearm by the hand's rest twist (the BVH's hand is taken as straight in
    line with its forearm at rest; any bend becomes part of the imported hand)."""
    return forearm_alignment(sk, s) @ matrix_from_axis_index(1, hand_twist(sk, s))


def alignments(ch: Character, sk) -> dict:
    """Per mapped joint: rotation taking our rest bone direction onto the BVH's.

    Torso and head: identity (both skeletons stand upright facing +Z).  Upper
    arm and forearm: :func:`arm_alignment`; the hand, when fingers exist,
    :func:`hand_alignment`; finger bones (and a fingerless hand): the shortest
    arc from the parent's aligned direction, so twist follows the parent.
    """
    pos, idx = sk.rest, sk.idx
    cr = ch.rest_joint_positions()
    A = {j: np.eye(3) for j in ("HumanoidRoot", "vl1", "vc7", "skullbase")}
    for name in JOINT_NAMES:
        if name in A or name not in idx:
            continue
        p = JOINT_NAMES[PARENT[JOINT_INDEX[name]]]
        Ap = A.get(p, np.eye(3))
        child = BONE_CHILD[name]
        if name.endswith(("_shoulder", "_elbow")):
            A[name] = arm_alignment(sk, name[0])[0 if name.endswith("_shoulder") else 1]
            continue
        if name.endswith("_wrist") and all(f"{name[0]}_{d}1" in idx for d in ("middle", "index", "pinky")):
            A[name] = hand_alignment(ch, sk, name[0])
            continue
        if name.endswith("_wrist") and child not in idx and "finger" in hand_tips(sk, name[0]):
            ours = cr[JOINT_INDEX[child]] - cr[JOINT_INDEX[name]]    # a hand without fingers:
            theirs, tname = hand_tips(sk, name[0])["finger"]         # towards its fingertip
            tip = fingerless_tip(ch, name[0], tname)
            if np.linalg.norm(theirs) >= STUB * np.linalg.norm(tip):
                ours = tip      # a fingertip (Xsens' wrist End Site): our fingertip points at it
        elif child is not None and child in idx:
            ours = cr[JOINT_INDEX[child]] - cr[JOINT_INDEX[name]]
            theirs = pos[idx[child]] - pos[idx[name]]
        else:
            pt = tip_point(name)
            ours = (ch.point_offset[POINT_INDEX[pt]] if pt
                    else cr[JOINT_INDEX[child]] - cr[JOINT_INDEX[name]])
            theirs = sk.tip(idx[name])
        if theirs is None or np.linalg.norm(theirs) < 1e-9:
            A[name] = Ap
            continue
        A[name] = min_rotation(Ap @ ours, theirs) @ Ap
    return A
