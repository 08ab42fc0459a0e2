"""Pose editing: picking on the body, rotating one joint, dragging a hand point by IK.

Everything a viewport does in pose mode, without the viewport: the window only
turns clicks into points of the character's world frame (metres,
``core.model.kinematics.forward`` coordinates) and calls these functions.

* :func:`nearest_bone` / :func:`pick_on_body` -- which joint a point on the body
  belongs to, and the point's offset in that joint's frame;
* :func:`key_pose`, :func:`set_dof` / :func:`nudge_dof` -- key DOF at one frame
  (clamped to the limits), optionally faded into the frames around it;
* :func:`drag_point` -- move a sensitive point of a hand to a target with the
  analytic arm IK (:func:`core.retarget.armik.reach`), keyed at one frame;
* :func:`pick_point` -- fix a sensitive point where the body was clicked.

Each returns a command for ``document.stack.push``; give the steps of one drag
or one series of nudges the same ``merge_id`` and they become one undo step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.character import POINT_INDEX, hand_points_mask
from ..model.kinematics import forward
from ..model.skeleton import DIGITS, DOFS, JOINT_DOFS, JOINT_INDEX, JOINT_NAMES, PARENT, arm_dofs
from .commands import EditError, SetKeys, SetPoint
from .names import dof_name, point_name as human_point

#: the point an IK drag of the wrist moves (on the wrist joint, 15 mm palm-ward on Joe)
WRIST_POINT = "palmar_wrist_pt"


@dataclass
class BodyPick:
    """Where a point on the body belongs.

    Attributes
    ----------
    joint : str
        The joint whose bone (or body part) the point is on.
    editable : str or None
        The joint that rotates that part: ``joint`` itself, or its nearest
        ancestor with DOF (the neck moves with the chest); ``None`` for the
        fixed pelvis.
    offset : ndarray (3,)
        The point in ``joint``'s frame, metres.
    distance : float
        Distance from the point to the joint's bone, metres.
    """

    joint: str
    editable: str | None
    offset: np.ndarray
    distance: float


def editable_joint(joint: str) -> str | None:
    """``joint`` if it has DOF, else its nearest ancestor that has (``None``: none has)."""
    j = JOINT_INDEX[joint]
    while j >= 0 and not JOINT_DOFS[JOINT_NAMES[j]]:
        j = int(PARENT[j])
    return None if j < 0 else JOINT_NAMES[j]


#: the bones of the joints without a child: the fingertips and the top of the head
_TIPS = {"skullbase": "skull_vertex_pt"} | {f"{s}_{d}3": f"{s}_carpal_distal_phalanx_{k}_tip"
                                            for s in ("l", "r") for k, d in enumerate(DIGITS, 1)}


def _bone_ends(character, pose) -> tuple:
    """Bone segments of one posed frame: joint index (K,), start (K, 3), end (K, 3).

    A joint's bones go from it to each child; a fingertip joint's to the
    digit's tip point, the head's to the top of the head.
    """
    P, pts = pose.positions[0], pose.points[0]
    bones = [(int(p), P[p], P[c]) for c, p in enumerate(PARENT) if p >= 0]
    bones += [(JOINT_INDEX[j], P[JOINT_INDEX[j]], pts[POINT_INDEX[t]]) for j, t in _TIPS.items()]
    owner, a, b = zip(*bones)
    return np.array(owner), np.array(a), np.array(b)


def _segment_distance(x, a, b) -> np.ndarray:
    ab = b - a
    t = np.clip(np.einsum("kj,kj->k", x - a, ab) / np.maximum(np.einsum("kj,kj->k", ab, ab), 1e-18), 0, 1)
    return np.linalg.norm(a + t[:, None] * ab - x, axis=1)


def _check_point(point) -> np.ndarray:
    x = np.asarray(point, dtype=np.float64)
    if x.shape != (3,) or not np.all(np.isfinite(x)):
        raise EditError("a point on the body must be three finite numbers (metres)")
    return x


def nearest_bone(character, q, point) -> BodyPick:
    """The bone of pose ``q`` (70 DOF, radians) nearest ``point`` (world, metres)."""
    x = _check_point(point)
    pose = forward(character, np.asarray(q, dtype=np.float64)[None])
    owner, a, b = _bone_ends(character, pose)
    d = _segment_distance(x, a, b)
    k = int(np.argmin(d))
    return _pick(pose, JOINT_NAMES[owner[k]], x, float(d[k]))


def pick_on_body(character, q, point, part: str | None = None) -> BodyPick:
    """Where ``point`` (world, metres) on the body of pose ``q`` belongs.

    ``part`` is the joint of the body part that was hit when the caller knows it
    (a picked mesh cell); otherwise the nearest bone decides.
    """
    if part is None:
        return nearest_bone(character, q, point)
    if part not in JOINT_INDEX:
        raise EditError(f"unknown joint {part!r}")
    x = _check_point(point)
    pose = forward(character, np.asarray(q, dtype=np.float64)[None])
    owner, a, b = _bone_ends(character, pose)
    mine = owner == JOINT_INDEX[part]
    d = float(_segment_distance(x, a[mine], b[mine]).min()) if mine.any() else \
        float(np.linalg.norm(x - pose.positions[0, JOINT_INDEX[part]]))
    return _pick(pose, part, x, d)


def _pick(pose, joint, x, distance) -> BodyPick:
    j = JOINT_INDEX[joint]
    R, p = pose.rotations[0, j], pose.positions[0, j]
    return BodyPick(joint, editable_joint(joint), R.T @ (x - p), distance)


# ---- keying at one frame ----------------------------------------------------------
def _frame(doc, frame) -> int:
    f = int(frame)
    if not 0 <= f < doc.clip.n_frames:
        raise EditError(f"frame {frame} is not inside 0..{doc.clip.n_frames - 1}")
    return f


def blend_weights(n_frames: int, frame: int, radius: int) -> tuple:
    """Frames ``frame - radius .. frame + radius`` inside the clip and their weights: a
    raised cosine, 1 at ``frame``, fading to 0 one frame beyond the radius."""
    r = max(int(radius), 0)
    k = np.arange(max(0, frame - r), min(n_frames - 1, frame + r) + 1)
    return k, 0.5 * (1.0 + np.cos(np.pi * (k - frame) / (r + 1)))


def key_pose(doc, frame: int, cols, row, radius: int = 0, base=None, merge_id=None) -> SetKeys:
    """Key DOF ``cols`` at ``frame`` to ``row`` (radians, clamped to the limits).

    With ``radius`` > 0 the change also reaches the ``radius`` frames on either
    side, fading out (:func:`blend_weights`), so the edit blends into the motion
    instead of making a one-frame spike.  The change is measured from ``base``
    (the (n_frames, n_dof) DOF before the interaction began; default: the
    document's now), so the steps of one drag do not pile up on the neighbours.
    """
    f = _frame(doc, frame)
    c = np.atleast_1d(np.asarray(cols, dtype=np.int64))
    base = doc.clip.dof if base is None else np.asarray(base, dtype=np.float64)
    if base.shape != doc.clip.dof.shape:
        raise EditError(f"the base motion must have shape {doc.clip.dof.shape}")
    frames, w = blend_weights(doc.clip.n_frames, f, radius)
    delta = doc.clamp(np.asarray(row, dtype=np.float64).reshape(1, -1), c) - base[f, c]
    values = base[np.ix_(frames, c)] + w[:, None] * delta
    return SetKeys(doc, frames, c, values, merge_id=merge_id)


def _dof_col(col) -> int:
    c = int(col)
    if not 0 <= c < len(DOFS):
        raise EditError(f"no DOF number {col!r}")
    return c


def set_dof(doc, frame: int, col: int, value: float, merge_id=None, radius: int = 0,
            base=None) -> SetKeys:
    """Key DOF ``col`` at ``frame`` to ``value`` (radians, clamped to the limits); see
    :func:`key_pose` for ``radius`` and ``base``."""
    c = _dof_col(col)
    if not np.isfinite(value):
        raise EditError(f"a joint angle must be a finite number, got {value!r}")
    cmd = key_pose(doc, frame, [c], [float(value)], radius, base, merge_id)
    cmd.text = f"Set {dof_name(c)}"
    return cmd


def nudge_dof(doc, frame: int, col: int, delta: float, merge_id=None, radius: int = 0) -> SetKeys:
    """Key DOF ``col`` at ``frame`` to its value plus ``delta`` (radians, clamped); the
    neighbours within ``radius`` move by the faded delta."""
    f = _frame(doc, frame)
    return set_dof(doc, f, col, doc.clip.dof[f, _dof_col(col)] + float(delta), merge_id, radius)


# ---- IK drag -----------------------------------------------------------------------
def hand_point(side: str, name: str) -> str:
    """The full name of a hand point: ``"palm_centre_pt"`` or ``"r_palm_centre_pt"`` on
    side ``"r"``; ``"wrist"`` means :data:`WRIST_POINT`."""
    if side not in ("l", "r"):
        raise EditError(f"a side is 'l' or 'r', got {side!r}")
    base = WRIST_POINT if name == "wrist" else name
    full = base if base.startswith(side + "_") else f"{side}_{base}"
    if full not in POINT_INDEX:
        raise EditError(f"unknown sensitive point {name!r}")
    return full


def drag_point(doc, frame: int, side: str, point_name: str, target_xyz, merge_id=None,
               radius: int = 0, base=None) -> SetKeys:
    """Move hand point ``point_name`` of arm ``side`` toward ``target_xyz`` at ``frame``.

    The shoulder, elbow and wrist DOF of that arm are solved by the analytic arm
    IK (:func:`core.retarget.armik.reach`: within the joint limits, keeping the
    hand's orientation as far as they allow); the hand DOF and the other arm
    are kept.  Returns the command (not yet done) keying the seven arm DOF at
    ``frame`` (faded over ``radius`` frames either side, from ``base``: see
    :func:`key_pose`); its ``reached`` is False when the target is out of reach
    (the closest pose found is keyed) and ``error`` is the distance left, metres.
    """
    from ..retarget.armik import ARM_DOF_NAMES, reach
    f = _frame(doc, frame)
    name = hand_point(side, point_name)
    target = _check_point(target_xyz)
    if not hand_points_mask(doc.character, side)[POINT_INDEX[name]]:
        raise EditError(f"{name!r} is not on the {side} hand of {doc.character.name}")
    q, ok = reach(doc.character, doc.clip.dof[f], side, name, target)
    cols = [i for i in arm_dofs(side) if DOFS[i].name[2:] in ARM_DOF_NAMES]
    cmd = key_pose(doc, f, cols, q[cols], radius, base, merge_id)
    cmd.text = f"Drag {human_point(name)}"
    q[cols] = cmd.new[list(cmd.f).index(f)]
    got = forward(doc.character, q[None]).points[0, POINT_INDEX[name]]
    cmd.error = float(np.linalg.norm(got - target))
    cmd.reached = bool(ok and cmd.error <= 1e-3)
    return cmd


# ---- sensitive points ---------------------------------------------------------------
def pick_point(doc, frame: int, name: str, point, part: str | None = None, merge_id=None) -> SetPoint:
    """Fix sensitive point ``name`` where ``point`` (world, metres) lies on the body at
    ``frame``: its joint becomes the picked part's (or the nearest bone's) and its
    offset the point in that joint's frame."""
    f = _frame(doc, frame)
    hit = pick_on_body(doc.character, doc.clip.dof[f], point, part)
    cmd = SetPoint(doc, name, hit.joint, hit.offset, merge_id=merge_id)
    cmd.text = f"Pick {human_point(name)} on the body"
    return cmd
