"""The main window: a view of the session (:mod:`core.session`) -- viewport, timeline,
library browser, diagnostics, menus -- and the controllers that change the session.

Opened by ``signretarget`` with no arguments on the bundled library and characters.  The
window holds no domain state: what is open lives in ``window.session`` (the clip, its
document, source, target, latest result, library, reviews); the controllers
(:mod:`app.word_controller`, :mod:`app.file_controller`, :mod:`app.retarget_controller`,
:mod:`app.live_view`, :mod:`app.editing`, :mod:`app.review`) change it and every panel
listens to its events.  Retargeting runs in a superqt worker around
``core.retarget.retarget_steps``; until the engine is installed the window shows the
direct copy only and says so in the status bar.
"""

from __future__ import annotations

import logging
import sys
import threading

from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtGui import QIcon
from PySide6.QtWidgets import QApplication, QDockWidget, QMainWindow, QProgressBar, QVBoxLayout, QWidget
from superqt.utils import WorkerBase

from core.io.resources import icons_dir
from core.model.characters import STANDARD, bundled_names, get_character
from core.session import Session

from . import actions, explain, help, layout, settings, window_state
from .character_actor import load_prepared, prepare
from .diagnostics_panel import DiagnosticsPanel
from .editing import install_editing
from .error_dialog import install_excepthook, one_line, show_error
from .file_controller import FileController
from .file_open import OpenProgress
from .library_browser import LibraryBrowser
from .live_view import LiveView, source_title  # noqa: F401 -- source_title: part of this module's API
from .retarget_controller import DIAGNOSTICS_PLAYING_MS, ENGINE_MISSING, RetargetController  # noqa: F401
from .retarget_runner import RetargetRunner
from .review import install_review
from .target_picker import TargetPicker
from .timeline import Timeline
from .viewport import Viewport
from .word_controller import WordController

log = logging.getLogger("signretarget")
#: how often a busy worker thread hands the GIL over (Python's default is 5 ms): the GUI
#: thread takes the GIL for every event, so while a retargeting or a batch runs each event
#: could wait up to this long
GIL_SWITCH_S = 0.001


def _forward(controller: str, name: str, doc: str = ""):
    """A window method that calls ``self.<controller>.<name>`` (the window's public API)."""
    def method(self, *args, **kwargs):
        return getattr(getattr(self, controller), name)(*args, **kwargs)
    method.__name__, method.__doc__ = name, doc or f"See ``{controller}.{name}``."
    return method


def _state(attr: str):
    """A read-only property forwarding to ``self.session.<attr>``."""
    return property(lambda self: getattr(self.session, attr), doc=f"``session.{attr}`` (read-only)")


class MainWindow(QMainWindow):
    """The SignRetarget window.

    Parameters
    ----------
    load_bundled : bool
        Open the bundled sign library at start (tests pass False and call
        :meth:`set_library`).

    Signals: ``clipOpened(Clip)`` after a clip (a word, a file, a take) is on show.
    ``clip``, ``source``, ``target``, ``result`` and ``library`` read the session.
    """

    clipOpened = Signal(object)
    clip, source, target, result, library = (_state(a) for a in ("clip", "source", "target", "result", "library"))

    def __init__(self, load_bundled: bool = True, parent=None):
        super().__init__(parent)
        self.setWindowTitle("SignRetarget")
        sys.setswitchinterval(GIL_SWITCH_S)
        icon = icons_dir() / "signretarget.svg"
        if icon.exists():
            self.setWindowIcon(QIcon(str(icon)))
        self.session = Session(source=get_character(STANDARD))
        self.runner = RetargetRunner(self)
        self.viewport = Viewport(self)
        self.timeline = Timeline(self)
        central = QWidget(self)
        lay = QVBoxLayout(central)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(0)
        lay.addWidget(self.viewport, 1)
        lay.addWidget(self.timeline)
        from .plausibility_banner import install_plausibility_banner   # issue 22: warnings
        self.plausibility_banner = install_plausibility_banner(self, lay)
        self.setCentralWidget(central)
        self.browser = LibraryBrowser(self)
        self.diagnostics = DiagnosticsPanel(self)
        self.library_dock = self.dock("Library", self.browser, Qt.LeftDockWidgetArea)
        self.diagnostics_dock = self.dock("Diagnostics", self.diagnostics, Qt.BottomDockWidgetArea)
        self.diagnostics_dock.dockLocationChanged.connect(
            lambda area: self.diagnostics.set_vertical(area in (Qt.LeftDockWidgetArea, Qt.RightDockWidgetArea)))
        self.retargeting = RetargetController(self, load=lambda spec: load_prepared(spec))
        self.word_control = WordController(self)
        self.words, self.opener = self.word_control.words, self.word_control.opener
        self.files = FileController(self)
        self.live = LiveView(self)
        self.capture_panel, self.capture_dock = self.live.panel, self.live.dock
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
        self.open_progress.cancelled.connect(self.word_control.cancel_open)
        self.statusBar().addPermanentWidget(self.open_progress)
        self.actions_by_name["cancel"].setEnabled(False)

        self.viewport.set_character("source", self.session.source)
        self.viewport.set_title("source", f"Standard: {self.session.source.name}")
        self.retargeting.connect_frames()
        self.browser.entryActivated.connect(self.word_control.open_entry)
        self.target_picker.targetChosen.connect(self.retargeting.choose_target)
        self.timeline.loop_box.toggled.connect(self.actions_by_name["loop"].setChecked)

        self.setAcceptDrops(True)     # a clip, BVH file or library folder dropped opens
        self._prewarm = threading.Thread(target=prepare, args=(bundled_names(),), daemon=True,
                                         name="prepare-bodies")
        self._prewarm.start()
        window_state.restore(self, settings.settings())
        if load_bundled:
            QTimer.singleShot(0, self.open_bundled_library)

    @property
    def _live(self) -> bool:
        return self.live.active

    @property
    def _loading_target(self):
        return self.retargeting.loading

    @property
    def _batch(self):
        return self.files.batch

    def menu(self, title: str):
        """The menu-bar menu called ``title`` (without the ``&``), created when missing."""
        for a in self.menuBar().actions():
            if a.menu() is not None and a.text().replace("&", "") == title:
                return a.menu()
        return self.menuBar().addMenu(title)

    def dock(self, title, widget, area) -> QDockWidget:
        """Add ``widget`` as a movable, closable, floatable dock called ``title``."""
        d = QDockWidget(title, self)
        d.setObjectName(title.lower() + "Dock")
        d.setWidget(widget)
        d.setFeatures(QDockWidget.DockWidgetMovable | QDockWidget.DockWidgetClosable
                      | QDockWidget.DockWidgetFloatable)
        self.addDockWidget(area, d)
        return d

    def prewarmed(self) -> bool:
        """Whether the bundled characters' bodies are prepared (a background thread at start)."""
        return not self._prewarm.is_alive()

    # ---- the controllers' entry points (menus, panels, tests and scripts call these) -------
    def open_bundled_library(self) -> None:
        """Open the last library used, else the bundled one."""
        self.word_control.open_bundled_library(ENGINE_MISSING)

    # the window's public names that tests, benchmarks and screenshot scripts still call;
    # everything else calls the controllers (word_control, files, retargeting, live)
    set_library = _forward("word_control", "set_library", "Open a library (or None, with a hint).")
    opening = _forward("word_control", "opening", "The word or file being read, or \"\".")
    set_clip = _forward("word_control", "set_clip", "Show a clip; False if the user kept the edits.")
    open_path = _forward("files", "open_path", "Open a clip, BVH file or library folder.")
    open_batch_dialog = _forward("files", "open_batch_dialog")
    set_target = _forward("retargeting", "set_target", "Use a target character (name or file).")
    dragEnterEvent = _forward("files", "drag_enter")     # Qt's event handlers
    dropEvent = _forward("files", "drop")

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
        window_state.save(self)
        if not self.word_control.shutdown():
            log.warning("reading a word did not stop within 5 s")
        self.retargeting.shutdown()
        if not self.runner.shutdown(5000):
            log.warning("the retargeting did not stop within 5 s")
        self.files.shutdown()
        self.live.shutdown()
        try:
            WorkerBase.await_workers(5000)
        except RuntimeError:  # a worker still inside one long step: do not block closing
            log.warning("a background worker did not stop within 5 s")
        self.viewport.close_plotter()
        super().closeEvent(event)


def run(argv=None) -> int:
    """Create the application, show the main window (opening ``argv[0]`` if given), run."""
    argv = list(argv or [])
    app = QApplication.instance() or QApplication(["signretarget"] + argv)
    app.setOrganizationName(settings.ORGANISATION)
    app.setApplicationName(settings.APPLICATION)
    install_excepthook()
    w = MainWindow()
    from .retarget_controller import KernelWarmUp   # the kernels: numpy until compiled
    w.kernel_warm_up = KernelWarmUp(w)
    w.show()
    if argv:
        QTimer.singleShot(50, lambda: w.open_path(argv[0]))
    QTimer.singleShot(200, w.editing.offer_recovery)
    return int(app.exec())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(run(sys.argv[1:]))
