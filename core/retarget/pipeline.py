"""Whole-clip and streamed retargeting: analysis -> mapping -> arm IK -> finger IK.

Per frame, on the source (the clip on its own character):

1. sensitive-point analysis gives, for the relations ``r-head``, ``l-head`` and
   ``hands``, the key pair, the secondary pair and a weight (0..1);
2. each hand takes the relation it is closest in (head or the other hand);
   hand-head pairs are mapped with one end fixed, hand-hand pairs with both
   ends moving -- or with one end fixed when the other hand is held by the head;
3. the goal of the key point is blended from where direct copying would put it
   to the mapped position by the relation's weight, so constraints fade in and
   out without pops; frames whose goal equals the direct position keep the
   source angles exactly (so Joe -> Joe returns the input);
4. the arm IK (:mod:`.armik`) places the key point, maximising G; with
   ``settings.smooth`` the elbow is kept coherent from frame to frame;
5. the finger IK (:mod:`.fingerik`) moves a secondary point on a finger to its
   mapped position.

NaN or infinite input frames are flagged ``invalid_input`` and replaced by the
previous valid frame (or the rest pose), so the output never holds NaN.
"""

from __future__ import annotations

import numpy as np

from ..character import HAND_SET, POINT_INDEX, hand_points_mask, head_ellipsoid
from ..characters import get_character
from ..kinematics import forward
from .analysis import analyse, frame_relations
from .api import RetargetResult, RetargetSettings, direct
from .armik import ArmChain, HeadGuard, head_depth, reference_normals, solve
from .fingerik import point_digit, solve_finger
from .mapping import map_fixed, map_moving
from .pins import apply_pins, check_pins, offset_pins

CHUNK = 1024


def _sanitize(q):
    q = np.array(q, dtype=np.float64)
    bad = ~np.all(np.isfinite(q), axis=1)
    if bad.any():
        last = np.zeros(q.shape[1])
        for i in range(q.shape[0]):
            if bad[i]:
                q[i] = last
            else:
                last = q[i]
    return q, bad


def temporal_ramp(w, seg, r):
    """Make constraint weights (N,) fade in and out over at least 2r + 1 frames.

    A moving maximum over +-r frames, then a moving average over +-r frames,
    within each segment: frames at full weight stay at full weight (the contact
    is untouched), and a hand moving fast near contact no longer switches the
    constraint on or off within a single frame.
    """
    out = np.empty_like(w)
    for sid in np.unique(seg):
        idx = np.nonzero(seg == sid)[0]
        x = w[idx]
        pad = np.pad(x, r, mode="edge")
        win = np.lib.stride_tricks.sliding_window_view(pad, 2 * r + 1)
        dil = win.max(1)
        pad2 = np.pad(dil, r, mode="edge")
        out[idx] = np.lib.stride_tricks.sliding_window_view(pad2, 2 * r + 1).mean(1)
    return out


def _slice_track(t, sl):
    from .analysis import RelationTrack
    return RelationTrack(**{f: (getattr(t, f)[sl] if f != "name" else t.name)
                            for f in t.__dataclass_fields__})


def _borrow_pairs(t, w0, seg):
    """Frames that only the ramp made active take the key pair of the nearest frame
    (same segment) that was active before the ramp: they fade towards the coming
    (or from the past) contact, not towards whatever far pair happens to be closest."""
    new = (w0 <= 0) & (t.weight > 0)
    if not new.any():
        return
    act = np.nonzero(w0 > 0)[0]
    if act.size == 0:
        t.weight = np.where(new, 0.0, t.weight)
        return
    for i in np.nonzero(new)[0]:
        cand = act[seg[act] == seg[i]]
        if cand.size == 0:
            t.weight[i] = 0.0
            continue
        j = cand[np.argmin(np.abs(cand - i))]
        t.key_a[i], t.key_b[i], t.d1[i] = t.key_a[j], t.key_b[j], t.d1[j]
        t.sec_a[i], t.sec_b[i], t.d2[i] = -1, -1, np.inf
        t.held_from[i] = j


def _raise_weights(tracks, extra):
    """Copies of the tracks whose weights are at least ``extra[relation]`` (N,)."""
    import copy
    out = {}
    for rel, t in tracks.items():
        t = copy.copy(t)
        for f in ("key_a", "key_b", "d1", "sec_a", "sec_b", "d2", "held_from", "d1_own", "pin"):
            setattr(t, f, getattr(t, f).copy())
        if rel in extra:
            t.weight = np.maximum(t.weight, extra[rel])
        out[rel] = t
    return out


def _use_head(tracks):
    """Per side (N,) bool: the hand takes its head relation (else the hands one).

    A hand closer to the head than to the other hand takes the head relation; a
    head pin always does.  Where a hands pin is active and both hands would take
    the head, the hand not pinned to the head (the right one first) takes the
    hands pin instead, its other end held by the head; with one hand on the head
    the other takes the pin with that end fixed, so both contacts are kept.
    """
    hands = tracks["hands"]
    use = {}
    for s in "rl":
        t = tracks[f"{s}-head"]
        auto = (t.weight > 0) & ((t.d1 <= hands.d1) | (hands.weight <= 0) | (t.weight > hands.weight))
        use[s] = auto | t.pinned
    both = use["r"] & use["l"] & hands.pinned
    pin_r, pin_l = tracks["r-head"].pinned, tracks["l-head"].pinned
    use["r"] &= ~(both & ~pin_r)
    use["l"] &= ~(both & pin_r & ~pin_l)
    return use


def _hand_goals(tracks, P_src, P_dir):
    """Per side: key point index (N,), goal (N, 3), weight (N,), relation name (N,) and
    the pending one-end-fixed hand-hand constraints, resolved after the head ones."""
    N = P_src.shape[0]
    i = np.arange(N)
    hands, rh, lh = tracks["hands"], tracks["r-head"], tracks["l-head"]
    goals = {}
    use_head = _use_head(tracks)
    use_hands = {s: (~use_head[s]) & (hands.weight > 0) for s in "rl"}
    for s, tr in (("r", rh), ("l", lh)):
        k = np.where(use_head[s], tr.key_a, -1)
        # hand-hand: right is key_a, left is key_b
        kh = hands.key_a if s == "r" else hands.key_b
        k = np.where(use_hands[s], kh, k)
        goal = np.full((N, 3), np.nan)
        w = np.zeros(N)
        rel = np.full(N, "", dtype=object)
        m = use_head[s]
        if m.any():
            t1, _ = map_fixed(P_src[i, tr.key_a], P_src[i, tr.key_b], P_dir[i, tr.key_b])
            goal[m] = t1[m]
            w[m] = tr.weight[m]
            rel[m] = tr.name
        goals[s] = {"k": k, "goal": goal, "w": w, "rel": rel,
                    "fixed_to_other": np.zeros(N, bool)}
    both = use_hands["r"] & use_hands["l"]
    if both.any():
        tr_, tl_ = map_moving(P_src[i, hands.key_a], P_src[i, hands.key_b],
                              P_dir[i, hands.key_a], P_dir[i, hands.key_b])
        for s, t in (("r", tr_), ("l", tl_)):
            g = goals[s]
            g["goal"][both] = t[both]
            g["w"][both] = hands.weight[both]
            g["rel"][both] = "hands"
    for s, o in (("r", "l"), ("l", "r")):
        m = use_hands[s] & ~use_hands[o]
        g = goals[s]
        g["fixed_to_other"][m] = True
        g["w"][m] = hands.weight[m]
        g["rel"][m] = "hands"
    return goals


class Context:
    """Per (source, target, settings) data that does not change from frame to frame."""

    def __init__(self, source, target, settings):
        self.source, self.target, self.settings = source, target, settings
        self.settings_dict = settings.to_dict()
        self.chains_s = {s: ArmChain.build(source, s) for s in "rl"}
        self.chains_t = {s: ArmChain.build(target, s) for s in "rl"}
        self.hand_length = source.hand_length()
        self.target_hand_length = target.hand_length()
        # points whose position in the wrist frame does not depend on the arm DOF
        self.on_hand = {s: hand_points_mask(target, s) for s in "rl"}


def _solve_arm(ctx, side, q_out, Pt, Ps, k, goal, frames, prev_elbow=None, breaks=None,
               prev_elbows=None, prev_x=None):
    """Arm IK for the given frames (sorted indices) from the target pose Pt of those
    frames (this arm still at its direct-copy angles); writes into q_out."""
    if frames.size == 0:
        return None
    chain_s, chain_t, settings = ctx.chains_s[side], ctx.chains_t[side], ctx.settings
    kk = k[frames]
    ii = np.arange(frames.size)
    S = Pt.positions[:, chain_t.shoulder]
    Rpar = Pt.rotations[:, chain_t.parent]
    # source reference normals and hand orientation
    Psf = _subpose(Ps, frames)
    ref = reference_normals(chain_s, Psf, Psf.points[ii, kk])
    Rh_src = Psf.rotations[:, chain_s.wrist]
    Rw = Pt.rotations[:, chain_t.wrist]
    W = Pt.positions[:, chain_t.wrist]
    f = np.einsum("nji,nj->ni", Rw, Pt.points[ii, kk] - W)
    w = (settings.alpha, settings.beta, settings.gamma)
    guard = _head_guard(ctx, side, Pt, Psf, Rw, W) if settings.avoid_head else None
    sol = solve(chain_t, S, Rpar, f, goal[frames], Rh_src, ref, w,
                sequential=settings.smooth, prev_elbow=prev_elbow, breaks=breaks, guard=guard,
                prev_elbows=prev_elbows, prev_x=prev_x, g_good=settings.g_good)
    q_out[np.ix_(frames, chain_t.dof_idx)] = sol.angles
    # points on the forearm (the styloids) move with the wrist angles: fixed point
    fa = np.nonzero(~ctx.on_hand[side][kk])[0]
    for _ in range(40):
        if fa.size == 0:
            break
        fr = frames[fa]
        P2 = forward(ctx.target, q_out[fr])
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


def _intrusion(ctx, Ps, Pt):
    """Per side (N,): 0..1, how far the direct copy pushes that hand into the target's
    head beyond what the source does (+ 2 mm); full weight at 1 cm beyond."""
    from .analysis import smoothstep
    c, R, radii = head_ellipsoid(ctx.target, Pt)
    cs, Rs, rs = head_ellipsoid(ctx.source, Ps)
    out = {}
    for side in "rl":
        hand = HAND_SET[side]
        excess = head_depth(Pt.points[:, hand], c, R, radii) - head_depth(Ps.points[:, hand], cs, Rs, rs) - 0.002
        out[side] = smoothstep(excess / 0.01)
    return out


_GUARD_POINTS = ([f"carpal_distal_phalanx_{k}_tip" for k in range(1, 6)]
                 + [f"distal_phalanx_{k}_pad_pt" for k in range(1, 6)]
                 + ["metacarpal_phalanx_2_pt", "metacarpal_phalanx_5_pt", "palm_centre_pt",
                    "back_of_hand_pt"])


def _head_guard(ctx, side, Pt, Ps, Rw, W):
    """HeadGuard for one arm: 14 of its hand points in the wrist frame, the target's
    head, and the depth the source already had (+ 2 mm); active where the hand is
    within half a hand length of the head."""
    hand = np.array([POINT_INDEX[f"{side}_{n}"] for n in _GUARD_POINTS])
    fh = (Pt.points[:, hand] - W[:, None]) @ Rw                       # R^T (p - W), row form
    c, R, radii = head_ellipsoid(ctx.target, Pt)
    cs, Rs, rs = head_ellipsoid(ctx.source, Ps)
    allow = head_depth(Ps.points[:, hand], cs, Rs, rs) + 0.002
    x = (Pt.points[:, hand] - c[:, None]) @ R
    near = np.linalg.norm(x / radii, axis=-1).min(-1) < 1.0 + 0.5 * ctx.target_hand_length / radii.min()
    return HeadGuard(fh=fh, centre=c, R=R, radii=radii, allow=allow, active=near)


class _Sub:
    def __init__(self, rotations, positions, points):
        self.rotations, self.positions, self.points = rotations, positions, points


def _subpose(P, frames):
    return _Sub(P.rotations[frames], P.positions[frames], P.points[frames])


def retarget_steps(clip, source, target, settings: RetargetSettings, state=None, context=None,
                   segments=None):
    """Generator: yields (done, total); returns a RetargetResult.

    ``state`` (a dict, optional) carries the last solved elbow of each arm from
    one call to the next, so a stream retargeted frame by frame stays coherent.
    ``segments`` (N,) ints: the frames hold several sequences (clips) one after
    the other; temporal coherence never crosses from one to the next.
    """
    source = get_character(source)
    target = get_character(target)
    base = direct(clip, target)
    q_src, invalid = _sanitize(clip.dof)
    N = q_src.shape[0]
    total = 4 + 2 * ((N + CHUNK - 1) // CHUNK)
    done = 0
    yield done, total
    if settings.method == "direct":
        out = base.copy(dof=q_src)
        return RetargetResult(clip=out, direct=base, diagnostics={"invalid_input": invalid})
    ctx = context if context is not None else Context(source, target, settings)
    seg = np.zeros(N, np.int64) if segments is None else np.asarray(segments)
    Ps = forward(source, q_src)
    P_dir = forward(target, q_src)
    extra = {}
    if settings.target_proximity:
        # a relation is also a constraint where the direct copy brings the target's
        # points close although the source's are not (a big head, narrow shoulders);
        # source and direct copy are analysed in one call
        hl = np.r_[np.full(N, ctx.hand_length), np.full(N, ctx.target_hand_length)]
        both = analyse(np.concatenate([Ps.points, P_dir.points]), hl, settings.secondary_threshold,
                       settings.influence, settings.full)
        tracks = {rel: _slice_track(t, slice(0, N)) for rel, t in both.items()}
        extra = {rel: t.weight[N:] for rel, t in both.items()}
    else:
        tracks = analyse(Ps.points, ctx.hand_length, settings.secondary_threshold,
                         settings.influence, settings.full)
    if settings.avoid_head:
        intr = _intrusion(ctx, Ps, P_dir)
        for side in "rl":
            rel = f"{side}-head"
            extra[rel] = np.maximum(extra.get(rel, 0.0), intr[side])
    tracks = _raise_weights(tracks, extra)
    i_all = np.arange(N)
    r = int(round(settings.ramp * clip.fps))
    if r > 0 and N > 1:
        for t in tracks.values():
            w0 = t.weight
            t.weight = temporal_ramp(w0, seg, r)
            _borrow_pairs(t, w0, seg)
    pins, _, pin_warnings = check_pins(clip.pins, N)
    apply_pins(tracks, pins, Ps.points, seg, r, settings.secondary_threshold)
    for t in tracks.values():
        t.d1_own = np.linalg.norm(Ps.points[i_all, t.key_a] - Ps.points[i_all, t.key_b], axis=1)
    goals = _hand_goals(tracks, Ps.points, P_dir.points)
    done += 1
    yield done, total
    q_out = q_src.copy()
    diag = {s: {"G": np.full(N, np.nan), "G_terms": np.full((N, 3), np.nan),
                "key_error": np.full(N, np.nan), "key_vector_error": np.full(N, np.nan),
                "unreachable": np.zeros(N, bool), "clamped": np.zeros(N, bool),
                "solved": np.zeros(N, bool)} for s in "rl"}

    def run_side(s, frames, P_before):
        nonlocal done
        g = goals[s]
        prev = None
        if state is not None and state.get(s) is not None and frames.size and frames[0] == 0:
            prev = (-1,) + tuple(state[s])
        for a in range(0, frames.size, CHUNK):
            fr = frames[a:a + CHUNK]
            if prev is not None and prev[0] >= 0 and seg[fr[0]] != seg[prev[0]]:
                prev = None
            breaks = np.concatenate([[False], seg[fr[1:]] != seg[fr[:-1]]])
            # a solved frame after an unsolved one follows that frame's (direct) elbow
            ext = np.full((fr.size, 3), np.nan)
            gap = np.concatenate([[fr[0] > 0], fr[1:] != fr[:-1] + 1]) & (fr > 0)
            gap &= seg[np.maximum(fr - 1, 0)] == seg[fr]
            if prev is not None and prev[0] == fr[0] - 1:
                gap[0] = False
            ext[gap] = P_before.positions[fr[gap] - 1, ctx.chains_t[s].elbow]
            sol = _solve_arm(ctx, s, q_out, _subpose(P_before, fr), Ps, g["k"], g["goal"], fr,
                             prev_elbow=None if prev is None else prev[1],
                             prev_x=None if prev is None else prev[2], breaks=breaks,
                             prev_elbows=ext)
            if sol is not None:
                d = diag[s]
                d["G"][fr], d["G_terms"][fr] = sol.G, sol.terms
                d["unreachable"][fr], d["clamped"][fr] = sol.unreachable, sol.clamped
                d["solved"][fr] = True
                prev = (fr[-1], sol.E[-1].copy(), np.r_[sol.rotvec[-1], sol.psi[-1]])
                if state is not None and fr[-1] == N - 1:
                    state[s] = prev[1:]
            done += 1
            yield done, total

    # goals that depend only on the direct pose
    for s in "rl":
        g = goals[s]
        k = g["k"]
        pd = np.where(k[:, None] >= 0, P_dir.points[i_all, np.maximum(k, 0)], np.nan)
        ready = (g["w"] > 0) & ~g["fixed_to_other"]
        g["goal"] = np.where(ready[:, None], pd + g["w"][:, None] * (g["goal"] - pd), g["goal"])
        # frames whose goal is where direct copying puts the point keep the source angles
        moved = ready & (np.linalg.norm(g["goal"] - pd, axis=1) > 1e-9)
        yield from run_side(s, np.nonzero(moved)[0], P_dir)
    # hand-hand constraints with the other hand held by the head: one end fixed
    hands = tracks["hands"]
    P_now = forward(target, q_out) if any(goals[s]["fixed_to_other"].any() for s in "rl") else None
    for s, o in (("r", "l"), ("l", "r")):
        g = goals[s]
        m = g["fixed_to_other"]
        if not m.any():
            continue
        mine, other = (hands.key_a, hands.key_b) if s == "r" else (hands.key_b, hands.key_a)
        t1, _ = map_fixed(Ps.points[i_all, mine], Ps.points[i_all, other], P_now.points[i_all, other])
        pd = P_now.points[i_all, mine]
        goal = pd + g["w"][:, None] * (t1 - pd)
        g["goal"] = np.where(m[:, None], goal, g["goal"])
        moved = m & (np.linalg.norm(goal - pd, axis=1) > 1e-9)
        yield from run_side(s, np.nonzero(moved)[0], P_dir)
    done += 1
    yield done, total
    # secondary pairs: finger IK
    if settings.finger_ik:
        _secondary(target, tracks, goals, Ps, q_out)
    done += 1
    yield done, total
    # diagnostics
    Pt = forward(target, q_out)
    for s in "rl":
        g, d = goals[s], diag[s]
        k = np.maximum(g["k"], 0)
        has = (g["k"] >= 0) & (g["w"] > 0)
        err = np.linalg.norm(Pt.points[i_all, k] - g["goal"], axis=1)
        d["key_error"] = np.where(has, err, np.nan)
        d["goal"] = np.where(has[:, None], g["goal"], np.nan)
        d["key_point"] = np.where(has, g["k"], -1)
        if state is not None and not d["solved"][-1]:
            state[s] = None     # the arm was free on the last frame: no elbow to follow
    for rel in ("hands", "r-head", "l-head"):
        t = tracks[rel]
        e = np.linalg.norm(t.key_vector(Pt.points) - t.key_vector(Ps.points), axis=1)
        diag[f"{rel}_key_vector_error"] = np.where(t.weight > 0, e, np.nan)
    relations = [frame_relations(tracks, i, pins) for i in range(N)]
    for i in range(N):
        for r in relations[i]:
            r["key_vector_error"] = float(diag[f"{r['relation']}_key_vector_error"][i])
    diag["relations"] = relations
    diag["invalid_input"] = invalid
    diag["tracks"] = tracks
    diag["pin_warnings"] = pin_warnings
    out = base.copy(dof=q_out, provenance={
        "kind": "retargeted", "method": "paper", "from": clip.gloss or clip.path,
        "source": source.name, "target": target.name, "settings": dict(ctx.settings_dict),
        "parent": clip.provenance})
    done = total
    yield done, total
    return RetargetResult(clip=out, direct=base, diagnostics=diag)


def _secondary(target, tracks, goals, Ps, q_out):
    """Finger IK for secondary pairs whose moving point is on a finger; updates q_out."""
    for s in "rl":
        g = goals[s]
        rel = g["rel"]
        for relname in ("r-head", "l-head", "hands"):
            t = tracks[relname]
            m = (rel == relname) & (t.sec_a >= 0) & (g["w"] >= 1.0)
            if relname == "hands":
                mine, other = (t.sec_a, t.sec_b) if s == "r" else (t.sec_b, t.sec_a)
                keymine = t.key_a if s == "r" else t.key_b
            else:
                mine, other, keymine = t.sec_a, t.sec_b, t.key_a
            if not m.any():
                continue
            for k in np.unique(mine[m]):
                fr = np.nonzero(m & (mine == k))[0]
                info = point_digit(target, int(k))
                if info is None or info[0] != s:
                    continue
                # do not move the finger that carries the key point
                kinfo = [point_digit(target, int(x)) for x in keymine[fr]]
                keep = np.array([ki is None or ki[1] != info[1] for ki in kinfo])
                fr = fr[keep]
                if fr.size == 0:
                    continue
                Pt = forward(target, q_out[fr])
                ii = np.arange(fr.size)
                goal, _ = map_fixed(Ps.points[fr, mine[fr]], Ps.points[fr, other[fr]],
                                    Pt.points[ii, other[fr]])
                q_out[fr], _ = solve_finger(target, q_out[fr], Pt, int(k), goal)


def _local_track(t, sl, pin_local):
    """A track over concatenated clips cut to one clip: frame and pin numbers local."""
    t = _slice_track(t, sl)
    t.held_from = np.where(t.held_from >= 0, t.held_from - sl.start, -1)
    t.pin = np.where(t.pin >= 0, np.asarray(pin_local, np.int64)[np.maximum(t.pin, 0)], -1)
    return t


def _local_relations(rels, a):
    out = []
    for frame in rels:
        out.append([dict(r, held_from=None if r["held_from"] is None else r["held_from"] - a)
                    for r in frame])
    return out


def split_result(res: RetargetResult, clips, bounds, pin_local=(), pin_warnings=None) -> list:
    """Cut a result over concatenated clips back into one result per clip.

    ``pin_local`` and ``pin_warnings`` as returned by :func:`.pins.offset_pins`.
    """
    out = []
    d = res.diagnostics
    pin_local = list(pin_local) or [-1]
    for ci, (clip, (a, b)) in enumerate(zip(clips, bounds)):
        sl = slice(a, b)
        dd = {}
        for k, v in d.items():
            if k in ("l", "r"):
                dd[k] = {kk: vv[sl] for kk, vv in v.items()}
            elif k == "tracks":
                dd[k] = {rel: _local_track(t, sl, pin_local) for rel, t in v.items()}
            elif k == "relations":
                dd[k] = _local_relations(v[sl], a)
            elif k == "pin_warnings":
                dd[k] = list(pin_warnings[ci]) if pin_warnings else []
            else:
                dd[k] = v[sl]
        prov = dict(res.clip.provenance, **{"from": clip.gloss or clip.path, "parent": clip.provenance})
        out.append(RetargetResult(
            clip=clip.copy(dof=res.clip.dof[sl].copy(), character=res.clip.character, provenance=prov),
            direct=direct(clip, res.clip.character), diagnostics=dd))
    return out


def retarget_batch_steps(clips, source, target, settings: RetargetSettings):
    """Retarget many clips in one vectorised pass (much faster than one by one).

    Generator: yields (done, total); returns a list of RetargetResult, one per clip.
    Temporal coherence never crosses from one clip to the next.
    """
    from ..clip import Clip
    clips = list(clips)
    if not clips:
        return []
    bounds, a = [], 0
    for c in clips:
        bounds.append((a, a + c.n_frames))
        a += c.n_frames
    seg = np.concatenate([np.full(c.n_frames, i) for i, c in enumerate(clips)])
    pins, pin_local, pin_warnings = offset_pins(clips, bounds)
    big = Clip(dof=np.concatenate([c.dof for c in clips]), fps=clips[0].fps,
               character=clips[0].character, pins=pins)
    res = yield from retarget_steps(big, source, target, settings, segments=seg)
    return split_result(res, clips, bounds, pin_local, pin_warnings)


class StreamRetargeter:
    """Frame-at-a-time retargeting for live capture (keeps the elbow coherent)."""

    def __init__(self, source, target, settings: RetargetSettings | None = None, fps=100.0):
        from ..clip import Clip
        self.source = get_character(source)
        self.target = get_character(target)
        # live preview: accept a slightly lower G for latency (see RetargetSettings.g_good)
        self.settings = settings or RetargetSettings(g_good=0.95)
        self._Clip = Clip
        self.fps = fps
        self.state = {}
        self.context = Context(self.source, self.target, self.settings)

    def reset(self):
        self.state = {}

    def step(self, q):
        """Retarget one frame (70,) radians; returns (q_out (70,), frame_info dict)."""
        clip = self._Clip(dof=np.asarray(q, dtype=np.float64)[None], fps=self.fps)
        gen = retarget_steps(clip, self.source, self.target, self.settings, self.state, self.context)
        while True:
            try:
                next(gen)
            except StopIteration as st:
                res = st.value
                break
        return res.clip.dof[0], res.frame_info(0)


__all__ = ["retarget_steps", "StreamRetargeter"]
