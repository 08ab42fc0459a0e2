"""Writing a clip on the user's own rig: its joint names, tree, rest offsets, channel orders,
unit, axes and rest pose.

The rig is read as an :class:`~core.skeletons.model.ImportSkeleton` (the same
mapping and alignments as for import), and the clip is played on the character
built from the rig (:func:`core.formats.bvh.convert.character_from_bvh`, the one a
retarget onto ``--target RIG.bvh`` solves on).  Each mapped rig joint gets the
world rotation of its project joint times the inverse of the rest alignment
(``W_b = G_j A_j^T``, the inverse of the import's ``G_j = W_b A_j``); every
other joint keeps its rest (local identity), so clavicles, twist bones,
metacarpals, legs and extra spine joints stay as the rig has them.  Local
rotations are written in each joint's own channel order.  Root motion goes
into the hips' position channels (scaled to the rig's unit) and the hips'
rotation (when the hips have no position channels, the nearest joint above
them that has some, such as a ground bone, carries the translation); a rig
with none cannot hold the translation, and the notes say so.
"""

from __future__ import annotations

import numpy as np

from ..formats.bvh import reader as B
from ..model.kinematics import forward
from ..model.skeleton import JOINT_INDEX
from ..model.transforms import euler_from_matrix
from .align import alignments
from .model import import_skeleton
from ..model.root import root_transform


def _world_rotations(clip, character, sk):
    """Per rig joint: world rotation (N, 3, 3) in our axes, or None (keeps its rest)."""
    A = alignments(character, sk)
    pose = forward(character, clip.dof, joints_only=True)
    R, _ = root_transform(clip.root, clip.n_frames)
    G = R[:, None] @ pose.rotations
    by_joint = {b: j for j, b in sk.idx.items() if j in JOINT_INDEX}
    out = []
    for b in range(len(sk.bvh.joints)):
        j = by_joint.get(b)
        out.append(None if j is None else G[:, JOINT_INDEX[j]] @ A.get(j, np.eye(3)).T)
    return out


def _rotation_channels(joint, L, notes):
    """Values (N, k) of ``joint``'s rotation channels reproducing local rotations L."""
    rot = [c[0] for c in joint.channels if c in B.ROTATION_CHANNELS]
    if len(rot) == 3:
        return np.degrees(euler_from_matrix(L, "".join(rot)))
    angle = np.degrees(np.arccos(np.clip((np.trace(L, axis1=1, axis2=2) - 1) / 2, -1, 1)))
    if angle.max() > 1e-6:
        notes.append(f"joint {joint.name!r} has {len(rot)} rotation channels: up to "
                     f"{angle.max():.1f} deg of its rotation is not written")
    if not rot:
        return np.zeros((L.shape[0], 0))
    e = euler_from_matrix(L, "".join(rot + [a for a in "XYZ" if a not in rot]))
    return np.degrees(e[:, :len(rot)])


def bvh_on_rig(clip, character, rig, units=None, mapping=None) -> tuple:
    """(:class:`~core.formats.bvh.reader.Bvh` of ``clip`` on the rig's own skeleton, notes).

    Parameters
    ----------
    clip : the motion (radians; ``clip.root`` optional)
    character : the character the clip is on, built from the rig
    rig : path of the rig's BVH file, or its :class:`~core.formats.bvh.reader.Bvh`
    units, mapping : as for import (the rig's unit, a mapping file or dict)
    """
    bvh = rig if isinstance(rig, B.Bvh) else B.read_bvh(rig)
    sk = import_skeleton(bvh, units, mapping)
    notes = []
    Wours = _world_rotations(clip, character, sk)
    C, n = sk.axes.C, clip.n_frames
    _, t = root_transform(clip.root, n)
    hips = sk.idx["HumanoidRoot"]
    mover = _translation_joint(bvh, hips)
    if mover is None and np.abs(t).max() > 1e-9:
        notes.append(f"neither the rig's hips {bvh.names[hips]!r} nor a joint above them have "
                     f"position channels: the root translation (up to "
                     f"{np.linalg.norm(t, axis=1).max():.3f} m) is not written")
    raw = bvh.rest_positions()
    W = [None] * len(bvh.joints)
    P = [None] * len(bvh.joints)
    cols = []
    for i, j in enumerate(bvh.joints):
        Wp = W[j.parent] if j.parent >= 0 else np.broadcast_to(np.eye(3), (n, 3, 3))
        W[i] = C.T @ Wours[i] @ C if Wours[i] is not None else Wp
        L = np.swapaxes(Wp, 1, 2) @ W[i]
        block = []
        if any(c in B.POSITION_CHANNELS for c in j.channels):
            want = np.broadcast_to(j.offset, (n, 3)).copy()
            if i != mover and _holds_offset(bvh, i):
                want = want + j.offset     # the rig repeats its offsets in the channels
            if i == mover:                 # moves the hips by the root translation
                Pp = P[j.parent] if j.parent >= 0 else np.zeros((n, 3))
                world = raw[i] + (t @ C) / sk.scale
                want = np.einsum("nba,nb->na", Wp, world - Pp)
            block.append(want - j.offset)
        P[i] = ((P[j.parent] + np.einsum("nab,b->na", Wp, j.offset)) if j.parent >= 0
                else np.broadcast_to(j.offset, (n, 3)))
        if block:
            P[i] = P[i] + np.einsum("nab,nb->na", Wp, block[0])
        rvals = _rotation_channels(j, L, notes)
        cols.append(_order_columns(j, block[0] if block else None, rvals))
    out = B.Bvh(joints=[B.BvhJoint(j.name, j.parent, j.offset.copy(), j.channels,
                                   None if j.end_site is None else j.end_site.copy())
                        for j in bvh.joints],
                frames=np.concatenate(cols, axis=1) if cols else np.zeros((n, 0)),
                frame_time=1.0 / clip.fps)
    return out, notes


def _translation_joint(bvh, hips):
    """The joint whose position channels carry the root translation: the hips, else the
    nearest joint above them with position channels (a ground bone), else None."""
    i = hips
    while i >= 0:
        if any(c in B.POSITION_CHANNELS for c in bvh.joints[i].channels):
            return i
        i = bvh.joints[i].parent
    return None


def _holds_offset(bvh, i) -> bool:
    """Whether a non-root joint's position channels repeat its offset in the rig's own first
    frame (Axis Neuron style, for readers that replace the offset by the channels) rather
    than hold zero (readers that add them); the output follows the rig."""
    if bvh.n_frames == 0:
        return False
    v = np.array([bvh.channel(i, c)[0] for c in ("Xposition", "Yposition", "Zposition")])
    off = bvh.joints[i].offset
    return bool(np.linalg.norm(off) > 1e-9 and np.linalg.norm(v - off) < np.linalg.norm(v))


def _order_columns(joint, pos, rot) -> np.ndarray:
    """The joint's channel values in its own channel order."""
    rot_names = [c for c in joint.channels if c in B.ROTATION_CHANNELS]
    out = []
    for c in joint.channels:
        if c in B.POSITION_CHANNELS:
            out.append(pos[:, B.POSITION_CHANNELS[c]])
        else:
            out.append(rot[:, rot_names.index(c)])
    return np.stack(out, axis=1) if out else np.zeros((rot.shape[0], 0))


def write_on_rig(path, clip, character, rig, units=None, mapping=None) -> list:
    """Write ``clip`` on the rig's skeleton to ``path`` (atomically); returns the notes."""
    out, notes = bvh_on_rig(clip, character, rig, units, mapping)
    B.write_bvh(path, out)
    return notes
