"""Batch dialog: retarget a whole library to chosen targets, with progress and cancel."""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (QComboBox, QDialog, QDialogButtonBox, QFileDialog, QFormLayout,
                               QHBoxLayout, QLabel, QLineEdit, QListWidget, QListWidgetItem,
                               QProgressBar, QPushButton, QVBoxLayout, QWidget)
from superqt.utils import create_worker

from core.characters import bundled_names, get_character

from .batch_job import batch_steps, engine_available
from .error_dialog import one_line


class BatchDialog(QDialog):
    """Runs :func:`app.batch_job.batch_steps` in a worker thread.

    ``state`` is ``"idle"``, ``"running"``, ``"done"``, ``"cancelled"`` or
    ``"failed"``; ``written`` lists the library folders saved.
    """

    batchFinished = Signal(str)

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
        self.start_button.clicked.connect(self.start)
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

    def start(self) -> None:
        """Start the batch in a worker thread (no-op while one runs)."""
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
        self._stop = False
        self.written = []
        self.state = "running"
        self.start_button.setEnabled(False)
        self.cancel_button.setText("Cancel")
        self.worker = create_worker(batch_steps, self.library, self.source, targets, out,
                                    method=self.method.currentData(), should_stop=lambda: self._stop,
                                    _ignore_errors=True, _start_thread=False)
        self.worker.yielded.connect(self._on_progress)
        self.worker.returned.connect(self._on_returned)
        self.worker.errored.connect(self._on_error)
        self.worker.aborted.connect(self._on_aborted)
        self.worker.finished.connect(self._on_finished)
        self.worker.start()

    def cancel(self) -> None:
        """Cancel a running batch (nothing half-written remains); else close."""
        if self.state != "running":
            self.reject()
            return
        self._stop = True
        self.worker.quit()
        self.status.setText("Cancelling...")

    def _browse(self):
        d = QFileDialog.getExistingDirectory(self, "Output folder", self.out_edit.text())
        if d:
            self.out_edit.setText(d)

    def _on_progress(self, item):
        done, total, msg, self.written = item
        self.progress.setValue(int(1000 * done / total) if total else 1000)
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

    def _on_aborted(self):
        self.state = "cancelled"
        self.status.setText(f"Cancelled; {len(self.written)} complete libraries written.")

    def _on_error(self, exc):
        self.state = "failed"
        if isinstance(exc, ImportError):
            self.status.setText("The retargeting engine is not available yet; choose the direct method.")
        else:
            self.status.setText("Batch failed: " + one_line(exc))

    def _on_finished(self):
        self.start_button.setEnabled(True)
        self.cancel_button.setText("Close")
        self.worker = None
        self.batchFinished.emit(self.state)

    def done(self, r):
        """Closing the dialog cancels a running batch first."""
        if self.state == "running" and self.worker is not None:
            self._stop = True
            self.worker.quit()
            try:
                self.worker.await_workers(5000)
            except RuntimeError:  # still inside one clip; it stops at its next step
                pass
        super().done(r)
