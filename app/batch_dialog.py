"""Batch dialog: retarget a whole library to chosen targets, with progress and cancel."""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (QComboBox, QDialog, QDialogButtonBox, QFileDialog, QFormLayout,
                               QHBoxLayout, QLabel, QLineEdit, QListWidget, QListWidgetItem,
                               QMenu, QMessageBox, QProgressBar, QPushButton, QVBoxLayout, QWidget)
from superqt.utils import create_worker

from core.model.characters import bundled_names, get_character

from .batch_job import batch_steps, engine_available, output_folder
from .error_dialog import one_line
from .progress import advance
from .worker_priority import children_in_background


class BatchDialog(QDialog):
    """Runs :func:`app.batch_job.batch_steps` in a worker thread.

    ``state`` is ``"idle"``, ``"running"``, ``"done"``, ``"cancelled"`` or
    ``"failed"``; ``written`` lists the library folders saved.
    """

    batchFinished = Signal(str)
    openResult = Signal(object)     # a written library folder (Path) to open

    def __init__(self, library, source, out_dir="", parent=None):
        super().__init__(parent)
        self.setWindowTitle("Batch retarget")
        self.setObjectName("batchDialog")
        self.library, self.source = library, source
        self.worker = None
        self.state = "idle"
        self.written: list[Path] = []
        self._stop = False
        self.targets = QListWidget(self, objectName="batchTargets")
        for n in bundled_names():
            if n != source.name:
                it = QListWidgetItem(n)
                it.setFlags(it.flags() | Qt.ItemIsUserCheckable)
                it.setCheckState(Qt.Checked)
                self.targets.addItem(it)
        self.out_edit = QLineEdit(str(out_dir), self, objectName="batchOut")
        browse = QPushButton("Browse...", self)
        browse.clicked.connect(self._browse)
        out_row = QWidget(self)
        h = QHBoxLayout(out_row)
        h.setContentsMargins(0, 0, 0, 0)
        h.addWidget(self.out_edit, 1)
        h.addWidget(browse)
        self.method = QComboBox(self, objectName="batchMethod")
        self.method.addItem("Paper (preserve contacts)", "paper")
        self.method.addItem("Direct copy of joint angles", "direct")
        if not engine_available():
            self.method.model().item(0).setEnabled(False)
            self.method.setCurrentIndex(1)
            self.method.setToolTip("The retargeting engine is not installed yet; only the direct copy is available.")
        self.progress = QProgressBar(self, objectName="batchProgress")
        self.progress.setRange(0, 1000)
        self.status = QLabel(f"{len(library)} words from {library.name or library.folder}", self)
        self.status.setWordWrap(True)
        self.buttons = QDialogButtonBox(self)
        self.start_button = self.buttons.addButton("Start", QDialogButtonBox.AcceptRole)
        self.cancel_button = self.buttons.addButton(QDialogButtonBox.Cancel)
        self.open_button = self.buttons.addButton("Open result", QDialogButtonBox.ActionRole)
        self.open_button.setObjectName("batchOpenResult")
        self.open_button.setEnabled(False)
        self.open_button.setToolTip("Open the retargeted library in the window")
        self.open_button.clicked.connect(lambda: self._open_result())
        self.overwrite_box = None
        self.start_button.clicked.connect(lambda: self.start())
        self.cancel_button.clicked.connect(self.cancel)
        form = QFormLayout()
        form.addRow("Targets", self.targets)
        form.addRow("Output folder", out_row)
        form.addRow("Method", self.method)
        lay = QVBoxLayout(self)
        lay.addLayout(form)
        lay.addWidget(self.progress)
        lay.addWidget(self.status)
        lay.addWidget(self.buttons)
        self.resize(520, 420)

    def chosen_targets(self) -> list[str]:
        return [self.targets.item(i).text() for i in range(self.targets.count())
                if self.targets.item(i).checkState() == Qt.Checked]

    def start(self, existing: str = "ask") -> None:
        """Start the batch in a worker thread (no-op while one runs).

        ``existing``: what to do when a library it would write already exists --
        ``"ask"`` (a question box, :attr:`overwrite_box`; nothing starts until it is
        answered), ``"replace"`` or ``"new"`` (write into a new output folder,
        ``<folder>-2``, ``-3``, ...).
        """
        if self.state == "running":
            return
        names, out = self.chosen_targets(), self.out_edit.text().strip()
        if not names or not out:
            self.status.setText("Choose at least one target and an output folder.")
            return
        try:
            targets = [get_character(n) for n in names]
        except Exception as e:  # a broken character file: say which
            self.status.setText(one_line(e))
            return
        clash = self._existing(out, targets)
        if clash and existing == "ask":
            self._ask_existing(clash)
            return
        if clash and existing == "new":
            out = self._free_folder(out, targets)
            self.out_edit.setText(out)
        self._run(targets, out)

    def _existing(self, out, targets) -> list[Path]:
        return [f for f in (output_folder(out, self.library, t) for t in targets) if f.exists()]

    def _free_folder(self, out, targets) -> str:
        """The first ``<out>-k`` (k = 2, 3, ...) where none of the libraries exists yet."""
        k = 2
        while self._existing(f"{out}-{k}", targets):
            k += 1
        return f"{out}-{k}"

    def _ask_existing(self, clash) -> None:
        box = QMessageBox(QMessageBox.Question, "Library exists",
                          f"{len(clash)} of the libraries already exist ({', '.join(p.name for p in clash)} "
                          f"in {clash[0].parent}). Replace them or write a new version into a new folder?",
                          QMessageBox.NoButton, self)
        box.setObjectName("batchExistsBox")
        replace = box.addButton("Replace", QMessageBox.DestructiveRole)
        new = box.addButton("New version", QMessageBox.AcceptRole)
        box.addButton(QMessageBox.Cancel)
        box.setDefaultButton(new)

        def answered(button):
            self.overwrite_box = None
            if button is replace:
                self.start("replace")
            elif button is new:
                self.start("new")
            else:
                self.status.setText("Not started: the existing libraries are kept.")
        box.buttonClicked.connect(answered)
        self.overwrite_box = box
        box.open()

    def _run(self, targets, out) -> None:
        self._stop = False
        self.written = []
        self.state = "running"
        self.start_button.setEnabled(False)
        self.open_button.setEnabled(False)
        self.cancel_button.setText("Cancel")
        self.worker = create_worker(children_in_background(batch_steps), self.library, self.source, targets, out,
                                    method=self.method.currentData(), should_stop=lambda: self._stop,
                                    _ignore_errors=True, _start_thread=False)
        self.worker.yielded.connect(self._on_progress)
        self.worker.returned.connect(self._on_returned)
        self.worker.errored.connect(self._on_error)
        self.worker.finished.connect(self._on_finished)
        self.worker.start()

    def _open_result(self, folder=None) -> None:
        """Emit ``openResult`` for a written library (the first, unless one is chosen)."""
        if self.written:
            self.openResult.emit(Path(folder or self.written[0]))

    def _fill_open_menu(self) -> None:
        menu = QMenu(self.open_button)
        for p in self.written:
            menu.addAction(Path(p).name).triggered.connect(lambda _=False, p=p: self._open_result(p))
        self.open_button.setMenu(menu if len(self.written) > 1 else None)

    def cancel(self) -> None:
        """Cancel a running batch (nothing half-written remains); else close.

        The batch polls ``should_stop`` and ends itself in its thread, its processes
        shut down and its staging folder removed; aborting the worker instead would
        leave the generator suspended for the garbage collector to end, on any thread."""
        if self.state != "running":
            self.reject()
            return
        self._stop = True
        self.status.setText("Cancelling...")

    def _browse(self):
        d = QFileDialog.getExistingDirectory(self, "Output folder", self.out_edit.text())
        if d:
            self.out_edit.setText(d)

    def _on_progress(self, item):
        done, total, msg, self.written = item
        advance(self.progress, 1000 * done / total if total else 1000)
        self.status.setText(msg)

    def _on_returned(self, written):
        self.written = list(written or [])
        if self._stop:
            self.state = "cancelled"
            self.status.setText(f"Cancelled; {len(self.written)} complete libraries written.")
        else:
            self.state = "done"
            self.progress.setValue(1000)
            self.status.setText("Done: " + ", ".join(str(p) for p in self.written))

    def _on_error(self, exc):
        self.state = "failed"
        if isinstance(exc, ImportError):
            self.status.setText("The retargeting engine is not available yet; choose the direct method.")
        else:
            self.status.setText("Batch failed: " + one_line(exc))

    def _on_finished(self):
        self.start_button.setEnabled(True)
        self.open_button.setEnabled(bool(self.written))
        self._fill_open_menu()
        self.cancel_button.setText("Close")
        self.worker = None
        self.batchFinished.emit(self.state)

    def done(self, r):
        """Closing the dialog cancels a running batch first."""
        if self.state == "running" and self.worker is not None:
            self._stop = True
            try:
                self.worker.await_workers(5000)
            except RuntimeError:  # still inside one clip; it stops at its next step
                pass
        super().done(r)
