"""Our 70 DOF from an imported skeleton's world motion: per-joint solve, parents first.

The chest by a rigid fit of shoulders and head, the arms by aiming the upper
arm and forearm at the file's elbow and wrist and reproducing the hand's
orientation, the head and finger base joints by exact Euler decomposition, the
finger hinges by the twist about their axis; every DOF clamped to the
character's limits (``docs/bvh.md``).
"""

from __future__ import annotations

import numpy as np

from ..model.character import Character
from ..model.skeleton import DOFS, JOINT_INDEX, JOINT_NAMES, N_DOF, PARENT
from ..model.transforms import (euler_from_matrix, matrix_from_axis_angle, matrix_from_axis_index,
                          normalize, quaternion_from_matrix)
from .align import BONE_CHILD, alignments, min_rotation

AXIS_NAMES = "XYZ"
#: a forearm behind the elbow's flexion plane and within this of the upper arm's line is
#: read as an elbow hyperextended, radians (:func:`solve_arm`)
HYPEREXTENSION = np.radians(30.0)

#: (dof index, principal axis 0/1/2, sign) per joint, in application order
JOINT_AXES = {j: [(i, int(np.argmax(np.abs(d.axis))), float(np.sign(d.axis[int(np.argmax(np.abs(d.axis)))])))
                  for i, d in enumerate(DOFS) if d.joint == j] for j in JOINT_NAMES}


def local_from_dof(joint: str, dof: np.ndarray) -> np.ndarray:
    """Local rotations (N, 3, 3) of ``joint`` from DOF values (N, 70), radians."""
    R = np.broadcast_to(np.eye(3), (dof.shape[0], 3, 3))
    for i, k, s in JOINT_AXES[joint]:
        R = R @ matrix_from_axis_index(k, s * dof[:, i])
    return R


def _into_limits(vals: np.ndarray, limits: np.ndarray) -> np.ndarray:
    """Each value or its 2 pi equivalent, whichever lies nearer to its limits (the same
    rotation; values inside their limits are kept as they are)."""
    def outside(v):
        return np.maximum(limits[:, 0] - v, 0.0) + np.maximum(v - limits[:, 1], 0.0)
    out = vals
    for k in (-1.0, 1.0):
        alt = vals + k * 2.0 * np.pi
        out = np.where(outside(alt) < outside(out) - 1e-12, alt, out)
    return out


def _clamped_error(L, joint, vals, limits, bone) -> np.ndarray:
    """(N,) how far the DOF ``vals``, clamped to ``limits``, leave the rotations L: the
    angle of the residual rotation, plus twice the angle the bone (``bone``: the joint's
    child offset direction, None: none) turns between them -- the bone's direction
    matters most, it carries every joint below."""
    dof = np.zeros((L.shape[0], N_DOF))
    for c, (i, _, _) in enumerate(JOINT_AXES[joint]):
        dof[:, i] = np.clip(vals[:, c], limits[c, 0], limits[c, 1])
    R = local_from_dof(joint, dof)
    err = rotation_angle(np.swapaxes(R, 1, 2) @ L)
    if bone is not None:
        cos = np.clip(np.sum((R @ bone) * (L @ bone), axis=1), -1.0, 1.0)
        err = err + 2.0 * np.arccos(cos)
    return err


def decompose(L: np.ndarray, joint: str, limits: np.ndarray | None = None, bone=None) -> tuple:
    """Best DOF values (radians, per DOF of ``joint``) for local rotations L (N, 3, 3).

    Three DOF: exact intrinsic Euler decomposition in our axis order.  With ``limits``
    ((n, 2) radians, the joint's DOF in order), of the two Euler solutions ``(a, b, c)``
    and ``(a + pi, pi - b, c + pi)`` of the same rotation (each angle or its 2 pi
    equivalent, whichever is nearer to its limits) the one that, clamped, stays nearer
    to L (:func:`_clamped_error`, ``bone`` its child bone's direction); the first where
    it lies inside its limits.  Near a locked middle axis (a shoulder abducted about 90
    deg) the first can put flexion and rotation half a turn outside their limits, which
    clamping turned into a flipped arm (samba_dancing: 170 deg off).  Two DOF:
    Euler with the missing axis last, which is dropped.  One DOF: the twist
    about the DOF axis (closest rotation about it).  Returns (values (N, n),
    dropped angle per frame (N,), radians).
    """
    axes = JOINT_AXES[joint]
    n = L.shape[0]
    if len(axes) == 1:
        _, k, s = axes[0]
        q = quaternion_from_matrix(L)
        th = 2.0 * np.arctan2(q[:, 1 + k], q[:, 0])
        th = (th + np.pi) % (2 * np.pi) - np.pi
        vals = (th / s)[:, None]
    else:
        order = [k for _, k, _ in axes]
        order += [k for k in range(3) if k not in order]
        e = euler_from_matrix(L, "".join(AXIS_NAMES[k] for k in order))
        vals = np.stack([e[:, c] / axes[c][2] for c in range(len(axes))], axis=1)
        if len(axes) == 3 and limits is not None:
            e2 = np.stack([e[:, 0] + np.pi, np.pi - e[:, 1], e[:, 2] + np.pi], axis=1)
            e2 = (e2 + np.pi) % (2 * np.pi) - np.pi
            v2 = np.stack([e2[:, c] / axes[c][2] for c in range(3)], axis=1)
            v1, v2 = _into_limits(vals, limits), _into_limits(v2, limits)
            inside = ((v1 >= limits[:, 0]) & (v1 <= limits[:, 1])).all(axis=1)
            e1 = _clamped_error(L, joint, v1, limits, bone)
            pick = ~inside & (_clamped_error(L, joint, v2, limits, bone) < e1 - 1e-6)
            # inside: v1 (its 2 pi equivalent inside the limits, e.g. 181 deg of a limit
            # widened to 182 where the Euler angle came out as -179)
            vals = np.where(pick[:, None], v2, v1)
    if len(axes) == 3:
        return vals, np.zeros(n)
    dof = np.zeros((n, N_DOF))
    for c, (i, _, _) in enumerate(axes):
        dof[:, i] = vals[:, c]
    return vals, rotation_angle(np.swapaxes(local_from_dof(joint, dof), 1, 2) @ L)


def rotation_angle(R) -> np.ndarray:
    """Rotation angle of matrices (..., 3, 3), radians."""
    c = (np.trace(R, axis1=-2, axis2=-1) - 1.0) / 2.0
    return np.arccos(np.clip(c, -1.0, 1.0))


class Solver:
    """Sequential per-joint solve, parents first, with clamping and bookkeeping."""

    def __init__(self, character: Character, n: int, clamp: bool = True):
        self.ch = character
        #: False: the DOF are the solved values, unclamped (the branch of a 3-DOF joint is
        #: still chosen by the character's limits, :func:`decompose`)
        self.clamp = clamp
        self.dof = np.zeros((n, N_DOF))
        self.G = np.empty((n, len(JOINT_NAMES), 3, 3))
        self.Y = np.empty((n, len(JOINT_NAMES), 3))
        self.dropped = {}
        self.raw = np.zeros((n, N_DOF))

    def set(self, joint: str, vals: np.ndarray, dropped=None) -> None:
        for c, (i, _, _) in enumerate(JOINT_AXES[joint]):
            self.raw[:, i] = vals[:, c]
            self.dof[:, i] = (np.clip(vals[:, c], self.ch.limits[i, 0], self.ch.limits[i, 1])
                              if self.clamp else vals[:, c])
        if dropped is not None:
            self.dropped[joint] = np.maximum(self.dropped.get(joint, 0.0), dropped)

    def place(self, joint: str) -> None:
        """World rotation and position of ``joint`` from its parent and its (clamped) DOF."""
        j = JOINT_INDEX[joint]
        p = PARENT[j]
        L = local_from_dof(joint, self.dof)
        if p < 0:
            self.G[:, j] = L
            self.Y[:, j] = self.ch.offsets[j]
        else:
            self.G[:, j] = self.G[:, p] @ L
            self.Y[:, j] = self.Y[:, p] + self.G[:, p] @ self.ch.offsets[j]

    def solve_generic(self, joint: str, target) -> None:
        """DOF of ``joint`` from a target world rotation (None: keep zero)."""
        j = JOINT_INDEX[joint]
        if target is not None and JOINT_AXES[joint]:
            L = np.swapaxes(self.G[:, PARENT[j]], 1, 2) @ target
            lim = self.ch.limits[[i for i, _, _ in JOINT_AXES[joint]]]
            child = BONE_CHILD.get(joint)
            bone = normalize(self.ch.offsets[JOINT_INDEX[child]]) if child else None
            vals, dropped = decompose(L, joint, lim, bone)
            self.set(joint, vals, dropped)
        self.place(joint)


def solve_arm(sol: Solver, s: str, T_sh, T_w, X_elb, X_wr) -> None:
    """Shoulder, elbow and wrist DOF of one arm.

    The upper arm is aimed at the BVH elbow and the forearm at the BVH wrist
    (our shoulder is fixed on the chest, the BVH's moves with its clavicle);
    the upper arm's twist is taken from the BVH and corrected so that the
    forearm lies in our elbow's flexion plane; pronation and the two wrist
    DOF reproduce the BVH hand orientation exactly (Euler decomposition),
    up to the joint limits.
    """
    ch = sol.ch
    J = JOINT_INDEX
    sh, el, wr = J[f"{s}_shoulder"], J[f"{s}_elbow"], J[f"{s}_wrist"]
    sol.place(f"{s}_shoulder")  # position of the shoulder joint (rotation recomputed below)
    Ysh = sol.Y[:, sh]
    e_up = normalize(ch.offsets[el])
    e_fore = normalize(ch.offsets[wr])
    (i_fl, k_fl, s_fl), (i_pr, k_pr, s_pr) = JOINT_AXES[f"{s}_elbow"]
    a_flex = np.eye(3)[k_fl] * s_fl
    G0 = min_rotation(T_sh @ e_up, X_elb - Ysh) @ T_sh
    f = normalize(X_wr - (Ysh + G0 @ ch.offsets[el]))
    fl = np.einsum("nba,nb->na", G0, f)  # in the shoulder frame
    f_perp = fl - np.outer(fl @ e_up, e_up)
    n_bend = np.cross(a_flex, e_fore)
    n_perp = normalize(n_bend - (n_bend @ e_up) * e_up)
    psi = np.arctan2(np.cross(n_perp, f_perp) @ e_up, f_perp @ n_perp)
    # a forearm slightly behind the plane is an elbow straightened past 0 (HYPEREXTENSION
    # at most), read as such: the upper arm keeps the file's twist instead of turning half
    # a turn to bend the elbow the other way (clamped at the anatomical 0 on a character
    # whose limits do not cover it)
    bend = np.arccos(np.clip(fl @ e_up, -1.0, 1.0))
    hyper = (np.abs(psi) > np.pi / 2) & (bend <= HYPEREXTENSION)
    psi = np.where(hyper, psi - np.pi * np.sign(psi), psi)
    w = np.clip((np.linalg.norm(f_perp, axis=1) - 0.05) / 0.15, 0.0, 1.0)
    Gsh = G0 @ matrix_from_axis_angle(e_up, w * psi)
    sol.solve_generic(f"{s}_shoulder", Gsh)
    Gsh = sol.G[:, sh]
    Yel = Ysh + Gsh @ ch.offsets[el]
    fl = np.einsum("nba,nb->na", Gsh, normalize(X_wr - Yel))
    fp = fl - np.outer(fl @ a_flex, a_flex)
    theta = np.arctan2(np.cross(e_fore, fp) @ a_flex, fp @ e_fore)
    out_of_plane = np.arcsin(np.clip(np.abs(fl @ a_flex), 0.0, 1.0))
    th_c = np.clip(theta, ch.limits[i_fl, 0], ch.limits[i_fl, 1]) if sol.clamp else theta
    Gfl = Gsh @ matrix_from_axis_index(k_fl, s_fl * th_c)
    M = np.swapaxes(Gfl, 1, 2) @ T_w
    (_, k_wf, _), (_, k_dv, _) = JOINT_AXES[f"{s}_wrist"]
    e = euler_from_matrix(M, AXIS_NAMES[k_pr] + AXIS_NAMES[k_wf] + AXIS_NAMES[k_dv])
    sol.set(f"{s}_elbow", np.stack([theta, e[:, 0] / s_pr], axis=1), out_of_plane)
    sol.place(f"{s}_elbow")
    # the wrist from the clamped elbow: exact unless pronation was clamped
    sol.solve_generic(f"{s}_wrist", T_w)


def chest_fit(ch: Character, X: np.ndarray, idx: dict) -> np.ndarray:
    """World chest rotation (N, 3, 3) that best fits the BVH's shoulders and head.

    Kabsch fit, about our chest joint, of our rest vectors chest -> shoulders
    and chest -> head joint onto the BVH's (positions ``X`` in our root frame).
    The BVH's spine bends over several joints and its shoulders ride on
    clavicles; a rigid fit places our shoulders closest to theirs.
    """
    J = JOINT_INDEX
    rest = ch.rest_joint_positions()
    c = rest[J["vl1"]]
    names = ["l_shoulder", "r_shoulder", "skullbase"]
    P = np.stack([rest[J[n]] - c for n in names])                    # (3, 3)
    Q = np.stack([X[:, idx[n]] - c for n in names], axis=1)          # (N, 3, 3)
    H = np.einsum("ka,nkb->nab", P, Q)
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(np.swapaxes(Vt, 1, 2) @ np.swapaxes(U, 1, 2)))
    D = np.broadcast_to(np.eye(3), H.shape).copy()
    D[:, 2, 2] = d
    return np.swapaxes(Vt, 1, 2) @ D @ np.swapaxes(U, 1, 2)


def solve_third_party(sk, ch, W, report, clamp: bool = True) -> "Solver":
    """Our DOF from the world rotations and positions of the mapped joints (hips frame);
    ``clamp=False``: not clamped to ``ch``'s limits (which still choose the Euler branch)."""
    idx, bvh = sk.idx, sk.bvh
    sol = Solver(ch, bvh.n_frames, clamp)
    hips = idx["HumanoidRoot"]
    Rr, Xr = W.rotations[:, hips], W.positions[:, hips]
    RrT = np.swapaxes(Rr, 1, 2)
    Wrel = RrT[:, None] @ W.rotations
    Xrel = np.einsum("nab,njb->nja", RrT, W.positions - Xr[:, None]) + ch.offsets[0]
    A = alignments(ch, sk)

    def target(j):
        return Wrel[:, idx[j]] @ A[j] if j in idx and j in A else None

    for name in JOINT_NAMES:
        if name.split("_")[-1] in ("shoulder", "elbow", "wrist"):
            if name.endswith("_shoulder"):
                s = name[0]
                solve_arm(sol, s, target(f"{s}_shoulder"), target(f"{s}_wrist"),
                     Xrel[:, idx[f"{s}_elbow"]], Xrel[:, idx[f"{s}_wrist"]])
            continue
        if name == "vc7":
            sol.place(name)
        elif name == "vl1":
            sol.solve_generic(name, chest_fit(ch, Xrel, idx))
        else:
            sol.solve_generic(name, target(name))
    report["mapped"] = {o: bvh.names[b] for o, b in idx.items()}
    used = set(idx.values())
    report["unused_bvh_joints"] = [nm for i, nm in enumerate(bvh.names) if i not in used]
    report["unsourced_joints"] = [j for j in JOINT_NAMES if j not in idx and JOINT_AXES[j]]
    report["convention"] = sk.mapping.title
    report["axes"] = {"up": sk.axes.up, "forward": sk.axes.forward}
    report["notes"] = list(sk.mapping.notes)
    return sol
