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
``R_forearm^T R_h``.  The search is coarse to fine: psi on a 10 degree grid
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

from ..model.character import POINT_INDEX, hand_points_mask
from ..model.kinematics import forward
from ..model.skeleton import DOFS, JOINT_INDEX, PARENT, dof
from ..model.transforms import cross3, matrix_from_rotvec, normalize
from . import kernel
from .guards import Guards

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
                   d_min=float(dmin) * (1 + 1e-12), d_max=float(dmax) * (1 - 1e-12))


def hand_plane_normal(W, M, N):
    """Normal of the plane M N W (paper's n1), unnormalised, consistent sign."""
    return cross3(M - W, N - W)


def plane_normal(A, B, C):
    """Unit normal of the plane through A, B, C: (B - A) x (C - A)."""
    return normalize(cross3(B - A, C - A))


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


@dataclass
class Circle:
    """The elbow circle about S-W for given hand rotations; arrays of shape (..., k)."""

    S: np.ndarray
    W: np.ndarray
    n: np.ndarray
    u: np.ndarray
    v: np.ndarray
    Ln: np.ndarray      # n, u, v in the parent (chest) frame
    Lu: np.ndarray
    Lv: np.ndarray
    Rh: np.ndarray      # (..., 3, 3)
    ca: np.ndarray      # cos / sin of the angle at S between S-W and S-E
    sa: np.ndarray
    flex: np.ndarray    # elbow flexion (fixed by |SW|)
    reach_gap: np.ndarray
    n1: np.ndarray      # hand plane normal (world)

    def take(self, rows):
        return Circle(**{k: getattr(self, k)[rows] for k in self.__dataclass_fields__})


_SWIVEL_REF = np.array([0.0, -0.7, -0.714])   # "down and back" in the chest frame
_SWIVEL_REF2 = np.array([1.0, 0.0, 0.0])


def _mv(R, x):
    """Batched matrix @ vector, R (..., 3, 3), x (..., 3)."""
    return (R @ x[..., None])[..., 0]


def wrist_circle(chain: ArmChain, S, Rpar, f, p, Rh) -> Circle:
    """Wrist position and elbow circle for hand rotation ``Rh`` (all (..., 3[, 3])).

    When |SW| is out of the reach allowed by the elbow limits, W is moved along
    S-W into reach and ``reach_gap`` records by how much.
    """
    W = p - _mv(Rh, f)
    SW = W - S
    d = np.linalg.norm(SW, axis=-1)
    dc = np.clip(d, chain.d_min, chain.d_max)
    n = SW / np.maximum(d, 1e-12)[..., None]
    W = S + n * dc[..., None]
    l1, l2 = chain.l1, chain.l2
    ca = np.clip((dc * dc + l1 * l1 - l2 * l2) / (2 * dc * l1), -1.0, 1.0)
    sa = np.sqrt(1.0 - ca * ca)
    # elbow flexion from the triangle: pi minus the interior angle at E
    cos_e = np.clip((l1 * l1 + l2 * l2 - dc * dc) / (2 * l1 * l2), -1.0, 1.0)
    flex = np.pi - np.arccos(cos_e)
    Ln = np.einsum("...ji,...j->...i", Rpar, n)           # Rpar^T n
    Lu = _SWIVEL_REF - np.sum(_SWIVEL_REF * Ln, -1, keepdims=True) * Ln
    Lu2 = _SWIVEL_REF2 - np.sum(_SWIVEL_REF2 * Ln, -1, keepdims=True) * Ln
    Lu = normalize(np.where(np.linalg.norm(Lu, axis=-1, keepdims=True) > 1e-6, Lu, Lu2))
    Lv = cross3(Ln, Lu)
    u, v = _mv(Rpar, Lu), _mv(Rpar, Lv)
    n1 = _mv(Rh, np.broadcast_to(chain.n1_local, n.shape))
    return Circle(S=S, W=W, n=n, u=u, v=v, Ln=Ln, Lu=Lu, Lv=Lv, Rh=Rh, ca=ca, sa=sa,
                  flex=flex, reach_gap=np.abs(d - dc), n1=n1)


def on_circle(chain: ArmChain, C: Circle, psi, F, ref, weights):
    """Joint angles, G and its terms at swivels ``psi`` (..., K) on circles C (...).

    Everything is closed form: the upper arm frame has columns x = n x dir (the
    elbow hinge), y = -(E - S)/l1, z = x x y; shoulder angles are the X-Z-Y
    Euler angles of R_parent^T R_ua, pronation and wrist the Y-Z-X angles of
    R_x(flex) R_ua^T R_h.  Returns (Candidates, G, terms).
    """
    e = lambda a: a[..., None, :]  # noqa: E731  circle arrays against the K axis
    c, s = np.cos(psi)[..., None], np.sin(psi)[..., None]
    ca, sa = C.ca[..., None, None], C.sa[..., None, None]
    # in the parent frame (shoulder angles)
    Ldir = c * e(C.Lu) + s * e(C.Lv)
    Lx = c * e(C.Lv) - s * e(C.Lu)
    Ly = -(ca * e(C.Ln) + sa * Ldir)
    Lz = cross3(Lx, Ly)
    # Euler X-Z-Y of M = [Lx Ly Lz]: M = Rx(a) Rz(b) Ry(c)
    sh0 = np.arctan2(Ly[..., 2], Ly[..., 1])
    sh1 = np.arcsin(np.clip(-Ly[..., 0], -1.0, 1.0))
    sh2 = np.arctan2(Lz[..., 0], Lx[..., 0])
    # world frame
    dirv = c * e(C.u) + s * e(C.v)
    x = c * e(C.v) - s * e(C.u)
    ua = ca * e(C.n) + sa * dirv
    E = e(C.S) + chain.l1 * ua
    y = -ua
    z = cross3(x, y)
    T = np.stack([x, y, z], axis=-2) @ C.Rh[..., None, :, :]    # R_ua^T R_h, (..., K, 3, 3)
    cf, sf = np.cos(C.flex)[..., None], np.sin(C.flex)[..., None]
    # M2 = R_x(flex) T; Euler Y-Z-X: M2 = Ry(a) Rz(b) Rx(c)
    m10 = cf * T[..., 1, 0] - sf * T[..., 2, 0]
    m20 = sf * T[..., 1, 0] + cf * T[..., 2, 0]
    m11 = cf * T[..., 1, 1] - sf * T[..., 2, 1]
    m12 = cf * T[..., 1, 2] - sf * T[..., 2, 2]
    w0 = np.arctan2(-m20, T[..., 0, 0])
    w1 = np.arcsin(np.clip(m10, -1.0, 1.0))
    w2 = np.arctan2(-m12, m11)
    flex = np.broadcast_to(C.flex[..., None], w0.shape)
    angles = np.stack([sh0 / chain.sh_signs[0], sh1 / chain.sh_signs[1], sh2 / chain.sh_signs[2],
                       flex, w0 / chain.wr_signs[0], w1 / chain.wr_signs[1],
                       w2 / chain.wr_signs[2]], -1)
    excess = np.maximum(chain.lo - angles, 0) + np.maximum(angles - chain.hi, 0)
    cand = Candidates(angles=angles, E=E, W=np.broadcast_to(e(C.W), E.shape),
                      violation=excess.sum(-1),
                      reach_gap=np.broadcast_to(C.reach_gap[..., None], w0.shape))
    a, b, g = weights
    t1 = np.broadcast_to(np.sum(C.n1 * ref[0], -1)[..., None], w0.shape)
    n2 = plane_normal(E, e(F), cand.W)
    t2 = np.sum(n2 * e(ref[1]), -1)
    n3 = s * e(C.u) - c * e(C.v)            # normal of S E W = dir x n
    t3 = np.sum(n3 * e(ref[2]), -1)
    return cand, a * t1 + b * t2 + g * t3, np.stack([t1, t2, t3], -1)


def solve_given(chain: ArmChain, S, Rpar, f, p, Rh, psi) -> Candidates:
    """Joint angles for hand rotation ``Rh`` (..., 3, 3) and elbow swivel ``psi`` (...)."""
    C = wrist_circle(chain, S, Rpar, f, p, Rh)
    ref = (np.zeros_like(S),) * 3
    cand, _, _ = on_circle(chain, C, np.asarray(psi)[..., None], p, ref, (0.0, 0.0, 0.0))
    return Candidates(*(getattr(cand, k)[..., 0, :] if getattr(cand, k).ndim > np.ndim(psi) + 1
                        else getattr(cand, k)[..., 0] for k in ("angles", "E", "W", "violation",
                                                                 "reach_gap")))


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


PSI_GRID = np.radians(np.arange(-180.0, 180.0, 10.0))
PSI_COARSE = PSI_GRID                            # 10 degree steps
#: hand-rotation perturbations (rotation vectors), rings of growing angle
DELTAS = np.concatenate([np.zeros((1, 3))] + [
    _sphere_dirs(n) * np.radians(a)
    for a, n in ((12.0, 12), (28.0, 20), (50.0, 26), (80.0, 32), (115.0, 32), (150.0, 32), (180.0, 16))], 0)
G_GOOD = 0.99       # stage 1 result good enough to refine the swivel only
G_FAIR = 0.9        # good enough for a local search without the wide search
FAIR_STARTS = 2     # starts of the local search: stage 1's choice + the best swivel sector
N_STARTS = 6
HOPS = 2
STREAM_ITERS = 5    # pattern-search iterations (from 2 degree steps) from a warm start


def _compose_rotvec(base, delta):
    """Rotation vector of R(base) @ R(delta), broadcasting."""
    from ..model.transforms import rotvec_from_matrix
    return rotvec_from_matrix(matrix_from_rotvec(base) @ matrix_from_rotvec(delta))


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
    #: with ``sequential``: the stage-1 elbow each frame passes on to the next one's
    #: coherent choice (N, 3), and the frames left to the wide search (N,) bool,
    #: whose successor warm starts from them (see :mod:`core.retarget.incremental`)
    chain_elbow: np.ndarray | None = None
    hard: np.ndarray | None = None


def _score(G, viol, gap):
    """Lexicographic: reachable first (then by gap), then within limits (then by excess), then G."""
    return np.where(gap > 1e-9, -20.0 - 100.0 * gap, np.where(viol > 1e-9, -10.0 - viol, G))


class _Problem:
    """N arm problems; evaluates candidate (rotvec, psi) arrays of shape (N, ..., 4),
    with the compiled kernel (:mod:`.kernel`) or the numpy reference."""

    def __init__(self, chain, S, Rpar, f, p, Rh_src, ref, weights, guard=None, packed=None):
        self.chain, self.S, self.Rpar, self.f, self.p = chain, S, Rpar, f, p
        self.Rh_src, self.ref, self.weights, self.guard = Rh_src, ref, weights, guard
        self._pk, self._circle = packed, None

    def take(self, rows):
        pk = self._pk
        if pk is not None:
            pr, cp, flags, fh, hg, hp, tg, tp = pk
            pk = (pr[rows], cp, flags, fh[rows] if flags.any() else fh, hg[rows] if flags[0] else hg, hp,
                  tg[rows] if flags[1] else tg, tp)
        return _Problem(self.chain, self.S[rows], self.Rpar[rows], self.f[rows], self.p[rows],
                        self.Rh_src[rows], tuple(r[rows] for r in self.ref), self.weights,
                        None if self.guard is None else self.guard.take(rows), pk)

    def packed(self):
        """The problems, chain and guards in the kernel's packed layout (built once)."""
        if self._pk is None:
            self._pk = (kernel.pack_problems(self.S, self.Rpar, self.f, self.p, self.Rh_src, self.ref),
                        kernel.pack_chain(self.chain, self.weights),
                        *kernel.pack_guards(self.guard, self.S.shape[0]))
        return self._pk

    def _bx(self, a, shp):
        extra = len(shp) - 1
        return np.broadcast_to(a.reshape(a.shape[:1] + (1,) * extra + a.shape[1:]), shp + a.shape[1:])

    def evaluate(self, X, Rd=None, guarded=True):
        """Score, G, terms, candidates, G less the guards for (rotvec, psi) candidates X (N, ..., 4).

        ``Rd``: the rotation matrices of X[..., :3] when known (numpy path only).
        ``guarded=False`` leaves the guards out (cheap probes that only rank starts)."""
        if kernel.backend() == "numba":
            pr, cp, *g = self.packed()
            shp = X.shape[:-1]
            Xr = np.ascontiguousarray(X.reshape(shp[0], -1, 4), dtype=np.float64)
            out = np.empty(Xr.shape[:2] + (kernel.NCOL,))
            kernel.evaluate(pr, cp, Xr, guarded, *g, out)
            return _unpack(out.reshape(shp + (kernel.NCOL,)))
        shp = X.shape[:-1]
        if Rd is None:
            Rd = matrix_from_rotvec(X[..., :3])
        Bx = lambda a: self._bx(a, shp)  # noqa: E731
        Rh = Bx(self.Rh_src) @ Rd
        C = wrist_circle(self.chain, Bx(self.S), Bx(self.Rpar), Bx(self.f), Bx(self.p), Rh)
        c, G, terms = on_circle(self.chain, C, X[..., 3:4], Bx(self.p),
                                tuple(Bx(r) for r in self.ref), self.weights)
        c = Candidates(*(getattr(c, k)[..., 0, :] if k in ("angles", "E", "W") else getattr(c, k)[..., 0]
                         for k in ("angles", "E", "W", "violation", "reach_gap")))
        G, terms = G[..., 0], terms[..., 0, :]
        Gp = G if self.guard is None or not guarded else G - self.guard.cost(Rh, C.W, c.E, Bx)
        return _score(Gp, c.violation, c.reach_gap), G, terms, c, Gp

    def scores(self, X, Rd=None, guarded=True):
        """The score alone of :meth:`evaluate` (N, ...): for probes that only rank candidates.
        Compiled, X broadcast over the problems (a grid shared by all) is passed once and
        no output rows are written."""
        if kernel.backend() != "numba":
            return self.evaluate(X, Rd=Rd, guarded=guarded)[0]
        pr, cp, *g = self.packed()
        shp = X.shape[:-1]
        Xs = X[:1] if X.strides[0] == 0 else X
        Xr = np.ascontiguousarray(Xs.reshape(Xs.shape[0], -1, 4), dtype=np.float64)
        out = np.empty((shp[0], Xr.shape[1], 1))
        kernel.evaluate(pr, cp, Xr, guarded, *g, out)
        return out.reshape(shp)

    def circle(self):
        """Elbow circles with the source hand orientation, one per problem (numpy path)."""
        if self._circle is None:
            self._circle = wrist_circle(self.chain, self.S, self.Rpar, self.f, self.p, self.Rh_src)
        return self._circle

    def group_best(self, X, groups, n_groups, guarded=True):
        """Per problem the first best-scoring candidate of each group of the candidates X
        (M, 4) shared by all problems (``groups`` (M,) in 0 .. n_groups - 1): (index (N,
        n_groups), score (N, n_groups)), as ``argmax`` within each group of the scores."""
        if kernel.backend() == "numba":
            pr, cp, *g = self.packed()
            return kernel.group_best(pr, cp, np.ascontiguousarray(X, dtype=np.float64),
                                     np.ascontiguousarray(groups, dtype=np.int64), n_groups, guarded, *g)
        n = self.S.shape[0]
        Rd = np.broadcast_to(matrix_from_rotvec(X[:, :3]), (n,) + X.shape[:1] + (3, 3))
        sc = self.scores(np.broadcast_to(X, (n,) + X.shape), Rd=Rd, guarded=guarded)
        picks = np.stack([np.argmax(np.where(groups[None] == q, sc, -np.inf), 1) for q in range(n_groups)], 1)
        return picks, np.take_along_axis(sc, picks, 1)

    def swivel_scores(self, psi):
        """The score alone of :meth:`evaluate_swivels` (N, K)."""
        if kernel.backend() != "numba":
            return self.evaluate_swivels(psi)[0]
        pr, cp, *g = self.packed()
        out = np.empty(psi.shape + (1,))
        kernel.swivels(pr, cp, np.ascontiguousarray(psi, dtype=np.float64), *g, out)
        return out[..., 0]

    def evaluate_swivels(self, psi):
        """As :meth:`evaluate` at swivels psi (N, K) with the source hand orientation."""
        if kernel.backend() == "numba":
            pr, cp, *g = self.packed()
            out = np.empty(psi.shape + (kernel.NCOL,))
            kernel.swivels(pr, cp, np.ascontiguousarray(psi, dtype=np.float64), *g, out)
            return _unpack(out)
        C = self.circle()
        c, G, terms = on_circle(self.chain, C, psi, self.p, self.ref, self.weights)
        Gp = G
        if self.guard is not None:   # the hand does not move with the swivel, the forearm does
            Gp = G - self.guard.cost(C.Rh, C.W, c.E, lambda a: a)
        return _score(Gp, c.violation, c.reach_gap), G, terms, c, Gp


def _unpack(out):
    """The kernel's output rows (..., NCOL) as (score, G, terms, Candidates, G less the guards)."""
    k = kernel
    c = Candidates(angles=out[..., k.C_ANG:k.C_ANG + 7], E=out[..., k.C_E:k.C_E + 3],
                   W=out[..., k.C_W:k.C_W + 3], violation=out[..., k.C_VIOL], reach_gap=out[..., k.C_GAP])
    return out[..., k.C_SCORE], out[..., k.C_G], out[..., k.C_T:k.C_T + 3], c, out[..., k.C_GP]


def _grid(rv, psi):
    """All (rotvec, psi) combinations, (len(rv) * len(psi), 4)."""
    R, P = np.broadcast_arrays(rv[:, None, :], psi[None, :, None])
    return np.concatenate([R, P[..., :1]], -1).reshape(-1, 4)


def compass(prob: _Problem, x, score, iters, step0, min_step):
    """Compass pattern search on (rotvec, psi) from starts x (n, 4), one per problem.

    ``score(sub, X, rows)`` gives (soft, hard) (n', m) for candidates X (n', m, 4) of the
    problems ``rows`` (``sub`` = those problems): the search walks on ``soft`` (moving
    to the best of the eight +- steps when it gains more than 1e-12, else halving the
    steps) and returns the point with the best ``hard`` value it visited and that value
    (the start's where none beats it).  A row stops once its steps fall below
    ``min_step`` degrees.  Used by :func:`_refine` and by the joint-space smoothing
    (:func:`.continuity.track`).
    """
    n = x.shape[0]
    x = x.copy()
    step = np.tile(np.radians([step0, step0, step0, step0 / 2]), (n, 1))
    moves = np.concatenate([np.eye(4), -np.eye(4)], 0)
    soft, hard = (v[:, 0] for v in score(prob, x[:, None], np.arange(n)))
    bx, bs = x.copy(), hard.copy()
    act = np.arange(n)
    for _ in range(iters):
        act = act[step[act, 0] > np.radians(min_step)]
        if act.size == 0:
            break
        sub = prob if act.size == n else prob.take(act)
        X = x[act, None, :] + moves[None] * step[act, None, :]
        sft, h = score(sub, X, act)
        r = np.arange(act.size)
        k = np.argmax(sft, 1)
        imp = sft[r, k] > soft[act] + 1e-12
        x[act[imp]] = X[imp, k[imp]]
        soft[act[imp]] = sft[r, k][imp]
        step[act] = np.where(imp[:, None], step[act], step[act] * 0.5)
        kh = np.argmax(h, 1)
        better = h[r, kh] > bs[act]
        bx[act[better]] = X[better, kh[better]]
        bs[act[better]] = h[r, kh][better]
    return bx, bs


def _refine(prob: _Problem, x, iters, penalty=4.0, step0=8.0, min_step=0.05):
    """Compass pattern search (:func:`compass`) on (rotvec, psi) from starts x (n, 4).

    The search walks on G (less the head guard's cost) minus ``penalty`` x limit
    excess, so it can slide along joint-limit boundaries; it returns the best
    *feasible* point it visited (or the least infeasible one when it found
    none).  A row stops once its steps fall below ``min_step`` degrees.
    """
    if kernel.backend() == "numba":
        pr, cp, *g = prob.packed()
        return kernel.refine(pr, cp, np.ascontiguousarray(x, dtype=np.float64), iters, penalty, step0,
                             min_step, np.zeros((0, 7)), 0.0, *g)

    def score(sub, X, rows):
        hard, G, _, c, Gp = sub.evaluate(X)
        return Gp - penalty * c.violation - 100.0 * c.reach_gap, hard
    return compass(prob, x, score, iters, step0, min_step)


def _refine_swivel(prob: _Problem, psi):
    """Refine the swivel alone (hand rotation fixed) on precomputed circles: two
    dense passes around the grid choice, +-10 deg at 1 deg, then +-1 deg at
    0.1 deg (the objective is smooth in psi; two calls instead of a search loop)."""
    psi = psi.copy()
    for half, n in ((np.radians(10.0), 21), (np.radians(1.0), 21)):
        P = psi[:, None] + np.linspace(-half, half, n)[None]
        sc = prob.swivel_scores(P)
        k = np.argmax(sc, 1)
        psi = P[np.arange(psi.size), k]
        best = sc[np.arange(psi.size), k]
    return psi, best


def solve(chain: ArmChain, S, Rpar, f, p, Rh_src, ref, weights=(0.8, 0.15, 0.05),
          sequential=False, prev_elbow=None, refine_iters=12, breaks=None,
          guard: Guards | None = None, local_from=None, prev_elbows=None,
          prev_x=None, g_good=G_GOOD) -> ArmSolution:
    """Solve N frames.  ``Rh_src`` (N,3,3) is the source's world hand rotation.

    Stage 1: hand orientation of the source, swivel on a 10 degree grid; frames
    with G >= ``G_GOOD`` then refine the swivel only, frames with G >= ``G_FAIR``
    run a local pattern search on all four parameters.  Stage 2 (frames that
    are infeasible or still below ``G_FAIR``): hand rotations on rings up to 180
    degrees x swivel every 10 degrees, the best ``N_STARTS`` diverse starts
    refined, then ``HOPS`` rounds of basin hopping around the best point.

    ``sequential=False`` solves every frame independently (the paper).  With
    ``sequential=True`` the frames are consecutive and the elbow is made
    coherent over time: among near-equal swivels (G within ``NEAR_EQUAL``) each
    frame takes the one nearest the previous frame's elbow (``prev_elbow`` (3,)
    for the frame before the first, if known); hard frames warm start from the
    previous frame's solution.
    ``breaks`` (N,) bool marks frames that start a new sequence (no predecessor).
    ``guard`` (optional) keeps the hand from going deeper into the head than in
    the source: penetration is subtracted from G while searching.
    ``local_from`` (N, 4) (rotvec, psi): only refine locally from there (used to
    follow a solution while the end effector's offset changes a little).
    ``prev_elbows`` (N, 3): where finite, the elbow of the frame just before
    (known from outside, e.g. a direct-copy frame between solved ones).
    ``prev_x`` (4,): the (rotvec, psi) solution of the frame before the first,
    a warm start for a hard first frame (streaming).
    ``g_good``: stage 1 results at least this good are kept without searching
    rotated hands (lower = faster, G a little lower).
    """
    N = S.shape[0]
    breaks = np.zeros(N, bool) if breaks is None else np.asarray(breaks, bool)
    prob = _Problem(chain, S, Rpar, f, p, Rh_src, ref, weights, guard)
    if local_from is not None:
        x, _ = _refine(prob, np.asarray(local_from, dtype=np.float64), refine_iters, step0=1.0)
        return _finish(chain, prob, x)
    # --- stage 1 ----------------------------------------------------------
    sc1, G1, _, c1, _ = prob.evaluate_swivels(np.broadcast_to(PSI_GRID, (N, PSI_GRID.size)))
    k1 = np.argmax(sc1, 1)
    if sequential:
        ext = np.full((N, 3), np.nan) if prev_elbows is None else np.array(prev_elbows, dtype=np.float64)
        if prev_elbow is not None and not np.isfinite(ext[0]).all():
            ext[0] = prev_elbow
        k1 = _coherent_choice(chain, sc1, c1.E, ext, breaks)
    x = np.concatenate([np.zeros((N, 3)), PSI_GRID[k1][:, None]], 1)
    best = sc1[np.arange(N), k1]
    # --- stage 3 for the good frames: swivel only, hand orientation exact --
    x[:, 3], best = _refine_swivel(prob, x[:, 3])
    good = best >= g_good
    # --- other frames: local search on all four parameters, sliding into the
    # feasible set from the least-violating swivel where stage 1 found none
    fair = ~good
    if fair.any() and sequential and prev_x is not None and N == 1:
        # streaming: the previous frame's solution is the natural second start;
        # refine only where it (or the frame's own result) leaves room to gain
        px = np.asarray(prev_x, dtype=np.float64)
        sp, *_ = prob.evaluate(px[None])
        if sp[0] > best[0] + 1e-3 or best[0] < G_FAIR:
            starts = np.stack([x[0], px])[None]
            xf, sf = _best_of_starts(prob, starts, STREAM_ITERS, step0=2.0)
            if sf[0] > best[0]:
                x[0], best[0] = xf[0], sf[0]
        good[0] = best[0] >= G_FAIR
        fair[:] = False
    if fair.any():
        i_f = np.nonzero(fair)[0]
        sub = prob.take(i_f)
        # starts: the stage 1 choice and, from a ring of small hand rotations x all
        # swivels, the best candidates of the three swivel sectors
        ring = np.concatenate([np.zeros((1, 3)), _sphere_dirs(12) * np.radians(15.0)], 0)
        Xr = _grid(ring, PSI_GRID)                                         # (13*36, 4)
        sector = (np.arange(Xr.shape[0]) % PSI_GRID.size) * 3 // PSI_GRID.size   # 0, 1, 2
        picks, pick_sc = sub.group_best(Xr, sector, 3, guarded=False)
        # where no rotated hand beats the swivel-refined stage 1, keep it
        keep = (pick_sc.max(1) <= best[i_f] + 1e-3) & (best[i_f] >= G_FAIR)
        good[i_f[keep]] = True
        run = ~keep
        if run.any():
            i_r = i_f[run]
            order = np.argsort(-pick_sc[run], 1)[:, :FAIR_STARTS - 1]
            picks = picks[run]
            starts = np.concatenate([x[i_r, None], Xr[np.take_along_axis(picks, order, 1)]], 1)
            xf, sf = _best_of_starts(sub.take(np.nonzero(run)[0]), starts, refine_iters)
            imp = sf > best[i_r]
            x[i_r[imp]], best[i_r[imp]] = xf[imp], sf[imp]
            good[i_r[best[i_r] >= G_FAIR]] = True
    # --- stage 2 + 3 for the others ----------------------------------------
    bad = np.nonzero(~good)[0]
    coherence = (c1.E[np.arange(N), k1], ~good) if sequential else (None, None)
    if bad.size and sequential:
        # consecutive hard frames: warm start from the previous frame's solution,
        # the wide search only where that fails
        warm = bad[1:][(np.diff(bad) == 1) & ~breaks[bad[1:]]]
        if prev_x is not None and bad[0] == 0:
            xs, ss = _refine(prob.take([0, 0]), np.stack([np.asarray(prev_x, dtype=np.float64), x[0]]),
                             refine_iters)
            k = int(np.argmax(ss))
            if ss[k] > best[0]:
                x[0], best[0] = xs[k], ss[k]
            if best[0] >= G_FAIR:
                bad = bad[1:]
        cold = np.setdiff1d(bad, warm)
        if cold.size:
            x[cold], best[cold] = _wide_chunked(prob, cold, x, best, refine_iters)
        for j in warm:                      # in order: frame j - 1 is already solved
            xs, ss = _refine(prob.take([j, j]), np.stack([x[j - 1], x[j]]), STREAM_ITERS, step0=2.0)
            k = int(np.argmax(ss))
            if ss[k] > best[j]:
                x[j], best[j] = xs[k], ss[k]
            if best[j] < -1.0:       # the warm start found nothing feasible: search wide
                xi, bi = _wide_search(prob.take([j]), x[[j]], best[[j]], refine_iters)
                x[j], best[j] = xi[0], bi[0]
    elif bad.size:
        x[bad], best[bad] = _wide_chunked(prob, bad, x, best, refine_iters)
    sol = _finish(chain, prob, x)
    sol.chain_elbow, sol.hard = coherence
    return sol


def _finish(chain, prob, x) -> ArmSolution:
    sc, G, terms, c, _ = prob.evaluate(x)
    clamped = c.violation > 1e-9
    angles = np.clip(c.angles, chain.lo, chain.hi)
    return ArmSolution(angles=angles, G=G, terms=terms, E=c.E, violation=c.violation,
                       unreachable=c.reach_gap > 1e-7, clamped=clamped, rotvec=x[:, :3], psi=x[:, 3])


def _best_of_starts(sub: _Problem, starts, iters, step0=8.0):
    """Refine M starts per problem (n, M, 4); the best refined point per problem."""
    n, M = starts.shape[:2]
    xs, ss = _refine(sub.take(np.repeat(np.arange(n), M)), starts.reshape(-1, 4), iters, step0=step0)
    ss = ss.reshape(n, M)
    j = np.argmax(ss, 1)
    return xs.reshape(n, M, 4)[np.arange(n), j], ss[np.arange(n), j]


def _aligned_rotvecs(sub: _Problem, n_twist=12):
    """Hand rotations (relative to the source) pointing f along S->goal, twisted."""
    a = normalize(sub.f)
    b = normalize(sub.p - sub.S)
    R0 = _rotation_a_to_b(a, b)                                           # (n, 3, 3)
    tw = np.linspace(-np.pi, np.pi, n_twist, endpoint=False)
    Rt = matrix_from_rotvec(b[:, None, :] * tw[None, :, None])            # (n, T, 3, 3)
    from ..model.transforms import rotvec_from_matrix
    Rrel = np.swapaxes(sub.Rh_src, -1, -2)[:, None] @ Rt @ R0[:, None]
    return rotvec_from_matrix(Rrel)


def _wide_chunked(prob, rows, x, best, iters, chunk=48):
    """:func:`_wide_search` on ``rows`` in chunks that bound the memory used."""
    xs, bs = x[rows].copy(), best[rows].copy()
    for a in range(0, rows.size, chunk):
        r = rows[a:a + chunk]
        xs[a:a + chunk], bs[a:a + chunk] = _wide_search(prob.take(r), x[r], best[r], iters)
    return xs, bs


def _wide_search(sub: _Problem, x, best, iters):
    """Hand rotations on rings up to 180 degrees x swivels, diverse multi-start refinement,
    then basin hopping around the best point.  x (n, 4), best (n,)."""
    n = x.shape[0]
    x, best = x.copy(), best.copy()
    X2 = _grid(DELTAS, PSI_COARSE)                                       # (C, 4)
    Rd = np.broadcast_to(matrix_from_rotvec(X2[:, :3]), (n,) + X2.shape[:1] + (3, 3))
    sc2 = sub.scores(np.broadcast_to(X2, (n,) + X2.shape), Rd=Rd)
    # diverse starts: the best swivel of each hand rotation, then the best rotations
    nd, npsi = DELTAS.shape[0], PSI_COARSE.size
    per = sc2.reshape(n, nd, npsi)
    kp = np.argmax(per, 2)                                               # (n, nd)
    top_d = np.argsort(-np.take_along_axis(per, kp[..., None], 2)[..., 0], 1)[:, :N_STARTS]
    top = top_d * npsi + np.take_along_axis(kp, top_d, 1)                # (n, M)
    starts = np.concatenate([X2[top], x[:, None]], 1)                    # + the earlier choice
    # near the edge of the workspace only a hand pointing along S->goal reaches:
    # add those orientations (twisted about that line) as starts too
    al = _aligned_rotvecs(sub)                                           # (n, T, 3)
    Xa = np.concatenate([np.repeat(al, npsi, 1),
                         np.tile(PSI_COARSE, al.shape[1])[None, :, None].repeat(n, 0)], 2)
    sca = sub.scores(Xa)
    ka = np.argsort(-sca, 1)[:, :2]
    starts = np.concatenate([starts, np.take_along_axis(Xa, ka[..., None], 1)], 1)
    xb, sb = _best_of_starts(sub, starts, iters)
    imp = sb > best
    x[imp], best[imp] = xb[imp], sb[imp]
    for hop in range(HOPS):
        ring = _sphere_dirs(24) * np.radians(15.0 / (hop + 1))          # (R, 3)
        rot = _compose_rotvec(np.broadcast_to(x[:, None, :3], (n, ring.shape[0], 3)),
                              np.broadcast_to(ring, (n, ring.shape[0], 3)))
        cand = np.concatenate([
            np.broadcast_to(rot[:, :, None, :], (n, ring.shape[0], npsi, 3)).reshape(n, -1, 3),
            np.broadcast_to(PSI_COARSE[None, None, :, None], (n, ring.shape[0], npsi, 1)).reshape(n, -1, 1)], 2)
        sc3 = sub.scores(cand)
        top = np.argsort(-sc3, 1)[:, :2]
        xb, sb = _best_of_starts(sub, np.take_along_axis(cand, top[..., None], 1), iters)
        imp = sb > best
        x[imp], best[imp] = xb[imp], sb[imp]
    return x, best


NEAR_EQUAL = 0.002   # G difference below which two swivels count as equally good


def _coherent_choice(chain, sc, E, ext, breaks):
    """Per frame, among the grid swivels whose score is within ``NEAR_EQUAL`` of the
    best, the one whose elbow is nearest the previous frame's: ``ext[t]`` when finite
    (known from outside), else the elbow chosen for frame t - 1 unless ``breaks[t]``.
    Never trades G for smoothness beyond that tolerance, so the arm does not lag.
    Compiled (:func:`.kernel.coherent_choice`, the same arithmetic) unless the numpy
    reference is selected."""
    if kernel.backend() == "numba":
        c = np.ascontiguousarray
        return kernel.coherent_choice(c(sc, dtype=np.float64), c(E, dtype=np.float64),
                                      c(ext, dtype=np.float64), c(breaks, dtype=np.bool_), NEAR_EQUAL)
    N = sc.shape[0]
    k = np.argmax(sc, 1)
    best = sc[np.arange(N), k]
    prevE = None
    for t in range(N):
        if np.isfinite(ext[t]).all():
            prevE = ext[t]
        elif breaks[t] or t == 0:
            prevE = None
        if prevE is not None and best[t] > -1.0:
            ok = sc[t] >= best[t] - NEAR_EQUAL
            d2 = np.where(ok, np.sum((E[t] - prevE) ** 2, -1), np.inf)
            k[t] = int(np.argmin(d2))
        prevE = E[t, k[t]]
    return k

# --------------------------------------------------------------------------
# convenience: whole-DOF interface
# --------------------------------------------------------------------------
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
    if not hand_points_mask(character, side)[k]:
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


# --------------------------------------------------------------------------
# the paper's brute-force search (baseline)
# --------------------------------------------------------------------------
def _rotation_a_to_b(a, b):
    """Smallest rotation taking unit a to unit b (..., 3) -> (..., 3, 3)."""
    axis = cross3(a, b)
    s = np.linalg.norm(axis, axis=-1)
    c = np.sum(a * b, -1)
    ang = np.arctan2(s, c)
    fallback = cross3(a, np.array([1.0, 0.0, 0.0]))
    fallback = np.where(np.linalg.norm(fallback, axis=-1, keepdims=True) < 1e-6,
                        cross3(a, np.array([0.0, 1.0, 0.0])), fallback)
    axis = np.where((s > 1e-12)[..., None], axis, fallback)
    return matrix_from_rotvec(normalize(axis) * ang[..., None])


def brute_force(chain: ArmChain, S, Rpar, f, p, ref, weights=(0.8, 0.15, 0.05),
                n_d2=20, n_psi=36, n_phi=36, n_tau=12):
    """The paper's exhaustive search over d2 = |EF|, psi (circle o1), phi (circle o2).

    One problem at a time (S (3,), Rpar (3,3), f (3,), p (3,), ref normals (3,) each).
    For every (d2, psi, phi) the hand twist about W-F is taken from a grid of
    ``n_tau`` values plus the value that best aligns n1.  Returns
    ``(best_G, angles (7,), feasible)``.
    """
    l1, l2 = chain.l1, chain.l2
    h = float(np.linalg.norm(f))
    SF = p - S
    d1 = float(np.linalg.norm(SF))
    lo = max(abs(d1 - l1), abs(h - l2))
    hi = min(d1 + l1, l2 + h)
    if hi <= lo or d1 < 1e-9:
        return -np.inf, None, False
    d2 = np.linspace(lo, hi, n_d2 + 2)[1:-1]
    psi = np.linspace(-np.pi, np.pi, n_psi, endpoint=False)
    phi = np.linspace(-np.pi, np.pi, n_phi, endpoint=False)
    D2, PSI, PHI = np.meshgrid(d2, psi, phi, indexing="ij")
    D2, PSI, PHI = D2.ravel(), PSI.ravel(), PHI.ravel()

    def circle(A, B, r_from_a, r_from_b, ang, ref_dir):
        """Points X with |AX| = r_from_a, |BX| = r_from_b at swivel ang about A-B."""
        AB = B - A
        dab = np.linalg.norm(AB, axis=-1, keepdims=True)
        n = AB / dab
        ca = np.clip((dab[..., 0] ** 2 + r_from_a ** 2 - r_from_b ** 2) / (2 * dab[..., 0] * r_from_a), -1, 1)
        u = normalize(ref_dir - np.sum(ref_dir * n, -1, keepdims=True) * n)
        v = cross3(n, u)
        return A + (r_from_a * ca)[..., None] * n + (r_from_a * np.sqrt(1 - ca * ca))[..., None] * (
            np.cos(ang)[..., None] * u + np.sin(ang)[..., None] * v)

    down = Rpar @ np.array([0.0, -0.7, -0.714])
    Sb = np.broadcast_to(S, D2.shape + (3,))
    Fb = np.broadcast_to(p, D2.shape + (3,))
    E = circle(Sb, Fb, l1, D2, PSI, np.broadcast_to(down, D2.shape + (3,)))
    W = circle(E, Fb, l2, np.full_like(D2, h), PHI, np.broadcast_to(down, D2.shape + (3,)))
    # hand rotations taking f to W->F, twisted about W->F
    b = normalize(Fb - W)
    a = np.broadcast_to(normalize(f), b.shape)
    R0 = _rotation_a_to_b(a, b)
    v = np.einsum("...ij,j->...i", R0, chain.n1_local)
    vperp = v - np.sum(v * b, -1, keepdims=True) * b
    A = np.sum(vperp * ref[0], -1)
    B = np.sum(cross3(b, vperp) * ref[0], -1)
    taus = np.concatenate([np.linspace(-np.pi, np.pi, n_tau, endpoint=False)[None].repeat(D2.size, 0),
                           np.arctan2(B, A)[:, None]], 1)                      # (M, T)
    Rt = matrix_from_rotvec(b[:, None, :] * taus[..., None])                   # (M, T, 3, 3)
    Rh = Rt @ R0[:, None]
    # closed-form angles for these (E, W, Rh): reuse solve_given with the swivel of E about S-W
    Wb = np.broadcast_to(W[:, None], Rh.shape[:2] + (3,))
    SWn = normalize(Wb - S)
    ref_s = np.einsum("ij,j->i", Rpar, np.array([0.0, -0.7, -0.714]))
    u = ref_s - np.sum(ref_s * SWn, -1, keepdims=True) * SWn
    u = normalize(u)
    vv = cross3(SWn, u)
    e = np.broadcast_to(E[:, None], Wb.shape) - S
    psi_sw = np.arctan2(np.sum(e * vv, -1), np.sum(e * u, -1))
    fb = np.broadcast_to(f, Wb.shape)
    pb = np.broadcast_to(p, Wb.shape)
    c = solve_given(chain, np.broadcast_to(S, Wb.shape), np.broadcast_to(Rpar, Wb.shape[:-1] + (3, 3)),
                    fb, pb, Rh, psi_sw)
    G, _ = objective(chain, c, np.broadcast_to(S, Wb.shape), Rh, pb,
                     tuple(np.broadcast_to(r, Wb.shape) for r in ref), weights)
    feas = (c.violation <= 1e-9) & (c.reach_gap <= 1e-9)
    if not feas.any():
        return -np.inf, None, False
    Gf = np.where(feas, G, -np.inf)
    k = np.unravel_index(np.argmax(Gf), Gf.shape)
    return float(Gf[k]), c.angles[k], True
