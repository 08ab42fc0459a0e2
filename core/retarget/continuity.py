"""Joint-space continuity of the solved arms (beyond the paper; ``joint_acc``).

The arm IK chooses each frame's solution for G and for a coherent elbow, and in
world space the arms move as smoothly as the source's.  Their joint angles can
still jump from one frame to the next, by three mechanisms (docs/retargeting.md):

* the shoulder's X-Z-Y Euler angles are singular at 90 degrees abduction: an arm
  passing next to that pole swings flexion and rotation by up to 180 degrees
  in a frame while the upper arm barely moves;
* on hard frames the search lands on another local optimum (the hand turned
  another way) from one frame to the next;
* for a frame or two another pair of points becomes the key pair and the wrist
  turns to hold it.

This stage finds the frames whose arm joint acceleration is above
``settings.joint_acc`` (deg/s^2), and around each (:func:`half_widths`, at most
``HALF_WINDOW`` seconds on either side, within one sequence; windows up to
``MERGE_GAP`` frames apart are one) re-solves the arm for a smooth joint path:

1. a smooth target path: the Whittaker smoother of the current angles (the
   least squares of second differences plus ``RHO`` times the distance to the
   angles) with the frames outside the window, and the frames not solved, fixed;
2. every solved frame of the window is moved in the arm IK's own parameters
   (hand rotation and elbow swivel, :mod:`.armik`) towards that target: a
   compass search on G less the guards' cost, less ``LAMBDA`` x the squared
   distance (rad) of the angles from the target, within the joint limits.
   Every point of that parameter space puts the key point exactly on its goal,
   so contacts are untouched;
3. steps 1-2 run ``ROUNDS`` times; where a window is still above ``RELEASE`` x
   the limit, its frames on the way to a contact or back (key pair farther apart
   than ``full`` on the source) take the smooth path itself, their key point off
   its goal (``joint_released``); a window is kept only where its peak joint
   acceleration fell.

The compass search scores the guards' cost; the frames it does not search (the
wrist-only ones below, the released ones) are checked against the same cost
afterwards, and keep their solved pose (released: their tracked pose) where
their new one would put the hand or forearm deeper into the head or chest.

Before the arm IK, :func:`ease_switches` spreads the jump of a hand's goal where its
key pair changes on the way to a contact or back (both pairs farther apart than
``full`` hand lengths on the source) over the ramp's 2r frames.

On frames whose key point is on the forearm (the styloids) only the wrist's
flexion and deviation move, which do not move that point.  Unreachable or
clamped frames, and frames where the other hand's constraint holds on this
hand (its goal depends on this hand as solved), stay as solved.  Each window depends on the solved
angles of its frames and two frames either side only (the reach
:mod:`.incremental` accounts for).  Angles in radians, ``fps`` frames per second.
"""

from __future__ import annotations

import numpy as np

from . import kernel
from .analysis import smoothstep
from .arms import arm_problem, subpose
from .armik import compass, plane_normal, reference_normals
from .mapping import map_fixed, map_moving

HALF_WINDOW = 0.2     #: seconds smoothed on either side of a frame above the limit
ROUNDS = 1            #: smooth target, then track it, this many times
RHO = 0.05            #: weight of the current angles against second differences
LAMBDA = 2.0          #: G given up per rad^2 of distance from the smooth target
STEP0 = 4.0           #: first compass step, degrees (swivel: half of it)
MIN_STEP = 0.1        #: the compass search stops below this step, degrees
ITERS = 30
RELEASE = 1.1         #: a window still above this x the limit lets its approach frames go
MERGE_GAP = 2         #: windows this many frames apart or fewer are smoothed as one


def joint_acc(q, seg, fps):
    """(N,) the largest |second difference| of the angles q (N, k) x fps^2 (rad/s^2);
    0 at the ends of each sequence (``seg`` (N,) sequence ids)."""
    N = q.shape[0]
    a = np.zeros(N)
    if N >= 3:
        d2 = np.abs(q[:-2] - 2.0 * q[1:-1] + q[2:]).max(1) * fps * fps
        same = (seg[:-2] == seg[1:-1]) & (seg[2:] == seg[1:-1])
        a[1:-1] = np.where(same, d2, 0.0)
    return a


def windows(spike, free, seg, half):
    """(first, last) frame ranges within ``half`` frames (an int, or (N,) per frame) of a
    spike, cut to the spike's sequence, merged (the frames between included) where
    they lie within ``MERGE_GAP`` frames of each other in one sequence, so that no
    window is smoothed or judged with a neighbour's frames fixed; only those holding
    a free frame.  ``seg`` must be non-decreasing (clips laid end to end)."""
    N = spike.size
    half = np.broadcast_to(half, (N,))
    cover = np.zeros(N, bool)
    for t in np.nonzero(spike)[0]:
        s0 = int(np.searchsorted(seg, seg[t], "left"))
        s1 = int(np.searchsorted(seg, seg[t], "right")) - 1
        cover[max(t - int(half[t]), s0):min(t + int(half[t]), s1) + 1] = True
    _close_gaps(cover, seg)
    out = []
    edges = np.flatnonzero(np.diff(np.r_[0, cover.astype(np.int8), 0]))
    for a, b in zip(edges[::2], edges[1::2] - 1):
        cuts = np.flatnonzero(seg[a + 1:b + 1] != seg[a:b]) + a
        for lo, hi in zip(np.r_[a, cuts + 1], np.r_[cuts, b]):
            if free[lo:hi + 1].any():
                out.append((int(lo), int(hi)))
    return out


def _close_gaps(cover, seg):
    """Set in place the runs of at most ``MERGE_GAP`` False frames of ``cover`` (N,) that
    lie between two True frames of one sequence."""
    on = np.flatnonzero(cover)
    step = np.diff(on)
    for g in np.flatnonzero((step > 1) & (step <= MERGE_GAP + 1) & (seg[on[:-1]] == seg[on[1:]])):
        cover[on[g] + 1:on[g + 1]] = True


def smooth_target(qn, q, var, seg, lo, hi, rho=RHO):
    """The Whittaker smoother on the frames ``lo..hi``: per DOF, the least squares of the
    second differences over ``lo - 2 .. hi + 2`` (cut to the sequence) plus ``rho`` x the
    squared distance to ``qn`` (N, k) where ``var`` (N, k) lets it move, everything else
    fixed at ``q`` (N, k).  Returns the rows ``lo..hi`` (hi - lo + 1, k)."""
    s0 = int(np.searchsorted(seg, seg[lo], "left"))
    s1 = int(np.searchsorted(seg, seg[lo], "right")) - 1
    e0, e1 = max(lo - 2, s0), min(hi + 2, s1)
    n = e1 - e0 + 1
    m = np.zeros((n, q.shape[1]), bool)
    m[lo - e0:hi - e0 + 1] = var[lo:hi + 1]
    out = np.where(m, qn[e0:e1 + 1], q[e0:e1 + 1])
    if n < 3:
        return out[lo - e0:hi - e0 + 1]
    D = np.zeros((n - 2, n))
    i = np.arange(n - 2)
    D[i, i], D[i, i + 1], D[i, i + 2] = 1.0, -2.0, 1.0
    cols, group = np.unique(m, axis=1, return_inverse=True)
    for j in range(cols.shape[1]):
        v, c = cols[:, j], np.ravel(group) == j
        if not v.any():
            continue
        Df, Dx = D[:, v], D[:, ~v]
        A = Df.T @ Df + rho * np.eye(int(v.sum()))
        b = rho * qn[e0:e1 + 1][v][:, c] - Df.T @ (Dx @ q[e0:e1 + 1][~v][:, c])
        out[np.ix_(np.flatnonzero(v), np.flatnonzero(c))] = np.linalg.solve(A, b)
    return out[lo - e0:hi - e0 + 1]


def _scores(prob, X, target, lam):
    """Soft (for walking) and hard (feasible only) objectives and the candidates at X (n, m, 4)."""
    _, G, terms, c, Gp = prob.evaluate(X)
    dev = np.sum((c.angles - target[:, None]) ** 2, -1)
    soft = Gp - 4.0 * c.violation - 100.0 * c.reach_gap - lam * dev
    ok = (c.violation <= 1e-9) & (c.reach_gap <= 1e-9)
    return soft, np.where(ok, Gp - lam * dev, -np.inf)


def track(prob, x, target, lam=None, iters=None, step0=None, min_step=None):
    """Compass search (:func:`.armik.compass`) from x (n, 4) (rotvec, psi) per problem
    towards the joint angles ``target`` (n, 7): the best feasible point visited by G
    less the guards' cost less ``lam`` x squared distance (the start where none beats it)."""
    lam = LAMBDA if lam is None else lam
    iters, min_step = ITERS if iters is None else iters, MIN_STEP if min_step is None else min_step
    step0 = STEP0 if step0 is None else step0
    if kernel.backend() == "numba":      # the same search compiled (kernel.refine towards target)
        pr, cp, *g = prob.packed()
        c = np.ascontiguousarray
        return kernel.refine(pr, cp, c(x, dtype=np.float64), int(iters), 4.0, float(step0), float(min_step),
                             c(target, dtype=np.float64), float(lam), *g)[0]
    return compass(prob, x, lambda sub, X, rows: _scores(sub, X, target[rows], lam), iters, step0, min_step)[0]


def half_widths(acc, limit, fps):
    """(N,) frames either side of each frame that a window about it spans: a jump
    spread with a raised cosine over n frames peaks at 4.93 x jump / (n dt)^2, so
    ``acc`` (rad/s^2) comes under ``limit`` over n = sqrt(4.93 acc / limit) frames;
    half of that plus 2, at most ``HALF_WINDOW`` seconds."""
    n = np.sqrt(4.93 * np.maximum(acc, 0.0) / limit)
    return np.minimum(np.ceil(n / 2) + 2, max(int(round(HALF_WINDOW * fps)), 1)).astype(np.int64)


WRIST = slice(5, 7)     #: wrist flexion and deviation among the arm's seven DOF


def movable(job, side):
    """(N, 7) bool: the arm DOF of each frame this stage may move.  All seven on solved
    frames whose key point is on the hand (moved through the IK's parameters); the
    wrist's two where it is on the forearm (they do not move it); none on frames not
    solved, unreachable or clamped, or where the other hand is held on this one."""
    d, g, ctx = job.diag[side], job.goals[side], job.ctx
    other = job.goals["l" if side == "r" else "r"]
    k = np.maximum(g["k"], 0)
    ok = d["solved"] & ~d["unreachable"] & ~d["clamped"] & ~other["fixed_to_other"]
    hand = ok & ctx.on_hand[side][k] & np.isfinite(job.arm_x[side]).all(1)
    fore = ok & (ctx.target.point_joint[k] == ctx.chains_t[side].elbow)
    var = np.zeros((job.N, 7), bool)
    var[hand] = True
    var[fore, WRIST] = True
    return var


def _rounds(job, side, q, var, wins, V, F):
    """Smooth target, then the frames V (all DOF) tracked and the frames F (wrist only)
    set to it, ``ROUNDS`` times.  Returns the new angles (N, 7), the parameters, G and
    its terms of V."""
    ctx, seg = job.ctx, job.seg
    chain, g = ctx.chains_t[side], job.goals[side]
    prob = arm_problem(ctx, side, subpose(job.P_dir, V), job.Ps, g["k"], g["goal"], V).problem()
    rows = np.concatenate([np.arange(a, b + 1) for a, b in wins])
    iV, iF = np.searchsorted(rows, V), np.searchsorted(rows, F)
    x, qn = job.arm_x[side][V], q.copy()
    G, terms = np.zeros((0, 1)), np.zeros((0, 1, 3))    # V empty: no rows of G or of its 3 terms
    for k in range(ROUNDS):
        T = np.concatenate([smooth_target(qn, q, var, seg, a, b) for a, b in wins])
        qn[F, WRIST] = np.clip(T[iF, WRIST], chain.lo[WRIST], chain.hi[WRIST])
        if V.size:
            x = track(prob, x, T[iV], step0=STEP0 if k == 0 else STEP0 / 4)
            _, G, terms, c, _ = prob.evaluate(x[:, None])
            qn[V] = np.clip(c.angles[:, 0], chain.lo, chain.hi)
    return qn, x, G[:, 0], terms[:, 0]


def _wrist_terms(job, side, F, terms):
    """G and its terms on frames F after their wrist moved: only n1 . n1' changes."""
    ctx = job.ctx
    ch_t, ch_s = ctx.chains_t[side], ctx.chains_s[side]
    n1 = ctx.forward(ctx.target, job.q_out[F]).rotations[:, ch_t.wrist] @ ch_t.n1_local
    n1s = job.Ps.rotations[F, ch_s.wrist] @ ch_s.n1_local
    terms = terms.copy()
    terms[:, 0] = np.sum(n1 * n1s, -1)
    st = ctx.settings
    return terms @ np.array([st.alpha, st.beta, st.gamma]), terms


def _pose_terms(job, side, frames):
    """G and its terms (n, 3) of the target's pose on ``frames`` against the source."""
    ctx, k = job.ctx, job.goals[side]["k"][frames]
    ch_t, ch_s = ctx.chains_t[side], ctx.chains_s[side]
    P = ctx.forward(ctx.target, job.q_out[frames])
    i = np.arange(frames.size)
    ref = reference_normals(ch_s, subpose(job.Ps, frames), job.Ps.points[frames, k])
    S, E, W = (P.positions[:, j] for j in (ch_t.shoulder, ch_t.elbow, ch_t.wrist))
    n = (P.rotations[:, ch_t.wrist] @ ch_t.n1_local, plane_normal(E, P.points[i, k], W),
         plane_normal(S, E, W))
    terms = np.stack([np.sum(a * b, -1) for a, b in zip(n, ref)], -1)
    st = ctx.settings
    return terms @ np.array([st.alpha, st.beta, st.gamma]), terms


def _release(job, side, qn, var, wins, acc_after, limit):
    """Where a window is still above ``RELEASE`` x the limit after tracking, its frames
    on the way to a contact or back (the key pair farther apart than ``full`` on the
    source, no pin) take the smooth path itself, their key point off its goal: (N,)
    bool of those frames, and the angles."""
    _, _, pinned, far = _key_pairs(job, side)
    free = var.all(1) & far & ~pinned
    out, rel = qn.copy(), np.zeros(job.N, bool)
    chain = job.ctx.chains_t[side]
    for a, b in wins:
        r = slice(max(a - 1, 0), b + 2)
        if acc_after[r].max() <= RELEASE * limit or not free[a:b + 1].any():
            continue
        m = np.zeros_like(var)
        m[a:b + 1] = free[a:b + 1, None]
        out[a:b + 1] = np.clip(smooth_target(qn, qn, m, job.seg, a, b), chain.lo, chain.hi)
        rel[a:b + 1] = free[a:b + 1]
    return rel, out


def smooth_arm(job, side):
    """Smooth the joint path of one arm where its acceleration is above the limit
    (in place: q_out, the arm's parameters, G, its terms, ``joint_smoothed``;
    ``joint_window`` marks the frames of every window looked at)."""
    st, seg = job.ctx.settings, job.seg
    chain = job.ctx.chains_t[side]
    q = job.q_out[:, chain.dof_idx]
    var = movable(job, side)
    acc, limit = joint_acc(q, seg, job.fps), np.radians(st.joint_acc)
    wins = windows(acc > limit, var.any(1), seg, half_widths(acc, limit, job.fps))
    if not wins:
        return
    inside = np.zeros(job.N, bool)
    for a, b in wins:
        inside[a:b + 1] = True
    job.diag[side]["joint_window"] |= inside
    V, F = np.flatnonzero(inside & var.all(1)), np.flatnonzero(inside & var.any(1) & ~var.all(1))
    qn, x, G, terms = _rounds(job, side, q, var, wins, V, F)
    F = F[~_undo_deeper(job, side, F, qn, q)]
    rel, qr = _release(job, side, qn, var, wins, _window_peaks(q, qn, wins, seg, job.fps), limit)
    R = np.flatnonzero(rel)
    rel[R[_undo_deeper(job, side, R, qr, q, back=qn)]] = False
    keep = _choose(q, qn, qr, rel, wins, acc, seg, job.fps)
    _commit(job, side, qn, (x, G, terms), V, F, keep, rel)


def _undo_deeper(job, side, frames, q_new, q_solved, back=None):
    """(n,) bool: the ``frames`` (n,) where the arm angles q_new (N, 7) put the hand or
    forearm deeper into the head or chest, beyond the guards' allowance, than the
    solved angles q_solved (N, 7) (the guards' cost the arm IK scores, :mod:`.guards`);
    those rows of q_new take ``back``'s (N, 7) (default q_solved's) in place."""
    deeper = np.zeros(frames.size, bool)
    if frames.size:
        g = job.goals[side]
        guard = arm_problem(job.ctx, side, subpose(job.P_dir, frames), job.Ps, g["k"], g["goal"],
                            frames).guard
        if guard is not None:
            cost_new, cost_old = (_guard_cost(job, side, frames, qa, guard) for qa in (q_new, q_solved))
            deeper = cost_new > cost_old + 1e-12
    f = frames[deeper]
    q_new[f] = (q_solved if back is None else back)[f]
    return deeper


def _guard_cost(job, side, frames, q_arm, guard):
    """The guards' cost (n,) (G per metre of excess depth) of the pose whose arm takes
    the angles q_arm (N, 7) on ``frames`` (n,), the rest of the body as solved."""
    ctx, chain = job.ctx, job.ctx.chains_t[side]
    qf = job.q_out[frames].copy()
    qf[:, chain.dof_idx] = q_arm[frames]
    P = ctx.forward(ctx.target, qf)
    W, E = P.positions[:, chain.wrist], P.positions[:, chain.elbow]
    return guard.cost(P.rotations[:, chain.wrist], W, E, lambda a: a)


def _choose(q, qn, qr, rel, wins, acc, seg, fps):
    """Per window: its released path qr where that lowers the peak joint acceleration
    below the tracked path qn's (else none of its frames is released), and whether the
    window is kept at all: where its peak fell below the solved angles' q.  Updates qn
    (the angles to write) and rel (N,) in place; returns keep (N,) bool."""
    keep = np.zeros(q.shape[0], bool)
    for a, b in wins:
        r = slice(max(a - 1, 0), b + 2)
        if rel[a:b + 1].any() and _peak(q, qr, a, b, seg, fps) < _peak(q, qn, a, b, seg, fps):
            qn[a:b + 1] = qr[a:b + 1]
        else:
            rel[a:b + 1] = False
        keep[a:b + 1] = _peak(q, qn, a, b, seg, fps) < acc[r].max()
    rel &= keep
    return keep


def _commit(job, side, qn, tracked, V, F, keep, rel):
    """Write the kept frames: the tracked ones V with their parameters, G and terms
    (``tracked`` = (x, G, terms) of V), the wrist-only ones F with G's new n1 term, the
    released ones with their pose's G and no parameters; mark them ``joint_smoothed``
    (and ``joint_released``)."""
    x, G, terms = tracked
    d, chain = job.diag[side], job.ctx.chains_t[side]
    kV, kF = keep[V] & ~rel[V], keep[F]
    Vk, Fk = V[kV], F[kF]
    job.q_out[np.ix_(np.r_[Vk, Fk], chain.dof_idx)] = qn[np.r_[Vk, Fk]]
    job.arm_x[side][Vk] = x[kV]
    d["G"][Vk], d["G_terms"][Vk] = G[kV], terms[kV]
    d["G"][Fk], d["G_terms"][Fk] = _wrist_terms(job, side, Fk, d["G_terms"][Fk])
    R = np.flatnonzero(rel)
    job.q_out[np.ix_(R, chain.dof_idx)] = qn[R]
    job.arm_x[side][R] = np.nan
    d["G"][R], d["G_terms"][R] = _pose_terms(job, side, R)
    d["joint_smoothed"][Vk] = d["joint_smoothed"][Fk] = d["joint_smoothed"][R] = True
    d["joint_released"] |= rel


def _peak(q, qn, a, b, seg, fps):
    """Peak joint acceleration over frames a - 1 .. b + 1 of q with rows a..b from qn."""
    q1 = q.copy()
    q1[a:b + 1] = qn[a:b + 1]
    return joint_acc(q1, seg, fps)[max(a - 1, 0):b + 2].max()


def _window_peaks(q, qn, wins, seg, fps):
    """(N,) joint acceleration with each window's rows from qn (windows do not touch)."""
    q1 = q.copy()
    for a, b in wins:
        q1[a:b + 1] = qn[a:b + 1]
    return joint_acc(q1, seg, fps)


def _key_pairs(job, side):
    """Per frame the key pair (a, b) (N,) of the relation side's hand takes (-1 for none),
    whether it is a user pin's (N,), and whether it is farther apart on the source than
    ``full`` hand lengths, on the way to a contact or back (N,)."""
    g, N = job.goals[side], job.N
    pa, pb, pinned = np.full(N, -1), np.full(N, -1), np.zeros(N, bool)
    for r in ("hands", f"{side}-head"):
        m = g["rel"] == r
        t = job.tracks[r]
        pa[m], pb[m] = t.key_a[m], t.key_b[m]
        pinned |= m & t.pinned
    i, Ps = np.arange(N), job.Ps.points
    d = np.linalg.norm(Ps[i, np.maximum(pa, 0)] - Ps[i, np.maximum(pb, 0)], axis=1)
    far = (pa >= 0) & (d > job.ctx.settings.full * job.ctx.hand_length)
    return pa, pb, pinned, far


def _mapped(job, side, rel, a, b, f):
    """The goal (n, 3) relation ``rel`` gives side's key point on frames f for the pair
    (a, b) (n,) before blending by the weight, and that key point (n,)."""
    Ps, Pd = job.Ps.points, job.P_dir.points
    if rel == "hands":
        t1, t2 = map_moving(Ps[f, a], Ps[f, b], Pd[f, a], Pd[f, b])
        return (t1, a) if side == "r" else (t2, b)
    t1, _ = map_fixed(Ps[f, a], Ps[f, b], Pd[f, b])
    return t1, a


def ease_switches(job):
    """Where a hand's key pair changes on the approach or the way back (both pairs
    farther apart on the source than ``full`` hand lengths), spread the jump of its
    goal over up to 2r frames (in place on ``job.goals`` and ``job.moved``).

    The correction a constraint gives the hand is ``c = goal - direct position`` of the
    key point; at a switch it jumps by ``D = c_old - c_new`` (the old pair's correction
    on the frame against the new one's).  The goal is moved by the sum over the
    switches before it of D x (1 - smoothstep) over the 2r frames after each, cut where
    the relation ends or its pair comes within ``full``.  ``eased`` (N,) marks the
    frames moved."""
    n, N, Pd = 2 * job.ramp_frames, job.N, job.P_dir.points
    for s in "rl":
        g = job.goals[s]
        g["eased"] = np.zeros(N, bool)
        if n == 0 or N < 2:
            continue
        rel, k, w = g["rel"], g["k"], g["w"]
        pa, pb, pinned, far = _key_pairs(job, s)
        ok = (w > 0) & ~g["fixed_to_other"] & (k >= 0) & ~pinned & far
        same = np.r_[False, (rel[1:] == rel[:-1]) & (job.seg[1:] == job.seg[:-1])]
        changed = (pa != np.roll(pa, 1)) | (pb != np.roll(pb, 1))
        switch = np.flatnonzero(ok & np.r_[False, ok[:-1]] & same & changed)
        if switch.size == 0:
            continue
        off = np.zeros((N, 3))
        for t in switch:
            old, ko = _mapped(job, s, rel[t], pa[t - 1:t], pb[t - 1:t], np.array([t]))
            D = w[t] * (old[0] - Pd[t, ko[0]]) - (g["goal"][t] - Pd[t, k[t]])
            m = 1
            while m < n and t + m < N and ok[t + m] and same[t + m]:
                m += 1
            off[t:t + m] += D * (1.0 - smoothstep(np.arange(1, m + 1) / (n + 1)))[:, None]
            g["eased"][t:t + m] = True
        g["goal"] = g["goal"] + off
        moved = np.flatnonzero(g["eased"])
        moved = moved[np.linalg.norm(g["goal"][moved] - Pd[moved, k[moved]], axis=1) > 1e-9]
        job.moved[s] = np.union1d(job.moved[s], moved)
