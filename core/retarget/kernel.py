"""Compiled candidate evaluation of the arm IK (numba), beside the numpy reference.

One candidate of :mod:`.armik` is a hand rotation relative to the source's
(rotation vector r) and an elbow swivel psi.  :func:`evaluate` fuses what the
numpy path does in ~200 array operations -- the rotation (Rodrigues), the
wrist and elbow circle (:func:`.armik.wrist_circle`), the closed-form joint
angles on it (:func:`.armik.on_circle`), joint-limit excess, reach gap, the
objective G and its terms, the head and torso guards (:mod:`.guards`) and the
lexicographic score -- into one loop over problems and candidates;
:func:`swivels` evaluates many swivels on one circle per problem (stage 1 and
the swivel refinement), and :func:`refine` runs the whole compass pattern
search of :func:`.armik._refine` per problem in compiled code.

Which path runs: :func:`backend` -- ``"numba"`` (default) or ``"numpy"`` (the
reference), from the environment variable ``SIGNRETARGET_KERNEL`` at import,
changed with :func:`set_backend`.  Both give the same choices; angles agree
to ~1e-12 rad (floating-point order differs; ``tests/test_kernel.py``).

Compiled functions are cached on disk (``cache=True``), in the folder
:mod:`core.numba_setup` settles (next to this file, numba's per-user cache, or a
temporary folder on a read-only install without a home).  :func:`warm_up` compiles (or loads) everything; the
app calls it in the background at start-up.

Packed layouts (float64): a problem row (36) is S, R_parent (row-major), f, p,
R_h source, n1', n2', n3'; the chain (30) is l1, l2, d_min, d_max, lo (7),
hi (7), shoulder signs (3), wrist signs (3), n1 local (3), (alpha, beta,
gamma); an output row (:data:`NCOL`) is score, G, terms (3), limit excess,
reach gap, G less the guards, angles (7), E (3), W (3).  Units: metres,
radians.
"""

from __future__ import annotations

import numpy as np

from ..model.volumes import FOREARM_SAMPLES, ROUNDNESS
from .kernel_base import backend, njit, set_backend  # noqa: F401  (backend, set_backend: the switch lives there)

NCOL = 21
C_SCORE, C_G, C_T, C_VIOL, C_GAP, C_GP, C_ANG, C_E, C_W = 0, 1, 2, 5, 6, 7, 8, 15, 18
_REF = (0.0, -0.7, -0.714)          # armik._SWIVEL_REF
_REF2 = (1.0, 0.0, 0.0)             # armik._SWIVEL_REF2
_FORE = FOREARM_SAMPLES
_E_BOX = 2.0 / ROUNDNESS            # exponent of the rounded box (core.model.volumes)
_S_BOX = ROUNDNESS / 2.0


# --------------------------------------------------------------------------
# packing (numpy side)
# --------------------------------------------------------------------------
def pack_chain(chain, weights) -> np.ndarray:
    """The chain's constants and G's weights as one (30,) array."""
    return np.concatenate([[chain.l1, chain.l2, chain.d_min, chain.d_max], chain.lo, chain.hi,
                           chain.sh_signs, chain.wr_signs, chain.n1_local,
                           np.asarray(weights, dtype=np.float64)]).astype(np.float64)


def pack_problems(S, Rpar, f, p, Rh_src, ref) -> np.ndarray:
    """Problem rows (n, 36) from the arrays of :class:`.armik._Problem`."""
    n = S.shape[0]
    return np.ascontiguousarray(np.concatenate(
        [S, Rpar.reshape(n, 9), f, p, Rh_src.reshape(n, 9), ref[0], ref[1], ref[2]], 1), dtype=np.float64)


def pack_guards(guards, n):
    """(flags (2,) int, fh (n, P, 3), head rows (n, 14), head constants (4,), torso rows
    (n, 15), torso constants (7,)) from a :class:`.guards.Guards` (or None)."""
    flags = np.zeros(2, np.int64)
    fh = np.zeros((1, 0, 3))
    hg, hp = np.zeros((1, 14)), np.zeros(4)
    tg, tp = np.zeros((1, 15)), np.zeros(7)
    h = None if guards is None else guards.head
    t = None if guards is None else guards.torso
    if h is not None:
        flags[0] = 1
        fh = h.fh
        hg = np.empty((n, 14))
        hg[:, :3], hg[:, 3:12], hg[:, 12], hg[:, 13] = h.centre, h.R.reshape(n, 9), h.allow, h.active
        hp = np.concatenate([h.radii, [h.weight]])
    if t is not None:
        flags[1] = 1
        fh = t.fh
        tg = np.empty((n, 15))
        tg[:, :3], tg[:, 3:12], tg[:, 12], tg[:, 13], tg[:, 14] = (t.origin, t.R.reshape(n, 9), t.allow_hand,
                                                                   t.allow_fore, t.active)
        tp = np.concatenate([t.centre, t.half, [t.weight]])
    c = np.ascontiguousarray
    return (flags, c(fh, dtype=np.float64), c(hg, dtype=np.float64), c(hp, dtype=np.float64),
            c(tg, dtype=np.float64), c(tp, dtype=np.float64))


# --------------------------------------------------------------------------
# compiled pieces
# --------------------------------------------------------------------------
@njit(cache=True, nogil=True)
def _clip(x, lo, hi):
    return lo if x < lo else (hi if x > hi else x)


@njit(cache=True, nogil=True)
def _rotation(pr, r0, r1, r2, Rh):
    """Rh = R_h source @ R(r) (Rodrigues, as transforms.matrix_from_rotvec)."""
    ang = np.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    if ang > 1e-12:
        x, y, z = r0 / ang, r1 / ang, r2 / ang
    else:
        x, y, z = 1.0, 0.0, 0.0
    c, s = np.cos(ang), np.sin(ang)
    C = 1.0 - c
    D = ((c + x * x * C, x * y * C - z * s, x * z * C + y * s),
         (y * x * C + z * s, c + y * y * C, y * z * C - x * s),
         (z * x * C - y * s, z * y * C + x * s, c + z * z * C))
    for a in range(3):
        for b in range(3):
            Rh[a, b] = pr[18 + 3 * a] * D[0][b] + pr[19 + 3 * a] * D[1][b] + pr[20 + 3 * a] * D[2][b]


@njit(cache=True, nogil=True)
def _source_rotation(pr, Rh):
    for a in range(3):
        for b in range(3):
            Rh[a, b] = pr[18 + 3 * a + b]


@njit(cache=True, nogil=True)
def _circle(pr, cp, Rh, ci):
    """The wrist and elbow circle for hand rotation Rh: fills ``ci`` [0:28]:
    W 0:3, n 3:6, u 6:9, v 9:12, Lu 12:15, Lv 15:18, Ln 18:21, ca, sa, flex, gap,
    cos and sin of flex, t1 (n1 . n1')."""
    l1, l2 = cp[0], cp[1]
    sw0 = (pr[15] - (Rh[0, 0] * pr[12] + Rh[0, 1] * pr[13] + Rh[0, 2] * pr[14])) - pr[0]
    sw1 = (pr[16] - (Rh[1, 0] * pr[12] + Rh[1, 1] * pr[13] + Rh[1, 2] * pr[14])) - pr[1]
    sw2 = (pr[17] - (Rh[2, 0] * pr[12] + Rh[2, 1] * pr[13] + Rh[2, 2] * pr[14])) - pr[2]
    d = np.sqrt(sw0 * sw0 + sw1 * sw1 + sw2 * sw2)
    dc = _clip(d, cp[2], cp[3])
    dd = max(d, 1e-12)
    ci[3], ci[4], ci[5] = sw0 / dd, sw1 / dd, sw2 / dd
    for a in range(3):
        ci[a] = pr[a] + ci[3 + a] * dc
    ca = _clip((dc * dc + l1 * l1 - l2 * l2) / (2 * dc * l1), -1.0, 1.0)
    ci[21], ci[22] = ca, np.sqrt(1.0 - ca * ca)
    ci[23] = np.pi - np.arccos(_clip((l1 * l1 + l2 * l2 - dc * dc) / (2 * l1 * l2), -1.0, 1.0))
    ci[24] = abs(d - dc)
    ci[25], ci[26] = np.cos(ci[23]), np.sin(ci[23])
    for a in range(3):     # Ln = Rpar^T n
        ci[18 + a] = pr[3 + a] * ci[3] + pr[6 + a] * ci[4] + pr[9 + a] * ci[5]
    k = ci[18] * _REF[0] + ci[19] * _REF[1] + ci[20] * _REF[2]
    lu0, lu1, lu2 = _REF[0] - k * ci[18], _REF[1] - k * ci[19], _REF[2] - k * ci[20]
    nl = np.sqrt(lu0 * lu0 + lu1 * lu1 + lu2 * lu2)
    if not nl > 1e-6:
        k = ci[18] * _REF2[0] + ci[19] * _REF2[1] + ci[20] * _REF2[2]
        lu0, lu1, lu2 = _REF2[0] - k * ci[18], _REF2[1] - k * ci[19], _REF2[2] - k * ci[20]
        nl = np.sqrt(lu0 * lu0 + lu1 * lu1 + lu2 * lu2)
    nl = max(nl, 1e-12)
    ci[12], ci[13], ci[14] = lu0 / nl, lu1 / nl, lu2 / nl
    ci[15] = ci[19] * ci[14] - ci[20] * ci[13]
    ci[16] = ci[20] * ci[12] - ci[18] * ci[14]
    ci[17] = ci[18] * ci[13] - ci[19] * ci[12]
    for a in range(3):     # u = Rpar Lu, v = Rpar Lv
        ci[6 + a] = pr[3 + 3 * a] * ci[12] + pr[4 + 3 * a] * ci[13] + pr[5 + 3 * a] * ci[14]
        ci[9 + a] = pr[3 + 3 * a] * ci[15] + pr[4 + 3 * a] * ci[16] + pr[5 + 3 * a] * ci[17]
    t1 = 0.0
    for a in range(3):
        t1 += (Rh[a, 0] * cp[24] + Rh[a, 1] * cp[25] + Rh[a, 2] * cp[26]) * pr[27 + a]
    ci[27] = t1


@njit(cache=True, nogil=True)
def _on_circle(pr, cp, Rh, ci, psi, o):
    """Angles, E, W, limit excess, reach gap, G and terms at swivel psi: fills the output row o."""
    c, s = np.cos(psi), np.sin(psi)
    ca, sa, flex = ci[21], ci[22], ci[23]
    lu, lv, ln, u, v, nn = ci[12:15], ci[15:18], ci[18:21], ci[6:9], ci[9:12], ci[3:6]
    Lx0, Lx1, Lx2 = c * lv[0] - s * lu[0], c * lv[1] - s * lu[1], c * lv[2] - s * lu[2]
    Ly0 = -(ca * ln[0] + sa * (c * lu[0] + s * lv[0]))
    Ly1 = -(ca * ln[1] + sa * (c * lu[1] + s * lv[1]))
    Ly2 = -(ca * ln[2] + sa * (c * lu[2] + s * lv[2]))
    x0, x1, x2 = c * v[0] - s * u[0], c * v[1] - s * u[1], c * v[2] - s * u[2]
    y0 = -(ca * nn[0] + sa * (c * u[0] + s * v[0]))
    y1 = -(ca * nn[1] + sa * (c * u[1] + s * v[1]))
    y2 = -(ca * nn[2] + sa * (c * u[2] + s * v[2]))
    for a in range(3):
        o[C_W + a] = ci[a]
    o[C_E], o[C_E + 1], o[C_E + 2] = pr[0] + cp[0] * -y0, pr[1] + cp[0] * -y1, pr[2] + cp[0] * -y2
    lz0 = Lx1 * Ly2 - Lx2 * Ly1
    z0, z1, z2 = x1 * y2 - x2 * y1, x2 * y0 - x0 * y2, x0 * y1 - x1 * y0
    T00 = x0 * Rh[0, 0] + x1 * Rh[1, 0] + x2 * Rh[2, 0]
    T10 = y0 * Rh[0, 0] + y1 * Rh[1, 0] + y2 * Rh[2, 0]
    T11 = y0 * Rh[0, 1] + y1 * Rh[1, 1] + y2 * Rh[2, 1]
    T12 = y0 * Rh[0, 2] + y1 * Rh[1, 2] + y2 * Rh[2, 2]
    T20 = z0 * Rh[0, 0] + z1 * Rh[1, 0] + z2 * Rh[2, 0]
    T21 = z0 * Rh[0, 1] + z1 * Rh[1, 1] + z2 * Rh[2, 1]
    T22 = z0 * Rh[0, 2] + z1 * Rh[1, 2] + z2 * Rh[2, 2]
    cf, sf = ci[25], ci[26]
    m10 = cf * T10 - sf * T20
    m20 = sf * T10 + cf * T20
    m11 = cf * T11 - sf * T21
    m12 = cf * T12 - sf * T22
    ang = (np.arctan2(Ly2, Ly1) / cp[18], np.arcsin(_clip(-Ly0, -1.0, 1.0)) / cp[19],
           np.arctan2(lz0, Lx0) / cp[20], flex, np.arctan2(-m20, T00) / cp[21],
           np.arcsin(_clip(m10, -1.0, 1.0)) / cp[22], np.arctan2(-m12, m11) / cp[23])
    viol = 0.0
    for j in range(7):
        o[C_ANG + j] = ang[j]
        viol += max(cp[4 + j] - ang[j], 0.0) + max(ang[j] - cp[11 + j], 0.0)
    # n2: normal of E F W, n3 = s u - c v
    e0, e1, e2 = pr[15] - o[C_E], pr[16] - o[C_E + 1], pr[17] - o[C_E + 2]
    w0, w1, w2 = ci[0] - o[C_E], ci[1] - o[C_E + 1], ci[2] - o[C_E + 2]
    n0, n1, n2 = e1 * w2 - e2 * w1, e2 * w0 - e0 * w2, e0 * w1 - e1 * w0
    nn = max(np.sqrt(n0 * n0 + n1 * n1 + n2 * n2), 1e-12)
    t2 = (n0 / nn) * pr[30] + (n1 / nn) * pr[31] + (n2 / nn) * pr[32]
    t3 = 0.0
    for a in range(3):
        t3 += (s * ci[6 + a] - c * ci[9 + a]) * pr[33 + a]
    t1 = ci[27]
    o[C_T], o[C_T + 1], o[C_T + 2] = t1, t2, t3
    o[C_VIOL], o[C_GAP] = viol, ci[24]
    o[C_G] = cp[27] * t1 + cp[28] * t2 + cp[29] * t3


@njit(cache=True, nogil=True)
def _ellipsoid_depth(x0, x1, x2, r):
    """character.ellipsoid_depth of one point in the ellipsoid frame (radii r)."""
    s2 = (x0 / r[0]) ** 2 + (x1 / r[1]) ** 2 + (x2 / r[2]) ** 2
    if s2 >= 1.0:
        return 0.0
    s = np.sqrt(s2)
    if s < 1.0:
        return np.sqrt(x0 * x0 + x1 * x1 + x2 * x2) * (1.0 / max(s, 1e-9) - 1.0)
    return 0.0


@njit(cache=True, nogil=True)
def _box_depth(x0, x1, x2, half):
    """volumes.rounded_box_depth of one point in the box frame (0 outside its bounding box).
    Outside the rounded box (F >= 1, so s >= 1) it stops as soon as the partial sum of
    F reaches 1: the terms are not negative and rounding is monotone, so the depth is 0
    exactly as if every power had been taken."""
    a0, a1, a2 = abs(x0 / half[0]), abs(x1 / half[1]), abs(x2 / half[2])
    if a0 >= 1.0 or a1 >= 1.0 or a2 >= 1.0:
        return 0.0
    F = a0 ** _E_BOX + a1 ** _E_BOX
    if F >= 1.0:
        return 0.0
    F = F + a2 ** _E_BOX
    if F >= 1.0:
        return 0.0
    s = F ** _S_BOX
    if s < 1.0:
        return np.sqrt(x0 * x0 + x1 * x1 + x2 * x2) * (1.0 / max(s, 1e-9) - 1.0)
    return 0.0


@njit(cache=True, nogil=True)
def _head_cost(i, Rh, W, fh, hg, hp):
    """HeadGuard.cost of one candidate (hand rotation Rh, wrist W)."""
    g = hg[i]
    if g[13] == 0.0:
        return 0.0
    deep = 0.0
    for q in range(fh.shape[1]):
        p0 = (W[0] + (Rh[0, 0] * fh[i, q, 0] + Rh[0, 1] * fh[i, q, 1] + Rh[0, 2] * fh[i, q, 2])) - g[0]
        p1 = (W[1] + (Rh[1, 0] * fh[i, q, 0] + Rh[1, 1] * fh[i, q, 1] + Rh[1, 2] * fh[i, q, 2])) - g[1]
        p2 = (W[2] + (Rh[2, 0] * fh[i, q, 0] + Rh[2, 1] * fh[i, q, 1] + Rh[2, 2] * fh[i, q, 2])) - g[2]
        d = _ellipsoid_depth(p0 * g[3] + p1 * g[6] + p2 * g[9], p0 * g[4] + p1 * g[7] + p2 * g[10],
                             p0 * g[5] + p1 * g[8] + p2 * g[11], hp)
        deep = max(deep, d)
    return hp[3] * max(deep - g[12], 0.0)


@njit(cache=True, nogil=True)
def _box_depth_bound(x0, x1, x2, half):
    """At least :func:`_box_depth` of the same point as computed, without its powers: inside
    the bounding box the rounded box's radius s is at least the largest |x_i / half_i|
    (one term of its sum), so 1 / s - 1 is at most 1 / that - 1; with room for rounding."""
    a0, a1, a2 = abs(x0 / half[0]), abs(x1 / half[1]), abs(x2 / half[2])
    if a0 >= 1.0 or a1 >= 1.0 or a2 >= 1.0:
        return 0.0
    am = max(a0, a1, a2)
    if not am > 1e-6:
        return np.inf
    inv = 1.0 / am
    return (abs(x0) + abs(x1) + abs(x2)) * ((inv - 1.0) + inv * 1e-12) * (1.0 + 1e-12) + 1e-15


@njit(cache=True, nogil=True)
def _torso_local(g, tp, p0, p1, p2):
    """A world point in the chest box's frame, less the box centre (as :func:`_torso_point`)."""
    p0, p1, p2 = p0 - g[0], p1 - g[1], p2 - g[2]
    return (p0 * g[3] + p1 * g[6] + p2 * g[9] - tp[0], p0 * g[4] + p1 * g[7] + p2 * g[10] - tp[1],
            p0 * g[5] + p1 * g[8] + p2 * g[11] - tp[2])


@njit(cache=True, nogil=True)
def _torso_point(g, tp, p0, p1, p2):
    x0, x1, x2 = _torso_local(g, tp, p0, p1, p2)
    return _box_depth(x0, x1, x2, tp[3:6])


@njit(cache=True, nogil=True)
def _hand_point(i, q, Rh, W, fh):
    """Hand point q of problem i in world for hand rotation Rh and wrist W."""
    return (W[0] + (Rh[0, 0] * fh[i, q, 0] + Rh[0, 1] * fh[i, q, 1] + Rh[0, 2] * fh[i, q, 2]),
            W[1] + (Rh[1, 0] * fh[i, q, 0] + Rh[1, 1] * fh[i, q, 1] + Rh[1, 2] * fh[i, q, 2]),
            W[2] + (Rh[2, 0] * fh[i, q, 0] + Rh[2, 1] * fh[i, q, 1] + Rh[2, 2] * fh[i, q, 2]))


@njit(cache=True, nogil=True)
def _torso_hand(i, Rh, W, fh, tg, tp):
    """TorsoGuard.hand_excess of one candidate, exact where it is positive: where no hand
    point's depth bound (:func:`_box_depth_bound`) exceeds the allowance g12, it is
    -g12 (<= 0, as the excess; the cost depends on it only through max(excess, 0))."""
    g = tg[i]
    exact = 0.0 - g[12] > 0.0
    for q in range(fh.shape[1]):
        if exact:
            break
        p0, p1, p2 = _hand_point(i, q, Rh, W, fh)
        x0, x1, x2 = _torso_local(g, tp, p0, p1, p2)
        exact = _box_depth_bound(x0, x1, x2, tp[3:6]) - g[12] > 0.0
    if not exact:
        return 0.0 - g[12]
    deep = 0.0
    for q in range(fh.shape[1]):
        p0, p1, p2 = _hand_point(i, q, Rh, W, fh)
        deep = max(deep, _torso_point(g, tp, p0, p1, p2))
    return deep - g[12]


@njit(cache=True, nogil=True)
def _torso_cost(i, hand, o, tg, tp):
    """TorsoGuard.cost of one candidate from its hand excess and its forearm (row o).
    The cost is tp6 max(hand, 0) unless a forearm sample is deeper than g13 + max(hand,
    0); the exact depths are only taken where a sample's bound says it may be."""
    g = tg[i]
    m = max(hand, 0.0)
    exact = 0.0 - g[13] > m
    for t in _FORE:
        if exact:
            break
        x0, x1, x2 = _torso_local(g, tp, o[C_E] + t * (o[C_W] - o[C_E]), o[C_E + 1] + t * (o[C_W + 1] - o[C_E + 1]),
                                  o[C_E + 2] + t * (o[C_W + 2] - o[C_E + 2]))
        exact = _box_depth_bound(x0, x1, x2, tp[3:6]) - g[13] > m
    if not exact:
        return tp[6] * m
    deep = 0.0
    for t in _FORE:
        deep = max(deep, _torso_point(g, tp, o[C_E] + t * (o[C_W] - o[C_E]),
                                      o[C_E + 1] + t * (o[C_W + 1] - o[C_E + 1]),
                                      o[C_E + 2] + t * (o[C_W + 2] - o[C_E + 2])))
    return tp[6] * max(max(hand, deep - g[13]), 0.0)


@njit(cache=True, nogil=True)
def _finish_row(o, cost):
    o[C_GP] = o[C_G] - cost
    if o[C_GAP] > 1e-9:
        o[C_SCORE] = -20.0 - 100.0 * o[C_GAP]
    elif o[C_VIOL] > 1e-9:
        o[C_SCORE] = -10.0 - o[C_VIOL]
    else:
        o[C_SCORE] = o[C_GP]


@njit(cache=True, nogil=True)
def _hand(pr, cp, i, r0, r1, r2, rotate, guarded, flags, fh, hg, hp, tg, tp, Rh, ci):
    """Hand rotation (the source's when not ``rotate``), circle and the hand's guard
    costs of problem i: ci[28] = head cost, ci[29] = torso hand excess, ci[30] = 1
    where the torso guard is active."""
    if rotate:
        _rotation(pr[i], r0, r1, r2, Rh)
    else:
        _source_rotation(pr[i], Rh)
    _circle(pr[i], cp, Rh, ci)
    ci[28] = _head_cost(i, Rh, ci, fh, hg, hp) if guarded and flags[0] != 0 else 0.0
    torso = guarded and flags[1] != 0 and tg[i, 14] != 0.0
    ci[29] = _torso_hand(i, Rh, ci, fh, tg, tp) if torso else 0.0
    ci[30] = 1.0 if torso else 0.0


@njit(cache=True, nogil=True)
def _swivel(pr, cp, i, psi, guarded, tg, tp, Rh, ci, o):
    """The candidate at swivel psi on the circle ci of problem i into the output row o."""
    _on_circle(pr[i], cp, Rh, ci, psi, o)
    cost = 0.0
    if guarded:
        cost = ci[28] + (_torso_cost(i, ci[29], o, tg, tp) if ci[30] != 0.0 else 0.0)
    _finish_row(o, cost)


@njit(cache=True, nogil=True)
def _candidate(pr, cp, i, r0, r1, r2, psi, guarded, flags, fh, hg, hp, tg, tp, Rh, ci, o):
    """One (rotation vector, swivel) candidate of problem i into the output row o."""
    _hand(pr, cp, i, r0, r1, r2, True, guarded, flags, fh, hg, hp, tg, tp, Rh, ci)
    _swivel(pr, cp, i, psi, guarded, tg, tp, Rh, ci, o)


@njit(cache=True, nogil=True)
def evaluate(pr, cp, X, guarded, flags, fh, hg, hp, tg, tp, out):
    """Candidates X (n, M, 4) of problems pr (n, 36) into out (n, M, NCOL); consecutive
    candidates with the same hand rotation share its circle and hand costs.  X of shape
    (1, M, 4): the same candidates for every problem.  out of shape (n, M, 1): the score
    alone (the rest of each row is computed in a scratch row and dropped), for probes
    that only rank candidates -- far less memory written, the same scores."""
    Rh = np.empty((3, 3))
    ci = np.empty(32)
    scratch = np.empty(NCOL)
    full = out.shape[2] == NCOL
    for i in range(out.shape[0]):
        Xi = X[0] if X.shape[0] == 1 else X[i]
        for m in range(Xi.shape[0]):
            r0, r1, r2 = Xi[m, 0], Xi[m, 1], Xi[m, 2]
            if m == 0 or r0 != Xi[m - 1, 0] or r1 != Xi[m - 1, 1] or r2 != Xi[m - 1, 2]:
                _hand(pr, cp, i, r0, r1, r2, True, guarded, flags, fh, hg, hp, tg, tp, Rh, ci)
            o = out[i, m] if full else scratch
            _swivel(pr, cp, i, Xi[m, 3], guarded, tg, tp, Rh, ci, o)
            if not full:
                out[i, m, 0] = o[C_SCORE]


@njit(cache=True, nogil=True)
def group_best(pr, cp, X, grp, ngrp, guarded, flags, fh, hg, hp, tg, tp):
    """Per problem and group of the candidates X (M, 4) shared by all problems (group
    ``grp[m]`` of candidate m, 0 .. ngrp - 1), the first best-scoring candidate and its
    score: (index (n, ngrp), score (n, ngrp)), as ``argmax`` over the scores of
    :func:`evaluate` within each group.  A candidate is skipped when it cannot reach its
    group's best so far: its score is at most alpha t1 + |beta| + |gamma| (t1 is fixed by
    the hand rotation, the other two terms are cosines; the guards only subtract), and
    out of reach it is -20 - 100 gap, known from the circle alone."""
    n = pr.shape[0]
    bi = np.zeros((n, ngrp), np.int64)
    bs = np.full((n, ngrp), -np.inf)
    Rh, ci, o = np.empty((3, 3)), np.empty(32), np.empty(NCOL)
    slack = abs(cp[28]) + abs(cp[29]) + 1e-9
    bound = 0.0
    for i in range(n):
        for m in range(X.shape[0]):
            r0, r1, r2 = X[m, 0], X[m, 1], X[m, 2]
            if m == 0 or r0 != X[m - 1, 0] or r1 != X[m - 1, 1] or r2 != X[m - 1, 2]:
                _hand(pr, cp, i, r0, r1, r2, True, guarded, flags, fh, hg, hp, tg, tp, Rh, ci)
                bound = cp[27] * ci[27] + slack
            g = grp[m]
            if ci[24] > 1e-9:
                sc = -20.0 - 100.0 * ci[24]          # as _finish_row scores it
            elif bound < bs[i, g]:
                continue
            else:
                _swivel(pr, cp, i, X[m, 3], guarded, tg, tp, Rh, ci, o)
                sc = o[C_SCORE]
            if sc > bs[i, g]:
                bs[i, g], bi[i, g] = sc, m
    return bi, bs


@njit(cache=True, nogil=True)
def swivels(pr, cp, psi, flags, fh, hg, hp, tg, tp, out):
    """Swivels psi (n, K) on the circle of the source hand orientation of each problem
    (guarded: the hand's costs once per circle, the forearm's per swivel); out (n, K,
    NCOL), or (n, K, 1) for the score alone (as :func:`evaluate`)."""
    Rh = np.empty((3, 3))
    ci = np.empty(32)
    scratch = np.empty(NCOL)
    full = out.shape[2] == NCOL
    for i in range(psi.shape[0]):
        _hand(pr, cp, i, 0.0, 0.0, 0.0, False, True, flags, fh, hg, hp, tg, tp, Rh, ci)
        for k in range(psi.shape[1]):
            o = out[i, k] if full else scratch
            _swivel(pr, cp, i, psi[i, k], True, tg, tp, Rh, ci, o)
            if not full:
                out[i, k, 0] = o[C_SCORE]


@njit(cache=True, nogil=True)
def _walk(o, penalty, toward, tgt, lam):
    """(soft, hard) of the candidate row o for :func:`refine`: soft = G less the guards
    less ``penalty`` x limit excess less 100 x reach gap, hard = its score; ``toward``:
    both less ``lam`` x the squared distance of its angles to ``tgt`` (7,), hard -inf
    where infeasible (as :func:`.continuity._scores`, summed in the same order)."""
    soft = o[C_GP] - penalty * o[C_VIOL] - 100.0 * o[C_GAP]
    if not toward:
        return soft, o[C_SCORE]
    dev = 0.0
    for j in range(7):
        d = o[C_ANG + j] - tgt[j]
        dev += d * d
    ok = o[C_VIOL] <= 1e-9 and o[C_GAP] <= 1e-9
    return soft - lam * dev, (o[C_GP] - lam * dev) if ok else -np.inf


@njit(cache=True, nogil=True)
def refine(pr, cp, x0, iters, penalty, step0, min_step, target, lam, flags, fh, hg, hp, tg, tp):
    """:func:`.armik._refine` per problem: the compass pattern search (:func:`.armik.compass`)
    from x0 (n, 4).  Returns (best point by the hard value (n, 4), that value (n,)).
    ``target`` (n, 7) (or (0, 7) for none): walk towards those arm angles as
    :func:`.continuity.track` does (:func:`_walk`).  The two moves in psi keep the hand
    rotation: they reuse the current point's circle."""
    n = x0.shape[0]
    toward = target.shape[0] > 0
    Rh, Rb = np.empty((3, 3)), np.empty((3, 3))
    ci, cb = np.empty(32), np.empty(32)
    o = np.empty(NCOL)
    bx = x0.copy()
    bs = np.empty(n)
    X = np.empty((8, 4))
    h = np.empty(8)
    sft = np.empty(8)
    lim = min_step * (np.pi / 180.0)
    for i in range(n):
        tgt = target[i] if toward else target[:0].ravel()
        x = x0[i].copy()
        st = np.empty(4)
        st[:3] = step0 * (np.pi / 180.0)
        st[3] = (step0 / 2) * (np.pi / 180.0)
        _hand(pr, cp, i, x[0], x[1], x[2], True, True, flags, fh, hg, hp, tg, tp, Rb, cb)
        _swivel(pr, cp, i, x[3], True, tg, tp, Rb, cb, o)
        soft, bs[i] = _walk(o, penalty, toward, tgt, lam)
        for _ in range(iters):
            if not st[0] > lim:
                break
            for j in range(8):
                sign = 1.0 if j < 4 else -1.0
                for d in range(4):
                    X[j, d] = x[d] + (sign if d == j % 4 else 0.0) * st[d]
                if j % 4 == 3:
                    _swivel(pr, cp, i, X[j, 3], True, tg, tp, Rb, cb, o)
                else:
                    _candidate(pr, cp, i, X[j, 0], X[j, 1], X[j, 2], X[j, 3], True, flags, fh, hg, hp,
                               tg, tp, Rh, ci, o)
                sft[j], h[j] = _walk(o, penalty, toward, tgt, lam)
            k = np.argmax(sft)
            if sft[k] > soft + 1e-12:
                x[:] = X[k]
                soft = sft[k]
                if k % 4 != 3:
                    _hand(pr, cp, i, x[0], x[1], x[2], True, True, flags, fh, hg, hp, tg, tp, Rb, cb)
            else:
                st *= 0.5
            kh = np.argmax(h)
            if h[kh] > bs[i]:
                bx[i] = X[kh]
                bs[i] = h[kh]
    return bx, bs


@njit(cache=True, nogil=True)
def coherent_choice(sc, E, ext, breaks, near):
    """:func:`.armik._coherent_choice`: per frame of scores sc (N, K) and elbows E (N, K, 3)
    the first best swivel, or among those within ``near`` of it the first with the elbow
    nearest the previous frame's (``ext[t]`` where finite, else the one chosen for frame
    t - 1 unless ``breaks[t]``); squared distances summed in numpy's order."""
    N, K = sc.shape
    k = np.empty(N, np.int64)
    prev = np.empty(3)
    have = False
    for t in range(N):
        j = 0
        for m in range(1, K):
            if sc[t, m] > sc[t, j]:
                j = m
        k[t] = j
        best = sc[t, j]
        if np.isfinite(ext[t, 0]) and np.isfinite(ext[t, 1]) and np.isfinite(ext[t, 2]):
            prev[:] = ext[t]
            have = True
        elif breaks[t] or t == 0:
            have = False
        if have and best > -1.0:
            dmin, jmin = np.inf, 0
            for m in range(K):
                d2 = np.inf
                if sc[t, m] >= best - near:
                    d2 = 0.0
                    for a in range(3):
                        d = E[t, m, a] - prev[a]
                        d2 += d * d
                if d2 < dmin:
                    dmin, jmin = d2, m
            k[t] = jmin
        prev[:] = E[t, k[t]]
        have = True
    return k


def warm_up() -> float:
    """Compile (or load from the disk cache) every kernel on a tiny problem, the forward
    kinematics (:mod:`.kernel_fk`), the body depths (:mod:`.kernel_body`) and the finger
    IK's (:mod:`.kernel_finger`) included; seconds taken."""
    import time
    t = time.perf_counter()
    pr = np.zeros((1, 36))
    pr[0, 3:12] = pr[0, 18:27] = np.eye(3).ravel()
    pr[0, 15] = 0.3
    cp = np.zeros(30)
    cp[:4] = 0.3, 0.25, 0.1, 0.54
    cp[4:11], cp[11:18], cp[18:24] = -3.0, 3.0, 1.0
    for guarded in (False, True):
        g = pack_guards(None, 1)
        evaluate(pr, cp, np.zeros((1, 2, 4)), guarded, *g, np.empty((1, 2, NCOL)))
        evaluate(pr, cp, np.zeros((1, 2, 4)), guarded, *g, np.empty((1, 2, 1)))
    swivels(pr, cp, np.zeros((1, 3)), *g, np.empty((1, 3, NCOL)))
    swivels(pr, cp, np.zeros((1, 3)), *g, np.empty((1, 3, 1)))
    group_best(pr, cp, np.zeros((2, 4)), np.arange(2), 2, False, *g)
    refine(pr, cp, np.zeros((1, 4)), 2, 4.0, 8.0, 0.05, np.zeros((0, 7)), 0.0, *g)
    coherent_choice(np.zeros((2, 3)), np.zeros((2, 3, 3)), np.full((2, 3), np.nan), np.zeros(2, np.bool_), 0.002)
    relation_pairs(np.zeros((1, 3, 3)), np.arange(1), np.arange(1, 3), 0.03, np.zeros(1), np.ones(1))
    two = np.array([0, 1, 2])
    pair_rows(np.zeros((1, 3, 3)), np.arange(2), np.arange(1, 3), two, np.arange(2), two, np.arange(1, 3), two,
              np.ones(1))
    from . import kernel_body, kernel_finger, kernel_fk    # (above this module: they import kernel_base only)
    kernel_body.warm_up()
    kernel_fk.warm_up()
    kernel_finger.warm_up()
    return time.perf_counter() - t


# --------------------------------------------------------------------------
# sensitive-point analysis and contacts
# --------------------------------------------------------------------------
@njit(cache=True, nogil=True)
def two_nearest(points, A, B):
    """Per frame of points (N, P, 3), the flat indices into A x B (row-major) and the
    distances of the two closest pairs, nearest first; non-finite distances count
    as infinite.  Ties go to the first pair in A x B order, as in the numpy
    reference of :func:`.analysis._two_nearest`."""
    N, na, nb = points.shape[0], A.size, B.size
    n = na * nb
    D = np.empty(n)
    two = np.empty((N, 2), np.int64)
    dd = np.empty((N, 2))
    for f in range(N):
        for i in range(na):
            for j in range(nb):
                dx = points[f, A[i], 0] - points[f, B[j], 0]
                dy = points[f, A[i], 1] - points[f, B[j], 1]
                dz = points[f, A[i], 2] - points[f, B[j], 2]
                d = np.sqrt(dx * dx + dy * dy + dz * dz)
                D[i * nb + j] = d if np.isfinite(d) else np.inf
        i1 = 0
        for k in range(1, n):
            if D[k] < D[i1]:
                i1 = k
        i2 = 1 if i1 == 0 else 0
        for k in range(i2 + 1, n):
            if k != i1 and D[k] < D[i2]:
                i2 = k
        two[f, 0], two[f, 1] = i1, i2
        dd[f, 0], dd[f, 1] = D[i1], D[i2]
    return two, dd


@njit(cache=True, nogil=True)
def relation_pairs(points, A, B, thr, lo, hi):
    """One relation of :func:`.analysis.analyse` for points (N, P, 3): per frame the key
    pair (key_a, key_b), the secondary pair (sec_a, sec_b; -1 where its distance is
    above ``thr``), distances (N, 2) (d1; d2, inf where no secondary pair) and the
    weight: 1 up to ``lo`` (N,), a smoothstep to 0 at ``hi`` (N,), 0 where d1 is not
    finite.  The same operations as the numpy reference, in the same order."""
    two, dd = two_nearest(points, A, B)
    N, nb = points.shape[0], B.size
    key_a, key_b = np.empty(N, np.int64), np.empty(N, np.int64)
    sec_a, sec_b = np.full(N, -1, np.int64), np.full(N, -1, np.int64)
    w = np.zeros(N)
    for f in range(N):
        key_a[f], key_b[f] = A[two[f, 0] // nb], B[two[f, 0] % nb]
        if dd[f, 1] <= thr:
            sec_a[f], sec_b[f] = A[two[f, 1] // nb], B[two[f, 1] % nb]
        else:
            dd[f, 1] = np.inf
        if np.isfinite(dd[f, 0]):
            x = min(max((dd[f, 0] - lo[f]) / max(hi[f] - lo[f], 1e-12), 0.0), 1.0)
            w[f] = 1.0 - x * x * (3 - 2 * x)
    return key_a, key_b, sec_a, sec_b, dd, w


@njit(cache=True, nogil=True)
def _box_gap2(points, f, A, B):
    """Squared gap between the bounding boxes of the points A and of the points B of
    frame f: no pair across them is closer (missing points are left out of the boxes)."""
    g2 = 0.0
    for c in range(3):
        amin, amax, bmin, bmax = np.inf, -np.inf, np.inf, -np.inf
        for p in A:
            amin, amax = min(amin, points[f, p, c]), max(amax, points[f, p, c])
        for p in B:
            bmin, bmax = min(bmin, points[f, p, c]), max(bmax, points[f, p, c])
        g = max(amin - bmax, bmin - amax, 0.0)
        g2 += g * g
    return g2


@njit(cache=True, nogil=True)
def pair_rows(points, a, b, starts, sa, sa_at, sb, sb_at, thr):
    """Rows (frame, a, b, d) of the candidate pairs (a[k], b[k]) closer than ``thr`` (N,)
    in points (N, P, 3): set by set (pairs ``starts[s]`` to ``starts[s + 1]``), within a
    set in (frame, pair) order.  As :func:`.contacts.source_contacts`' numpy reference.
    ``sa[sa_at[s]:sa_at[s + 1]]``, ``sb[...]``: the points of each side of set s.
    One pass over the pairs, the row buffers doubled as they fill.  Skipped without
    changing a row: a set's frame where the bounding boxes of its two sides are clearly
    farther apart than the threshold, and a pair's square root where its squared
    distance is (NaN distances fail every comparison, as in the reference)."""
    N = points.shape[0]
    cap = max(N, 16)
    f_out, d_out = np.empty(cap, np.int64), np.empty(cap)
    a_out, b_out = np.empty(cap, np.int64), np.empty(cap, np.int64)
    count = 0
    for s in range(starts.size - 1):
        for f in range(N):
            far = (thr[f] * (1.0 + 1e-6)) ** 2       # squared distances above it are far for sure
            if _box_gap2(points, f, sa[sa_at[s]:sa_at[s + 1]], sb[sb_at[s]:sb_at[s + 1]]) > far:
                continue
            for k in range(starts[s], starts[s + 1]):
                dx = points[f, a[k], 0] - points[f, b[k], 0]
                dy = points[f, a[k], 1] - points[f, b[k], 1]
                dz = points[f, a[k], 2] - points[f, b[k], 2]
                d2 = dx * dx + dy * dy + dz * dz
                if d2 > far:
                    continue
                d = np.sqrt(d2)
                if d <= thr[f]:
                    if count == cap:
                        cap *= 2
                        f_out, d_out = _grown(f_out, cap), _grown(d_out, cap)
                        a_out, b_out = _grown(a_out, cap), _grown(b_out, cap)
                    f_out[count], a_out[count], b_out[count], d_out[count] = f, a[k], b[k], d
                    count += 1
    return f_out[:count].copy(), a_out[:count].copy(), b_out[:count].copy(), d_out[:count].copy()


@njit(cache=True, nogil=True)
def _grown(x, cap):
    y = np.empty(cap, x.dtype)
    y[:x.size] = x
    return y
