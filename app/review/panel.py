"""The word-review panel: status, aspects at fault and a note for the open word on a character.

Changes are stored at once in the library's ``reviews.json`` (beside a user library;
in the user's data folder for the bundled or a read-only one)
(:class:`core.model.reviews.ReviewStore`, atomic save): choosing a status or
an aspect saves; the note saves with *Save note* (Ctrl+Return in the note) and
before another word or target is shown.  The reviewer id is kept in the
settings; a review saved while no id is entered first asks for it (a review is never
stored as by "unknown"; cancelling stores nothing).
"""

from __future__ import annotations

from dataclasses import replace

from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QKeySequence, QShortcut
from PySide6.QtWidgets import (QButtonGroup, QCheckBox, QComboBox, QFormLayout, QGridLayout, QInputDialog,
                               QLabel, QLineEdit, QPlainTextEdit, QPushButton, QRadioButton, QVBoxLayout,
                               QWidget)

from core.model.reviews import ASPECTS, STATUSES, WordReview, load_reviews

from .. import settings

STATUS_TEXT = {"unreviewed": "&Unreviewed", "approved": "&Approved", "needs-work": "Needs &work"}


class WordReviewPanel(QWidget):
    """Review of one word on one character; emits ``changed(WordReview)`` after each save."""

    changed = Signal(object)
    failed = Signal(object)

    def __init__(self, parent=None):
        super().__init__(parent)
        self.store, self.gloss, self.targets = None, "", []
        self._loading = False
        self.heading = QLabel("No word open", self, objectName="reviewHeading")
        self.heading.setWordWrap(True)
        self.on = QComboBox(self, objectName="reviewTarget")
        self.on.currentIndexChanged.connect(self._show)
        self.reviewer = QLineEdit(settings.value("review/reviewer", "", str), self, objectName="reviewer")
        self.reviewer.setPlaceholderText("your id, e.g. initials")
        self.reviewer.editingFinished.connect(lambda: settings.settings().setValue(
            "review/reviewer", self.reviewer.text().strip()))
        self.status_group = QButtonGroup(self)
        status_box = QGridLayout()
        for k, s in enumerate(STATUSES):
            b = QRadioButton(STATUS_TEXT[s], self, objectName=f"status_{s}")
            self.status_group.addButton(b, k)
            status_box.addWidget(b, k // 2, k % 2)     # two a row: the dock stays narrow (issue 24.2)
        self.status_group.idClicked.connect(lambda _k: self.save())
        self.aspects = {}
        aspect_box = QGridLayout()
        for k, a in enumerate(ASPECTS):
            c = QCheckBox(a, self, objectName=f"aspect_{a}")
            c.toggled.connect(lambda _on: self.save())
            self.aspects[a] = c
            aspect_box.addWidget(c, k // 3, k % 3)
        self.note = QPlainTextEdit(self, objectName="reviewNote")
        self.note.setPlaceholderText("What is wrong, or what to check")
        self.note.setMaximumHeight(90)
        QShortcut(QKeySequence("Ctrl+Return"), self.note, self.save, context=Qt.WidgetShortcut)
        self.save_button = QPushButton("&Save note", self)
        self.save_button.clicked.connect(self.save)
        self.stamp = QLabel(self, objectName="reviewStamp")
        self.stamp.setWordWrap(True)
        form = QFormLayout()
        form.addRow("Judged on", self.on)
        form.addRow("Reviewer", self.reviewer)
        lay = QVBoxLayout(self)
        lay.addWidget(self.heading)
        lay.addLayout(form)
        lay.addLayout(status_box)
        lay.addWidget(QLabel("Aspects at fault:", self))
        lay.addLayout(aspect_box)
        lay.addWidget(self.note)
        lay.addWidget(self.save_button)
        lay.addWidget(self.stamp)
        lay.addStretch(1)
        self._set_enabled(False)

    # ---- what is shown -------------------------------------------------------------------
    def set_library(self, library) -> None:
        """Use the reviews of ``library`` (None: nothing to review)."""
        self.save_pending()
        self.store = None
        if library is not None:
            try:
                self.store = load_reviews(library.folder)
            except Exception as e:  # noqa: BLE001 -- a bad reviews.json must not break the window
                self.failed.emit(e)
        self.set_word("", [])

    def set_word(self, gloss: str, targets) -> None:
        """Show the review of library word ``gloss``; ``targets`` are ``(name, label)`` pairs of the
        characters it can be judged on (the first is shown)."""
        self.save_pending()
        self.gloss, self.targets = gloss, list(targets)
        self._loading = True
        self.on.clear()
        for name, label in self.targets:
            self.on.addItem(label, name)
        self._loading = False
        self._show()

    def current(self) -> WordReview | None:
        """The review as it is on screen (None when no library word is open)."""
        if self.store is None or not self.gloss or self.on.currentData() is None:
            return None
        k = self.status_group.checkedId()
        return WordReview(self.gloss, self.on.currentData(), STATUSES[k] if k >= 0 else "unreviewed",
                          self.reviewer.text().strip(), note=self.note.toPlainText().strip(),
                          aspects=tuple(a for a, c in self.aspects.items() if c.isChecked()))

    def _show(self, *_):
        if self._loading:
            return
        r = self.current_stored()
        self._loading = True
        self._set_enabled(r is not None)
        if r is None:
            self.heading.setText("Open a word of the library to review it.")
            self.stamp.clear()
        else:
            self.heading.setText(f"<b>{r.gloss}</b> on {self.on.currentData()}")
            self.status_group.button(STATUSES.index(r.status)).setChecked(True)
            for a, c in self.aspects.items():
                c.setChecked(a in r.aspects)
            self.note.setPlainText(r.note)
            self.stamp.setText(self._stamp_text(r))
        self._loading = False

    def current_stored(self) -> WordReview | None:
        if self.store is None or not self.gloss or self.on.currentData() is None:
            return None
        return self.store.get(self.gloss, self.on.currentData())

    @staticmethod
    def _stamp_text(r) -> str:
        if r.status == "unreviewed" and not r.date:
            return "Not reviewed yet."
        text = f"{r.status} by {r.reviewer or 'unknown'} on {r.date[:16].replace('T', ' ')}"
        if r.carried_from:
            text += f" (carried from {r.carried_from})"
        return text

    # ---- saving ------------------------------------------------------------------------------
    def set_status(self, status: str) -> None:
        """Choose a status and save (the Review menu's shortcuts)."""
        if self.current() is None:
            return
        self.status_group.button(STATUSES.index(status)).setChecked(True)
        self.save()

    def save_pending(self) -> None:
        """Save the note if it was edited and not saved yet."""
        r, old = self.current(), self.current_stored()
        if r is not None and old is not None and r.note != old.note:
            self.save()

    def save(self) -> None:
        """Store what is on screen in ``reviews.json`` (atomically)."""
        if self._loading:
            return
        r = self.current()
        if r is None:
            return
        old = self.current_stored()
        if old is not None and replace(r, reviewer=old.reviewer) == replace(old, date="", carried_from=""):
            return   # nothing changed
        if not r.reviewer:
            if not self.ask_reviewer():
                self._show()          # back to what is stored: nothing saved without an id
                return
            r = replace(r, reviewer=self.reviewer.text().strip())
        try:
            r = self.store.set(r)
            self.store.save()
        except Exception as e:  # noqa: BLE001 -- e.g. a read-only library folder
            self.failed.emit(e)
            return
        self.stamp.setText(self._stamp_text(r))
        self.changed.emit(r)

    def ask_reviewer(self) -> bool:
        """Ask for the reviewer id (a review needs one); True once one is entered."""
        dlg = QInputDialog(self)
        dlg.setObjectName("reviewerIdDialog")
        dlg.setWindowTitle("Reviewer id")
        dlg.setLabelText("Your reviewer id (e.g. your initials), stored with every review:")
        dlg.setTextValue(self.reviewer.text().strip())
        if not dlg.exec() or not dlg.textValue().strip():
            return False
        self.reviewer.setText(dlg.textValue().strip())
        settings.settings().setValue("review/reviewer", self.reviewer.text())
        return True

    def _set_enabled(self, on: bool) -> None:
        for w in [self.on, self.note, self.save_button, *self.aspects.values(), *self.status_group.buttons()]:
            w.setEnabled(on)
