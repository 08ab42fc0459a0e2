"""The project skeleton: joint tree and degrees of freedom (DOF).

The skeleton is fixed for every character; characters differ in rest offsets,
joint limits, sensitive points and body shape (see :mod:`core.model.character`).

Joint names follow H-Anim 1.1: ``HumanoidRoot`` (pelvis, fixed), ``vl1``
(chest), ``vc7`` (neck base), ``skullbase`` (head) and for each side ``s`` in
``l``/``r``: ``s_shoulder``, ``s_elbow``, ``s_wrist`` and the 15 finger joints
``s_thumb1..3``, ``s_index1..3``, ``s_middle1..3``, ``s_ring1..3``,
``s_pinky1..3`` -- 18 joints per arm, as in the paper.

Rest pose: standing, arms hanging along the body, palms facing the thighs,
fingers extended and pointing down, thumbs forward.  Every joint frame is
aligned with the world frame in the rest pose (as in BVH), so a DOF is a
rotation about a fixed axis of the joint's own frame.

DOF per arm (32, the paper's count): shoulder 3, elbow 2 (flexion and forearm
pronation/supination), wrist 2, and five DOF on each of the five digits
(joint 1: flexion, abduction, axial roll; joint 2: flexion; joint 3: flexion),
25 in the hand.  Body DOF: chest 3, head 3 (copied, never solved).

Sign of every DOF (left side; the right side is the mirror image, so the same
angle means the same anatomical motion on both sides):

=====================  =========  ============================================
DOF                    axis (l)   positive angle means
=====================  =========  ============================================
shoulder_flexion       -X         arm raised forward
shoulder_abduction     +Z         arm raised sideways, away from the body
shoulder_rotation      -Y         internal (medial) rotation
elbow_flexion          -X         forearm bends forward/up
elbow_pronation        -Y         pronation (palm turns backward/down)
wrist_flexion          -Z         palm-ward flexion
wrist_deviation        -X         radial deviation (toward the thumb)
<digit>1_flexion       -Z         (thumb: +X) curl toward the palm
<digit>1_abduction     -X/+X      spread away from the middle finger
                                  (thumb: -Z, away from the palm)
<digit>1_roll          -Y         axial roll of the proximal phalanx
<digit>2/3_flexion     -Z         (thumb: +X) curl toward the palm
chest_* / head_*       X, Y, Z    flexion (forward), rotation (to the left),
                                  lateral bend (to the left)
=====================  =========  ============================================

Within one joint the DOF rotations are applied in the order listed
(intrinsic), e.g. ``R_shoulder = R(-X, flex) R(+Z, abd) R(-Y, rot)``.
Mirroring an axis to the right side maps ``(x, y, z) -> (x, -y, -z)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SIDES = ("l", "r")
DIGITS = ("thumb", "index", "middle", "ring", "pinky")
BODY_JOINTS = ("HumanoidRoot", "vl1", "vc7", "skullbase")


@dataclass(frozen=True)
class Dof:
    """One rotational degree of freedom."""

    name: str            # e.g. "l_shoulder_flexion"
    joint: str           # e.g. "l_shoulder"
    axis: tuple          # unit axis in the joint frame (sign included)
    default_limits: tuple  # (min, max) in degrees


def _mirror_axis(axis):
    x, y, z = axis
    return (x, -y if y else 0.0, -z if z else 0.0)


def _arm_dof_templates():
    """(joint suffix, dof suffix, left axis, limits in degrees)."""
    t = [
        ("shoulder", "flexion", (-1.0, 0.0, 0.0), (-60.0, 180.0)),
        ("shoulder", "abduction", (0.0, 0.0, 1.0), (-40.0, 90.0)),
        ("shoulder", "rotation", (0.0, -1.0, 0.0), (-90.0, 70.0)),
        ("elbow", "flexion", (-1.0, 0.0, 0.0), (0.0, 150.0)),
        ("elbow", "pronation", (0.0, -1.0, 0.0), (-80.0, 80.0)),
        ("wrist", "flexion", (0.0, 0.0, -1.0), (-70.0, 80.0)),
        ("wrist", "deviation", (-1.0, 0.0, 0.0), (-30.0, 20.0)),
    ]
    flex = (0.0, 0.0, -1.0)
    for digit in DIGITS:
        if digit == "thumb":
            t += [
                ("thumb1", "flexion", (1.0, 0.0, 0.0), (-20.0, 50.0)),
                ("thumb1", "abduction", (0.0, 0.0, -1.0), (0.0, 70.0)),
                ("thumb1", "roll", (0.0, -1.0, 0.0), (-10.0, 60.0)),
                ("thumb2", "flexion", (1.0, 0.0, 0.0), (-10.0, 50.0)),
                ("thumb3", "flexion", (1.0, 0.0, 0.0), (-20.0, 80.0)),
            ]
            continue
        # spread away from the middle finger; the middle finger spreads radially
        spread = (-1.0, 0.0, 0.0) if digit in ("index", "middle") else (1.0, 0.0, 0.0)
        abd = {"index": (-10.0, 20.0), "middle": (-15.0, 15.0),
               "ring": (-10.0, 20.0), "pinky": (-10.0, 30.0)}[digit]
        t += [
            (f"{digit}1", "flexion", flex, (-45.0, 90.0)),
            (f"{digit}1", "abduction", spread, abd),
            (f"{digit}1", "roll", (0.0, -1.0, 0.0), (-10.0, 10.0)),
            (f"{digit}2", "flexion", flex, (0.0, 110.0)),
            (f"{digit}3", "flexion", flex, (0.0, 90.0)),
        ]
    return t


def _build():
    joints = []  # (name, parent)
    joints += [("HumanoidRoot", None), ("vl1", "HumanoidRoot"), ("vc7", "vl1"),
               ("skullbase", "vc7")]
    dofs = [
        Dof("chest_flexion", "vl1", (1.0, 0.0, 0.0), (-20.0, 30.0)),
        Dof("chest_rotation", "vl1", (0.0, 1.0, 0.0), (-35.0, 35.0)),
        Dof("chest_bend", "vl1", (0.0, 0.0, -1.0), (-25.0, 25.0)),
        Dof("head_flexion", "skullbase", (1.0, 0.0, 0.0), (-50.0, 60.0)),
        Dof("head_rotation", "skullbase", (0.0, 1.0, 0.0), (-70.0, 70.0)),
        Dof("head_bend", "skullbase", (0.0, 0.0, -1.0), (-40.0, 40.0)),
    ]
    for side in SIDES:
        joints += [(f"{side}_shoulder", "vl1"), (f"{side}_elbow", f"{side}_shoulder"),
                   (f"{side}_wrist", f"{side}_elbow")]
        for digit in DIGITS:
            joints += [(f"{side}_{digit}1", f"{side}_wrist"),
                       (f"{side}_{digit}2", f"{side}_{digit}1"),
                       (f"{side}_{digit}3", f"{side}_{digit}2")]
        for joint, dof, axis, lim in _arm_dof_templates():
            ax = axis if side == "l" else _mirror_axis(axis)
            dofs.append(Dof(f"{side}_{joint}_{dof}", f"{side}_{joint}", ax, lim))
    return tuple(joints), tuple(dofs)


JOINTS, DOFS = _build()
JOINT_NAMES = tuple(j for j, _ in JOINTS)
JOINT_INDEX = {j: i for i, j in enumerate(JOINT_NAMES)}
PARENT = np.array([JOINT_INDEX[p] if p else -1 for _, p in JOINTS], dtype=np.int64)
DOF_NAMES = tuple(d.name for d in DOFS)
DOF_INDEX = {d: i for i, d in enumerate(DOF_NAMES)}
N_DOF = len(DOFS)
N_JOINTS = len(JOINTS)

#: DOF indices per joint, in application order
JOINT_DOFS = {j: [i for i, d in enumerate(DOFS) if d.joint == j] for j in JOINT_NAMES}


def arm_dofs(side: str) -> list[int]:
    """Indices of the 32 DOF of one arm, shoulder to pinky."""
    return [i for i, d in enumerate(DOFS) if d.name.startswith(side + "_")]


def hand_dofs(side: str) -> list[int]:
    """Indices of the 25 hand DOF of one side."""
    return [i for i in arm_dofs(side)
            if any(DOFS[i].joint == f"{side}_{dg}{k}" for dg in DIGITS for k in (1, 2, 3))]


def digit_dofs(side: str, digit: str) -> list[int]:
    """Indices of the 5 DOF of one digit."""
    return [i for i, d in enumerate(DOFS)
            if d.joint in (f"{side}_{digit}1", f"{side}_{digit}2", f"{side}_{digit}3")]


def dof(name: str) -> int:
    """Index of a DOF by name; raises KeyError with a helpful message."""
    try:
        return DOF_INDEX[name]
    except KeyError:
        raise KeyError(f"unknown DOF {name!r}") from None


assert sum(1 for j in JOINT_NAMES if j.startswith("l_")) == 18
assert len(arm_dofs("l")) == 32 and len(hand_dofs("l")) == 25
