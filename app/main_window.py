"""The main window: viewport, timeline, library browser, diagnostics, menus.

Opened by ``signretarget`` with no arguments on the bundled library and
characters.  Retargeting runs in a superqt worker around
``core.retarget.retarget_steps``; until the engine is installed the window shows
the direct copy only and says so in the status bar.
"""

from __future__ import annotations

import logging
import sys
import threading
from pathlib import Path

from PySide6.QtCore import QByteArray, Qt, QTimer, Signal
from PySide6.QtGui import QIcon
from PySide6.QtWidgets import (QApplication, QDockWidget, QFileDialog, QMainWindow,
                               QProgressBar, QStyle, QVBoxLayout, QWidget)
from superqt.utils import WorkerBase, create_worker

from core.model.characters import STANDARD, bundled_names, get_character
from core.errors import FormatError
from core.model.library import Entry, bundled_library, load_library
from core.io.resources import icons_dir
from core.retarget import direct

from . import actions, explain, export_png, help, layout, settings
from .batch_dialog import BatchDialog
from .batch_job import engine_available
from .character_actor import load_prepared, prepare
from .progress import advance
from .diagnostics_model import highlight_pairs
from .diagnostics_panel import DiagnosticsPanel
from .editing import install_editing
from .error_dialog import install_excepthook, one_line, show_error
from .file_open import FileRequest, OpenProgress, dropped_path, imported_message, read_file
from .library_browser import LibraryBrowser
from .retarget_runner import RetargetRunner
from .review import install_review
from .target_picker import TargetPicker
from .timeline import Timeline
from .viewport import Viewport
from .word_cache import WordCache
from .word_open import WordOpener
from .worker_priority import lower_this_thread

log = logging.getLogger("signretarget")
ENGINE_MISSING = "Retargeting engine not available yet: showing the direct copy only."
#: how often a busy worker thread hands the GIL over (Python's default is 5 ms): the GUI
#: thread takes the GIL for every event, so while a retargeting or a batch runs each event
#: could wait up to this long
GIL_SWITCH_S = 0.001
DIAGNOSTICS_PLAYING_MS = 250   # while playing, the diagnostics follow the frame this often


def source_title(clip, source) -> str:
    """Title of the left pane: the standard character, or a clip that is itself retargeted."""
    prov = clip.provenance if isinstance(clip.provenance, dict) else {}
    if prov.get("kind") == "retargeted":
        return f"{source.name}: retargeted from {prov.get('source') or 'another character'}"
    return f"Standard: {source.name}"


class MainWindow(QMainWindow):
    """The SignRetarget window.

    Parameters
    ----------
    load_bundled : bool
        Open the bundled sign library at start (tests pass False and call
        :meth:`set_library`).

    Signals: ``clipOpened(Clip)`` after a clip (a word, a file, a take) is on show.
    """

    clipOpened = Signal(object)

    def __init__(self, load_bundled: bool = True, parent=None):
        super().__init__(parent)
        self.setWindowTitle("SignRetarget")
        sys.setswitchinterval(GIL_SWITCH_S)
        icon = icons_dir() / "signretarget.svg"
        if icon.exists():
            self.setWindowIcon(QIcon(str(icon)))
        self.library = None
        self.clip = None
        self.source = get_character(STANDARD)
        self.target = None
        self.result = None
        self.runner = RetargetRunner(self)
        self.runner.progress.connect(lambda f: advance(self.progress, 1000 * f))
        self.runner.done.connect(self._on_retarget_done)
        self.runner.failed.connect(self._on_retarget_error)
        self.runner.stopped.connect(self._on_retarget_stopped)
        self._batch = None
        self._live = False
        self.words = WordCache()        # the library's words read ahead off the GUI thread
        self.opener = WordOpener(self.words, self)   # words not read ahead, and files: in a worker
        self.opener.opened.connect(self._opened)
        self.opener.failed.connect(self._open_failed)
        self.opener.progressed.connect(self._open_progressed)
        self._loading_target = None     # the worker loading a chosen target file, if any
        self._diag_timer = QTimer(self, singleShot=True)
        self._diag_timer.timeout.connect(
            lambda: self.result is not None and self.diagnostics.set_frame(self.timeline.frame))
        s = settings.settings()

        self.viewport = Viewport(self)
        self.timeline = Timeline(self)
        central = QWidget(self)
        lay = QVBoxLayout(central)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(0)
        lay.addWidget(self.viewport, 1)
        lay.addWidget(self.timeline)
        self.setCentralWidget(central)
        self.browser = LibraryBrowser(self)
        self.diagnostics = DiagnosticsPanel(self)
        self.library_dock = self._dock("Library", self.browser, Qt.LeftDockWidgetArea)
        self.diagnostics_dock = self._dock("Diagnostics", self.diagnostics, Qt.BottomDockWidgetArea)
        self.diagnostics_dock.dockLocationChanged.connect(
            lambda area: self.diagnostics.set_vertical(area in (Qt.LeftDockWidgetArea, Qt.RightDockWidgetArea)))
        self.capture_panel, self.capture_dock = self._capture_dock()
        self.setCorner(Qt.BottomLeftCorner, Qt.LeftDockWidgetArea)
        self.setCorner(Qt.BottomRightCorner, Qt.RightDockWidgetArea)
        self.target_picker = TargetPicker(self)
        self.actions_by_name = actions.build(self)
        help.install_help(self)
        layout.install_view_menu(self, self.menu("View"))
        explain.install_help_entry(self)
        install_review(self)   # Review menu, word-review panel, review filter (app.review)
        self.editing = install_editing(self)
        self.progress = QProgressBar(self, objectName="retargetProgress")
        self.progress.setMaximumWidth(200)
        self.progress.setRange(0, 1000)
        self.progress.hide()
        self.statusBar().addPermanentWidget(self.progress)
        self.open_progress = OpenProgress(self)
        self.open_progress.cancelled.connect(self.cancel_open)
        self.statusBar().addPermanentWidget(self.open_progress)
        self.actions_by_name["cancel"].setEnabled(False)

        self.viewport.set_character("source", self.source)
        self.viewport.set_title("source", f"Standard: {self.source.name}")
        self.timeline.frameChanged.connect(self.show_frame)
        self.timeline.playingChanged.connect(self._on_playing)
        self.browser.entryActivated.connect(self.open_entry)
        self.target_picker.targetChosen.connect(self.choose_target)
        self.timeline.loop_box.toggled.connect(self.actions_by_name["loop"].setChecked)
        self.viewport.followChanged.connect(self._on_follow)

        self.setAcceptDrops(True)     # a clip, BVH file or library folder dropped opens
        self._prewarm = threading.Thread(target=prepare, args=(bundled_names(),), daemon=True,
                                         name="prepare-bodies")
        self._prewarm.start()
        self._restore(s)
        if load_bundled:
            QTimer.singleShot(0, self.open_bundled_library)

    def menu(self, title: str):
        """The menu-bar menu called ``title`` (without the ``&``), created when missing."""
        for a in self.menuBar().actions():
            if a.menu() is not None and a.text().replace("&", "") == title:
                return a.menu()
        return self.menuBar().addMenu(title)

    def prewarmed(self) -> bool:
        """Whether the bundled characters' bodies are prepared (a background thread at start)."""
        return not self._prewarm.is_alive()

    # ---- setup helpers ---------------------------------------------------------
    def _dock(self, title, widget, area):
        d = QDockWidget(title, self)
        d.setObjectName(title.lower() + "Dock")
        d.setWidget(widget)
        d.setFeatures(QDockWidget.DockWidgetMovable | QDockWidget.DockWidgetClosable
                      | QDockWidget.DockWidgetFloatable)
        self.addDockWidget(area, d)
        return d

    def _capture_dock(self):
        """The capture panel (app.capture) as a dock tabbed with the library, if installed."""
        try:
            from .capture import CapturePanel
        except ImportError:
            return None, None
        panel = CapturePanel(self)
        panel.pose.connect(self.show_live_pose)
        panel.take_recorded.connect(self.open_take)
        panel.status.connect(lambda text: self.statusBar().showMessage(text, 5000))
        if hasattr(panel, "retargeted"):
            panel.retargeted.connect(self.show_live_retargeted)
        dock = self._dock("Capture", panel, Qt.LeftDockWidgetArea)
        self.tabifyDockWidget(self.library_dock, dock)
        self.library_dock.raise_()
        return panel, dock

    def show_live_pose(self, dof) -> None:
        """Show a live capture pose (DOF (70,) radians on the standard character) and its
        direct copy; the clip comes back with the next frame change."""
        if not self._live:
            self._begin_live()
        self.viewport.show_pose("source", dof)
        self.viewport.show_pose("direct", dof)

    def _begin_live(self) -> None:
        """Live mode: the standard character in the left pane, no pair lines of the clip."""
        self._live = True
        self.timeline.pause()
        standard = get_character(STANDARD)
        if self.viewport.actors["source"].character is not standard:
            self.viewport.set_character("source", standard)
        for role in ("source", "direct", "retargeted"):
            self.viewport.set_pairs(role, [])
        t = self.target.name if self.target is not None else "target"
        self.viewport.set_title("source", f"Live: {standard.name}")
        self.viewport.set_title("direct", f"Live: {t}, direct copy")
        self.viewport.set_title("retargeted", f"Live: {t}, retargeted")
        self.diagnostics.set_result(None, "Live capture: the diagnostics of a take appear when it is "
                                          "recorded; a frame of the open clip brings its own back.")

    def _end_live(self) -> None:
        """Back from live mode to the open clip (its character, motion, titles)."""
        self._live = False
        if self.viewport.actors["source"].character is not self.source:
            self.viewport.set_character("source", self.source)
        if self.clip is not None:
            self.viewport.set_title("source", source_title(self.clip, self.source))
            self.viewport.set_motion("source", self.clip.dof, self.clip.root)
        if self.target is not None:
            self.viewport.set_title("direct", f"{self.target.name}: direct copy")
            self.viewport.set_title("retargeted", f"{self.target.name}: " +
                                    ("retargeted" if self.result is not None else "direct copy"))
        if self.result is not None:
            self.diagnostics.set_result(self.result)

    def show_live_retargeted(self, spec: str, dof) -> None:
        """A live pose retargeted by the capture panel onto ``spec``: show it if that is the target."""
        if spec == self.target_picker.current_spec():
            self.viewport.show_pose("retargeted", dof)

    def _live_target(self, spec: str) -> None:
        """Tell the capture panel which target to retarget live poses onto."""
        if self.capture_panel is None or not hasattr(self.capture_panel, "set_live_targets"):
            return
        try:
            self.capture_panel.set_live_targets([spec])
        except Exception as e:  # a target the live retargeter cannot use: say so, keep capturing
            self.statusBar().showMessage("Live retargeting unavailable: " + one_line(e), 8000)

    def open_take(self, clip) -> None:
        """A take just recorded: review and retarget it like a word."""
        self.set_clip(clip)
        self.statusBar().showMessage(f"Recorded take: {clip.n_frames} frames", 5000)

    def _restore(self, s):
        geo = s.value("window/geometry")
        restored = isinstance(geo, QByteArray) and self.restoreGeometry(geo)
        layout.fit_to_screen(self, keep_size=restored)
        state = s.value("window/state")
        if isinstance(state, QByteArray):
            self.restoreState(state)
        self.diagnostics.set_vertical(self.dockWidgetArea(self.diagnostics_dock)
                                      in (Qt.LeftDockWidgetArea, Qt.RightDockWidgetArea))
        names = bundled_names()
        target = settings.value("target", names[1] if len(names) > 1 else STANDARD, str, s)
        try:
            self.set_target(target, quiet=True)
        except Exception:  # a target file that has gone: fall back to the first bundled one
            self.set_target(names[1] if len(names) > 1 else STANDARD)
        self.actions_by_name["two_panes"].setChecked(settings.value("two_panes", False, bool, s))
        self.actions_by_name["markers"].setChecked(settings.value("markers", False, bool, s))
        root_motion = settings.value("root_motion", True, bool, s)
        self.actions_by_name["root_motion"].setChecked(root_motion)
        self.viewport.set_root_motion(root_motion)
        self.actions_by_name["png_caption"].setChecked(settings.value("png_caption", True, bool, s))
        self.actions_by_name["loop"].setChecked(settings.value("loop", True, bool, s))
        self.timeline.set_speed(settings.value("speed", 1.0, float, s))

    def _save(self):
        s = settings.settings()
        s.setValue("window/geometry", self.saveGeometry())
        s.setValue("window/state", self.saveState())
        s.setValue("target", self.target_picker.current_spec())
        s.setValue("two_panes", self.viewport.two_panes)
        s.setValue("markers", self.viewport.markers_visible)
        s.setValue("root_motion", self.viewport.root_motion)
        s.setValue("png_caption", self.actions_by_name["png_caption"].isChecked())
        s.setValue("loop", self.timeline.loop)
        s.setValue("speed", self.timeline.speed)
        if self.library is not None:
            s.setValue("library", str(self.library.folder))
        if self.clip is not None and self.clip.gloss:
            s.setValue("word", self.clip.gloss)
        s.sync()

    # ---- library and clips ------------------------------------------------------
    def open_bundled_library(self) -> None:
        """Open the last library used, else the bundled one (an empty one is fine)."""
        last = settings.value("library", "", str)
        try:
            self.set_library(load_library(last) if last and Path(last).exists() else bundled_library())
        except FormatError:
            self.set_library(None, "The bundled sign library is not installed yet. "
                                   "Open a clip or BVH file with File > Open.")
        if self.library is not None and len(self.library) and self.clip is None:
            word = settings.value("word", "", str)
            try:
                self.browser.select(word or self.library.entries[0].gloss)
            except KeyError:
                self.browser.select(self.library.entries[0].gloss)
        if not engine_available():
            self.statusBar().showMessage(ENGINE_MISSING, 10000)

    def set_library(self, library, hint: str = "") -> None:
        self._drop_opening()
        self.library = library
        self.words.set_library(library)
        self.browser.set_library(library, hint)
        if library is not None:
            self.statusBar().showMessage(f"Library {library.name}: {len(library)} words", 5000)

    def open_entry(self, entry) -> None:
        """Open a word of the current library: at once when it was read ahead, else read
        in a worker (:mod:`app.word_open`) while the word on show stays usable.  Unsaved
        edits of the word on show are offered for saving first."""
        pending = self.opener.pending
        if isinstance(pending, Entry) and pending.gloss == entry.gloss:
            return
        self._drop_opening(keep_answer=True)
        if not self.editing.confirm_discard(defer=True):
            self.browser.mark_open(self.browser.open_gloss)
            return
        if not self.opener.request(self.library, entry):
            self.statusBar().showMessage(f"Opening {entry.gloss}...")
            self.open_progress.begin()

    def opening(self) -> str:
        """The word or file being read for opening (its gloss or file name), or "" (none)."""
        pending = self.opener.pending
        if pending is None:
            return ""
        return pending.gloss if isinstance(pending, Entry) else pending.name

    def _drop_opening(self, keep_answer: bool = False) -> None:
        """Forget the word or file being read, if any (and its "Opening..." message and
        progress); a "Discard" given for it is taken back unless ``keep_answer``
        (another word or clip replaces it)."""
        if self.opener.cancel():
            self._end_opening()
            if not keep_answer:
                self.editing.keep_edits()

    def _end_opening(self) -> None:
        self.statusBar().clearMessage()
        self.open_progress.end()

    def cancel_open(self) -> None:
        """Stop reading the word or file asked for: what is on show stays as it was (and
        stays selected in the library)."""
        self._drop_opening()
        self.browser.mark_open(self.browser.open_gloss)

    def _opened(self, request, result) -> None:
        self._end_opening()
        if isinstance(request, Entry):
            self._word_read(request, result)
        else:
            self._file_read(request, result)

    def _open_failed(self, request, exc) -> None:
        """A word or file could not be read: say so; what is on show stays (a word, selected)."""
        self._end_opening()
        self.editing.keep_edits()
        self.browser.mark_open(self.browser.open_gloss)
        self.error(exc)

    def _open_progressed(self, request, fraction: float) -> None:
        if request is self.opener.pending:
            self.open_progress.set_fraction(fraction)

    def _word_read(self, entry, clip) -> None:
        """A word requested by :meth:`open_entry` was read: show it."""
        self.set_clip(clip, gloss=entry.gloss)
        if self.library is not None:
            self.words.prioritise(self.words.neighbours(self.library.entries, entry))

    def open_path(self, path, first_word: bool = False) -> bool:
        """Open a clip (``.sgclip``), a BVH file or a library folder (``first_word``: and
        then its first word): read and made ready in a worker (:mod:`app.file_open`) with
        progress and Cancel, while what is open stays usable; then shown in one step, or
        its error shown in the error dialog.  Unsaved edits are offered for saving first
        (a Discard takes effect when the new clip appears).  False if the user kept the
        edits (nothing is read); True when the file is being read."""
        request = FileRequest.of(path, first_word)
        replaces_clip = request.kind != "library"
        self._drop_opening(keep_answer=replaces_clip)
        if replaces_clip and not self.editing.confirm_discard(defer=True):
            return False
        self.opener.start(request, read_file, request, self.target, progress=True)
        self.statusBar().showMessage(f"Opening {request.name}...")
        self.open_progress.begin()
        return True

    def _file_read(self, request, opened) -> None:
        """A file requested by :meth:`open_path` was read: show it, remember it."""
        if opened.library is not None:
            self.set_library(opened.library)
            if request.first_word and len(opened.library):
                self.browser.select(opened.library.entries[0].gloss)
        elif not self.set_clip(opened.clip, opened.character, shown=opened.shown):
            return
        elif request.kind == "bvh":
            self.statusBar().showMessage(imported_message(request.name, opened), 8000)
        settings.add_recent(str(request.path))

    def set_clip(self, clip, source=None, gloss: str = "", shown=None) -> bool:
        """Show ``clip`` on its character (``source``: a Character, e.g. from a BVH file);
        False if the user kept the unsaved edits of the clip on show.

        ``gloss``: the library word it was opened from (selected in the library), if any.
        ``shown``: its poses made ready in a worker (:class:`app.file_open.Shown`).
        A word or file still being read for opening is dropped.
        """
        self._drop_opening()
        if not self.editing.confirm_discard():
            self.browser.mark_open(self.browser.open_gloss)
            return False
        self.cancel_retarget()
        if source is None:
            try:
                source = get_character(clip.character or STANDARD)
            except Exception:
                source = get_character(STANDARD)
                self.statusBar().showMessage(f"Unknown character {clip.character!r}; playing on {STANDARD}", 8000)
        self._live = False
        if source is not self.viewport.actors["source"].character:
            self.viewport.set_character("source", source)
        self.source = source
        self.clip = clip
        self.viewport.set_title("source", source_title(clip, source))
        self.viewport.set_motion("source", clip.dof, clip.root, poses=shown.source if shown else None)
        self.setWindowTitle(f"{clip.gloss or Path(clip.path).stem or 'clip'} - SignRetarget")
        self.browser.mark_open(gloss)
        self.timeline.set_clip(clip.n_frames, clip.fps)
        self.editing.clip_opened(clip, source)
        self.start_retarget(shown)
        self.clipOpened.emit(clip)
        return True

    # ---- target and retargeting ---------------------------------------------
    def choose_target(self, spec: str) -> None:
        """The user picked the target ``spec``: load the character and build its body off
        the GUI thread (a file or BVH skeleton; bundled ones are prepared at start), then
        :meth:`set_target`."""
        self._loading_target = None       # the last choice wins over a file still loading
        if self.prewarmed() and any(spec.lower() == n.lower() for n in bundled_names()):
            self.set_target(spec)
            return
        self.statusBar().showMessage(f"Loading the target {Path(spec).name}...")
        worker = create_worker(load_prepared, spec, _ignore_errors=True, _start_thread=False)
        worker.returned.connect(lambda character: self._target_loaded(worker, spec, character))
        worker.errored.connect(lambda e: self._target_loaded(worker, spec, None, e))
        self._loading_target = worker
        worker.start()

    def _target_loaded(self, worker, spec: str, character, error=None) -> None:
        """A target file's load ended: applied (or its error shown) only if it is still
        the latest choice; a superseded load, or one ending after close, is dropped."""
        if self._loading_target is not worker:
            return
        self._loading_target = None
        self.statusBar().clearMessage()
        if error is not None:
            self.error(error)
        else:
            self.set_target(spec, character=character)

    def set_target(self, spec: str, quiet: bool = False, character=None) -> None:
        """Use the target character ``spec`` (bundled name, character file or BVH file;
        ``character``: the Character already loaded from it)."""
        try:
            target = character if character is not None else get_character(spec)
        except Exception as e:
            if quiet:
                raise
            self.error(e)
            return
        self.target_picker.set_spec(str(spec))
        self.target = target
        self._live_target(str(spec))
        self.viewport.set_character("direct", target)
        self.viewport.set_character("retargeted", target)
        self.viewport.set_title("direct", f"{target.name}: direct copy")
        self.viewport.set_title("retargeted", f"{target.name}: retargeted")
        if self.clip is not None:
            self.start_retarget()

    def start_retarget(self, shown=None) -> None:
        """Show the direct copy now and retarget in the background (``shown``: the direct
        copy made ready in a worker, used if it is on the current target)."""
        if self.clip is None or self.target is None:
            return
        self.runner.cancel()
        ready = shown is not None and shown.target is self.target
        d = shown.direct if ready else direct(self.clip, self.target)
        poses = shown.direct_poses if ready else None
        self.viewport.set_motion("direct", d.dof, d.root, poses=poses)
        self.viewport.set_motion("retargeted", d.dof, d.root, poses=poses)
        self.result = None
        self.diagnostics.set_result(None, "Retargeting...")
        for role in ("source", "direct", "retargeted"):
            self.viewport.set_pairs(role, [])
        self._diagnostics_poses()
        if not engine_available():
            self._engine_missing()
            return
        self.viewport.set_title("retargeted", f"{self.target.name}: retargeting...")
        self.progress.setValue(0)
        self.progress.show()
        self.actions_by_name["cancel"].setEnabled(True)
        self.runner.start(self.clip, self.source, self.target)

    def _diagnostics_poses(self) -> None:
        """Give the diagnostics panel each pane's points, for the frame's own distances."""
        poses = self.viewport.poses
        t = self.target.name if self.target is not None else "target"
        self.diagnostics.set_poses({r: p.points for r, p in poses.items() if p is not None},
                                   {"source": self.source.name, "direct": f"{t} (direct copy)",
                                    "retargeted": f"{t} (retargeted)"})

    def cancel_retarget(self) -> None:
        if self.runner.cancel() and self.target is not None:
            self.viewport.set_title("retargeted", f"{self.target.name}: retargeting cancelled")

    def _engine_missing(self):
        self.viewport.set_title("retargeted", f"{self.target.name}: engine not available (direct copy)")
        self.diagnostics.set_result(None, ENGINE_MISSING)
        self.statusBar().showMessage(ENGINE_MISSING, 10000)

    def _on_retarget_done(self, result):
        self.result = result
        self.viewport.set_motion("retargeted", result.clip.dof, result.clip.root, poses=self.runner.poses_of(result))
        self.viewport.set_title("retargeted", f"{self.target.name}: retargeted")
        self.diagnostics.set_result(result)
        self._diagnostics_poses()
        self.statusBar().showMessage("Retargeting finished", 4000)
        self.show_frame(self.timeline.frame)

    def _on_retarget_error(self, exc):
        if isinstance(exc, ImportError):
            self._engine_missing()
            return
        self.viewport.set_title("retargeted", f"{self.target.name}: retargeting failed (direct copy)")
        self.diagnostics.set_result(None, "Retargeting failed: " + one_line(exc))
        self.error(exc)

    def _on_retarget_stopped(self):
        self.progress.hide()
        self.actions_by_name["cancel"].setEnabled(False)

    # ---- frames ---------------------------------------------------------------
    def show_frame(self, i: int) -> None:
        """Show frame ``i`` (0-based): the panes, their key and secondary pairs, the diagnostics."""
        if self._live:
            self._end_live()
        pairs = None
        if self.result is not None:
            pairs = highlight_pairs(self.result.frame_info(min(i, self.result.clip.n_frames - 1)))
        self.viewport.set_frame(i, pairs)
        if self.result is not None:
            self._diagnostics_frame(i)

    def _diagnostics_frame(self, i: int) -> None:
        """Show frame ``i`` in the diagnostics: at once when paused; while playing at most
        every :data:`DIAGNOSTICS_PLAYING_MS` (the tree is rebuilt for every frame it shows,
        and nobody reads 30 trees a second), the frame playing when the time comes."""
        if not self.timeline.playing:
            self._diag_timer.stop()
            self.diagnostics.set_frame(i)
        elif not self._diag_timer.isActive():
            self._diag_timer.start(DIAGNOSTICS_PLAYING_MS)

    def _on_follow(self, mode: str) -> None:
        a = self.actions_by_name["follow_contact"]
        a.blockSignals(True)
        a.setChecked(mode == "contact")
        a.blockSignals(False)

    def _on_playing(self, playing):
        self.viewport.playing = bool(playing)
        if not playing and self.result is not None:
            self._diagnostics_frame(self.timeline.frame)
        a = self.actions_by_name["play"]
        a.setIcon(self.style().standardIcon(QStyle.SP_MediaPause if playing else QStyle.SP_MediaPlay))
        a.setIconText("Pause" if playing else "Play")

    # ---- dialogs ------------------------------------------------------------
    def open_file_dialog(self):
        path, _ = QFileDialog.getOpenFileName(self, "Open clip or BVH file", "",
                                              "Clips and BVH (*.sgclip *.bvh);;All files (*)")
        if path:
            self.open_path(path)

    def open_library_dialog(self):
        d = QFileDialog.getExistingDirectory(self, "Open sign library folder")
        if d:
            self.open_path(d)

    def dragEnterEvent(self, event):
        if dropped_path(event.mimeData()) is not None:
            event.acceptProposedAction()

    def dropEvent(self, event):
        """A file or folder dropped on the window opens as with File > Open."""
        path = dropped_path(event.mimeData())
        if path is not None:
            event.acceptProposedAction()
            self.open_path(path)

    def fill_recent_menu(self):
        m = self.recent_menu
        m.clear()
        files = settings.recent_files()
        for p in files:
            a = m.addAction(p)
            a.triggered.connect(lambda _=False, p=p: self.open_path(p))
        if not files:
            m.addAction("(none)").setEnabled(False)

    def export_png_dialog(self):
        """Ask for a file (default ``word-target-frame.png``) and save the viewport there."""
        gloss = self.clip.gloss if self.clip is not None else ""
        name = export_png.default_name(gloss, self.target.name if self.target else "", self.timeline.frame)
        folder = settings.value("png_folder", str(Path.home()), str)
        path, _ = QFileDialog.getSaveFileName(self, "Export viewport", str(Path(folder) / name),
                                              "PNG images (*.png)")
        if path:
            settings.settings().setValue("png_folder", str(Path(path).parent))
            self.export_png(path)

    def caption(self) -> str:
        """The caption of an exported image: word, characters, frame, key-pair distances."""
        c = self.clip
        if c is None:
            return ""
        return export_png.caption_text(c.gloss, c.meaning, self.source.name,
                                       self.target.name if self.target else "-", self.timeline.frame,
                                       c.n_frames, c.fps, self.diagnostics.frame_relations,
                                       self.diagnostics.names)

    def export_png(self, path, caption: bool | None = None) -> None:
        """Save the viewport as PNG (``caption``: add the caption strip; default: the
        *Caption on exported images* setting)."""
        path = str(path) if str(path).lower().endswith(".png") else str(path) + ".png"
        if caption is None:
            caption = self.actions_by_name["png_caption"].isChecked()
        try:
            export_png.save_png(self.viewport.grab_image(), path, self.caption() if caption else "")
        except Exception as e:
            self.error(e)
            return
        self.statusBar().showMessage(f"Saved {path}", 5000)

    def open_batch_dialog(self):
        if self.library is None or not len(self.library):
            self.error_message("Open a library with words first (File > Open library).")
            return
        out = settings.value("batch_out", str(Path.home() / "signretarget-batch"), str)
        self._batch = BatchDialog(self.library, get_character(self.library.character or STANDARD), out, self)
        self._batch.batchFinished.connect(
            lambda state: settings.settings().setValue("batch_out", self._batch.out_edit.text()))
        self._batch.openResult.connect(self.open_batch_result)
        self._batch.open()

    def open_batch_result(self, folder) -> None:
        """Open a library the batch wrote, on its first word."""
        self.open_path(folder, first_word=True)

    def show_about(self):
        help.show_about(self)

    def show_shortcuts(self):
        help.show_shortcuts(self)

    # ---- errors and closing ---------------------------------------------------
    def error(self, exc: BaseException) -> None:
        self.error_message(one_line(exc))

    def error_message(self, message: str) -> None:
        self.statusBar().showMessage(message, 10000)
        show_error(self, message)

    def closeEvent(self, event):
        if not self.editing.confirm_discard():
            event.ignore()
            return
        self.editing.shutdown()
        self._save()
        self.words.stop()
        if not self.opener.shutdown(5000):
            log.warning("reading a word did not stop within 5 s")
        self.timeline.pause()
        self.cancel_retarget()
        if not self.runner.shutdown(5000):
            log.warning("the retargeting did not stop within 5 s")
        self._loading_target = None      # a target still loading is not applied any more
        if self._batch is not None:
            self._batch.done(0)
        if self.capture_panel is not None:
            self.capture_panel.shutdown()
        try:
            WorkerBase.await_workers(5000)
        except RuntimeError:  # a worker still inside one long step: do not block closing
            log.warning("a background worker did not stop within 5 s")
        self.viewport.close_plotter()
        super().closeEvent(event)


def _warm_up_kernel() -> None:
    """Compile the arm-IK kernel (or load it from its disk cache) at background priority;
    nothing to do when the numpy reference is selected."""
    lower_this_thread()
    from core.retarget import kernel   # imports numba: off the GUI thread
    if kernel.backend() == "numba":
        kernel.warm_up()


def run(argv=None) -> int:
    """Create the application, show the main window (opening ``argv[0]`` if given), run."""
    argv = list(argv or [])
    app = QApplication.instance() or QApplication(["signretarget"] + argv)
    app.setOrganizationName(settings.ORGANISATION)
    app.setApplicationName(settings.APPLICATION)
    install_excepthook()
    threading.Thread(target=_warm_up_kernel, daemon=True, name="compile-kernel").start()
    w = MainWindow()
    w.show()
    if argv:
        QTimer.singleShot(50, lambda: w.open_path(argv[0]))
    QTimer.singleShot(200, w.editing.offer_recovery)
    return int(app.exec())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(run(sys.argv[1:]))
