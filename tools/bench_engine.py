"""Benchmark of the retargeting engine (``signretarget bench``); not a test.

Measures, in one process on one core:

* full-pipeline throughput (frames/s) over every clip of a library for every target,
  with the whole library in one call (:func:`retarget_batch`) and clip by clip.  An
  untimed warm-up pass first loads the compiled kernels and whatever the first call
  of a process prepares (:func:`warm_up`); then each target's library call is timed
  ``REPS + 1`` times: the first is reported as its *cold* figure, the median of the
  other ``REPS`` as its *steady* figure (wall and thread CPU time), which is the one
  the engine's goal (2,000 frames/s per core on every target) is judged on;
* per-frame latency (p50 / p99 / max, wall and thread CPU) when frames are
  streamed one at a time, as live capture does, beside the same path on numpy
  kinematics (:mod:`.bench_engine_stream`);
* an IK peer on the *same* arm goals (key point + the source's hand
  orientation): ikpy over the same seven arm DOF and limits, started from the
  direct-copy angles (:mod:`.bench_engine_peer`): solves/s, ours one goal per call and
  batched, the share reaching within 0.1 mm, orientation error and G;
* jitter: peak joint angular acceleration of the arm DOF against the source's:
  the engine as it is, without its joint-space smoothing (``joint_acc=0``), and
  with every frame solved independently (the paper); the clips above twice the
  source's peak; world-space peak acceleration of elbows, wrists and index tips
  (max and median over the clips) of the same three, so ``raw`` against ours is
  the smoothing's before and after in world space;
* joint-limit violations of every output.
"""

from __future__ import annotations

import time

import numpy as np

from core.model.character import hand_points_mask
from core.model.characters import bundled_names, get_character
from core.model.kinematics import forward, limit_violations
from core.retarget.api import RetargetSettings, retarget, retarget_batch
from core.retarget.armik import ArmChain, reference_normals

TOL = 1e-4  # 0.1 mm
REPS = 3    # timed repetitions per target after its cold call (median reported)


def _peak_acc(q, fps, idx):
    """Peak joint angular acceleration of the DOF ``idx``, deg/s^2."""
    if q.shape[0] < 3:
        return 0.0
    a = np.diff(q[:, idx], 2, axis=0) * fps * fps
    return float(np.degrees(np.abs(a).max()))


_WORLD = None


def _peak_world_acc(character, q, fps):
    """Peak acceleration (m/s^2) of elbows, wrists and index fingertips in world space."""
    global _WORLD
    from core.model.character import POINT_INDEX
    from core.model.skeleton import JOINT_INDEX
    if q.shape[0] < 3:
        return 0.0
    P = forward(character, q)
    pts = np.concatenate([P.positions[:, [JOINT_INDEX[f"{s}_{j}"] for s in "lr" for j in ("elbow", "wrist")]],
                          P.points[:, [POINT_INDEX[f"{s}_carpal_distal_phalanx_2_tip"] for s in "lr"]]], 1)
    a = np.diff(pts, 2, axis=0) * fps * fps
    return float(np.linalg.norm(a, axis=-1).max())


def _G_of(character, source, q, qs, side, k):
    """G of pose q on character against the source pose qs (single frame)."""
    ch, chs = ArmChain.build(character, side), ArmChain.build(source, side)
    P, Ps = forward(character, q[None]), forward(source, qs[None])
    ref = reference_normals(chs, Ps, Ps.points[:, k])
    n1 = P.rotations[0, ch.wrist] @ ch.n1_local
    from core.retarget.armik import plane_normal
    S, E, W, F = (P.positions[0, ch.shoulder], P.positions[0, ch.elbow], P.positions[0, ch.wrist],
                  P.points[0, k])
    t = (n1 @ ref[0][0], plane_normal(E, F, W) @ ref[1][0], plane_normal(S, E, W) @ ref[2][0])
    return 0.8 * t[0] + 0.15 * t[1] + 0.05 * t[2]


def warm_up(clips, source, target):
    """The untimed pass before anything is timed: the compiled kernels loaded (or compiled)
    and a retargeting of a few clips onto ``target``, so lazy imports and first-call
    set-up of the process are paid here.  Returns the seconds it took."""
    from core.retarget import kernel
    t0 = time.perf_counter()
    kernel.warm_up()
    retarget_batch(clips[:3], source, target)
    return time.perf_counter() - t0


def throughput(clips, source, target, reps=REPS):
    """Time :func:`retarget_batch` of ``clips`` onto ``target`` ``reps + 1`` times.

    Returns (the results of the first call, a dict): ``frames_per_s`` (median of the last
    ``reps`` calls, wall), ``frames_per_s_cpu`` (the same in thread CPU time),
    ``frames_per_s_cold`` and ``frames_per_s_cold_cpu`` (the first call: anything the
    engine prepares per target or allocates afresh is paid there), ``frames_per_s_reps``
    (every call, wall, in order) and ``seconds`` (the median's).
    """
    nf = sum(c.n_frames for c in clips)
    wall, cpu, results = [], [], None
    for _ in range(reps + 1):
        t0, c0 = time.perf_counter(), time.thread_time()
        res = retarget_batch(clips, source, target)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.thread_time() - c0)
        results = res if results is None else results
    dt, dc = float(np.median(wall[1:])), float(np.median(cpu[1:]))
    return results, {"frames_per_s": nf / dt, "frames_per_s_cpu": nf / dc, "seconds": dt,
                     "frames_per_s_cold": nf / wall[0], "frames_per_s_cold_cpu": nf / cpu[0],
                     "frames_per_s_reps": [nf / w for w in wall]}


def run_bench(library=None, targets=None, stream_frames=300, peer_goals=120, progress=None):
    """Run the benchmark; returns a dict of results (see module docstring)."""
    from core.model.library import bundled_library, load_library
    lib = load_library(library) if library else bundled_library()
    clips = [c for _, c in lib.clips()]
    targets = targets or [n for n in bundled_names() if n != "Joe"]
    source = get_character("Joe")
    arm_idx = np.concatenate([ArmChain.build(source, s).dof_idx for s in "lr"])
    out = {"library": str(lib.folder), "clips": len(clips),
           "frames_per_target": int(sum(c.n_frames for c in clips)), "targets": {}}
    total_frames, total_time = 0, 0.0
    goals = []  # (target, clip index, frame, side, k, goal)
    out["warm_up_seconds"] = warm_up(clips, source, get_character(targets[0]))
    for name in targets:
        tgt = get_character(name)
        results, speed = throughput(clips, source, tgt)
        dt = speed["seconds"]
        t0 = time.perf_counter()
        for c in clips[:10]:
            retarget(c, source, tgt)
        dt1 = time.perf_counter() - t0
        nf = sum(c.n_frames for c in clips)
        nf1 = sum(c.n_frames for c in clips[:10])
        total_frames += nf
        total_time += dt
        viol = int(sum(limit_violations(tgt, r.clip.dof).sum() for r in results))
        ke, solved, within, flagged, taken_back, released = [], 0, 0, 0, 0, 0
        on_hand = {s: hand_points_mask(tgt, s) for s in "lr"}
        for ci, r in enumerate(results):
            for s in "lr":
                d = r.diagnostics[s]
                m = d["solved"] & np.isfinite(d["key_error"])
                back = m & (d["direct_blend"] > 0)
                taken_back += int(back.sum())
                released += int((m & ~back & d["joint_released"]).sum())
                m &= ~back & ~d["joint_released"]
                flagged += int((m & (d["unreachable"] | d["clamped"])).sum())
                m &= ~d["unreachable"] & ~d["clamped"]
                solved += int(m.sum())
                within += int((d["key_error"][m] <= TOL).sum())
                ke += list(d["key_error"][m])
                for i in np.nonzero(m)[0]:
                    if on_hand[s][int(d["key_point"][i])]:
                        goals.append((name, ci, int(i), s, int(d["key_point"][i]), d["goal"][i]))
        # jitter: ours, ours without the joint-space smoothing, independent frames (the paper)
        ind = retarget_batch(clips, source, tgt, RetargetSettings(smooth=False, joint_acc=0.0))
        raw = retarget_batch(clips, source, tgt, RetargetSettings(joint_acc=0.0))
        jit = [_peak_acc(r.clip.dof, c.fps, arm_idx) for r, c in zip(results, clips)]
        jit_s, jit_src = max(jit), max(_peak_acc(c.dof, c.fps, arm_idx) for c in clips)
        jit_r = max(_peak_acc(r.clip.dof, c.fps, arm_idx) for r, c in zip(raw, clips))
        jit_i = max(_peak_acc(r.clip.dof, c.fps, arm_idx) for r, c in zip(ind, clips))
        smoothed = sum(int(r.diagnostics[s]["joint_smoothed"].sum()) for r in results for s in "lr")
        w_s = [_peak_world_acc(tgt, r.clip.dof, c.fps) for r, c in zip(results, clips)]
        w_i = [_peak_world_acc(tgt, r.clip.dof, c.fps) for r, c in zip(ind, clips)]
        w_r = [_peak_world_acc(tgt, r.clip.dof, c.fps) for r, c in zip(raw, clips)]
        w_src = [_peak_world_acc(source, c.dof, c.fps) for c in clips]
        out["targets"][name] = {
            **speed, "limit_violations": viol,
            "flagged_frames": flagged, "taken_back_frames": taken_back, "joint_released_frames": released,
            "frames_per_s_clip_by_clip": nf1 / dt1,
            "solved_frames": solved, "within_0.1mm": within,
            "max_key_error_mm": float(np.max(ke) * 1000) if ke else 0.0,
            "peak_acc_deg_s2_source": jit_src,
            "peak_acc_deg_s2_coherent": jit_s, "peak_acc_deg_s2_independent": jit_i,
            "peak_acc_deg_s2_no_joint_smoothing": jit_r,
            "clips_above_2x_source_joint_peak": int(sum(j > 2 * jit_src for j in jit)),
            "joint_smoothed_frames": smoothed,
            "world_peak_acc_m_s2_source": float(np.max(w_src)),
            "world_peak_acc_m_s2_coherent": float(np.max(w_s)),
            "world_peak_acc_m_s2_independent": float(np.max(w_i)),
            "world_peak_acc_m_s2_no_joint_smoothing": float(np.max(w_r)),
            "world_median_peak_acc_coherent": float(np.median(w_s)),
            "world_median_peak_acc_independent": float(np.median(w_i)),
            "world_median_peak_acc_no_joint_smoothing": float(np.median(w_r)),
            "world_median_peak_acc_source": float(np.median(w_src))}
        if progress:
            progress(f"{name}: {speed['frames_per_s']:.0f} frames/s steady (median of {REPS}; "
                     f"{speed['frames_per_s_cpu']:.0f} per thread-CPU second), cold "
                     f"{speed['frames_per_s_cold']:.0f}")
    out["frames_per_s"] = total_frames / total_time
    # streaming latency, beside the same path on numpy kinematics
    from tools.bench_engine_stream import stream_row
    out["stream"] = stream_row(source, get_character(targets[0]),
                               np.concatenate([c.dof for c in clips])[:stream_frames])
    if progress:
        s = out["stream"]
        progress(f"stream: p50 {s['p50_ms']:.2f} ms, p99 {s['p99_ms']:.2f} ms (thread CPU p50 "
                 f"{s['cpu_p50_ms']:.2f}, p99 {s['cpu_p99_ms']:.2f}); numpy-kinematics peer p50 "
                 f"{s['reference']['p50_ms']:.2f} ms")
    # peer on the same goals (a deterministic sample)
    from tools.bench_engine_peer import peer_row
    rng = np.random.default_rng(0)
    sample = [goals[i] for i in rng.choice(len(goals), size=min(peer_goals, len(goals)), replace=False)]
    out["peer"] = peer_row(sample, clips, source, get_character)
    if progress and not out["peer"].get("missing"):
        progress(f"peer: ours {out['peer']['ours_solves_per_s']:.0f} solves/s "
                 f"({out['peer']['ours_batched_solves_per_s']:.0f} batched), "
                 f"ikpy {out['peer']['peer_solves_per_s']:.1f}")
    return out


def format_table(r) -> str:
    lines = [f"library {r['library']}: {r['clips']} clips, {r['frames_per_target']} frames per target", "",
             f"{'target':8s} {'frames/s':>9s} {'CPU':>6s} {'cold':>6s} {'1 by 1':>7s} {'solved':>7s} {'<=0.1mm':>8s} {'max err mm':>10s} "
             f"{'limit viol':>10s} | world peak acc m/s^2 src/coh/raw/ind (max; median) | joint peak acc deg/s^2 "
             "src/ours/raw/ind, clips > 2x src"]
    for n, t in r["targets"].items():
        lines.append(f"{n:8s} {t['frames_per_s']:9.0f} {t['frames_per_s_cpu']:6.0f} {t['frames_per_s_cold']:6.0f} "
                     f"{t['frames_per_s_clip_by_clip']:7.0f} {t['solved_frames']:7d} {t['within_0.1mm']:8d} "
                     f"{t['max_key_error_mm']:10.4f} {t['limit_violations']:10d} | "
                     f"{t['world_peak_acc_m_s2_source']:5.1f}/{t['world_peak_acc_m_s2_coherent']:5.1f}/"
                     f"{t['world_peak_acc_m_s2_no_joint_smoothing']:5.1f}/"
                     f"{t['world_peak_acc_m_s2_independent']:5.1f} ; {t['world_median_peak_acc_source']:4.1f}/"
                     f"{t['world_median_peak_acc_coherent']:4.1f}/{t['world_median_peak_acc_no_joint_smoothing']:4.1f}/"
                     f"{t['world_median_peak_acc_independent']:4.1f} | "
                     f"{t['peak_acc_deg_s2_source']:.0f}/{t['peak_acc_deg_s2_coherent']:.0f}/"
                     f"{t['peak_acc_deg_s2_no_joint_smoothing']:.0f}/{t['peak_acc_deg_s2_independent']:.0f}, "
                     f"{t['clips_above_2x_source_joint_peak']}")
    lines.append("solved = frames with a key-point goal that is reachable within the limits; "
                 "flagged (unreachable or limit-clamped): " +
                 ", ".join(f"{n} {t['flagged_frames']}" for n, t in r["targets"].items()))
    lines.append("arm frames taken back towards the direct copy (do no harm, not counted as solved): " +
                 ", ".join(f"{n} {t['taken_back_frames']}" for n, t in r["targets"].items()))
    lines.append(f"all targets: {r['frames_per_s']:.0f} frames/s (full two-arm pipeline, one process, "
                 f"a library per call; frames/s = steady, the median of {REPS} calls after the first, wall "
                 "time; CPU = the same in thread CPU time; cold = the first call per target, after an "
                 f"untimed warm-up of {r['warm_up_seconds']:.1f} s; '1 by 1' = one retarget() call per clip)")
    from tools.bench_engine_stream import format_stream
    lines += format_stream(r["stream"])
    from tools.bench_engine_peer import format_peer
    lines += format_peer(r["peer"])
    lines.append("world peak acc: elbows, wrists, index tips; joint peak acc: arm DOF; src = the clip on Joe, "
                 "coh/ours = the engine (temporally coherent, joint-space smoothing), raw = without the "
                 "joint-space smoothing (joint_acc=0), ind = every frame independent (the paper); goal: "
                 "ours <= 2x src. Arm frames re-solved for a smooth joint path: " +
                 ", ".join(f"{n} {t['joint_smoothed_frames']}" for n, t in r["targets"].items()) +
                 "; of them let off their goal on the way to a contact or back (not counted as solved): " +
                 ", ".join(f"{n} {t['joint_released_frames']}" for n, t in r["targets"].items()))
    for row in r.get("scale", []):
        lines.append(f"scale: {row['words']:5d} words ({row['frames']} frames) onto {row['target']}: "
                     f"{row['frames_per_s']:.0f} frames/s ({row['cpu_frames_per_s']:.0f} per CPU second), "
                     f"peak RSS {row['peak_rss_mb']:.0f} MB")
    if r.get("batch"):
        b = r["batch"]
        lines.append(f"batch of {b['words']} words ({b['frames']} frames) to {','.join(b['targets'])}: "
                     f"serial {b['serial_s']:.1f} s ({b['serial_cpu_s']:.1f} s CPU), {b['workers']} workers "
                     f"({b['start_method']}) {b['parallel_s']:.1f} s ({b['parallel_cpu_s']:.1f} s CPU): "
                     f"speed-up {b['speedup']:.2f}x, efficiency {100 * b['efficiency']:.0f}%; pool CPU overhead "
                     f"{100 * b['cpu_overhead']:.0f}%, so {b['cpu_bound_speedup']:.2f}x with the cores free")
    return "\n".join(lines)
