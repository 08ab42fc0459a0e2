"""Expert review in the main window: the Review menu, the word-review panel, the library's review
filter, blind studies (setup dialog, trial window), results, ELAN export and import.

:func:`install_review` is the one call the main window makes.  Everything
here is a thin layer over :mod:`core.review`.
"""

from __future__ import annotations

from PySide6.QtCore import QEvent, QObject, Qt, QTimer
from PySide6.QtGui import QAction, QBrush, QColor, QKeySequence
from PySide6.QtWidgets import QComboBox, QDockWidget, QFileDialog, QMessageBox
from superqt.utils import create_worker

from core.model.reviews import STATUSES
from core.review.session import EXTENSION, Session

from .panel import WordReviewPanel

STATUS_COLOURS = {"approved": "#2e7d32", "needs-work": "#c62828"}
#: name -> (text, shortcut or None, method of ReviewController)
ACTIONS = [
    ("review_approve", "&Approve word", "Ctrl+Shift+A", "approve"),
    ("review_needs_work", "Word &needs work", "Ctrl+Shift+W", "needs_work"),
    ("review_clear", "&Clear review", "Ctrl+Shift+U", "clear"),
    (None, None, None, None),
    ("review_new_study", "New blind &study...", "Ctrl+Shift+N", "new_study"),
    ("review_resume", "&Resume study session...", "Ctrl+Shift+O", "resume_dialog"),
    ("review_results", "Study r&esults...", "Ctrl+Shift+R", "results_dialog"),
    (None, None, None, None),
    ("review_export_eaf", "E&xport word reviews to ELAN...", None, "export_reviews_dialog"),
    ("review_export_word_video", "Export this &word to ELAN with video...", None, "export_word_video_dialog"),
    ("review_export_study_eaf", "Export s&tudy to ELAN...", None, "export_study_dialog"),
    ("review_import_eaf", "&Import word reviews from ELAN...", None, "import_dialog"),
]


def install_review(window) -> "ReviewController":
    """Add the Review menu, panel and library filter to ``window`` (a MainWindow)."""
    window.review = ReviewController(window)
    from .web_export import install_web_export   # Review > Export study for the web...
    install_web_export(window.review)
    return window.review


class ReviewController(QObject):
    """Wires :mod:`app.review` into the main window; holds the open trial windows."""

    def __init__(self, window):
        super().__init__(window)
        self.window, self.session = window, window.session
        self.trial_windows, self.jobs = [], []
        self.panel = WordReviewPanel(window)
        self.panel.failed.connect(window.error)
        self.panel.changed.connect(lambda _r: self.decorate())
        self.dock = QDockWidget("Review", window)
        self.dock.setObjectName("reviewDock")
        self.dock.setWidget(self.panel)
        window.addDockWidget(Qt.RightDockWidgetArea, self.dock)
        self.dock.hide()   # shown from the Review menu (or a review shortcut): the viewport keeps its width
        self.filter = QComboBox(window.browser, objectName="reviewFilter")
        self.filter.addItem("All review states", "")
        for s in STATUSES:
            self.filter.addItem(f"Review: {s}", s)
        self.filter.setToolTip("Review state of the words on the current target")
        self.filter.currentIndexChanged.connect(lambda _i: window.browser.refilter())
        lay = window.browser.layout()
        lay.insertWidget(lay.indexOf(window.browser.contact) + 1, self.filter)
        window.browser.extra_filters.append(self._passes)
        self.actions = self._menu()
        window.browser.libraryChanged.connect(self._library_changed)
        self.session.clip_opened.connect(lambda _clip: self.refresh_word())
        window.target_picker.targetChosen.connect(lambda _t: QTimer.singleShot(0, self.refresh_word))
        window.installEventFilter(self)
        self._library_changed(self.session.library)

    def _menu(self) -> dict:
        bar = self.window.menuBar()
        help_action = next((a for a in bar.actions() if a.text().replace("&", "") == "Help"), None)
        menu = bar.addMenu("Re&view") if help_action is None else None
        if menu is None:
            from PySide6.QtWidgets import QMenu
            menu = QMenu("Re&view", bar)
            bar.insertMenu(help_action, menu)
        menu.setObjectName("reviewMenu")
        out = {}
        for name, text, key, method in ACTIONS:
            if name is None:
                menu.addSeparator()
                continue
            a = QAction(text, self.window, objectName=f"action_{name}")
            if key:
                a.setShortcut(QKeySequence(key))
            a.triggered.connect(lambda _=False, m=method: getattr(self, m)())
            menu.addAction(a)
            self.window.addAction(a)
            out[name] = a
        menu.addSeparator()
        menu.addAction(self.dock.toggleViewAction())
        self.menu = menu
        return out

    # ---- word reviews ----------------------------------------------------------------------
    def _library_changed(self, library) -> None:
        """The browser shows the session's new library: load its reviews into the session."""
        self.panel.set_library(library)
        self.session.set_reviews(self.panel.store)
        self.refresh_word()

    def refresh_word(self) -> None:
        """Show the open word (if it is a word of the open library) on the current target."""
        s = self.session
        targets = []
        if s.target is not None:
            targets.append((s.target.name, f"{s.target.name} (retargeted)"))
        if s.library is not None:
            targets.append((s.library.character, f"{s.library.character} (the library's clip)"))
        self.panel.set_word(s.word(), targets)
        self.decorate()

    def approve(self):
        self.set_status("approved")

    def needs_work(self):
        self.set_status("needs-work")

    def clear(self):
        self.set_status("unreviewed")

    def set_status(self, status: str) -> None:
        """Review the open word on the current target (and show the Review panel)."""
        self.dock.show()
        self.panel.set_status(status)

    def _target_name(self):
        return self.session.target.name if self.session.target is not None else None

    def _passes(self, entry) -> bool:
        want = self.filter.currentData()
        if not want or self.panel.store is None:
            return True
        return self.panel.store.status(entry.gloss, self._target_name()) == want

    def decorate(self) -> None:
        """Colour the glosses in the library list by review state on the current target."""
        tree, store = self.window.browser.tree, self.panel.store
        target = self._target_name()
        for i in range(tree.topLevelItemCount()):
            it = tree.topLevelItem(i)
            s = store.status(it.text(0), target) if store is not None else "unreviewed"
            it.setForeground(0, QBrush(QColor(STATUS_COLOURS[s])) if s in STATUS_COLOURS else QBrush())
            it.setToolTip(0, f"review: {s}" + (f" on {target}" if target else ""))
        self.window.browser.refilter()

    def eventFilter(self, obj, event):
        if obj is self.window and event.type() == QEvent.Close:
            self.panel.save_pending()
            for t in list(self.trial_windows):
                t.close()
        return False

    # ---- studies --------------------------------------------------------------------------
    def new_study(self):
        from .study_dialog import StudyDialog
        lib = self.session.library
        if lib is None or not len(lib):
            self.window.error_message("Open a library with words first.")
            return None
        d = StudyDialog(lib, str(lib.folder), self.window)
        if d.exec() and d.session is not None:
            return self.open_trials(d.session)
        return None

    def resume_dialog(self):
        p, _ = QFileDialog.getOpenFileName(self.window, "Resume a study session", "",
                                           f"Review sessions (*{EXTENSION});;All files (*)")
        return self.resume(p) if p else None

    def resume(self, path):
        """Open the session file ``path`` and continue with its first unanswered trial."""
        try:
            s = Session.open(path)
        except Exception as e:  # noqa: BLE001 -- one-line message for any unreadable file
            self.window.error(e)
            return None
        if s.recovery.damaged:
            QMessageBox.warning(self.window, "Session file was damaged",
                                "Every complete answer was recovered.\n\n" + s.recovery.summary())
        return self.open_trials(s)

    def open_trials(self, session):
        from core.review.stimuli import study_library

        from .trial_window import TrialWindow
        try:
            lib = study_library(session.study, self._same_library(session.study))
        except Exception as e:  # noqa: BLE001
            self.window.error(e)
            return None
        t = TrialWindow(session, lib)
        t.failed.connect(self.window.error)
        t.destroyed.connect(lambda _=None, t=t: self.trial_windows.remove(t) if t in self.trial_windows else None)
        t.setAttribute(Qt.WA_DeleteOnClose)
        self.trial_windows.append(t)
        t.show()
        t.activateWindow()
        return t

    def _same_library(self, study):
        lib = self.session.library
        if lib is not None and study.library and str(lib.folder) == study.library:
            return lib
        return None

    def results_dialog(self):
        paths, _ = QFileDialog.getOpenFileNames(self.window, "Session files of one study", "",
                                                f"Review sessions (*{EXTENSION});;All files (*)")
        if paths:
            self.results(paths)

    def results(self, paths):
        """Compute the results of ``paths`` off the GUI thread, then show them."""
        from core.review.results import build_result
        self._job(build_result, (list(paths),), self._show_results, "Computing the study results...",
                  dict(say=lambda _m: None))

    def _show_results(self, result):
        from .report_dialog import ReportDialog
        self.report = ReportDialog(result, self.window)
        self.report.show()

    # ---- ELAN --------------------------------------------------------------------------------
    def export_reviews_dialog(self):
        p, _ = QFileDialog.getSaveFileName(self.window, "Export word reviews to ELAN", "", "ELAN (*.eaf)")
        if p:
            self.export_reviews(p)

    def export_reviews(self, path):
        from core.review.elan import export_reviews, review_items
        lib, store = self.session.library, self.panel.store
        if lib is None or store is None:
            return
        self._job(lambda: export_reviews(path, review_items(lib, store)), (), self._exported,
                  "Exporting the word reviews...")

    def export_study_dialog(self):
        paths, _ = QFileDialog.getOpenFileNames(self.window, "Session files of one study", "",
                                                f"Review sessions (*{EXTENSION})")
        if not paths:
            return
        p, _ = QFileDialog.getSaveFileName(self.window, "Export the study to ELAN", "", "ELAN (*.eaf)")
        if p:
            self.export_study(paths, p)

    def export_study(self, sessions, path):
        from core.review.elan import export_study
        from core.review.merge import merge_sessions
        from core.review.stimuli import prepare, study_library

        def job():
            m = merge_sessions(sessions)
            lib = study_library(m.study, self._same_library(m.study))
            return export_study(path, m.study, m.answers, prepare(lib, m.study))
        self._job(job, (), self._exported, "Exporting the study...")

    def export_word_video_dialog(self):
        if self.panel.current() is None or self.session.target is None:
            self.window.error_message("Open a word of the library and choose a target first.")
            return
        p, _ = QFileDialog.getSaveFileName(self.window, "Export the word with video to ELAN",
                                           f"{self.panel.gloss.lower()}-{self.session.target.name.lower()}.eaf",
                                           "ELAN (*.eaf)")
        if p:
            self.export_word_video(p)

    def export_word_video(self, path):
        """The open word on the current target: its three panes as ``<path stem>.mp4`` (rendered
        frame by frame on the GUI thread between events, with progress and cancel), then the
        ``.eaf`` with the word's review on that target, the video as media and the distances."""
        from pathlib import Path

        from PySide6.QtWidgets import QProgressDialog

        from core.review.elan import export_reviews

        from .video import word_panes, word_video_steps
        w, s, path = self.window, self.session, Path(path)
        review = self.panel.current_stored()
        if review is None or s.target is None or s.clip is None:
            return None
        after = s.result.clip if s.result is not None and s.result.clip.character == s.target.name else None
        if after is None:
            from core.retarget import retarget
            after = retarget(s.clip, s.source, s.target).clip
        video = path.with_suffix(".mp4")
        steps = word_video_steps(video, word_panes(s.clip, s.source, s.target, after), s.clip.fps)
        dlg = QProgressDialog("Rendering the video...", "Cancel", 0, s.clip.n_frames, w)
        dlg.setWindowTitle("Export to ELAN")
        dlg.setMinimumDuration(0)
        timer = QTimer(self)

        def step():
            try:
                done, _total = next(steps)
                dlg.setValue(done)
                if dlg.wasCanceled():
                    timer.stop()
                    steps.close()   # removes the partial video
            except StopIteration:
                timer.stop()
                dlg.close()
                self._exported(export_reviews(path, [(review, after)], media=[video]))
            except Exception as e:  # noqa: BLE001 -- a rendering or encoder failure is shown, not raised
                timer.stop()
                dlg.close()
                w.error(e)
        timer.timeout.connect(step)
        timer.start(0)
        self.video_timer = timer
        return timer

    def _exported(self, path):
        self.window.statusBar().showMessage(f"Wrote {path} (with its linked time series)", 8000)

    def import_dialog(self):
        p, _ = QFileDialog.getOpenFileName(self.window, "Import word reviews from ELAN", "", "ELAN (*.eaf)")
        if p:
            self.import_eaf(p)

    def import_eaf(self, path) -> int:
        """Store the reviews of an ``.eaf`` file in the open library; returns how many changed."""
        from core.review.elan import import_reviews
        store, lib = self.panel.store, self.session.library
        if store is None:
            return 0
        try:
            reviews, problems = import_reviews(path)
        except Exception as e:  # noqa: BLE001
            self.window.error(e)
            return 0
        known = {g.lower() for g in lib.glosses()}
        changed = [r for r in reviews if r.gloss.lower() in known and store.get(r.gloss, r.target) != r]
        problems += [f"{r.gloss}: not a word of this library" for r in reviews if r.gloss.lower() not in known]
        for r in changed:
            store.set(r, stamp=False)
        try:
            store.save()
        except OSError as e:
            self.window.error(e)
            return 0
        self.refresh_word()
        msg = f"Imported {len(changed)} changed reviews of {len(reviews)} from {path}"
        if problems:
            QMessageBox.warning(self.window, "Some annotations were not imported", "\n".join(problems))
        self.window.statusBar().showMessage(msg, 8000)
        return len(changed)

    # ---- long work off the GUI thread -----------------------------------------------------------
    def _job(self, fn, args, done, message, kwargs=None):
        self.window.statusBar().showMessage(message)
        w = create_worker(fn, *args, _start_thread=False, _ignore_errors=True, **(kwargs or {}))
        w.returned.connect(done)
        w.errored.connect(self.window.error)
        w.finished.connect(lambda w=w: self.jobs.remove(w) if w in self.jobs else None)
        self.jobs.append(w)
        w.start()
        return w
