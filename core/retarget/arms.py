"""The arm stage: per (source, target, settings) context, the arm IK of a set of
frames with the head and torso guards, and the fixed point for key points on the forearm."""

from __future__ import annotations

import numpy as np

from ..model.volumes import torso_box
from ..model.character import HAND_SET, POINT_INDEX, hand_points_mask, head_ellipsoid
from ..model.skeleton import JOINT_INDEX
from .analysis import smoothstep
from .armik import ArmChain, _Problem, reference_normals, solve
from .guards import FOREARM_SAMPLES, SLACK, Guards, HeadGuard, TorsoGuard, head_depth, torso_depth
from .kernel_fk import forward


class Context:
    """Per (source, target, settings) data that does not change from frame to frame."""

    def __init__(self, source, target, settings, fk=forward):
        self.source, self.target, self.settings = source, target, settings
        #: the forward kinematics the stages use: compiled (:mod:`.kernel_fk`; numpy where the
        #: numpy reference backend is selected); the streaming path's reference passes numpy's
        self.forward = fk
        self.settings_dict = settings.to_dict()
        self.chains_s = {s: ArmChain.build(source, s) for s in "rl"}
        self.chains_t = {s: ArmChain.build(target, s) for s in "rl"}
        self.hand_length = source.hand_length()
        self.target_hand_length = target.hand_length()
        # points whose position in the wrist frame does not depend on the arm DOF
        self.on_hand = {s: hand_points_mask(target, s) for s in "rl"}
        # the chests the torso guard keeps hands and forearms out of (vl1 frame)
        self.torso_t, self.torso_s = torso_box(target), torso_box(source)


class ArmProblem:
    """The arm-IK problem of some frames: :func:`.armik.solve`'s inputs (target chain,
    shoulder S, chest rotation Rpar, key point in the wrist frame f, goal p, source hand
    rotation Rh_src, source normals ref, G's weights w, guards)."""

    def __init__(self, chain, S, Rpar, f, p, Rh_src, ref, w, guard):
        self.chain, self.S, self.Rpar, self.f, self.p = chain, S, Rpar, f, p
        self.Rh_src, self.ref, self.w, self.guard = Rh_src, ref, w, guard

    def problem(self):
        """The same as the :class:`.armik._Problem` the solver evaluates candidates on."""
        return _Problem(self.chain, self.S, self.Rpar, self.f, self.p, self.Rh_src, self.ref, self.w,
                        self.guard)


def arm_problem(ctx, side, Pt, Ps, k, goal, frames) -> ArmProblem:
    """The arm-IK problem of ``frames`` (sorted indices) for key points ``k`` and goals
    ``goal`` (N, 3): from the target pose Pt of those frames (this arm still at its
    direct-copy angles) and the source pose Ps (all frames)."""
    chain_s, chain_t, settings = ctx.chains_s[side], ctx.chains_t[side], ctx.settings
    kk = k[frames]
    ii = np.arange(frames.size)
    # source reference normals and hand orientation
    Psf = subpose(Ps, frames)
    ref = reference_normals(chain_s, Psf, Psf.points[ii, kk])
    Rw = Pt.rotations[:, chain_t.wrist]
    W = Pt.positions[:, chain_t.wrist]
    f = np.einsum("nji,nj->ni", Rw, Pt.points[ii, kk] - W)
    w = (settings.alpha, settings.beta, settings.gamma)
    guard = _guards(ctx, side, Pt, Psf, Rw, W, goal[frames])
    return ArmProblem(chain_t, Pt.positions[:, chain_t.shoulder], Pt.rotations[:, chain_t.parent], f,
                      goal[frames], Psf.rotations[:, chain_s.wrist], ref, w, guard)


def solve_arm(ctx, side, q_out, Pt, Ps, k, goal, frames, prev_elbow=None, breaks=None,
               prev_elbows=None, prev_x=None):
    """Arm IK for the given frames (sorted indices) from the target pose Pt of those
    frames (this arm still at its direct-copy angles); writes into q_out."""
    if frames.size == 0:
        return None
    chain_t, settings = ctx.chains_t[side], ctx.settings
    kk = k[frames]
    a = arm_problem(ctx, side, Pt, Ps, k, goal, frames)
    S, Rpar, Rh_src, ref, w, guard = a.S, a.Rpar, a.Rh_src, a.ref, a.w, a.guard
    sol = solve(chain_t, S, Rpar, a.f, a.p, Rh_src, ref, w,
                sequential=settings.smooth, prev_elbow=prev_elbow, breaks=breaks, guard=guard,
                prev_elbows=prev_elbows, prev_x=prev_x, g_good=settings.g_good)
    q_out[np.ix_(frames, chain_t.dof_idx)] = sol.angles
    # points on the forearm (the styloids) move with the wrist angles: fixed point
    fa = np.nonzero(~ctx.on_hand[side][kk])[0]
    for _ in range(40):
        if fa.size == 0:
            break
        fr = frames[fa]
        P2 = ctx.forward(ctx.target, q_out[fr])
        i2 = np.arange(fa.size)
        err = np.linalg.norm(P2.points[i2, kk[fa]] - goal[fr], axis=1)
        keep = err > 1e-7
        fa, fr, i2 = fa[keep], fr[keep], i2[keep]
        if fa.size == 0:
            break
        Rw, W = P2.rotations[i2, chain_t.wrist], P2.positions[i2, chain_t.wrist]
        f2 = np.einsum("nji,nj->ni", Rw, P2.points[i2, kk[fa]] - W)
        s2 = solve(chain_t, S[fa], Rpar[fa], f2, goal[fr], Rh_src[fa], tuple(r[fa] for r in ref), w,
                   guard=None if guard is None else guard.take(fa),
                   local_from=np.concatenate([sol.rotvec[fa], sol.psi[fa, None]], 1))
        q_out[np.ix_(fr, chain_t.dof_idx)] = s2.angles
        for name in ("angles", "G", "terms", "E", "violation", "unreachable", "clamped", "rotvec", "psi"):
            getattr(sol, name)[fa] = getattr(s2, name)
    return sol


def intrusion(ctx, Ps, Pt):
    """Per side (N,): 0..1, how far the direct copy pushes that hand into the target's
    head beyond what the source does (+ 2 mm); full weight at 1 cm beyond."""
    c, R, radii = head_ellipsoid(ctx.target, Pt)
    cs, Rs, rs = head_ellipsoid(ctx.source, Ps)
    out = {}
    for side in "rl":
        hand = HAND_SET[side]
        excess = head_depth(Pt.points[:, hand], c, R, radii) - head_depth(Ps.points[:, hand], cs, Rs, rs) - SLACK
        out[side] = smoothstep(excess / 0.01)
    return out


_GUARD_POINTS = ([f"carpal_distal_phalanx_{k}_tip" for k in range(1, 6)]
                 + [f"distal_phalanx_{k}_pad_pt" for k in range(1, 6)]
                 + ["metacarpal_phalanx_2_pt", "metacarpal_phalanx_5_pt", "palm_centre_pt",
                    "back_of_hand_pt"])
_GUARDED = {s: np.array([POINT_INDEX[f"{s}_{n}"] for n in _GUARD_POINTS]) for s in "rl"}


def _guards(ctx, side, Pt, Ps, Rw, W, goal):
    """The guards the settings ask for (None for none) on one arm's frames."""
    st = ctx.settings
    if not (st.avoid_head or st.avoid_torso):
        return None
    hand = _GUARDED[side]
    fh = (Pt.points[:, hand] - W[:, None]) @ Rw                       # R^T (p - W), row form
    return Guards(head=_head_guard(ctx, hand, fh, Pt, Ps) if st.avoid_head else None,
                  torso=_torso_guard(ctx, side, hand, fh, Pt, Ps, goal) if st.avoid_torso else None)


def _head_guard(ctx, hand, fh, Pt, Ps):
    """HeadGuard for one arm: its guarded hand points in the wrist frame, the target's
    head, and the depth the source already had (+ 2 mm); active where the hand is
    within half a hand length of the head."""
    c, R, radii = head_ellipsoid(ctx.target, Pt)
    cs, Rs, rs = head_ellipsoid(ctx.source, Ps)
    allow = head_depth(Ps.points[:, hand], cs, Rs, rs) + SLACK
    x = (Pt.points[:, hand] - c[:, None]) @ R
    near = np.linalg.norm(x / radii, axis=-1).min(-1) < 1.0 + 0.5 * ctx.target_hand_length / radii.min()
    return HeadGuard(fh=fh, centre=c, R=R, radii=radii, allow=allow, active=near)


def _torso_guard(ctx, side, hand, fh, Pt, Ps, goal):
    """TorsoGuard for one arm: the target's chest, the depth the source's hand and
    forearm had in the source's chest (+ 2 mm); active where the goal is within
    forearm + 2 hand lengths of the chest's bounding box (so neither can reach it
    from farther)."""
    v = JOINT_INDEX["vl1"]
    centre, half = ctx.torso_t
    cs, hs = ctx.torso_s
    Ov, Rv = Pt.positions[:, v], Pt.rotations[:, v]
    Osv, Rsv = Ps.positions[:, v], Ps.rotations[:, v]
    allow_hand = torso_depth(Ps.points[:, hand], Osv, Rsv, cs, hs) + SLACK
    chain_s = ctx.chains_s[side]
    Es, Ws = Ps.positions[:, chain_s.elbow], Ps.positions[:, chain_s.wrist]
    fore = Es[:, None] + np.array(FOREARM_SAMPLES)[:, None] * (Ws - Es)[:, None]
    allow_fore = torso_depth(fore, Osv, Rsv, cs, hs) + SLACK
    x = np.einsum("nji,nj->ni", Rv, goal - Ov) - centre
    out = np.linalg.norm(np.maximum(np.abs(x) - half, 0.0), axis=-1)
    near = out < ctx.chains_t[side].l2 + 2.0 * ctx.target_hand_length
    return TorsoGuard(fh=fh, origin=Ov, R=Rv, centre=centre, half=half, allow_hand=allow_hand,
                      allow_fore=allow_fore, active=near)


class Subpose:
    """Rotations, positions and points of some frames of a pose (duck-types Pose)."""

    def __init__(self, rotations, positions, points):
        self.rotations, self.positions, self.points = rotations, positions, points


def subpose(P, frames):
    """The frames ``frames`` (indices) of pose P."""
    return Subpose(P.rotations[frames], P.positions[frames], P.points[frames])
