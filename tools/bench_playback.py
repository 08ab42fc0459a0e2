"""Playback benchmark (not a test): frame rate, GUI stalls and start-up time of the window.

``python -m tools.bench_playback [--json FILE] [--seconds S] [--words N] [--targets M]
[--widget native|qopengl] [--avatar FILE] [--peer DIR]``

1. Window up: seconds from creating the window to its first rendered frame.
2. The longest stall of the GUI thread (a 5 ms ``QTimer`` heartbeat records the
   largest gap between ticks, minus the interval) while a word is opened (read ahead,
   and not: read in the opening worker) and while the target is changed, each until
   its retargeting is done.
3. Frames per second the viewport sustains with three characters: every frame
   posed and rendered synchronously (the ceiling), the posing alone, and the
   distinct frames drawn per second while the timeline plays the clip at 1x.
4. The longest GUI stall while a batch retarget runs in the background, with the
   window idle and while the timeline plays.
   With ``--avatar FILE`` the same frame rates with that avatar (.glb/.gltf/.vrm) as the
   target, drawn skinned in the direct and retargeted panes, and their ratios to the
   capsule figures' of the same run (``avatar_to_capsules``); ``triangles`` is the full
   mesh (drawn paused and in the synchronous frame rate), ``triangles_playing`` the
   lighter one drawn while the timeline plays (None: the avatar has one mesh).
5. The longest GUI stall opening a BVH file with File > Open (the largest third-party
   one, else the demo clip written as BVH), until it is retargeted
   (``longest_gui_stall_ms_open_bvh``; long files: :mod:`tools.bench_open`).

``--peer DIR`` first runs the same benchmark of another checkout (``DIR``: the
code before a change, with this same command) in a subprocess, then this one, and
prints both with the ratios (this / peer) of the CPU times per frame: numbers of the
same minutes, which on a loaded machine compare where the absolute ones do not.

Needs a display (run under ``xvfb-run -a`` on a headless machine).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time

import app  # noqa: F401  (selects PySide6 for qtpy)

from app.native_view import WIDGET_ENV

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
    from core.model.library import bundled_library, write_library
    from app.demo_clip import demo_clip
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


def _wait(qapp, cond, seconds=30.0):
    t_end = time.perf_counter() + seconds
    while not cond() and time.perf_counter() < t_end:
        qapp.processEvents()
        time.sleep(0.001)


def _bvh_file(tmp) -> str:
    """The largest third-party BVH file (:func:`tools.bench_open.third_party`), else the demo
    clip written as BVH into ``tmp``."""
    from tools.bench_open import third_party
    src = third_party()
    if src is not None:
        return str(src)
    from core.formats.bvh.convert import write_clip_bvh
    from core.model.characters import STANDARD, get_character
    from app.demo_clip import demo_clip
    path = os.path.join(tmp, "demo.bvh")
    write_clip_bvh(path, demo_clip(), get_character(STANDARD))
    return path


def startup(qapp):
    """Seconds from creating the window to its first rendered frame on screen (window up)."""
    from app.main_window import MainWindow
    t0 = time.perf_counter()
    w = MainWindow(load_bundled=False)
    w.resize(1600, 1000)
    w.show()
    done = []
    w.viewport.rendered.connect(lambda: done.append(time.perf_counter()))
    _wait(qapp, lambda: done, 10.0)
    return w, round((done[0] if done else time.perf_counter()) - t0, 2)


def timed_stall(qapp, w, action, until, seconds=30.0):
    """Longest GUI stall (ms) from ``action()`` until ``until()`` holds, and how long it took (s)."""
    beat = Heartbeat()
    beat.start()
    t0 = time.perf_counter()
    action()
    _wait(qapp, until, seconds)
    took = time.perf_counter() - t0
    _wait(qapp, lambda: time.perf_counter() - t0 > took + 0.2, 1.0)   # the renders that follow
    beat.stop()
    return round(beat.worst, 1), round(took, 2)


def sync_fps(qapp, w, seconds):
    """Frames per second with every frame posed and rendered synchronously, the posing alone
    (ms per frame, no render) and the CPU time of the process per frame (ms, all threads:
    llvmpipe renders on the CPU; less sensitive to other load than the frame rate)."""
    n = w.clip.n_frames
    frames, t0, c0 = 0, time.perf_counter(), time.process_time()
    while time.perf_counter() - t0 < seconds:
        w.viewport.set_frame(frames % n)
        w.viewport.render_now()
        qapp.processEvents()
        frames += 1
    fps = frames / (time.perf_counter() - t0)
    cpu_ms = (time.process_time() - c0) / max(frames, 1) * 1000.0
    t0 = time.perf_counter()
    for k in range(200):
        w.viewport.set_frame(k % n)
    pose_ms = (time.perf_counter() - t0) / 200 * 1000.0
    w.viewport._timer.stop()
    return round(fps, 1), round(pose_ms, 2), round(cpu_ms, 1)


def playback_fps(qapp, w, seconds):
    """Distinct frames drawn per second while the timeline plays the clip (30 frames/s) at
    1x -- the changes of frame over the time from the first drawn frame to the last --,
    the CPU time per frame drawn (ms) of the process (all threads) and of the GUI thread,
    and how many frames were skipped (a frame drawn more than one after the last)."""
    shown = []
    w.viewport.rendered.connect(lambda: shown.append((time.perf_counter(), w.viewport.frame)))
    w.timeline.set_speed(1.0)
    c0, g0 = time.process_time(), time.thread_time()
    w.timeline.play()
    t0 = time.perf_counter()
    _wait(qapp, lambda: time.perf_counter() - t0 > seconds, seconds + 1)
    w.timeline.pause()
    cpu, gui = time.process_time() - c0, time.thread_time() - g0
    w.viewport.rendered.disconnect()
    # paused, the panes are drawn once more at full detail: let that render happen here,
    # not in the next measurement (the batch with the window idle)
    _wait(qapp, lambda: not w.viewport._timer.isActive(), 2.0)
    n = w.clip.n_frames
    steps = [(b[1] - a[1]) % n for a, b in zip(shown, shown[1:])]
    changes = sum(1 for d in steps if d)
    span = shown[-1][0] - shown[0][0] if len(shown) > 1 else 0.0
    per = max(changes + bool(shown), 1)
    return {"rate": round(changes / span if span > 0 else 0.0, 1), "clip_fps": round(w.clip.fps, 1),
            "cpu_ms": round(1000.0 * cpu / per, 1), "gui_cpu_ms": round(1000.0 * gui / per, 1),
            "skipped": sum(d - 1 for d in steps if d > 1)}


def avatar_fps(qapp, w, avatar, seconds) -> dict:
    """The frame rates of :func:`sync_fps` and :func:`playback_fps` with ``avatar`` as the
    target (both target panes draw its mesh skinned), then the target set back."""
    before = w.target_picker.current_spec()
    w.target_picker.targetChosen.emit(avatar)
    _wait(qapp, lambda: w.target_picker.current_spec() == avatar and not w.runner.running, 120)
    body = w.viewport.actors["retargeted"].body
    skinned = hasattr(body, "skinner")
    tris = body.mesh.n_cells if skinned else None
    light = getattr(body, "light", None)          # the lighter mesh drawn while playing
    light_tris = light.n_triangles if light is not None else None
    fps, pose_ms, cpu_ms = sync_fps(qapp, w, seconds)
    play = playback_fps(qapp, w, seconds)
    load = list(os.getloadavg())
    w.set_target(before)
    _wait(qapp, lambda: not w.runner.running, 60)
    return {"file": os.path.basename(avatar), "triangles": tris, "triangles_playing": light_tris,
            "textured": bool(getattr(body, "textured", False)),
            "back_faces_culled": bool(getattr(body, "culled", False)),
            "playback_frames_per_s_three_panes": play["rate"], "clip_fps": play["clip_fps"],
            "viewport_fps_three_panes": fps, "pose_update_ms_three_panes": pose_ms,
            "cpu_ms_per_rendered_frame": cpu_ms, "cpu_ms_per_shown_frame_playing": play["cpu_ms"],
            "frames_skipped_playing": play["skipped"], "load_average": load}


def batch_stall(qapp, w, lib, tmp, targets, play: bool):
    """Longest GUI stall while a batch retarget runs (with the timeline playing or not)."""
    from core.model.characters import get_character
    from app.batch_dialog import BatchDialog
    dlg = BatchDialog(lib, get_character("Joe"), tempfile.mkdtemp(prefix="out-", dir=tmp), w)
    for i in range(dlg.targets.count()):
        it = dlg.targets.item(i)
        it.setCheckState(it.checkState().Checked if i < targets else it.checkState().Unchecked)
    renders = []
    w.viewport.rendered.connect(lambda: renders.append(time.perf_counter()))
    if play:
        w.timeline.play()
    beat = Heartbeat()
    beat.start()
    t0 = time.perf_counter()
    dlg.start()
    _wait(qapp, lambda: dlg.state != "running", 600)
    seconds = time.perf_counter() - t0
    beat.stop()
    w.timeline.pause()
    w.viewport.rendered.disconnect()
    state = dlg.state
    dlg.done(0)
    return {"stall_ms": round(beat.worst, 1), "seconds": round(seconds, 2), "state": state,
            "heartbeat_ticks": beat.ticks, "renders": len(renders)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tools.bench_playback", description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="also write the numbers to this JSON file")
    ap.add_argument("--seconds", type=float, default=3.0, help="length of the frame-rate runs")
    ap.add_argument("--words", type=int, default=12, help="words in the batch")
    ap.add_argument("--targets", type=int, default=2, help="targets in the batch")
    ap.add_argument("--widget", choices=("native", "qopengl"), default="native",
                    help="viewport widget: VTK in a native window (the default), or pyvistaqt's "
                         "QOpenGLWidget composed by Qt (the earlier design, as a peer)")
    ap.add_argument("--avatar", metavar="FILE",
                    help="also measure the frame rates with this avatar (.glb/.gltf/.vrm) as the "
                         "target, drawn skinned, in the same run as the capsule figures")
    ap.add_argument("--peer", metavar="DIR",
                    help="first run this benchmark of the checkout DIR (e.g. the code before a "
                         "change) in a subprocess, then report both and the ratios of CPU per frame")
    args = ap.parse_args(argv)
    peer = run_peer(args.peer, argv) if args.peer else None
    os.environ[WIDGET_ENV] = args.widget

    from PySide6.QtCore import QSettings
    from PySide6.QtWidgets import QApplication
    QSettings.setPath(QSettings.IniFormat, QSettings.UserScope, tempfile.mkdtemp(prefix="srbench-settings-"))
    qapp = QApplication.instance() or QApplication(["bench"])
    lib, tmp = _library(args.words)
    w, up_s = startup(qapp)
    w.set_library(lib)
    _wait(qapp, lambda: w.prewarmed(), 30.0)
    def opened():   # the word asked for is open and retargeted
        return not w.opening() and not w.runner.running
    open_ms, open_s = timed_stall(qapp, w, lambda: w.word_control.open_entry(lib.entries[0]), opened)
    target_ms, target_s = timed_stall(qapp, w, lambda: w.set_target("Susan"), lambda: not w.runner.running)
    word2_ms, _ = timed_stall(qapp, w, lambda: w.word_control.open_entry(lib.entries[min(1, len(lib) - 1)]), opened)
    w.words.set_library(None)          # no read-ahead: the word is read in the opening worker
    cold_ms, _ = timed_stall(qapp, w, lambda: w.word_control.open_entry(lib.entries[0]), opened)
    fps, pose_ms, cpu_ms = sync_fps(qapp, w, args.seconds)
    play = playback_fps(qapp, w, args.seconds)
    avatar = avatar_fps(qapp, w, args.avatar, args.seconds) if args.avatar else None
    idle = batch_stall(qapp, w, lib, tmp, args.targets, False)
    playing = batch_stall(qapp, w, lib, tmp, args.targets, True)
    bvh = _bvh_file(tmp)
    bvh_ms, bvh_s = timed_stall(qapp, w, lambda: w.open_path(bvh), opened)
    out = {
        "window_up_s": up_s,
        "playback_frames_per_s_three_characters": play["rate"],
        "clip_fps": play["clip_fps"],
        "cpu_ms_per_shown_frame_playing": play["cpu_ms"],
        "gui_thread_cpu_ms_per_shown_frame_playing": play["gui_cpu_ms"],
        "frames_skipped_playing": play["skipped"],
        "viewport_fps_three_characters": fps,
        "pose_update_ms_three_characters": pose_ms,
        "cpu_ms_per_rendered_frame": cpu_ms,
        "longest_gui_stall_ms_open_word": max(open_ms, word2_ms),
        "longest_gui_stall_ms_open_word_not_read_ahead": cold_ms,
        "longest_gui_stall_ms_change_target": target_ms,
        "retarget_seconds_open_word": open_s,
        "retarget_seconds_change_target": target_s,
        "batch_clips": len(lib) * args.targets,
        "longest_gui_stall_ms_batch_window_idle": idle["stall_ms"],
        "longest_gui_stall_ms_batch_while_playing": playing["stall_ms"],
        "longest_gui_stall_ms_open_bvh": bvh_ms,
        "open_bvh_file": os.path.basename(bvh),
        "open_bvh_seconds_until_retargeted": bvh_s,
        "batch_idle": idle,
        "batch_playing": playing,
        "widget": type(w.viewport.plotter).__name__,
        "window": [w.width(), w.height()],
        "gl_renderer": _gl_renderer(w),
        "machine": platform.platform(),
        "load_average": list(os.getloadavg()),
    }
    if avatar is not None:
        out["avatar"] = avatar
        # the avatar's figures over the capsule figures' of the same run (minutes apart at most)
        out["avatar_to_capsules"] = {
            "playback_frames_per_s": _ratio(avatar["playback_frames_per_s_three_panes"], play["rate"]),
            "viewport_fps": _ratio(avatar["viewport_fps_three_panes"], fps),
            "cpu_ms_per_rendered_frame": _ratio(avatar["cpu_ms_per_rendered_frame"], cpu_ms),
            "cpu_ms_per_shown_frame_playing": _ratio(avatar["cpu_ms_per_shown_frame_playing"], play["cpu_ms"])}
    w.close()
    if peer is not None:
        out["peer"] = peer
        out["ratios_to_peer"] = {k: round(out[k] / peer[k], 2) for k in RATIOS if peer.get(k)}
    for k, v in out.items():
        print(f"{k:40s} {v}")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(out, f, indent=2)
    return 0


def _ratio(a, b):
    return round(a / b, 2) if b else None


#: CPU times per frame compared with the peer (this run / the peer's)
RATIOS = ("cpu_ms_per_shown_frame_playing", "gui_thread_cpu_ms_per_shown_frame_playing",
          "cpu_ms_per_rendered_frame")


def run_peer(folder, argv) -> dict:
    """The numbers of this benchmark run by the checkout ``folder`` (same options, without
    ``--peer`` and ``--json``), in a subprocess importing that checkout's code."""
    args, skip = [], False
    for a in list(argv or sys.argv[1:]):
        if skip:
            skip = False
        elif a in ("--peer", "--json"):
            skip = True
        elif not a.startswith(("--peer=", "--json=")):
            args.append(a)
    with tempfile.TemporaryDirectory(prefix="srbench-peer-") as tmp:
        out = os.path.join(tmp, "peer.json")
        env = dict(os.environ, PYTHONPATH=os.path.abspath(folder))
        # a checkout from before the benchmarks left the app has it as app.bench_playback
        moved = os.path.isfile(os.path.join(folder, "tools", "bench_playback.py"))
        module = "tools.bench_playback" if moved else "app.bench_playback"
        subprocess.run([sys.executable, "-m", module, "--json", out] + args,
                       cwd=os.path.abspath(folder), env=env, check=True, stdout=subprocess.DEVNULL)
        with open(out, encoding="utf-8") as f:
            return json.load(f)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
