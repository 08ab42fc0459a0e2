"""Joint-space continuity of the retargeted arms (core.retarget.continuity, ``joint_acc``):
the one-frame jumps of the shoulder's Euler singularity and of solution switches are
spread over a smooth path, the key points stay on their goals, and incremental updates
still equal a full retarget."""

from __future__ import annotations

import numpy as np
import pytest

from core.model.characters import get_character
from core.model.clip import Clip
from core.model.library import bundled_library
from core.retarget import RetargetSettings, retarget
from core.retarget.armik import ArmChain
from tools.bench_engine import _peak_world_acc
from core.retarget.continuity import MERGE_GAP, half_widths, joint_acc, smooth_target, windows
from core.retarget.incremental import edited_frames, retarget_update

from test_incremental import differences

JOE = get_character("Joe")
OFF = RetargetSettings(joint_acc=0.0)
ARM = np.concatenate([ArmChain.build(JOE, s).dof_idx for s in "lr"])


def peak_deg(q, fps):
    """Peak arm joint acceleration, deg/s^2 (as the bench measures it)."""
    return float(np.degrees(np.abs(np.diff(q[:, ARM], 2, axis=0)).max()) * fps * fps)


@pytest.fixture(scope="module")
def source_peak():
    """The source's peak arm joint acceleration over the bundled library (13,806 deg/s^2)."""
    return max(peak_deg(c.dof, c.fps) for _, c in bundled_library().clips())


@pytest.mark.parametrize("word,target", [("EAR", "Lisa"), ("EAR", "Jali"), ("HEAD", "YuXin"), ("HIT", "Lisa"),
                                         ("HEAD", "Lili")])
def test_one_frame_jumps_fall_below_twice_the_source(word, target, source_peak):
    """EAR on Lisa crosses the shoulder's Euler pole (152,679 deg/s^2 before), HEAD on
    YuXin switches the hand's solution on hard frames (100,756 before), HIT on Lisa
    turns the wrist for the three frames its key point is the ulnar styloid, on the
    forearm (48,312 before); HEAD on Lili (165,051 before) lets a few frames on the way
    back from the head off their goal (at the edge of her reach)."""
    clip = bundled_library().load(word)
    tgt = get_character(target)
    old, new = retarget(clip, JOE, tgt, OFF), retarget(clip, JOE, tgt)
    assert peak_deg(old.clip.dof, clip.fps) > 2 * source_peak
    assert peak_deg(new.clip.dof, clip.fps) <= 2 * source_peak
    far = RetargetSettings().full * JOE.hand_length()
    for s in "rl":
        d, d0 = new.diagnostics[s], old.diagnostics[s]
        assert np.array_equal(d["solved"], d0["solved"])
        moved, rel = d["joint_smoothed"], d["joint_released"]
        assert not (moved & ~d["joint_window"]).any() and not (rel & ~moved).any()
        # the key point stays on its goal on every frame moved but those let go, whose
        # key pair is farther apart than ``full`` on the source (no contact)
        assert np.nanmax(np.r_[0.0, d["key_error"][moved & ~rel]]) <= 1e-6
        held = d["solved"] & ~rel
        assert not (np.nan_to_num(d["key_error"][held]) > np.maximum(np.nan_to_num(d0["key_error"][held]), 1e-6)).any()
        rels = new.diagnostics["tracks"][f"{s}-head"], new.diagnostics["tracks"]["hands"]
        assert all(min(t.d1_own[i] for t in rels) > far for i in np.flatnonzero(rel))
    assert any(new.diagnostics[s]["joint_smoothed"].any() for s in "rl")
    assert any(new.diagnostics[s]["joint_released"].any() for s in "rl") == (target == "Lili")
    # no world-space cost: elbows, wrists and index tips accelerate no more than before
    assert _peak_world_acc(tgt, new.clip.dof, clip.fps) <= 1.05 * _peak_world_acc(tgt, old.clip.dof, clip.fps)


def _guard_excess(tgt, Ps, q, side):
    """(N,) the arm IK guards' measure of pose q (N, 70) of ``tgt``: how far its guarded hand
    points lie deeper in the head, plus how far they or the forearm samples lie deeper
    in the chest, than the source pose Ps's (+ SLACK), metres."""
    from core.model.volumes import torso_box
    from core.model.character import head_ellipsoid
    from core.model.kinematics import forward
    from core.model.skeleton import JOINT_INDEX
    from core.retarget.arms import _GUARDED
    from core.retarget.guards import FOREARM_SAMPLES, SLACK, head_depth, torso_depth
    hand, v, out = _GUARDED[side], JOINT_INDEX["vl1"], []
    for ch, P in ((tgt, forward(tgt, q)), (JOE, Ps)):
        c = ArmChain.build(ch, side)
        E, W = P.positions[:, c.elbow], P.positions[:, c.wrist]
        fore = E[:, None] + np.array(FOREARM_SAMPLES)[:, None] * (W - E)[:, None]
        O, R, box = P.positions[:, v], P.rotations[:, v], torso_box(ch)
        out.append((head_depth(P.points[:, hand], *head_ellipsoid(ch, P)), torso_depth(P.points[:, hand], O, R, *box),
                    torso_depth(fore, O, R, *box)))
    (h, th, tf), (hs, ths, tfs) = out
    return np.maximum(h - hs - SLACK, 0) + np.maximum(np.maximum(th - ths, tf - tfs) - SLACK, 0)


@pytest.mark.parametrize("word,target", [("HIT", "Lisa"), ("HEAD", "Lili")])
def test_released_and_wrist_only_frames_go_no_deeper_into_head_or_chest(word, target, monkeypatch):
    """The frames the smoothing lets off their goal (HEAD on Lili) or turns at the wrist only
    (HIT on Lisa), which the compass search's guard cost does not score, put the hand
    and forearm no deeper into the head or chest than the solved arm did (the stages
    after it switched off, so the clip holds the smoothing's angles)."""
    import core.retarget.stages as stages
    from core.model.kinematics import forward
    for name in ("fingers", "no_harm", "follow"):
        monkeypatch.setattr(stages, name, lambda job: None)
    clip, tgt = bundled_library().load(word), get_character(target)
    res = retarget(clip, JOE, tgt)
    q0, Ps, checked = res.trace["q_arms"], forward(JOE, clip.dof), 0
    for s in "rl":
        d, dof = res.diagnostics[s], ArmChain.build(tgt, s).dof_idx
        q1 = q0.copy()
        q1[:, dof] = res.clip.dof[:, dof]
        wrist_only = d["joint_smoothed"] & (q1[:, dof[:5]] == q0[:, dof[:5]]).all(1)
        f = np.flatnonzero(d["joint_released"] | wrist_only)
        e0, e1 = (_guard_excess(tgt, Ps, q, s)[f] for q in (q0, q1))
        assert (e1 <= e0 + 1e-9).all(), f[e1 > e0 + 1e-9]
        checked += f.size
    assert checked


def test_windows_and_the_smooth_target():
    seg = np.r_[np.zeros(20, np.int64), np.ones(20, np.int64)]
    spike = np.zeros(40, bool)
    spike[[3, 5, 18, 21]] = True
    free = np.ones(40, bool)
    free[30:] = False
    assert windows(spike, free, seg, 2) == [(1, 7), (16, 19), (20, 23)]
    free[:10] = False
    assert windows(spike, free, seg, 2) == [(16, 19), (20, 23)]
    # windows up to MERGE_GAP frames apart are one (the frames between included)
    assert MERGE_GAP == 2
    one = np.zeros(40, bool)
    one[[3, 10]] = True
    assert windows(one, np.ones(40, bool), seg, 2) == [(1, 12)]
    one[10], one[11] = False, True
    assert windows(one, np.ones(40, bool), seg, 2) == [(1, 5), (9, 13)]
    # a window spans the frames a raised cosine needs to bring the jump under the limit
    acc = np.radians([0.0, 25000.0, 152679.0, 1e6])
    assert half_widths(acc, np.radians(25000.0), 30.0).tolist() == [2, 4, 5, 6]
    # a step of one DOF becomes a smooth ramp; a straight line is kept; fixed DOF stay
    seg1 = np.zeros(20, np.int64)
    q = np.c_[np.r_[np.zeros(10), np.ones(10)], np.linspace(0, 1, 20), np.r_[np.zeros(10), np.ones(10)]]
    var = np.ones((20, 3), bool)
    var[:, 2] = False
    full = q.copy()
    full[4:16] = smooth_target(q, q, var, seg1, 4, 15, rho=1e-3)
    assert joint_acc(full[:, :1], seg1, 1.0).max() < 0.2 * joint_acc(q[:, :1], seg1, 1.0).max()
    np.testing.assert_allclose(full[:, 1], q[:, 1], atol=1e-9)
    assert np.array_equal(full[:, 2], q[:, 2])


def test_off_keeps_the_solved_arms():
    clip = bundled_library().load("EAR")
    res = retarget(clip, JOE, "Lisa", OFF)
    assert not res.diagnostics["r"]["joint_window"].any()
    assert not res.diagnostics["r"]["joint_smoothed"].any()


@pytest.mark.parametrize("st", [RetargetSettings(), RetargetSettings(all_contacts=False, do_no_harm=False)])
def test_incremental_updates_around_a_window_equal_a_full_retarget(st):
    """Edits inside, next to and away from the smoothed windows of EAR on Lisa, on the
    word itself and inside a longer clip (where the update runs on a window of it);
    without the contact stages nothing but the windows carries a change further."""
    lib = bundled_library()
    ear, hello = lib.load("EAR"), lib.load("HELLO")
    long = Clip(dof=np.concatenate([hello.dof, ear.dof, hello.dof, ear.dof]), fps=30.0, character="Joe",
                gloss="LONG")
    tgt = get_character("Lisa")
    rng = np.random.default_rng(5)
    for clip in (ear, long):
        prev = retarget(clip, JOE, tgt, st)
        win = np.nonzero(prev.diagnostics["r"]["joint_window"])[0]
        assert win.size
        for a in (int(win[0]) - 9, int(win[0]) + 2, int(win[-1]) + 4, int(win[-1]) + 12):
            a = int(np.clip(a, 0, clip.n_frames - 2))
            d = clip.dof.copy()
            d[a:a + 2, ARM[7:]] += rng.normal(0.0, 0.05, size=(2, 7))
            new = clip.copy(dof=d)
            up = retarget_update(prev, new, JOE, tgt, edited_frames(clip, new), st)
            full = retarget(new, JOE, tgt, st)
            assert up.full == ""
            assert differences(up.result, full) == []


def test_a_key_pair_switch_on_the_approach_eases_the_goal(monkeypatch):
    """HEAD on Lili: the key pair changes from the thumb pad to the palm centre 7 cm
    from the head, where the two pairs' goals disagree by 8 cm; the goal now eases
    across the switch (the joint-space smoothing then lets half as many frames off
    their goal as without), and is unchanged wherever the key pair is within ``full``."""
    import core.retarget.stages as stages
    clip = bundled_library().load("HEAD")
    old, new = retarget(clip, JOE, "Lili", OFF), retarget(clip, JOE, "Lili")
    g0, g1 = old.diagnostics["r"]["goal"], new.diagnostics["r"]["goal"]
    t = new.diagnostics["tracks"]["r-head"]
    near = t.d1_own <= RetargetSettings().full * JOE.hand_length()
    assert near.any() and (np.linalg.norm(g1 - g0, axis=1) > 0.01).any()
    np.testing.assert_array_equal(g1[near], g0[near])
    monkeypatch.setattr(stages, "ease_switches", lambda job: None)
    uneased = retarget(clip, JOE, "Lili")
    n_rel = lambda r: int(r.diagnostics["r"]["joint_released"].sum())  # noqa: E731
    assert 0 < n_rel(new) <= 0.6 * n_rel(uneased)
    for s in "rl":
        d = new.diagnostics[s]
        assert np.nanmax(np.r_[0.0, d["key_error"][~d["joint_released"]]]) <= 1e-6


def test_the_depth_check_measures_what_the_guards_measure(monkeypatch):
    """The check on the frames the compass search does not score (wrist-only, released)
    finds exactly the frames where perturbed arm angles put the hand deeper into the
    head (HEAD on Lili: the hand at the forehead) or chest, beyond the source's
    depth, as measured here from the poses, and takes their solved angles back."""
    import core.retarget.stages as stages
    from core.model.kinematics import forward
    from core.retarget.continuity import _undo_deeper
    jobs = []
    monkeypatch.setattr(stages, "joints", jobs.append)
    clip, tgt = bundled_library().load("HEAD"), get_character("Lili")
    retarget(clip, JOE, tgt)
    job, Ps, rng = jobs[0], forward(JOE, clip.dof), np.random.default_rng(2)
    dof = ArmChain.build(tgt, "r").dof_idx
    frames = np.flatnonzero(job.diag["r"]["solved"])
    q, deeper, checked = job.q_out[:, dof].copy(), 0, 0
    e_old = _guard_excess(tgt, Ps, job.q_out, "r")[frames]
    for _ in range(6):
        q_new = q + rng.normal(0.0, 0.6, q.shape)
        q_full = job.q_out.copy()
        q_full[:, dof] = q_new
        e_new = _guard_excess(tgt, Ps, q_full, "r")[frames]
        want = e_new > e_old + 1e-9
        q_try = q_new.copy()
        got = _undo_deeper(job, "r", frames, q_try, q)
        sure = (e_new - e_old > 1e-6) | (e_new <= e_old)      # clearly deeper, or not deeper
        assert np.array_equal(got[sure], want[sure])
        assert np.array_equal(q_try[frames[got]], q[frames[got]])
        assert np.array_equal(q_try[frames[~got]], q_new[frames[~got]])
        deeper, checked = deeper + int(want[sure].sum()), checked + int(sure.sum())
    assert deeper > 10 and checked - deeper > 10      # some deeper, some not
