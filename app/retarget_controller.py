"""The target and the retargeting of the open clip, and the frame on show.

:class:`RetargetController` loads the target the user picks (a file off the GUI thread),
retargets the session's clip in the window's worker (:class:`app.retarget_runner.RetargetRunner`)
and hands each result to the session (:meth:`core.session.Session.set_result`).  The panes
and the diagnostics show whatever result the session gets -- this whole-clip one or an
edit's incremental one (:mod:`app.editing.controller`) -- through ``result_changed``.
"""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QObject, Qt, QTimer, Signal, Slot
from PySide6.QtWidgets import QLabel, QStyle
from superqt.utils import create_worker

from core.model.characters import bundled_names, get_character
from core.retarget import direct
from core.session import RESULT_WHOLE

from .batch_job import engine_available
from .diagnostics_model import highlight_pairs
from .error_dialog import one_line
from .progress import advance

ENGINE_MISSING = "Retargeting engine not available yet: showing the direct copy only."
DIAGNOSTICS_PLAYING_MS = 250   # while playing, the diagnostics follow the frame this often


KERNEL_COMPILING = ("Preparing the fast engine (first start only, a few minutes): "
                    "retargeting with the reference engine meanwhile, same results")
KERNEL_READY = "Fast engine ready ({:.0f} s)"
KERNEL_FAILED = "The fast engine could not be prepared ({}): the reference engine goes on"


class KernelWarmUp(QObject):
    """The compiled kernels at start (:func:`core.retarget.warmup.prepare`): with a cold
    cache the numpy path retargets at once while the kernels compile in a child process;
    a label in the status bar (``kernelStatus``) says so until they are in use."""

    changed = Signal(str, object)

    def __init__(self, window, command=None, cold=None):
        super().__init__(window)
        self.w = window
        self.label = QLabel(KERNEL_COMPILING, objectName="kernelStatus")
        self.label.hide()
        window.statusBar().addPermanentWidget(self.label)
        self.changed.connect(self._show, Qt.QueuedConnection)
        from core.retarget import warmup
        self.warm = warmup.prepare(report=lambda state, detail: self.changed.emit(state, detail),
                                   command=command, cold=cold)
        window.destroyed.connect(lambda *_: self.warm.stop())
        from PySide6.QtWidgets import QApplication
        app = QApplication.instance()
        if app is not None:
            app.aboutToQuit.connect(self.warm.stop)    # no compiling child outlives the app

    @Slot(str, object)
    def _show(self, state, detail) -> None:
        if state == "compiling":
            self.label.setText(KERNEL_COMPILING)
            self.label.show()
            return
        self.label.hide()
        if state == "ready":
            self.w.statusBar().showMessage(KERNEL_READY.format(float(detail or 0)), 8000)
        elif state == "failed":
            self.w.statusBar().showMessage(KERNEL_FAILED.format(detail), 15000)

    def stop(self) -> None:
        self.warm.stop()


class RetargetController(QObject):
    """Target, retargeting and frames of ``window`` (an :class:`app.main_window.MainWindow`).

    ``load(spec)``: reads a target file and prepares its body (run in a worker).
    """

    def __init__(self, window, load):
        super().__init__(window)
        self.w, self.session, self.load = window, window.session, load
        self.loading = None       # the worker loading a chosen target file, if any
        r = window.runner
        r.progress.connect(lambda f: advance(window.progress, 1000 * f))
        r.done.connect(lambda result: self.session.set_result(result, RESULT_WHOLE))
        r.failed.connect(self.on_error)
        r.stopped.connect(self._stopped)
        self.session.result_changed.connect(self._show_result)
        self._diag_timer = QTimer(self, singleShot=True)
        self._diag_timer.timeout.connect(
            lambda: self.session.result is not None and window.diagnostics.set_frame(window.timeline.frame))

    def connect_frames(self) -> None:
        """Follow the timeline and the camera (once the panels are in: they hear a frame first)."""
        w = self.w
        w.timeline.frameChanged.connect(self.show_frame)
        w.timeline.playingChanged.connect(self._on_playing)
        w.viewport.followChanged.connect(self._on_follow)

    # ---- target ---------------------------------------------------------------
    def choose_target(self, spec: str) -> None:
        """The user picked the target ``spec``: load the character and build its body off
        the GUI thread (a file or BVH skeleton; bundled ones are prepared at start), then
        :meth:`set_target`."""
        self.loading = None       # the last choice wins over a file still loading
        if self.w.prewarmed() and any(spec.lower() == n.lower() for n in bundled_names()):
            self.set_target(spec)
            return
        self.w.statusBar().showMessage(f"Loading the target {Path(spec).name}...")
        worker = create_worker(self.load, spec, _ignore_errors=True, _start_thread=False)
        worker.returned.connect(lambda character: self._target_loaded(worker, spec, character))
        worker.errored.connect(lambda e: self._target_loaded(worker, spec, None, e))
        self.loading = worker
        worker.start()

    def _target_loaded(self, worker, spec: str, character, error=None) -> None:
        """A target file's load ended: applied (or its error shown) only if it is still
        the latest choice; a superseded load, or one ending after close, is dropped."""
        if self.loading is not worker:
            return
        self.loading = None
        self.w.statusBar().clearMessage()
        if error is not None:
            self.w.error(error)
        else:
            self.set_target(spec, character=character)

    def set_target(self, spec: str, quiet: bool = False, character=None) -> None:
        """Use the target character ``spec`` (bundled name, character file or BVH file;
        ``character``: the Character already loaded from it)."""
        w = self.w
        try:
            target = character if character is not None else get_character(spec)
        except Exception as e:
            if quiet:
                raise
            w.error(e)
            return
        w.target_picker.set_spec(str(spec))
        self.session.set_target(target, str(spec))
        w.live.set_target(str(spec))
        w.viewport.set_character("direct", target)
        w.viewport.set_character("retargeted", target)
        w.viewport.set_title("direct", f"{target.name}: direct copy")
        w.viewport.set_title("retargeted", f"{target.name}: retargeted")
        if self.session.clip is not None:
            self.start_retarget()

    # ---- retargeting ---------------------------------------------------------------
    def start_retarget(self, shown=None) -> None:
        """Show the direct copy now and retarget in the background (``shown``: the direct
        copy made ready in a worker, used if it is on the current target)."""
        w, s = self.w, self.session
        if s.clip is None or s.target is None:
            return
        w.runner.cancel()
        ready = shown is not None and shown.target is s.target
        d = shown.direct if ready else direct(s.clip, s.target)
        poses = shown.direct_poses if ready else None
        w.viewport.set_motion("direct", d.dof, d.root, poses=poses)
        w.viewport.set_motion("retargeted", d.dof, d.root, poses=poses)
        s.clear_result()
        w.diagnostics.set_result(None, "Retargeting...")
        for role in ("source", "direct", "retargeted"):
            w.viewport.set_pairs(role, [])
        self.diagnostics_poses()
        if not engine_available():
            self._engine_missing()
            return
        w.viewport.set_title("retargeted", f"{s.target.name}: retargeting...")
        w.progress.setValue(0)
        w.progress.show()
        w.actions_by_name["cancel"].setEnabled(True)
        w.runner.start(s.clip, s.source, s.target)

    def diagnostics_poses(self) -> None:
        """Give the diagnostics panel each pane's points, for the frame's own distances."""
        s, poses = self.session, self.w.viewport.poses
        t = s.target.name if s.target is not None else "target"
        self.w.diagnostics.set_poses({r: p.points for r, p in poses.items() if p is not None},
                                     {"source": s.source.name, "direct": f"{t} (direct copy)",
                                      "retargeted": f"{t} (retargeted)"})

    def cancel_retarget(self) -> None:
        if self.w.runner.cancel() and self.session.target is not None:
            self.w.viewport.set_title("retargeted", f"{self.session.target.name}: retargeting cancelled")

    def _engine_missing(self):
        w = self.w
        w.viewport.set_title("retargeted", f"{self.session.target.name}: engine not available (direct copy)")
        w.diagnostics.set_result(None, ENGINE_MISSING)
        w.statusBar().showMessage(ENGINE_MISSING, 10000)

    def _show_result(self, result, _how) -> None:
        """The session's latest result, however it was computed, on show."""
        if result is None:
            return
        w = self.w
        w.viewport.set_motion("retargeted", result.clip.dof, result.clip.root, poses=w.runner.poses_of(result))
        w.viewport.set_title("retargeted", f"{self.session.target.name}: retargeted")
        w.diagnostics.set_result(result)
        self.diagnostics_poses()
        w.statusBar().showMessage("Retargeting finished", 4000)
        self.show_frame(w.timeline.frame)

    def on_error(self, exc):
        if isinstance(exc, ImportError):
            self._engine_missing()
            return
        w = self.w
        w.viewport.set_title("retargeted", f"{self.session.target.name}: retargeting failed (direct copy)")
        w.diagnostics.set_result(None, "Retargeting failed: " + one_line(exc))
        w.error(exc)

    def _stopped(self):
        self.w.progress.hide()
        self.w.actions_by_name["cancel"].setEnabled(False)

    # ---- frames ---------------------------------------------------------------
    def show_frame(self, i: int) -> None:
        """Show frame ``i`` (0-based): the panes, their key and secondary pairs, the diagnostics."""
        w, result = self.w, self.session.result
        w.live.leave()
        pairs = None
        if result is not None:
            pairs = highlight_pairs(result.frame_info(min(i, result.clip.n_frames - 1)))
        w.viewport.set_frame(i, pairs)
        if result is not None:
            self._diagnostics_frame(i)

    def _diagnostics_frame(self, i: int) -> None:
        """Show frame ``i`` in the diagnostics: at once when paused; while playing at most
        every :data:`DIAGNOSTICS_PLAYING_MS` (the tree is rebuilt for every frame it shows,
        and nobody reads 30 trees a second), the frame playing when the time comes."""
        if not self.w.timeline.playing:
            self._diag_timer.stop()
            self.w.diagnostics.set_frame(i)
        elif not self._diag_timer.isActive():
            self._diag_timer.start(DIAGNOSTICS_PLAYING_MS)

    def _on_follow(self, mode: str) -> None:
        a = self.w.actions_by_name["follow_contact"]
        a.blockSignals(True)
        a.setChecked(mode == "contact")
        a.blockSignals(False)

    def _on_playing(self, playing):
        w = self.w
        w.viewport.playing = bool(playing)
        if not playing and self.session.result is not None:
            self._diagnostics_frame(w.timeline.frame)
        a = w.actions_by_name["play"]
        a.setIcon(w.style().standardIcon(QStyle.SP_MediaPause if playing else QStyle.SP_MediaPlay))
        a.setIconText("Pause" if playing else "Play")

    def shutdown(self) -> None:
        self.w.timeline.pause()
        self.cancel_retarget()
        self.loading = None      # a target still loading is not applied any more
