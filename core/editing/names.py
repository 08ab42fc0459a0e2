"""Human names of what a user reads: sensitive points, joints and DOF.

``point_name("r_carpal_distal_phalanx_2_tip")`` is "right index fingertip",
``joint_name("r_index2")`` "right index finger, middle joint", ``dof_name("r_elbow_flexion")``
"right elbow flexion".  Undo texts, the pin table and the cleanup summary use them; the
internal names stay in files, tooltips and the command line.
"""

from __future__ import annotations

from ..model.character import point_label
from ..model.skeleton import DOF_INDEX, DOFS

BODY = {"HumanoidRoot": "pelvis", "vl1": "chest", "vc7": "neck", "skullbase": "head"}
PHALANX = {"1": "base joint", "2": "middle joint", "3": "end joint"}


def point_name(name: str) -> str:
    """'right index fingertip' (a user point: 'user point NAME')."""
    label = point_label(name)
    return f"user point {name}" if label == name else label


def joint_name(joint: str) -> str:
    """'right elbow', 'left index finger, middle joint', 'chest'."""
    if joint in BODY:
        return BODY[joint]
    side, _, rest = joint.partition("_")
    side = {"l": "left", "r": "right"}.get(side)
    if side is None or not rest:
        return joint
    if rest[-1] in PHALANX:
        digit = rest[:-1]
        return f"{side} {digit}{'' if digit == 'thumb' else ' finger'}, {PHALANX[rest[-1]]}"
    return f"{side} {rest}"


def dof_name(dof) -> str:
    """'right elbow flexion', 'head rotation', 'right index finger middle joint flexion'
    for a DOF name or column."""
    d = DOFS[dof if isinstance(dof, int) else DOF_INDEX[dof]]
    if not d.name.startswith(d.joint + "_"):      # the body's: chest_flexion, head_rotation
        return d.name.replace("_", " ")
    what = d.name[len(d.joint) + 1:].replace("_", " ")
    return f"{joint_name(d.joint).replace(',', '')} {what}"
