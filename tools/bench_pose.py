"""Pose-editing benchmark (not a test): one IK drag step -> the panes posed and drawn.

``python -m tools.bench_pose [--json FILE] [--steps N]``

EYE of the bundled library is opened on Joe with the target Lisa.  At frame 14,
``--steps`` times, the right index fingertip is dragged to the next point of a
small loop (5 cm) and measured, each stage on its own:

* ``pick``: the body under the forearm's screen point (:func:`pose_pick.pick_body`);
* ``drag_point``: the arm IK and the command (:func:`core.editing.pose.drag_point`);
* ``push``: the command done through the controller, the source and direct-copy
  panes posed (the background retargeting is only started);
* ``render``: one render of the three panes (the peer: what any frame costs).

Wall time and the GUI thread's CPU time (``time.thread_time``, which a loaded
machine inflates less) are reported as p50 and p95, printed and written as JSON.
Needs a display (``xvfb-run -a python -m tools.bench_pose``).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import app  # noqa: F401  (selects PySide6 for qtpy)

FRAME = 14
TIP = "carpal_distal_phalanx_2_tip"


def _timed(fn, out: dict, name: str):
    t0, c0 = time.perf_counter(), time.thread_time()
    r = fn()
    out.setdefault(name, {"wall": [], "cpu": []})
    out[name]["wall"].append(1000.0 * (time.perf_counter() - t0))
    out[name]["cpu"].append(1000.0 * (time.thread_time() - c0))
    return r


def _open_window(qapp):
    from tools.screenshot_editing import scripted_window
    w = scripted_window(qapp, "EYE")
    w.timeline.set_frame(FRAME)
    return w


def run(qapp, steps: int) -> dict:
    """Measure ``steps`` drag steps; returns {stage: {"wall": [...], "cpu": [...]}} (ms)."""
    from core.editing.pose import drag_point
    from core.model.character import POINT_INDEX
    from core.model.kinematics import forward
    from core.model.skeleton import JOINT_INDEX
    from app.editing import pose_pick
    w = _open_window(qapp)
    doc, vp, out = w.editing.doc, w.viewport, {}
    P = forward(doc.character, doc.clip.dof[FRAME][None])
    start = P.points[0, POINT_INDEX["r_" + TIP]]
    fore = 0.5 * (P.positions[0, JOINT_INDEX["r_elbow"]] + P.positions[0, JOINT_INDEX["r_wrist"]])
    for k in range(steps):
        vp.render_now()
        pts = forward(doc.character, doc.clip.dof[FRAME][None]).points[0]
        xy = pose_pick.display_xy(vp, *pose_pick.qt_xy(vp, pose_pick.to_drawn(vp, pts, fore)))
        _timed(lambda: pose_pick.pick_body(vp, *xy, pts), out, "pick")
        a = 2 * np.pi * k / max(steps, 1)
        target = start + 0.05 * np.array([np.sin(a), np.cos(a) - 1.0, 0.3 * np.sin(2 * a)])
        cmd = _timed(lambda: drag_point(doc, FRAME, "r", TIP, target, merge_id="bench"), out, "drag_point")
        _timed(lambda: w.editing.push(cmd), out, "push")
        _timed(vp.render_now, out, "render")
        qapp.processEvents()
    doc.stack.set_clean()
    w.close()
    return out


def summary(out: dict) -> dict:
    return {name: {kind: {"p50": float(np.percentile(v, 50)), "p95": float(np.percentile(v, 95))}
                   for kind, v in d.items()} for name, d in out.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tools.bench_pose", description=__doc__.split("\n")[0])
    ap.add_argument("--json", help="also write the summary to this file")
    ap.add_argument("--steps", type=int, default=40, help="drag steps to measure (default 40)")
    args = ap.parse_args(argv)
    from tools.screenshot_editing import scripted_app
    qapp = scripted_app("pose_bench")
    res = summary(run(qapp, max(args.steps, 1)))
    print(f"{'stage (ms)':12s} {'wall p50':>9s} {'wall p95':>9s} {'cpu p50':>8s} {'cpu p95':>8s}")
    for name, d in res.items():
        print(f"{name:12s} {d['wall']['p50']:9.1f} {d['wall']['p95']:9.1f} {d['cpu']['p50']:8.1f} {d['cpu']['p95']:8.1f}")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump({"steps": args.steps, "frame": FRAME, "stages_ms": res}, f, indent=2)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
