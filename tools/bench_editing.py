"""Editing benchmark (not a test): one key edit -> the three panes show the new pose.

``python -m tools.bench_editing [--json FILE] [--edits N] [--target NAME]``

A word of the bundled library resampled to 60 frames is opened on Joe with the
target (default Lisa) and retargeted.  Then ``--edits`` times a key of the right
elbow at a random frame is set through the editing controller (the path of a
curve-editor drag step), the timeline at that frame, and the event loop runs
idle as in the app.  Measured from the push:

* ``panes_ms``: the first render after it (source and direct-copy panes posed);
* ``edit_ms``: the end of the first render after the retargeted pane took the
  edit's result -- all three panes show the new pose, the retargeted pane every
  affected frame (the goal: p95 <= 100 ms);
* ``gui_cpu_ms``: the GUI thread's CPU time over that span, ``worker_cpu_ms``
  the updater thread's for the incremental retargeting.

The same edits are then made once more with the whole clip retargeted after
each (``whole_edit_ms``, the window's worker as before incremental updates), and
peers are measured in the same run, so that a loaded machine can be read as
ratios: a render of the three panes with nothing changed, and the engine on
this thread (thread CPU time), whole clip against incremental update.

Prints mean, p50, p95 and max of each (and writes them as JSON).  Needs a display
(``xvfb-run -a python -m tools.bench_editing`` on a headless machine).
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

from tools.bench_playback import _gl_renderer, _wait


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


class _Watch:
    """Times, from ``start()``, the first render and the first render after ``signal``."""

    def __init__(self, w, signal):
        from PySide6.QtCore import QEventLoop
        self.w, self.signal, self.loop = w, signal, QEventLoop()
        self.t0 = self.panes = self.done = self.job = None
        self._applied = False

    def _rendered(self):
        t = time.perf_counter()
        if self.panes is None:
            self.panes = t
        if self._applied and self.done is None:
            self.done = t
            self.loop.quit()

    def _result(self, job=None):
        self.job, self._applied = job, True

    def run(self, push, seconds=30.0):
        from PySide6.QtCore import QTimer
        self.w.viewport.rendered.connect(self._rendered)
        self.signal.connect(self._result)
        QTimer.singleShot(int(seconds * 1000), self.loop.quit)
        cpu0, self.t0 = time.thread_time(), time.perf_counter()
        push()
        self.loop.exec()
        cpu = time.thread_time() - cpu0
        self.w.viewport.rendered.disconnect(self._rendered)
        self.signal.disconnect(self._result)
        ms = (lambda t: float("nan") if t is None else 1000.0 * (t - self.t0))
        return ms(self.panes), ms(self.done), 1000.0 * cpu


def _settle(qapp, w):
    """Render what is pending and let the event loop go idle."""
    w.viewport.render_now()
    end = time.perf_counter() + 0.05
    while time.perf_counter() < end:
        qapp.processEvents()


def one_edit(qapp, w, frame, value, whole=False):
    """Push one key edit at ``frame``; (panes ms, edit ms, GUI CPU ms, job) from the push.
    ``whole``: retarget the whole clip after it (the window's worker) instead."""
    from core.editing import SetKeys
    from core.model.skeleton import dof
    ed = w.editing
    w.timeline.set_frame(frame)
    if whole:
        ed._forget_base()
    _settle(qapp, w)
    watch = _Watch(w, w.runner.done if whole else ed.retargeted)
    panes, edit, cpu = watch.run(lambda: ed.push(SetKeys(ed.doc, [frame], [dof("r_elbow_flexion")], [value])))
    return panes, edit, cpu, watch.job


def peers(w, clip, edits, frames=20):
    """Peers measured in the same run: one render of the three panes with nothing changed
    (ms), and the engine on this thread for the same edits (thread CPU ms): the whole
    clip, and the incremental update from the previous result."""
    from core.model.skeleton import dof
    from core.retarget import retarget
    from core.retarget.incremental import edited_frames, retarget_update
    render = []
    for k in range(frames):
        w.viewport.set_frame(k)
        t0 = time.perf_counter()
        w.viewport.render_now()
        render.append((time.perf_counter() - t0) * 1000.0)
    source, target = w.editing.doc.character, w.target
    # an update from the whole retarget first: it computes the per-frame cache once
    prev = retarget_update(retarget(clip, source, target), clip, source, target, (0, 0)).result
    whole, inc, spliced = [], [], []
    for frame, value in edits:       # each update from the previous one, as in the editor
        new = clip.copy(dof=clip.dof.copy())
        new.dof[frame, dof("r_elbow_flexion")] = value + 0.1     # the clip holds the GUI edits
        t0 = time.thread_time()
        retarget(new, source, target)
        t1 = time.thread_time()
        up = retarget_update(prev, new, source, target, edited_frames(clip, new))
        t2 = time.thread_time()
        whole.append(1000.0 * (t1 - t0))
        inc.append(1000.0 * (t2 - t1))
        spliced.append(up.frames[1] - up.frames[0] + 1)
        clip, prev = new, up.result
    return stats(render), stats(whole), stats(inc), stats(spliced)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m tools.bench_editing", description=__doc__.split("\n")[0])
    p.add_argument("--json", metavar="FILE")
    p.add_argument("--edits", type=int, default=40)
    p.add_argument("--target", default="Lisa")
    args = p.parse_args(argv)
    os.environ.setdefault("SIGNRETARGET_RECOVERY_DIR", tempfile.mkdtemp(prefix="srbench-rec-"))
    from PySide6.QtWidgets import QApplication
    from app.main_window import MainWindow
    qapp = QApplication.instance() or QApplication([])
    w = MainWindow(load_bundled=False)
    w.resize(1600, 1000)
    w.show()
    w.set_target(args.target)
    w.set_clip(clip_60())
    _wait(qapp, lambda: w.result is not None, 60.0)
    rng = np.random.default_rng(0)
    edits = [(int(rng.integers(0, 60)), float(rng.uniform(0.3, 1.8))) for _ in range(args.edits)]
    runs = {}
    for mode in ("incremental", "whole"):
        rows = [one_edit(qapp, w, f, v, whole=mode == "whole") for f, v in edits]
        runs[mode] = rows
    inc, whole = runs["incremental"], runs["whole"]
    render, eng_whole, eng_inc, spliced = peers(w, w.editing.doc.clip, edits)
    jobs = [r[3] for r in inc if r[3] is not None]
    out = {"clip_frames": w.editing.doc.clip.n_frames, "target": args.target,
           "panes_ms": stats([r[0] for r in inc]), "edit_ms": stats([r[1] for r in inc]),
           "gui_cpu_ms": stats([r[2] for r in inc]),
           "worker_cpu_ms": stats([1000.0 * j.cpu_s for j in jobs]),
           "whole_edit_ms": stats([r[1] for r in whole]), "whole_gui_cpu_ms": stats([r[2] for r in whole]),
           "peer_render_only_ms": render, "peer_engine_whole_cpu_ms": eng_whole,
           "peer_engine_incremental_cpu_ms": eng_inc, "spliced_frames": spliced,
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
