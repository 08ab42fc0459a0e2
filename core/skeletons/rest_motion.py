"""The rest pose from the motion, when a file's zero pose is not a rest pose.

Some files (LaFAN1, the Bandai-Namco motion datasets) lay every bone along +X
when all channels are zero: taken as the rest, that pose gives "up = +X" and a
figure lying on its side.  :func:`zero_pose_problem` says whether the zero pose
is such a pose, from the mapped joints:

* **collinear**: the shoulder line runs along the hips-to-head direction
  (|cos| above :data:`COLLINEAR_COS`);
* **legs beside the head**: the mapped legs' lowest points lie on the head's
  side of the hips;
* **the motion disagrees**: over the clip the hips-to-head direction lies more
  than :data:`MOTION_DEG` away from the zero pose's (the body never stands the
  way the zero pose says it does).

:func:`rest_from_motion` then takes a **characterisation frame** of the motion:
among the frames standing nearly as upright as the most upright one (hips-to-head
within 15 deg; the clip's up is the median hips-to-head direction snapped to a
file axis), the one whose elbows are bent most (up to 25 deg: a bent rest elbow
tells the upper arm's twist), turned about that up so that the body faces the
nearest file axis.  Its world joint rotations
``Q_j`` become the rest: the returned skeleton has offsets and End Sites
``Q_parent t_j`` (the bones as they are in that frame) and world rotations
``W_j Q_jᵀ`` on every frame, world positions unchanged, so everything
downstream (axes, unit, rest-pose alignment, character, solve) reads it like any
other file, and the root motion keeps the real up and heading.

:func:`hips_rotation_problem` and :func:`pelvis_from_geometry`: when every child of the
hips sits on them (zero offset: CMU's ``LHipJoint``, ``RHipJoint``, ``LowerBack``) the
hips' own rotation places nothing and can be anything (a network's output from video
turns it 90 deg and those children back); the pelvis rotation is then fitted to the hip
joints and the lowest spine joint, when the hips' own lies more than
:data:`PELVIS_DEG` from that fit.
"""

from __future__ import annotations

import copy
from dataclasses import replace

import numpy as np

COLLINEAR_COS = 0.7
MOTION_DEG = 45.0
AXES = np.eye(3)


def _unit(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n < 1e-12, 1.0, n)


def _legs(bvh, idx) -> list:
    """Leaves below the hips that are not under the chest branch (the feet's ends)."""
    hips, chest = idx["HumanoidRoot"], idx.get("vl1", idx["skullbase"])
    upper = set()
    todo = [chest]
    while todo:
        j = todo.pop()
        upper.add(j)
        todo += bvh.children(j)
    out, todo = [], list(bvh.children(hips))
    while todo:
        j = todo.pop()
        if j in upper:
            continue
        kids = bvh.children(j)
        if not kids:
            out.append(j)
        todo += kids
    anc_chest = set()
    j = chest
    while j >= 0:
        anc_chest.add(j)
        j = bvh.joints[j].parent
    return [j for j in out if j not in anc_chest]


def zero_pose_problem(bvh, idx: dict) -> str | None:
    """Why the zero pose is not a rest pose (one line), or None when it is one."""
    P = bvh.rest_positions()
    hips, head = P[idx["HumanoidRoot"]], P[idx["skullbase"]]
    up = head - hips
    if np.linalg.norm(up) < 1e-9:
        return "the head sits on the hips"
    up = up / np.linalg.norm(up)
    left = P[idx["l_shoulder"]] - P[idx["r_shoulder"]]
    if np.linalg.norm(left) > 1e-9 and abs(left @ up) / np.linalg.norm(left) > COLLINEAR_COS:
        return ("collinear bones: the shoulder line runs along the hips-to-head direction "
                f"({np.degrees(np.arccos(min(1.0, abs(left @ up) / np.linalg.norm(left)))):.0f} "
                "deg from it)")
    feet = _legs(bvh, idx)
    if feet:
        low = min(float((P[f] - hips) @ up) for f in feet)
        reach = max(float(np.linalg.norm(P[f] - hips)) for f in feet)
        if reach > 0.2 * np.linalg.norm(head - hips) and low > -0.2 * reach:
            return "the legs do not hang below the hips"
    if bvh.n_frames:
        W = bvh.world()
        v = _unit(W.positions[:, idx["skullbase"]] - W.positions[:, idx["HumanoidRoot"]])
        m = _unit(np.median(v, axis=0))
        a = float(np.degrees(np.arccos(np.clip(m @ up, -1.0, 1.0))))
        if a > MOTION_DEG:
            return (f"head not above the hips: over the motion the hips-to-head direction "
                    f"lies {a:.0f} deg from the zero pose's")
    return None


def _axis(v):
    k = int(np.argmax(np.abs(v)))
    out = np.zeros(3)
    out[k] = np.sign(v[k]) or 1.0
    return out


def _about(axis, angle):
    from ..model.transforms import matrix_from_axis_angle
    return matrix_from_axis_angle(np.asarray(axis, float), float(angle))


#: frames whose hips-to-head lies within this of the most upright one are candidates
UPRIGHT_DEG = 15.0
#: a rest elbow bent this much tells the twist; more is not preferred (the most upright wins)
ELBOW_DEG = 25.0


def _characterisation_frame(X, cos_up, idx) -> int:
    """Of the frames standing within :data:`UPRIGHT_DEG` of the most upright one, the one
    whose less bent elbow is bent most (up to :data:`ELBOW_DEG`, then the most upright): a bent rest elbow tells the upper arm's twist
    (:mod:`.align`), a straight one does not."""
    best = float(np.degrees(np.arccos(np.clip(cos_up.max(), -1.0, 1.0))))
    ang = np.degrees(np.arccos(np.clip(cos_up, -1.0, 1.0)))
    ok = np.flatnonzero(ang <= best + UPRIGHT_DEG)
    bends = []
    for s in "lr":
        a = _unit(X[ok, idx[f"{s}_elbow"]] - X[ok, idx[f"{s}_shoulder"]])
        b = _unit(X[ok, idx[f"{s}_wrist"]] - X[ok, idx[f"{s}_elbow"]])
        bends.append(np.degrees(np.arccos(np.clip(np.sum(a * b, axis=1), -1.0, 1.0))))
    bend = np.minimum(*bends)
    return int(ok[int(np.argmax(np.minimum(bend, ELBOW_DEG) - 0.01 * ang[ok]))])


def rest_from_motion(bvh, idx: dict) -> tuple:
    """(the skeleton re-based on a characterisation frame of its motion, that frame,
    the file's up axis found from the motion); see the module docstring."""
    W = bvh.world()
    X, R = W.positions, W.rotations
    v = _unit(X[:, idx["skullbase"]] - X[:, idx["HumanoidRoot"]])
    up = _axis(np.median(v, axis=0))
    t0 = _characterisation_frame(X, v @ up, idx)
    left = X[t0, idx["l_shoulder"]] - X[t0, idx["r_shoulder"]]
    left = left - (left @ up) * up
    fwd = np.cross(left, up)
    if np.linalg.norm(fwd) < 1e-9:
        fwd = np.cross(AXES[(int(np.argmax(np.abs(up))) + 1) % 3], up)
    fwd = fwd / np.linalg.norm(fwd)
    cand = [s * a for a in AXES for s in (1.0, -1.0) if abs(a @ up) < 0.5]
    target = max(cand, key=lambda a: a @ fwd)
    ang = np.arctan2(np.cross(fwd, target) @ up, fwd @ target)
    H = _about(up, ang)                      # turns the frame-t0 body to face ``target``
    Q = H @ R[t0]                            # (J, 3, 3): the rest's world rotations
    joints = []
    for i, j in enumerate(bvh.joints):
        if j.parent < 0:
            off = np.array(j.offset, float)
        else:
            off = H @ (X[t0, i] - X[t0, j.parent])
        end = None if j.end_site is None else Q[i] @ np.asarray(j.end_site, float)
        joints.append(replace(j, offset=off, end_site=end))
    out = copy.copy(bvh)
    out.joints = joints
    orig_world = bvh.world
    QT = np.swapaxes(Q, -1, -2)

    def world(scale: float = 1.0):
        w = orig_world(scale)
        return type(w)(w.rotations @ QT, w.positions, w.end_positions, w.end_joint)

    out.world = world
    out.rest_frame = t0
    out.rest_rotations = Q          # file-axes world rotations of the re-based rest
    return out, t0, up


# ---- the hips' rotation when the hips place nothing themselves ---------------------------
#: the hips' own rotation is the pelvis's unless it lies more than this from the rotation
#: of the pelvis's geometry (median over the frames)
PELVIS_DEG = 30.0


def _pelvis_points(bvh, hips: int, P) -> list:
    """The first joints below the hips at a distance from them (the legs' hip joints and
    the spine), walking through zero-length joints (CMU's ``LHipJoint``, ``LowerBack``)."""
    size = float(np.ptp(P, axis=0).max()) or 1.0
    out, todo = [], list(bvh.children(hips))
    while todo:
        c = todo.pop(0)
        if np.linalg.norm(P[c] - P[hips]) < 1e-3 * size:
            todo += bvh.children(c)
        else:
            out.append(c)
    return out


def _fit_rotations(A, B):
    """(N, 3, 3) rotations best turning the rest vectors ``A`` (K, 3) onto each frame's
    ``B`` (N, K, 3) (Kabsch, proper rotations)."""
    M = np.einsum("npi,pj->nij", B, A)
    U, _, Vt = np.linalg.svd(M)
    D = np.ones((len(M), 3))
    D[:, 2] = np.sign(np.linalg.det(U @ Vt))
    return (U * D[:, None, :]) @ Vt


def hips_rotation_problem(bvh, idx: dict):
    """(why the hips' own rotation is not the pelvis's, the pelvis rotations (N, 3, 3) in
    the file's axes), or None when it is.

    Only when the hips place nothing themselves -- every child of theirs sits on them (zero
    offset), so their rotation moves no point of the body except through joints that
    rotate again -- can that rotation be anything: a network's output from video
    (deep_motion_editing's ``demo_video_1_raw``) turns CMU's ``Hips`` 90 deg and its
    zero-length ``LHipJoint``, ``RHipJoint`` and ``LowerBack`` back.  The pelvis then is the
    rotation that best carries the rest's hip joints and lowest spine joint onto each
    frame's (:func:`_pelvis_points`), taken when the hips' own lies more than
    :data:`PELVIS_DEG` from it (the zero-length joints of ordinary CMU files turn a few
    degrees: those files keep their hips' rotation exactly)."""
    hips = idx["HumanoidRoot"]
    if not bvh.n_frames:
        return None
    P = bvh.rest_positions()
    kids = bvh.children(hips)
    size = float(np.ptp(P, axis=0).max()) or 1.0
    if not kids or any(np.linalg.norm(P[c] - P[hips]) >= 1e-3 * size for c in kids):
        return None
    pts = _pelvis_points(bvh, hips, P)
    A = P[pts] - P[hips]
    if len(pts) < 2 or np.linalg.matrix_rank(A, tol=1e-6 * size) < 2:
        return None
    W = bvh.world()
    R = _fit_rotations(A, W.positions[:, pts] - W.positions[:, hips][:, None])
    rel = np.swapaxes(W.rotations[:, hips], 1, 2) @ R
    ang = np.degrees(np.arccos(np.clip((np.trace(rel, axis1=1, axis2=2) - 1) / 2, -1, 1)))
    med = float(np.median(ang))
    if med <= PELVIS_DEG:
        return None
    names = ", ".join(bvh.names[i] for i in pts)
    return (f"the hips' own rotation lies {med:.0f} deg (median over the frames) from the "
            f"pelvis's ({names}, reached through zero-length joints): the pelvis rotation "
            "is taken from them"), R


def pelvis_from_geometry(bvh, idx: dict, R) -> object:
    """The skeleton whose hips' world rotation on every frame is ``R`` (file axes, from
    :func:`hips_rotation_problem`); every other joint's rotation, and every position, as
    the file has them."""
    out = copy.copy(bvh)
    hips = idx["HumanoidRoot"]
    orig_world = bvh.world

    def world(scale: float = 1.0, **kw):
        w = orig_world(scale, **kw)
        rot = w.rotations.copy()
        rot[:, hips] = R
        return type(w)(rot, w.positions, w.end_positions, w.end_joint)

    out.world = world
    out.pelvis_rotations = R
    return out
