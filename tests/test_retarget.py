"""Retargeting engine: mapping, analysis, arm IK, finger IK, whole clips."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st
from numpy.testing import assert_allclose

from core.model.character import POINT_INDEX
from core.model.characters import bundled_names, get_character
from core.model.clip import Clip
from core.model.kinematics import forward, limit_violations
from core.retarget import RetargetSettings, direct, retarget
from core.retarget.analysis import analyse
from core.retarget.armik import ArmChain, brute_force, reach, reference_normals, solve
from core.retarget.fingerik import solve_finger
from core.retarget.mapping import map_fixed, map_moving
from core.model.skeleton import N_DOF, dof

TIP = "r_carpal_distal_phalanx_2_tip"
TARGETS = [n for n in bundled_names() if n != "Joe"]


def pointing_pose():
    q = np.zeros(N_DOF)
    for d in ("middle", "ring", "pinky"):
        q[dof(f"r_{d}1_flexion")] = np.radians(85)
        q[dof(f"r_{d}2_flexion")] = np.radians(100)
        q[dof(f"r_{d}3_flexion")] = np.radians(60)
    q[dof("r_shoulder_flexion")] = np.radians(40)
    q[dof("r_elbow_flexion")] = np.radians(100)
    return q


def eye_clip(joe, gap=0.003, n=40):
    q0 = pointing_pose()
    P = forward(joe, q0).points[0]
    q1, ok = reach(joe, q0, "r", TIP, P[POINT_INDEX["l_eye_pt"]] + [0, 0, gap])
    assert ok
    frames = [q0 + (q1 - q0) * min(1.0, t / (n // 2)) for t in range(n)]
    return Clip(dof=np.array(frames), fps=30, gloss="EYE", contact_class="hand-head")


# ---- mapping -----------------------------------------------------------
def test_map_fixed_hand_made():
    s1, s2 = np.array([0.1, 1.6, 0.12]), np.array([0.03, 1.64, 0.11])
    t2 = np.array([0.025, 1.40, 0.09])
    t1p, t2p = map_fixed(s1, s2, t2)
    assert_allclose(t1p, [0.095, 1.36, 0.10])
    assert_allclose(t2p, t2)
    assert_allclose(t1p - t2p, s1 - s2)


def test_map_moving_hand_made():
    s1, s2 = np.array([0.02, 1.2, 0.3]), np.array([-0.02, 1.2, 0.3])
    t1, t2 = np.array([0.05, 1.0, 0.2]), np.array([-0.01, 1.1, 0.2])
    t1p, t2p = map_moving(s1, s2, t1, t2)
    assert_allclose(t1p, [0.04, 1.05, 0.2])
    assert_allclose(t2p, [0.0, 1.05, 0.2])
    assert_allclose(t1p - t2p, s1 - s2)
    assert_allclose((t1p + t2p) / 2, (t1 + t2) / 2)


# ---- analysis ------------------------------------------------------------
def test_analysis_finds_key_and_secondary_pairs(joe):
    clip = eye_clip(joe, gap=0.0)
    P = forward(joe, clip.dof).points
    tr = analyse(P, joe.hand_length(), secondary_threshold=0.03)
    rh = tr["r-head"]
    assert rh.key_a[-1] == POINT_INDEX[TIP] and rh.key_b[-1] == POINT_INDEX["l_eye_pt"]
    assert rh.d1[-1] < 1e-9 and rh.weight[-1] == 1.0
    assert rh.sec_a[-1] >= 0 and rh.d2[-1] <= 0.03 and rh.d2[-1] >= rh.d1[-1]
    assert rh.weight[0] == 0.0          # hand far from the head at the start
    # threshold is a parameter: with 1 mm no secondary pair survives
    tr2 = analyse(P, joe.hand_length(), secondary_threshold=0.001)
    assert tr2["r-head"].sec_a[-1] == -1


# ---- arm IK --------------------------------------------------------------
def _random_problem(ch_t, target, source, ch_s, rng, k):
    q = rng.uniform(target.limits[:, 0], target.limits[:, 1])
    qt = q.copy()
    qt[ch_t.dof_idx] = rng.uniform(ch_t.lo, ch_t.hi)
    p = forward(target, qt).points[0, k]
    P = forward(target, q)
    Rw, W = P.rotations[:, ch_t.wrist], P.positions[:, ch_t.wrist]
    f = np.einsum("nji,nj->ni", Rw, P.points[:, k] - W)
    Ps = forward(source, rng.uniform(source.limits[:, 0], source.limits[:, 1]))
    ref = reference_normals(ch_s, Ps, Ps.points[:, k])
    return q, P, f, p, Ps, ref


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), name=st.sampled_from(TARGETS), side=st.sampled_from("lr"))
def test_ik_reaches_random_reachable_targets_within_limits(seed, name, side):
    rng = np.random.default_rng(seed)
    target, source = get_character(name), get_character("Joe")
    ch_t, ch_s = ArmChain.build(target, side), ArmChain.build(source, side)
    k = POINT_INDEX[f"{side}_carpal_distal_phalanx_{rng.integers(1, 6)}_tip"]
    q, P, f, p, Ps, ref = _random_problem(ch_t, target, source, ch_s, rng, k)
    sol = solve(ch_t, P.positions[:, ch_t.shoulder], P.rotations[:, ch_t.parent], f, p[None],
                Ps.rotations[:, ch_s.wrist], ref)
    q2 = q.copy()
    q2[ch_t.dof_idx] = sol.angles[0]
    err = np.linalg.norm(forward(target, q2).points[0, k] - p)
    assert not sol.clamped[0] and not sol.unreachable[0]
    assert err <= 1e-4
    assert not limit_violations(target, q2).any()
    assert np.all(np.isfinite(sol.G))


@pytest.mark.parametrize("seed", range(5))
def test_G_no_lower_than_brute_force(seed, joe):
    """Sampled retargeting problems: a source pose on Joe, its key point goal moved
    by a few centimetres on the target; compare with the paper's dense grid."""
    rng = np.random.default_rng(100 + seed)
    target = get_character(TARGETS[seed % len(TARGETS)])
    side = "rl"[seed % 2]
    ch_t, ch_s = ArmChain.build(target, side), ArmChain.build(joe, side)
    k = POINT_INDEX[f"{side}_carpal_distal_phalanx_2_tip"]
    qs = rng.uniform(joe.limits[:, 0], joe.limits[:, 1])
    qs[ch_s.dof_idx] = rng.uniform(ch_s.lo, ch_s.hi) * 0.7
    Ps, Pt = forward(joe, qs), forward(target, qs)
    p = Pt.points[0, k] + rng.normal(scale=0.02, size=3)
    Rw, W = Pt.rotations[:, ch_t.wrist], Pt.positions[:, ch_t.wrist]
    f = np.einsum("nji,nj->ni", Rw, Pt.points[:, k] - W)
    ref = reference_normals(ch_s, Ps, Ps.points[:, k])
    S, Rpar = Pt.positions[:, ch_t.shoulder], Pt.rotations[:, ch_t.parent]
    sol = solve(ch_t, S, Rpar, f, p[None], Ps.rotations[:, ch_s.wrist], ref)
    G_bf, ang, feasible = brute_force(ch_t, S[0], Rpar[0], f[0], p, tuple(r[0] for r in ref))
    if feasible:
        assert not sol.clamped[0]
        assert sol.G[0] >= G_bf - 1e-3, (sol.G[0], G_bf)


def test_unreachable_target_is_flagged_not_nan(joe):
    ch = ArmChain.build(joe, "r")
    q = pointing_pose()
    P = forward(joe, q)
    k = POINT_INDEX[TIP]
    Rw, W = P.rotations[:, ch.wrist], P.positions[:, ch.wrist]
    f = np.einsum("nji,nj->ni", Rw, P.points[:, k] - W)
    far = P.positions[0, ch.shoulder] + np.array([0.0, 0.0, 5.0])
    ref = reference_normals(ch, P, P.points[:, k])
    sol = solve(ch, P.positions[:, ch.shoulder], P.rotations[:, ch.parent], f, far[None], Rw, ref)
    assert sol.unreachable[0]
    assert np.all(np.isfinite(sol.angles)) and np.all(np.isfinite(sol.G))
    assert np.all(sol.angles >= ch.lo - 1e-12) and np.all(sol.angles <= ch.hi + 1e-12)
    q2, ok = reach(joe, q, "r", TIP, far)
    assert not ok and np.all(np.isfinite(q2))


def test_finger_ik_moves_secondary_point(joe):
    from core.model.skeleton import digit_dofs
    rng = np.random.default_rng(3)
    idx = digit_dofs("r", "thumb")
    q = np.repeat(pointing_pose()[None], 8, 0)
    q[:, idx] = rng.uniform(joe.limits[idx, 0], joe.limits[idx, 1], (8, 5)) * 0.5
    qg = q.copy()
    qg[:, idx] += rng.normal(scale=0.25, size=(8, 5))
    qg = np.clip(qg, joe.limits[:, 0], joe.limits[:, 1])
    k = POINT_INDEX["r_carpal_distal_phalanx_1_tip"]
    goal = forward(joe, qg).points[:, k]          # reachable by construction
    q2, err = solve_finger(joe, q, forward(joe, q), k, goal)
    assert np.all(err < 1e-4), err
    assert not limit_violations(joe, q2).any()
    changed = np.nonzero(np.any(np.abs(q2 - q) > 1e-12, axis=0))[0]
    assert set(changed) <= set(idx)


# ---- whole clips ---------------------------------------------------------
@pytest.mark.cpu_sensitive
def test_joe_to_joe_is_identity(joe):
    clip = eye_clip(joe)
    res = retarget(clip, "Joe", "Joe")
    assert np.array_equal(res.clip.dof, clip.dof)


@pytest.mark.parametrize("name", TARGETS)
def test_contact_preserved_on_every_target(joe, name):
    clip = eye_clip(joe, gap=0.002)
    res = retarget(clip, joe, name)
    tr = res.diagnostics["tracks"]["r-head"]
    full = tr.weight >= 1.0
    assert full.sum() >= 10
    err = res.diagnostics["r-head_key_vector_error"][full]
    assert np.nanmax(err) <= 1e-4
    before = forward(get_character(name), res.direct.dof).points
    src = forward(joe, clip.dof).points
    kv = lambda P: P[:, POINT_INDEX[TIP]] - P[:, POINT_INDEX["l_eye_pt"]]  # noqa: E731
    assert np.linalg.norm(kv(before)[-1] - kv(src)[-1]) > 0.01  # direct copy misses the eye
    assert not limit_violations(get_character(name), res.clip.dof).any()
    assert res.clip.provenance["target"] == name and res.clip.provenance["method"] == "paper"


def test_nan_and_coincident_frames(joe):
    clip = eye_clip(joe, gap=0.0)   # last frames: key points coincide (d1 = 0)
    q = clip.dof.copy()
    q[5, 3] = np.nan
    q[6, :] = np.inf
    res = retarget(Clip(dof=q, fps=30), joe, "YuXin")
    assert np.all(np.isfinite(res.clip.dof))
    assert res.diagnostics["invalid_input"][[5, 6]].all()
    assert not res.diagnostics["invalid_input"][[4, 7]].any()
    e = res.diagnostics["r-head_key_vector_error"][-5:]
    assert np.nanmax(e) < 1e-4


def test_direct_copies_angles(joe):
    clip = eye_clip(joe)
    d = direct(clip, get_character("Lili"))
    assert np.array_equal(d.dof, clip.dof) and d.character == "Lili"
    assert d.provenance["method"] == "direct"


def test_settings_validate():
    with pytest.raises(ValueError):
        RetargetSettings(method="magic")
    with pytest.raises(ValueError):
        RetargetSettings(alpha=float("nan"))


@pytest.mark.cpu_sensitive
def test_batch_equals_clip_by_clip(joe):
    from core.model.library import bundled_library
    from core.retarget import retarget_batch
    lib = bundled_library()
    clips = [lib.load(g) for g in ("EYE", "HUMAN", "HIT", "HELLO")]
    batch = retarget_batch(clips, joe, "Susan")
    for c, b in zip(clips, batch):
        one = retarget(c, joe, "Susan")
        assert np.array_equal(one.clip.dof, b.clip.dof)
        assert b.clip.n_frames == c.n_frames and b.clip.gloss == c.gloss
        assert b.frame_info(3)["frame"] == 3


def test_hand_kept_out_of_a_larger_head(joe):
    """MOTHER (thumb at the chin, fingers spread) on the big-headed Lili: without the
    head guard the fingers sink into the face; with it, no deeper than the source + 2.5 mm."""
    from core.evaluation.metrics import head_penetration
    from core.model.library import bundled_library
    clip = bundled_library().load("MOTHER")
    lili = get_character("Lili")
    src = head_penetration(joe, forward(joe, clip.dof)).max()
    off = retarget(clip, joe, lili, RetargetSettings(avoid_head=False))
    on = retarget(clip, joe, lili)
    d_off = head_penetration(lili, forward(lili, off.clip.dof)).max()
    d_on = head_penetration(lili, forward(lili, on.clip.dof)).max()
    assert d_off > src + 0.01
    assert d_on <= src + 0.0025
    for side in "lr":
        ke = on.diagnostics[side]["key_error"]
        assert np.nanmax(np.r_[ke, 0]) <= 1e-4


def test_streamed_frames_reach_their_goals(joe):
    from core.retarget.stream import StreamRetargeter
    clip = eye_clip(joe, gap=0.002)
    sr = StreamRetargeter(joe, "YuXin")
    out = []
    for q in clip.dof:
        out.append(sr.step(q).copy())
        info = sr.frame_info()
        if "r" in info and info["r"]["key_error"] is not None and np.isfinite(info["r"]["key_error"]):
            assert info["r"]["key_error"] <= 1e-4
    out = np.array(out)
    assert np.all(np.isfinite(out)) and not limit_violations(get_character("YuXin"), out).any()
    whole = retarget(clip, joe, "YuXin").clip.dof
    # frame by frame lands on the same contact as the whole clip (the elbow may differ)
    P1, P2 = forward(get_character("YuXin"), out).points, forward(get_character("YuXin"), whole).points
    k = POINT_INDEX[TIP]
    assert np.max(np.linalg.norm(P1[-5:, k] - P2[-5:, k], axis=-1)) < 1e-4


def test_temporal_ramp_keeps_contacts_and_slows_switches():
    from core.retarget.weights import temporal_ramp
    w = np.zeros(30)
    w[10:15] = 1.0                       # a contact switched on and off within one frame
    seg = np.zeros(30, int)
    seg[20:] = 1                         # a second clip starts at frame 20
    w[20] = 1.0
    r = temporal_ramp(w, seg, 3)
    assert np.all(r[10:15] == 1.0)                       # full-weight frames untouched
    assert 0 < r[8] < r[9] < 1 and 0 < r[16] < r[15]     # fades before and after
    assert np.all(np.diff(r[:10]) >= 0) and r[3] == 0.0  # at least 2r+1 frames of fade
    assert r[20] == 1.0 and 0 < r[23] < 1 and r[27] == 0.0
    # nothing leaks across clips: the first clip alone gives the same weights
    assert np.array_equal(r[:20], temporal_ramp(w[:20], seg[:20], 3))


def test_temporal_ramp_of_all_segments_at_once_equals_one_segment_at_a_time():
    """The one-pass ramp gives bit for bit the per-segment moving max and mean (edges
    repeated per segment): segments in any order, of one frame, windows longer than a
    segment and long enough for numpy's pairwise sums, no frames at all."""
    from core.retarget.weights import temporal_ramp

    def per_segment(w, seg, r):
        out = np.empty_like(w)
        for sid in np.unique(seg):
            idx = np.nonzero(seg == sid)[0]
            pad = np.pad(w[idx], r, mode="edge")
            dil = np.lib.stride_tricks.sliding_window_view(pad, 2 * r + 1).max(1)
            out[idx] = np.lib.stride_tricks.sliding_window_view(np.pad(dil, r, mode="edge"), 2 * r + 1).mean(1)
        return out
    rng = np.random.default_rng(0)
    for trial in range(400):
        n, r = int(rng.integers(1, 120)), int(rng.integers(0, 12))
        w = np.where(rng.random(n) < 0.5, rng.random(n), 0.0)
        seg = np.sort(rng.integers(0, 6, n)) if trial % 3 else rng.integers(0, 5, n)
        assert np.array_equal(temporal_ramp(w, seg, r), per_segment(w, seg, r)), trial
    assert temporal_ramp(np.zeros(0), np.zeros(0, int), 3).shape == (0,)


def test_target_proximity_keeps_the_approach_off_a_larger_nose(joe):
    """DREAM goes to the forehead past the nose; on the child YuXin the direct copy's
    path brushes the nose (a few cm) although Joe's stays ~10 cm away.  With
    target_proximity the approach keeps Joe's relative distance."""
    from core.model.library import bundled_library
    from core.retarget.analysis import analyse
    clip = bundled_library().load("DREAM")
    yx = get_character("YuXin")
    src = analyse(forward(joe, clip.dof).points, joe.hand_length())["r-head"].d1
    dist = {}
    for on in (False, True):   # ramp off: the weight ramp alone also widens the approach
        r = retarget(clip, joe, yx, RetargetSettings(target_proximity=on, ramp=0.0))
        dist[on] = analyse(forward(yx, r.clip.dof).points, yx.hand_length())["r-head"].d1
    approach = (src > 0.08) & (src < 0.13)
    assert approach.any()
    assert dist[False][approach].min() < 0.05
    assert dist[True][approach].min() > 0.08
