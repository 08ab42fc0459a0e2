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
with none cannot hold the translation, and the notes say so.  The root is
written in the rig's own convention (:func:`root_convention`), so the result
stands on the ground at the rig's own hips height in Blender and bvhio.
"""

from __future__ import annotations

import numpy as np

from ..errors import FormatError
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


#: a pose "stands" when its lowest point is within this fraction of the stature of the
#: ground and the hips are at least :data:`HIPS_ABOVE_FEET` of the stature above it
GROUND_TOLERANCE = 0.1
HIPS_ABOVE_FEET = 0.3


def _body(bvh, hips) -> list:
    """The hips and the joints below them: the body that stands on the floor (a ground
    bone or reference joint above the hips is no foot)."""
    out = []
    for i in range(len(bvh.joints)):
        k = i
        while k >= 0 and k != hips:
            k = bvh.joints[k].parent
        if k == hips:
            out.append(i)
    return out


def _lowest_and_hips(w, C, scale, hips, body):
    """(lowest point height over ``body`` and its End Sites, hips height), metres, our
    axes, of frame 0 of a world pose."""
    up = C[1] * scale                      # height of a file point p = (C p)[1] * scale
    ends = [e for e, j in enumerate(w.end_joint) if j in body]
    pts = np.concatenate([w.positions[0, body], w.end_positions[0, ends]])
    return float((pts @ up).min()), float(w.positions[0, hips] @ up)


def root_convention(bvh, sk) -> dict:
    """How the rig keeps its root position, and the hips height its result is written at.

    Returns a dict: ``convention`` (``"absolute"``: the channels hold the hips position,
    read as Blender and bvhio do, replacing the OFFSET -- e.g. Axis Neuron ``0 93 0`` in
    OFFSET and channels, Unity with OFFSET 0 and 1.04 m in the channel; ``"ground bone"``:
    the same, on a joint above the hips; ``"displacement"``: the OFFSET holds the height
    and the channels a displacement from it -- only when the rig's frame 0 stands that way
    and not the other; ``"none"``: nothing above the hips has position channels),
    ``mover`` (the joint index carrying the translation, or None), ``hips_height_m``
    (the height the result's hips start at: the rig's rest pose with its lowest point on
    the ground -- the legs are written at rest, so the feet stand on the floor -- or,
    for a rig without legs at rest, its frame 0 where that stands), ``from`` (which),
    ``rest_hips_m`` and ``frame0_hips_m`` (the frame-0 hips height where frame 0 stands
    in the convention found, else None), ``hips`` (the hips' joint index).
    """
    hips = sk.idx["HumanoidRoot"]
    mover = _translation_joint(bvh, hips)
    C, scale = sk.axes.C, sk.scale
    rest_y = sk.rest[:, 1]
    body = _body(bvh, hips)            # the lowest point is the body's, not a ground bone's
    tips = [float(sk.rest[b, 1] + sk.tip(b)[1]) for b in body
            if bvh.joints[b].end_site is not None]
    low_rest = min([float(rest_y[body].min())] + tips)
    stature = max(float(rest_y.max()) - low_rest, 1e-9)
    rest_h = float(rest_y[hips] - low_rest)
    legs = rest_h >= HIPS_ABOVE_FEET * stature       # the rest pose stands on its legs
    out = {"convention": "none", "mover": mover, "hips": hips, "hips_height_m": rest_h,
           "from": "the rig's rest pose, feet on the ground", "rest_hips_m": rest_h,
           "frame0_hips_m": None}
    if not legs:    # nothing to stand on (an avatar without legs): the rest as the file places it
        out.update(hips_height_m=float(rest_y[hips]), rest_hips_m=float(rest_y[hips]),
                   **{"from": "the rig's rest pose as placed in the file (no legs to stand on)"})
    if mover is None:
        return out
    out["hips"] = hips
    out["convention"] = "absolute" if mover == hips else "ground bone"
    if bvh.n_frames == 0:
        return out

    def stands(w):
        low, hy = _lowest_and_hips(w, C, scale, hips, body)
        return abs(low) <= GROUND_TOLERANCE * stature and hy - low >= HIPS_ABOVE_FEET * stature, hy

    one = B.Bvh(bvh.joints, bvh.frames[:1], bvh.frame_time)
    ok, hy = stands(one.world())
    if not ok:
        ok2, hy2 = stands(one.world(add=(mover,)))
        if ok2:
            ok, hy = True, hy2
            out["convention"] = "displacement"
    if ok:
        out["frame0_hips_m"] = hy
        if not legs:     # no legs at rest to stand on: the rig's own frame 0
            out.update(hips_height_m=hy, **{"from": "the rig's frame 0"})
    return out


_root_convention = root_convention     # bvh_on_rig's parameter of that name shadows it

#: ``--root-convention`` choices: ``auto`` the rig's own (:func:`root_convention`), else
#: the convention the root is written in whatever the rig's take uses
ROOT_CONVENTIONS = ("auto", "absolute", "displacement", "ground")


def choose_convention(bvh, conv, choice="auto", path=None) -> dict:
    """``conv`` (:func:`root_convention`) with the convention ``choice`` written in:
    ``auto`` the rig's own; ``absolute`` the hips' absolute position in the channels,
    replacing the OFFSET (Blender, bvhio and MotionBuilder show it standing; on a rig
    whose translation rides on a ground bone that is the ground bone's channels);
    ``displacement`` a displacement from the mover's OFFSET (a reader that adds the two);
    ``ground`` the ground bone's channels (a rig with one).  A
    :class:`~core.errors.FormatError` naming ``path`` (the rig) where it cannot hold it."""
    if choice in (None, "auto"):
        return conv
    if choice not in ROOT_CONVENTIONS:
        raise FormatError(f"root convention must be one of {', '.join(ROOT_CONVENTIONS)}, "
                          f"got {choice!r}", path)
    mover = conv["mover"]
    if mover is None:
        raise FormatError(f"--root-convention {choice}: the rig has no position channels on "
                          "the hips or above them, so it holds no root position", path)
    hips = conv["hips"]
    if choice == "ground" and mover == hips:
        raise FormatError("--root-convention ground: the rig has no ground bone (no joint "
                          f"above the hips {bvh.names[hips]!r} has position channels)", path)
    out = dict(conv)
    out["convention"] = {"displacement": "displacement", "ground": "ground bone",
                         "absolute": "absolute" if mover == hips else "ground bone"}[choice]
    out["chosen"] = choice
    return out


def offset_height_m(bvh, sk, conv) -> float:
    """The height of the mover's OFFSET, metres on the rig's up axis: how much lower than
    a reader that adds OFFSET and channels, Blender and bvhio show a displacement rig."""
    if conv["mover"] is None:
        return 0.0
    return float(sk.axes.C[1] @ bvh.joints[conv["mover"]].offset * sk.scale)


def displacement_warning(bvh, sk, conv) -> str | None:
    """The one-line warning for a rig that keeps its height in OFFSET, else None."""
    if conv["convention"] != "displacement" or conv.get("chosen"):
        return None
    return (f"this rig keeps its height in OFFSET, Blender and bvhio show its own take "
            f"{offset_height_m(bvh, sk, conv):.2f} m low; --root-convention absolute writes "
            f"it so it stands there")


def rig_displacement_warning(path, units=None, mapping=None) -> str | None:
    """:func:`displacement_warning` of the rig BVH file ``path`` (read here)."""
    bvh = B.read_bvh(path)
    sk = import_skeleton(bvh, units, mapping)
    return displacement_warning(bvh, sk, root_convention(bvh, sk))


def bvh_on_rig(clip, character, rig, units=None, mapping=None,
               root_convention="auto") -> tuple:
    """(:class:`~core.formats.bvh.reader.Bvh` of ``clip`` on the rig's own skeleton, notes).

    Parameters
    ----------
    clip : the motion (radians; ``clip.root`` optional)
    character : the character the clip is on, built from the rig
    rig : path of the rig's BVH file, or its :class:`~core.formats.bvh.reader.Bvh`
    units, mapping : as for import (the rig's unit, a mapping file or dict)

    The root is written in the rig's own convention (:func:`root_convention`): the hips
    start at the rig's own height, on the ground, and move by the clip's root
    translation; position channels of other joints hold their OFFSETs (the rig's bone
    lengths, as Blender and bvhio read them).  ``root_convention`` (``auto``, ``absolute``,
    ``displacement``, ``ground``) overrides the rig's own (:func:`choose_convention`).
    """
    out, notes, _ = bvh_on_rig_ex(clip, character, rig, units, mapping, root_convention)
    return out, notes


def bvh_on_rig_ex(clip, character, rig, units=None, mapping=None,
                  root_convention="auto") -> tuple:
    """:func:`bvh_on_rig` and the :func:`root_convention` it wrote the root in
    (``root_convention``: one of :data:`ROOT_CONVENTIONS`, see :func:`choose_convention`)."""
    bvh = rig if isinstance(rig, B.Bvh) else B.read_bvh(rig)
    sk = import_skeleton(bvh, units, mapping)
    notes = []
    Wours = _world_rotations(clip, character, sk)
    C, n = sk.axes.C, clip.n_frames
    _, t = root_transform(clip.root, n)
    hips = sk.idx["HumanoidRoot"]
    conv = choose_convention(bvh, _root_convention(bvh, sk), root_convention,
                             None if isinstance(rig, B.Bvh) else rig)
    mover = conv["mover"]
    if mover is None and np.abs(t).max() > 1e-9:
        notes.append(f"neither the rig's hips {bvh.names[hips]!r} nor a joint above them have "
                     f"position channels: the root translation (up to "
                     f"{np.linalg.norm(t, axis=1).max():.3f} m) is not written")
    Q = getattr(sk.bvh, "rest_rotations", None)    # rest taken from the motion (rest_motion)
    # the rest the mapping's alignments were taken in: the zero pose, or the motion's
    # frame (re-based offsets, file axes; bones as that frame's channels have them)
    raw = sk.bvh.rest_positions()
    base = np.array([j.offset for j in bvh.joints], float) if Q is None \
        else bvh.local_translations()[sk.bvh.rest_frame]
    # the hips' world position, file units: the rest's, at the convention's height, moved
    start = sk.to_ours(raw[hips])
    start[1] = conv["hips_height_m"]
    hips_world = (start + t) @ C / sk.scale          # (n, 3) file units
    W = [None] * len(bvh.joints)
    Wr = [None] * len(bvh.joints)                   # relative to that rest
    P = [None] * len(bvh.joints)
    cols = []
    for i, j in enumerate(bvh.joints):
        Wp = W[j.parent] if j.parent >= 0 else np.broadcast_to(np.eye(3), (n, 3, 3))
        Wrp = Wr[j.parent] if j.parent >= 0 else np.broadcast_to(np.eye(3), (n, 3, 3))
        Pp = P[j.parent] if j.parent >= 0 else np.zeros((n, 3))
        Wr[i] = C.T @ Wours[i] @ C if Wours[i] is not None else Wrp
        W[i] = Wr[i] if Q is None else Wr[i] @ Q[i]
        L = np.swapaxes(Wp, 1, 2) @ W[i]
        loc = np.broadcast_to(base[i], (n, 3)).copy()      # local translation
        if i == mover:      # joints between the mover and the hips keep their rest
            world = hips_world + (raw[i] - raw[hips])
            loc = np.einsum("nba,nb->na", Wp, world - Pp)
        block = None
        if any(c in B.POSITION_CHANNELS for c in j.channels):
            block = loc - j.offset if (i == mover and conv["convention"] == "displacement") \
                else loc
            for c, ax in B.POSITION_CHANNELS.items():   # components without a channel
                if c not in j.channels:                 # keep the OFFSET's
                    loc[:, ax] = j.offset[ax]
        P[i] = Pp + np.einsum("nab,nb->na", Wp, loc) if j.parent >= 0 else loc
        rvals = _rotation_channels(j, L, notes)
        cols.append(_order_columns(j, block, rvals))
    out = B.Bvh(joints=[B.BvhJoint(j.name, j.parent, j.offset.copy(), j.channels,
                                   None if j.end_site is None else j.end_site.copy())
                        for j in bvh.joints],
                frames=np.concatenate(cols, axis=1) if cols else np.zeros((n, 0)),
                frame_time=1.0 / clip.fps)
    return out, notes, conv


def _translation_joint(bvh, hips):
    """The joint whose position channels carry the root translation: the hips, else the
    nearest joint above them with position channels (a ground bone), else None."""
    i = hips
    while i >= 0:
        if any(c in B.POSITION_CHANNELS for c in bvh.joints[i].channels):
            return i
        i = bvh.joints[i].parent
    return None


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


def write_on_rig(path, clip, character, rig, units=None, mapping=None,
                 root_convention="auto") -> list:
    """Write ``clip`` on the rig's skeleton to ``path`` (atomically); returns the notes.
    ``root_convention``: as for :func:`bvh_on_rig`."""
    out, notes = bvh_on_rig(clip, character, rig, units, mapping, root_convention)
    B.write_bvh(path, out)
    return notes
