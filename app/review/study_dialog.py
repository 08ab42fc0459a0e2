"""The study setup dialog: words, targets, conditions, seed, reviewer and session file."""

from __future__ import annotations

from pathlib import Path

from PySide6.QtWidgets import (QCheckBox, QComboBox, QDialog, QDialogButtonBox, QFileDialog, QFormLayout,
                               QHBoxLayout, QLabel, QLineEdit, QPushButton, QSpinBox, QWidget)

from core.model.characters import bundled_names
from core.model.clip import CONTACT_CLASSES
from core.errors import SignRetargetError
from core.review.report import counted
from core.review.session import EXTENSION, Session
from core.review.study import CONDITIONS, make_study

from .. import settings

SELECTION_TEXT = (("all", "All words"), ("sample", "A seeded random sample"), ("class", "By contact class"))


def _checks(parent, names, checked):
    box, row = QWidget(parent), QHBoxLayout()
    row.setContentsMargins(0, 0, 0, 0)
    out = {}
    for n in names:
        c = QCheckBox(n, box, objectName=f"check_{n}")
        c.setChecked(n in checked)
        row.addWidget(c)
        out[n] = c
    row.addStretch(1)
    box.setLayout(row)
    return box, out


class StudyDialog(QDialog):
    """Makes a study on ``library`` and a reviewer's session file; ``session`` holds it after OK."""

    def __init__(self, library, library_path: str = "", parent=None):
        super().__init__(parent)
        self.setWindowTitle("New blind recognition study")
        self.library, self.library_path, self.session = library, library_path, None
        self.reviewer = QLineEdit(settings.value("review/reviewer", "", str), self, objectName="studyReviewer")
        self.reviewer.setPlaceholderText("your id, e.g. initials")
        self.selection = QComboBox(self, objectName="studySelection")
        for key, text in SELECTION_TEXT:
            self.selection.addItem(text, key)
        self.n = QSpinBox(self, objectName="studyWords", minimum=1, maximum=max(len(library), 1))
        self.n.setValue(min(10, len(library)))
        cls_box, self.classes = _checks(self, CONTACT_CLASSES, ("hand-head", "hand-hand"))
        others = [n for n in bundled_names() if n != library.character]
        tgt_box, self.targets = _checks(self, others, others[:2])
        cond_box, self.conditions = _checks(self, CONDITIONS, ("direct", "retargeted"))
        self.seed = QSpinBox(self, objectName="studySeed", minimum=0, maximum=2 ** 31 - 1)
        self.path = QLineEdit(self, objectName="studyPath")
        self.path.textEdited.connect(lambda _t: self.path.setProperty("auto", False))
        browse = QPushButton("Browse...", self)
        browse.clicked.connect(self._browse)
        path_row = QHBoxLayout()
        path_row.addWidget(self.path, 1)
        path_row.addWidget(browse)
        self.summary = QLabel(self, objectName="studySummary")
        form = QFormLayout(self)
        form.addRow("Reviewer", self.reviewer)
        form.addRow("Words", self.selection)
        form.addRow("Number of words", self.n)
        form.addRow("Contact classes", cls_box)
        form.addRow("Target characters", tgt_box)
        form.addRow("Conditions", cond_box)
        form.addRow("Seed", self.seed)
        form.addRow("Session file", path_row)
        form.addRow(self.summary)
        buttons = QDialogButtonBox(QDialogButtonBox.Ok | QDialogButtonBox.Cancel, parent=self)
        buttons.button(QDialogButtonBox.Ok).setText("Start")
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        form.addRow(buttons)
        for w in (self.selection, self.n, self.seed):
            (w.currentIndexChanged if isinstance(w, QComboBox) else w.valueChanged).connect(self._update)
        for c in [*self.classes.values(), *self.targets.values(), *self.conditions.values()]:
            c.toggled.connect(self._update)
        self.reviewer.textChanged.connect(self._update)
        self._update()

    def _browse(self):
        p, _ = QFileDialog.getSaveFileName(self, "Session file", self.path.text(),
                                           f"Review sessions (*{EXTENSION})")
        if p:
            self.path.setText(p if p.endswith(EXTENSION) else p + EXTENSION)

    def study(self):
        """The study as chosen (raises SignRetargetError when the choice is incomplete)."""
        pick = lambda d: [k for k, c in d.items() if c.isChecked()]  # noqa: E731
        return make_study(self.library, pick(self.targets), pick(self.conditions), self.selection.currentData(),
                          self.n.value(), pick(self.classes), self.seed.value(), library_path=self.library_path)

    def _update(self, *_):
        mode = self.selection.currentData()
        self.n.setEnabled(mode != "all")
        for c in self.classes.values():
            c.setEnabled(mode == "class")
        try:
            st = self.study()
        except SignRetargetError as e:
            self.summary.setText(f"<span style='color:#b71c1c'>{e}</span>")
            return
        who = self.reviewer.text().strip() or "reviewer"
        if not self.path.text() or self.path.property("auto"):
            folder = Path(settings.value("review/folder", str(Path.home()), str))
            self.path.setText(str(folder / f"study-{st.id}-{who}{EXTENSION}"))
            self.path.setProperty("auto", True)
        self.summary.setText(f"{counted(len(st.trials()), 'trial')}: {counted(len(st.words), 'word')} on "
                             f"{counted(len(st.targets), 'target')}; study {st.id}")

    def accept(self):
        try:
            st = self.study()
            self.session = Session.create(self.path.text().strip(), st, self.reviewer.text())
        except (SignRetargetError, OSError) as e:
            self.summary.setText(f"<span style='color:#b71c1c'>{e}</span>")
            return
        settings.settings().setValue("review/reviewer", self.session.reviewer)
        settings.settings().setValue("review/folder", str(self.session.path.parent))
        super().accept()
