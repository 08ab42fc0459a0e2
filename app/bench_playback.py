"""Playback benchmark (not a test): viewport frame rate and the longest GUI stall.

``python -m app.bench_playback [--json FILE] [--seconds S] [--words N] [--targets M]``

1. Frames per second the viewport sustains with three characters: every frame
   is posed and rendered synchronously (``Viewport.set_frame`` + ``render_now``),
   so this is the ceiling of playback, not the clip's frame rate; and the time
   to pose the three characters alone (no render).
2. The longest stall of the GUI thread while a batch retarget runs in the
   background (while the timeline plays): a 5 ms ``QTimer`` heartbeat records
   the largest gap between ticks, minus the interval.

Needs a display (run under ``xvfb-run -a`` on a headless machine).
"""

from __future__ import annotations

import argparse
import json
import platform
import tempfile
import time

import app  # noqa: F401  (selects PySide6 for qtpy)

HEARTBEAT_MS = 5


class Heartbeat:
    """Largest gap between ticks of a fast QTimer on the GUI thread, in milliseconds."""

    def __init__(self):
        from PySide6.QtCore import QTimer
        self.timer = QTimer()
        self.timer.setInterval(HEARTBEAT_MS)
        self.timer.timeout.connect(self._tick)
        self.last = None
        self.worst = 0.0
        self.ticks = 0

    def start(self):
        self.last = time.perf_counter()
        self.timer.start()

    def stop(self):
        self.timer.stop()

    def _tick(self):
        now = time.perf_counter()
        self.worst = max(self.worst, (now - self.last) * 1000.0 - HEARTBEAT_MS)
        self.last = now
        self.ticks += 1


def _library(n_words):
    """The first ``n_words`` of the bundled library, or demo clips when it is missing."""
    from core.errors import FormatError
    from core.library import bundled_library, write_library
    from .demo_clip import demo_clip
    folder = tempfile.mkdtemp(prefix="srbench-")
    try:
        lib = bundled_library()
        clips = [lib.load(e) for e in lib.entries[:n_words]]
        name = "bundled subset"
    except FormatError:
        clips = [demo_clip().copy(gloss=f"DEMO{k}") for k in range(n_words)]
        name = "demo clips"
    return write_library(f"{folder}/lib", clips, name=name, character="Joe"), folder


def _gl_renderer(w) -> str:
    """The OpenGL renderer string (software 'llvmpipe' under Xvfb)."""
    for line in w.viewport.plotter.render_window.ReportCapabilities().splitlines():
        if "renderer string" in line:
            return line.split(":", 1)[1].strip()
    return "unknown"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m app.bench_playback", description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="also write the numbers to this JSON file")
    ap.add_argument("--seconds", type=float, default=3.0, help="length of the frame-rate run")
    ap.add_argument("--words", type=int, default=12, help="words in the batch")
    ap.add_argument("--targets", type=int, default=2, help="targets in the batch")
    args = ap.parse_args(argv)

    from PySide6.QtCore import QSettings
    from PySide6.QtWidgets import QApplication
    QSettings.setPath(QSettings.IniFormat, QSettings.UserScope, tempfile.mkdtemp(prefix="srbench-settings-"))
    qapp = QApplication.instance() or QApplication(["bench"])
    from core.characters import get_character
    from .batch_dialog import BatchDialog
    from .main_window import MainWindow

    lib, tmp = _library(args.words)
    w = MainWindow(load_bundled=False)
    w.resize(1600, 1000)
    w.show()
    w.set_library(lib)
    w.set_clip(lib.load(lib.entries[0]))
    t_end = time.perf_counter() + 10
    while w.runner.running and time.perf_counter() < t_end:
        qapp.processEvents()
    n = w.clip.n_frames

    # 1. frame rate with three characters
    frames, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < args.seconds:
        w.viewport.set_frame(frames % n)
        w.viewport.render_now()
        qapp.processEvents()
        frames += 1
    fps = frames / (time.perf_counter() - t0)
    # the model side alone: posing three characters (user matrices, markers, pairs), no render
    t0 = time.perf_counter()
    for k in range(200):
        w.viewport.set_frame(k % n)
    pose_ms = (time.perf_counter() - t0) / 200 * 1000.0
    w.viewport._timer.stop()

    # 2. longest GUI stall during a batch retarget: window idle, then while playing
    def batch_stall(play: bool):
        dlg = BatchDialog(lib, get_character("Joe"), tempfile.mkdtemp(prefix="out-", dir=tmp), w)
        for i in range(dlg.targets.count()):
            it = dlg.targets.item(i)
            it.setCheckState(it.checkState().Checked if i < args.targets else it.checkState().Unchecked)
        beat = Heartbeat()
        renders = []
        w.viewport.rendered.connect(lambda: renders.append(time.perf_counter()))
        if play:
            w.timeline.play()
        beat.start()
        t0 = time.perf_counter()
        dlg.start()
        while dlg.state == "running":
            qapp.processEvents()
            time.sleep(0.001)
        seconds = time.perf_counter() - t0
        beat.stop()
        w.timeline.pause()
        w.viewport.rendered.disconnect()
        state = dlg.state
        dlg.done(0)
        return {"stall_ms": round(beat.worst, 1), "seconds": round(seconds, 2), "state": state,
                "heartbeat_ticks": beat.ticks, "renders": len(renders)}

    idle = batch_stall(False)
    playing = batch_stall(True)
    out = {
        "viewport_fps_three_characters": round(fps, 1),
        "frames_rendered": frames,
        "pose_update_ms_three_characters": round(pose_ms, 2),
        "batch_clips": len(lib) * args.targets,
        "longest_gui_stall_ms_batch_window_idle": idle["stall_ms"],
        "longest_gui_stall_ms_batch_while_playing": playing["stall_ms"],
        "batch_idle": idle,
        "batch_playing": playing,
        "window": [w.width(), w.height()],
        "gl_renderer": _gl_renderer(w),
        "machine": platform.platform(),
    }
    w.close()
    for k, v in out.items():
        print(f"{k:32s} {v}")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(out, f, indent=2)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
