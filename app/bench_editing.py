"""Editing benchmark (not a test): one key edit -> the three panes show the new pose.

``python -m app.bench_editing [--json FILE] [--edits N] [--target NAME]``

A word of the bundled library resampled to 60 frames is opened on Joe with the
target (default Lisa) and retargeted.  Then ``--edits`` times a key of the right
elbow at a random frame is set through the editing controller (the path of a
curve-editor drag step), and two latencies are measured from the push:

* ``panes_ms``: the source and direct-copy panes posed with the edit and rendered;
* ``retargeted_ms``: the whole clip retargeted again in the background worker
  (the retargeted pane covers every affected frame) and that pane rendered,
  the event loop idle meanwhile as in the app.

Two peers are measured in the same run, so that a loaded machine can be read
as ratios: a render of the three panes with nothing changed, and the engine
retargeting the clip synchronously.

Prints mean, p50, p95 and max of each (and writes them as JSON).  Needs a display
(``xvfb-run -a python -m app.bench_editing`` on a headless machine).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time

import numpy as np

import app  # noqa: F401  (selects PySide6 for qtpy)

from .bench_playback import _gl_renderer, _wait


def _idle_until(signal, seconds):
    """Run the event loop (idle, as the app does) until ``signal`` fires; True if it did."""
    from PySide6.QtCore import QEventLoop, QTimer
    loop, fired = QEventLoop(), []
    signal.connect(lambda *_: (fired.append(1), loop.quit()))
    QTimer.singleShot(int(seconds * 1000), loop.quit)
    loop.exec()
    signal.disconnect()
    return bool(fired)


def clip_60():
    """A bundled word (HEAD) resampled to 60 frames over its duration."""
    from core.editing.filters import resample
    from core.model.library import bundled_library
    c = bundled_library().load("HEAD")
    return resample(c, 59.0 / ((c.n_frames - 1) / c.fps)).copy(fps=30.0, gloss="HEAD60", path="")


def stats(ms) -> dict:
    a = np.asarray(ms, dtype=float)
    return {"n": int(a.size), "mean": round(float(a.mean()), 1), "p50": round(float(np.percentile(a, 50)), 1),
            "p95": round(float(np.percentile(a, 95)), 1), "max": round(float(a.max()), 1)}


def one_edit(qapp, w, frame, value):
    """Push one key edit; (panes ms, retargeted ms) from the push."""
    from core.editing import SetKeys
    from core.model.skeleton import dof
    ed = w.editing
    w.timeline.set_frame(frame)
    w.viewport.render_now()
    t0 = time.perf_counter()
    ed.push(SetKeys(ed.doc, [frame], [dof("r_elbow_flexion")], [value]))
    w.viewport.render_now()
    panes = (time.perf_counter() - t0) * 1000.0
    ok = _idle_until(w.runner.done, 30.0)        # the window's handler sets the pane's motion
    w.viewport.render_now()
    retargeted = (time.perf_counter() - t0) * 1000.0
    return panes, retargeted if ok else float("nan")


def peers(w, clip, frames=20):
    """Peers measured in the same run: one render of the three panes with nothing changed,
    and the engine retargeting the clip synchronously on this thread (ms)."""
    from core.retarget import retarget
    render = []
    for k in range(frames):
        w.viewport.set_frame(k)
        t0 = time.perf_counter()
        w.viewport.render_now()
        render.append((time.perf_counter() - t0) * 1000.0)
    engine = []
    for _ in range(5):
        t0 = time.perf_counter()
        retarget(clip, w.editing.doc.character, w.target)
        engine.append((time.perf_counter() - t0) * 1000.0)
    return stats(render), stats(engine)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m app.bench_editing", description=__doc__.split("\n")[0])
    p.add_argument("--json", metavar="FILE")
    p.add_argument("--edits", type=int, default=40)
    p.add_argument("--target", default="Lisa")
    args = p.parse_args(argv)
    os.environ.setdefault("SIGNRETARGET_RECOVERY_DIR", tempfile.mkdtemp(prefix="srbench-rec-"))
    from PySide6.QtWidgets import QApplication
    from .main_window import MainWindow
    qapp = QApplication.instance() or QApplication([])
    w = MainWindow(load_bundled=False)
    w.resize(1600, 1000)
    w.show()
    w.set_target(args.target)
    w.set_clip(clip_60())
    _wait(qapp, lambda: w.result is not None, 60.0)
    rng = np.random.default_rng(0)
    panes, ret = [], []
    for _ in range(args.edits):
        a, b = one_edit(qapp, w, int(rng.integers(0, 60)), float(rng.uniform(0.3, 1.8)))
        panes.append(a)
        ret.append(b)
    render, engine = peers(w, w.editing.doc.clip)
    out = {"clip_frames": w.editing.doc.clip.n_frames, "target": args.target,
           "panes_ms": stats(panes), "retargeted_ms": stats(ret),
           "peer_render_only_ms": render, "peer_engine_sync_ms": engine,
           "load_average": os.getloadavg()[0],
           "renderer": _gl_renderer(w), "machine": platform.platform(), "cpus": os.cpu_count()}
    w.editing.doc.stack.set_clean()
    w.close()
    print(json.dumps(out, indent=1))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
