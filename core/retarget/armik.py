"""Analytic arm IK of Ge et al. (2005), section 6, vectorised over frames.

The chain is shoulder S (3 DOF), elbow E (flexion + forearm pronation), wrist
W (flexion + deviation) and the end effector F, a sensitive point on the hand
whose position in the wrist frame is fixed by the (kept) hand DOF, so
``h = |WF|`` is known.  Position of F is a hard constraint; among the
remaining four degrees of redundancy the solver maximises the paper's

    G = alpha (n1 . n1') + beta (n2 . n2') + gamma (n3 . n3')

with n1 the normal of the hand plane M N W (M, N: index and little-finger
knuckles), n2 the normal of the plane E F W, n3 of S E W; primed normals come
from the source pose.  Joint limits of shoulder, elbow and wrist are hard.

Parametrisation.  The paper searches ``d2 = |EF|`` and the swivel angles psi
(elbow circle o1 about S-F) and phi (wrist circle o2 about E-F).  We use an
equivalent parametrisation of the same 4-D solution set that makes most of it
closed form: the world rotation of the hand ``R_h`` (which fixes W = p - R_h f
and therefore d2) and the swivel ``psi`` of the elbow about S-W (Tolani's
circle).  Given (R_h, psi) every joint angle is closed form: the upper arm
frame from S, E, W (hinge axis normal to the arm plane), elbow flexion from
the triangle, and pronation + wrist angles as a Y-Z-X Euler decomposition of
``R_forearm^T R_h``.  The search is coarse to fine: psi on a 5 degree grid
with ``R_h`` equal to the source hand orientation (n1 . n1' = 1), widening to
rotated hand orientations only where limits leave no feasible psi, then a
local pattern search on all four parameters.  :func:`brute_force` is the
paper's grid over (d2, psi, phi), kept as the baseline the tests and the
benchmark compare against.

All arrays carry a leading batch axis; angles in radians; metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..character import POINT_INDEX
from ..kinematics import forward
from ..skeleton import DOFS, JOINT_INDEX, PARENT, dof
from ..transforms import euler_from_matrix, matrix_from_axis_index, matrix_from_rotvec, normalize

ARM_DOF_NAMES = ("shoulder_flexion", "shoulder_abduction", "shoulder_rotation",
                 "elbow_flexion", "elbow_pronation", "wrist_flexion", "wrist_deviation")


def _axis_sign(name):
    ax = np.array(DOFS[dof(name)].axis)
    k = int(np.argmax(np.abs(ax)))
    return k, float(np.sign(ax[k]))


@dataclass
class ArmChain:
    """Geometry and limits of one arm of one character."""

    side: str
    l1: float
    l2: float
    dof_idx: np.ndarray      # (7,) indices into the 70-DOF vector
    lo: np.ndarray           # (7,) limits, radians
    hi: np.ndarray
    sh_signs: np.ndarray     # (3,) signs of the shoulder DOF about X, Z, Y
    el_sign: float           # sign of the elbow flexion about X
    wr_signs: np.ndarray     # (3,) signs of pronation (Y), wrist flexion (Z), deviation (X)
    shoulder: int            # joint indices
    parent: int
    elbow: int
    wrist: int
    n1_local: np.ndarray     # hand plane normal in the wrist frame
    d_min: float             # |SW| range allowed by elbow limits
    d_max: float

    @classmethod
    def build(cls, character, side: str) -> "ArmChain":
        names = [f"{side}_{n}" for n in ARM_DOF_NAMES]
        idx = np.array([dof(n) for n in names])
        axes = [_axis_sign(n) for n in names]
        assert [a[0] for a in axes] == [0, 2, 1, 0, 1, 2, 0], "unexpected arm DOF axes"
        assert axes[3][1] == -1.0, "elbow flexion must be about -X"
        lim = character.limits[idx]
        l1 = character.segment_length(f"{side}_elbow")
        l2 = character.segment_length(f"{side}_wrist")
        # hand plane: wrist, index knuckle M, little-finger knuckle N (fixed in the wrist frame)
        pj, po = character.point_joint, character.point_offset
        w = JOINT_INDEX[f"{side}_wrist"]
        M = POINT_INDEX[f"{side}_metacarpal_phalanx_2_pt"]
        N = POINT_INDEX[f"{side}_metacarpal_phalanx_5_pt"]
        assert pj[M] == w and pj[N] == w
        n1 = normalize(hand_plane_normal(np.zeros(3), po[M], po[N]))
        fmin, fmax = lim[3]
        dmax = np.sqrt(l1 * l1 + l2 * l2 + 2 * l1 * l2 * np.cos(max(fmin, 0.0)))
        dmin = np.sqrt(l1 * l1 + l2 * l2 + 2 * l1 * l2 * np.cos(min(fmax, np.pi)))
        return cls(side=side, l1=l1, l2=l2, dof_idx=idx, lo=lim[:, 0].copy(), hi=lim[:, 1].copy(),
                   sh_signs=np.array([a[1] for a in axes[:3]]), el_sign=axes[3][1],
                   wr_signs=np.array([a[1] for a in axes[4:]]),
                   shoulder=JOINT_INDEX[f"{side}_shoulder"],
                   parent=int(PARENT[JOINT_INDEX[f"{side}_shoulder"]]),
                   elbow=JOINT_INDEX[f"{side}_elbow"], wrist=w, n1_local=n1,
                   d_min=float(dmin) * (1 + 1e-9), d_max=float(dmax) * (1 - 1e-6))


def hand_plane_normal(W, M, N):
    """Normal of the plane M N W (paper's n1), unnormalised, consistent sign."""
    return np.cross(M - W, N - W)


def plane_normal(A, B, C):
    """Unit normal of the plane through A, B, C: (B - A) x (C - A)."""
    return normalize(np.cross(B - A, C - A))


# --------------------------------------------------------------------------
# closed-form kernel
# --------------------------------------------------------------------------
@dataclass
class Candidates:
    angles: np.ndarray      # (..., 7)
    E: np.ndarray           # (..., 3)
    W: np.ndarray           # (..., 3)
    violation: np.ndarray   # (...,) sum of limit excess, radians (0 = feasible)
    reach_gap: np.ndarray   # (...,) metres by which |SW| was clamped into reach


def solve_given(chain: ArmChain, S, Rpar, f, p, Rh, psi) -> Candidates:
    """Joint angles for hand rotation ``Rh`` and elbow swivel ``psi``.

    S (..., 3) shoulder, Rpar (..., 3, 3) world rotation of the shoulder's parent,
    f (..., 3) end effector in the wrist frame, p (..., 3) goal of the end
    effector, Rh (..., 3, 3) world hand rotation, psi (...) swivel.  When
    |SW| is out of reach W is moved along S-W into reach (``reach_gap`` > 0).
    """
    W = p - np.einsum("...ij,...j->...i", Rh, f)
    SW = W - S
    d = np.linalg.norm(SW, axis=-1)
    dc = np.clip(d, chain.d_min, chain.d_max)
    n = SW / np.maximum(d, 1e-12)[..., None]
    W = S + n * dc[..., None]
    l1, l2 = chain.l1, chain.l2
    cos_a = np.clip((dc * dc + l1 * l1 - l2 * l2) / (2 * dc * l1), -1.0, 1.0)
    sin_a = np.sqrt(1.0 - cos_a * cos_a)
    # swivel reference: the parent's "down and back" direction, projected
    ref = np.einsum("...ij,j->...i", Rpar, np.array([0.0, -0.7, -0.714]))
    ref2 = np.einsum("...ij,j->...i", Rpar, np.array([1.0, 0.0, 0.0]))
    u = ref - np.sum(ref * n, -1, keepdims=True) * n
    un = np.linalg.norm(u, axis=-1, keepdims=True)
    u2 = ref2 - np.sum(ref2 * n, -1, keepdims=True) * n
    u = np.where(un > 1e-6, u, u2)
    u = normalize(u)
    v = np.cross(n, u)
    c, s = np.cos(psi)[..., None], np.sin(psi)[..., None]
    dirv = c * u + s * v
    E = S + (l1 * cos_a)[..., None] * n + (l1 * sin_a)[..., None] * dirv
    ua = (E - S) / l1
    fd = (W - E) / l2
    x = normalize(np.cross(n, dirv))
    y = -ua
    z = np.cross(x, y)
    Rua = np.stack([x, y, z], axis=-1)
    flex = np.arctan2(np.sum(fd * z, -1), np.sum(fd * ua, -1))
    RparT = np.swapaxes(Rpar, -1, -2)
    sh = euler_from_matrix(RparT @ Rua, "XZY") / chain.sh_signs
    # forearm frame with zero pronation: R_ua @ R(-X, flex)
    Rfa0 = Rua @ matrix_from_axis_index(0, -flex)
    wr = euler_from_matrix(np.swapaxes(Rfa0, -1, -2) @ Rh, "YZX") / chain.wr_signs
    angles = np.concatenate([sh, flex[..., None], wr], axis=-1)
    excess = np.maximum(chain.lo - angles, 0) + np.maximum(angles - chain.hi, 0)
    return Candidates(angles=angles, E=E, W=W, violation=excess.sum(-1),
                      reach_gap=np.abs(d - dc))


def objective(chain: ArmChain, cand: Candidates, S, Rh, F, ref, weights):
    """G and its three terms for candidates; ``ref`` = (n1', n2', n3')."""
    a, b, g = weights
    n1 = np.einsum("...ij,j->...i", Rh, chain.n1_local)
    n2 = plane_normal(cand.E, F, cand.W)
    n3 = plane_normal(S, cand.E, cand.W)
    t1 = np.sum(n1 * ref[0], -1)
    t2 = np.sum(n2 * ref[1], -1)
    t3 = np.sum(n3 * ref[2], -1)
    return a * t1 + b * t2 + g * t3, np.stack([t1, t2, t3], -1)


# --------------------------------------------------------------------------
# coarse-to-fine search
# --------------------------------------------------------------------------
def _sphere_dirs(n):
    """n roughly uniform unit vectors (Fibonacci sphere), deterministic."""
    k = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * k / n)
    th = np.pi * (1 + 5 ** 0.5) * k
    return np.stack([np.cos(th) * np.sin(phi), np.sin(th) * np.sin(phi), np.cos(phi)], -1)


PSI_GRID = np.radians(np.arange(-180.0, 180.0, 5.0))
_DELTA_RINGS = [np.zeros((1, 3))] + [_sphere_dirs(14) * np.radians(a) for a in (10.0, 25.0, 45.0, 70.0)]
DELTAS = np.concatenate(_DELTA_RINGS, 0)          # (57, 3) hand-rotation perturbations


@dataclass
class ArmSolution:
    angles: np.ndarray       # (N, 7)
    G: np.ndarray            # (N,)
    terms: np.ndarray        # (N, 3)
    E: np.ndarray            # (N, 3)
    violation: np.ndarray    # (N,) radians, 0 when within limits
    unreachable: np.ndarray  # (N,) bool
    clamped: np.ndarray      # (N,) bool: no feasible solution, angles clamped to limits
    rotvec: np.ndarray       # (N, 3) hand rotation chosen, relative to the source
    psi: np.ndarray          # (N,)


def _score(G, viol, gap):
    """Lexicographic: reachable first, then feasible, then G."""
    return np.where(viol > 1e-9, -10.0 - viol, G) - 100.0 * gap


def solve(chain: ArmChain, S, Rpar, f, p, Rh_src, ref, weights=(0.8, 0.15, 0.05),
          sequential=False, prev_elbow=None, smooth=0.5, refine_iters=12) -> ArmSolution:
    """Solve N frames.  ``Rh_src`` (N,3,3) is the source's world hand rotation.

    ``sequential=False`` solves every frame independently (the paper).  With
    ``sequential=True`` the frames are consecutive and the elbow is made
    coherent over time: among the swivels each frame picks the best G minus
    ``smooth`` times the squared elbow step (in upper-arm lengths) from the
    previous frame (``prev_elbow`` (3,) for the frame before the first, if known).
    """
    N = S.shape[0]
    K = PSI_GRID.size
    # --- stage 1: hand orientation kept, swivel on a grid ---------------
    B = lambda a: np.broadcast_to(a[:, None], (N, K) + a.shape[1:])  # noqa: E731
    psi = np.broadcast_to(PSI_GRID, (N, K))
    c1 = solve_given(chain, B(S), B(Rpar), B(f), B(p), B(Rh_src), psi)
    F = B(p)
    G1, _ = objective(chain, c1, B(S), B(Rh_src), F, tuple(B(r) for r in ref), weights)
    sc1 = _score(G1, c1.violation, c1.reach_gap)
    best_rv = np.zeros((N, 3))
    best_psi = PSI_GRID[np.argmax(sc1, 1)]
    best_sc = sc1.max(1)
    # --- stage 2: rotate the hand where no feasible swivel exists -------
    bad = best_sc < -1.0
    if np.any(bad):
        ib = np.nonzero(bad)[0]
        nb, D = ib.size, DELTAS.shape[0]
        psi_c = PSI_GRID[::3]  # 15 degree steps
        Kc = psi_c.size
        Rd = matrix_from_rotvec(DELTAS)                   # (D,3,3)
        Rh = np.einsum("nij,djk->ndik", Rh_src[ib], Rd)   # (nb,D,3,3)
        shp = (nb, D, Kc)
        E_ = lambda a: np.broadcast_to(a[:, None, None], shp + a.shape[1:])  # noqa: E731
        Rh_b = np.broadcast_to(Rh[:, :, None], shp + (3, 3))
        psi_b = np.broadcast_to(psi_c, shp)
        c2 = solve_given(chain, E_(S[ib]), E_(Rpar[ib]), E_(f[ib]), E_(p[ib]), Rh_b, psi_b)
        G2, _ = objective(chain, c2, E_(S[ib]), Rh_b, E_(p[ib]), tuple(E_(r[ib]) for r in ref), weights)
        sc2 = _score(G2, c2.violation, c2.reach_gap).reshape(nb, -1)
        k = np.argmax(sc2, 1)
        better = sc2[np.arange(nb), k] > best_sc[ib]
        di, pi = np.unravel_index(k, (D, Kc))
        best_rv[ib[better]] = DELTAS[di[better]]
        best_psi[ib[better]] = psi_c[pi[better]]
        best_sc[ib[better]] = sc2[np.arange(nb), k][better]
    # --- temporal coherence: choose among near-equal swivels ------------
    if sequential and (N > 1 or prev_elbow is not None):
        best_psi = _coherent_swivel(chain, S, Rpar, f, p, Rh_src, ref, weights, best_rv,
                                    best_psi, smooth, prev_elbow)
    # --- stage 3: local pattern search on (rotvec, psi) -----------------
    x = np.concatenate([best_rv, best_psi[:, None]], 1)   # (N, 4)
    step = np.tile(np.radians([4.0, 4.0, 4.0, 2.5]), (N, 1))
    moves = np.concatenate([np.eye(4), -np.eye(4)], 0)     # (8, 4)

    def evaluate(X):
        shp = X.shape[:-1]
        Bx = lambda a: np.broadcast_to(a.reshape((N,) + (1,) * (len(shp) - 1) + a.shape[1:]), shp + a.shape[1:])  # noqa: E731
        Rh = np.einsum("...ij,...jk->...ik", Bx(Rh_src), matrix_from_rotvec(X[..., :3]))
        c = solve_given(chain, Bx(S), Bx(Rpar), Bx(f), Bx(p), Rh, X[..., 3])
        G, terms = objective(chain, c, Bx(S), Rh, Bx(p), tuple(Bx(r) for r in ref), weights)
        return _score(G, c.violation, c.reach_gap), G, terms, c

    cur_sc, *_ = evaluate(x)
    only_psi = np.all(best_rv == 0, axis=1) & (cur_sc > -1.0)
    for _ in range(refine_iters):
        X = x[:, None, :] + moves[None] * step[:, None, :]
        # keep the hand orientation exact where the source orientation is feasible
        X[only_psi, :, :3] = 0.0
        sc, *_ = evaluate(X)
        k = np.argmax(sc, 1)
        scb = sc[np.arange(N), k]
        imp = scb > cur_sc + 1e-12
        x[imp] = X[imp, k[imp]]
        cur_sc = np.where(imp, scb, cur_sc)
        step = np.where(imp[:, None], step, step * 0.5)
    sc, G, terms, c = evaluate(x)
    clamped = c.violation > 1e-9
    angles = np.clip(c.angles, chain.lo, chain.hi)
    return ArmSolution(angles=angles, G=G, terms=terms, E=c.E, violation=c.violation,
                       unreachable=c.reach_gap > 1e-7, clamped=clamped, rotvec=x[:, :3], psi=x[:, 3])


def _coherent_swivel(chain, S, Rpar, f, p, Rh_src, ref, weights, rv, psi0, smooth, prev_elbow):
    """Per frame, among swivels on the grid pick the best G minus an elbow-step penalty."""
    N = S.shape[0]
    K = PSI_GRID.size
    B = lambda a: np.broadcast_to(a[:, None], (N, K) + a.shape[1:])  # noqa: E731
    Rh = Rh_src @ matrix_from_rotvec(rv)
    c = solve_given(chain, B(S), B(Rpar), B(f), B(p), B(Rh), np.broadcast_to(PSI_GRID, (N, K)))
    G, _ = objective(chain, c, B(S), B(Rh), B(p), tuple(B(r) for r in ref), weights)
    sc = _score(G, c.violation, c.reach_gap)
    out = psi0.copy()
    if prev_elbow is None:
        k0 = int(np.argmax(sc[0]))
        out[0] = PSI_GRID[k0]
        prevE, start = c.E[0, k0], 1
    else:
        prevE, start = np.asarray(prev_elbow, dtype=np.float64), 0
    for t in range(start, N):
        step2 = np.sum((c.E[t] - prevE) ** 2, -1) / (chain.l1 ** 2)
        k = int(np.argmax(sc[t] - smooth * step2))
        out[t] = PSI_GRID[k]
        prevE = c.E[t, k]
    return out


# --------------------------------------------------------------------------
# convenience: whole-DOF interface
# --------------------------------------------------------------------------
def arm_state(character, q, side):
    """World S, parent rotation, wrist rotation, joint positions for DOF q (N, 70)."""
    pose = forward(character, q)
    ch = ArmChain.build(character, side)
    return ch, pose


def reference_normals(chain: ArmChain, pose, F):
    """(n1', n2', n3') of a posed arm with end effector F (N, 3)."""
    Rw = pose.rotations[:, chain.wrist]
    S = pose.positions[:, chain.shoulder]
    E = pose.positions[:, chain.elbow]
    W = pose.positions[:, chain.wrist]
    n1 = np.einsum("nij,j->ni", Rw, chain.n1_local)
    return n1, plane_normal(E, F, W), plane_normal(S, E, W)


def reach(character, q, side, point, target, hand_rotation=None, weights=(0.8, 0.15, 0.05)):
    """Move one arm so that sensitive point ``point`` reaches ``target``.

    Only shoulder, elbow and wrist DOF of ``side`` change; hand DOF are kept.
    ``hand_rotation`` is the desired world rotation of the wrist frame (None:
    keep the current one as far as limits allow).  Returns ``(q_new, ok)``;
    ``ok`` is False when the target is out of reach within the joint limits
    (the closest solution found is returned).
    """
    q = np.asarray(q, dtype=np.float64).copy()
    chain = ArmChain.build(character, side)
    pose = forward(character, q[None])
    k = POINT_INDEX[point]
    if character.point_joint[k] not in _hand_joints(side):
        raise ValueError(f"{point!r} is not a point on the {side} hand")
    Rw = pose.rotations[:, chain.wrist]
    W = pose.positions[:, chain.wrist]
    f = np.einsum("nji,nj->ni", Rw, pose.points[:, k] - W)
    Rh = Rw if hand_rotation is None else np.asarray(hand_rotation, dtype=np.float64)[None]
    ref = reference_normals(chain, pose, pose.points[:, k])
    if hand_rotation is not None:
        ref = (np.einsum("nij,j->ni", Rh, chain.n1_local), ref[1], ref[2])
    sol = solve(chain, pose.positions[:, chain.shoulder], pose.rotations[:, chain.parent], f,
                np.asarray(target, dtype=np.float64)[None], Rh, ref, weights)
    q[chain.dof_idx] = sol.angles[0]
    got = forward(character, q[None]).points[0, k]
    ok = bool(np.linalg.norm(got - target) <= 1e-4 and not sol.clamped[0] and not sol.unreachable[0])
    return q, ok


def _hand_joints(side):
    from ..skeleton import DIGITS
    js = {JOINT_INDEX[f"{side}_wrist"]}
    for d in DIGITS:
        for i in (1, 2, 3):
            js.add(JOINT_INDEX[f"{side}_{d}{i}"])
    return js
