"""The sensitive-point editor: the character's 55 points (and user points) in a table.

Columns: point, label, joint, offset x / y / z in millimetres in the joint's
frame.  Typing a joint name or an offset moves the point (one SetPoint command, or
SetExtraPoint for a user point); *Reset point* puts the selected point back where
it was when the word was opened; *Add point* / *Remove point* manage user points; *Save character...*
writes the character file with its moved and user points (atomic,
``signretarget-character`` version 2) to a file of the user's -- never into the
installed resources (the bundled characters).
"""

from __future__ import annotations

import numpy as np
from pathlib import Path

from PySide6.QtCore import Qt
from PySide6.QtWidgets import (QFileDialog, QHBoxLayout, QInputDialog, QPushButton, QTableWidget,
                               QTableWidgetItem, QVBoxLayout, QWidget)

from core.model.character import POINT_INDEX, POINT_NAMES, point_label
from core.editing import AddExtraPoint, EditError, RemoveExtraPoint, SetExtraPoint, SetPoint
from core.model.skeleton import JOINT_NAMES

COLUMNS = ("point", "label", "joint", "x mm", "y mm", "z mm")


class PointsEditor(QWidget):
    """Edits ``controller.doc.character``'s sensitive points and the user points."""

    def __init__(self, controller, parent=None):
        super().__init__(parent)
        self.c = controller
        self.original = None
        self.table = QTableWidget(0, len(COLUMNS), self, objectName="pointsTable")
        self.table.setHorizontalHeaderLabels(COLUMNS)
        self.table.itemChanged.connect(self._edited)
        bar = QHBoxLayout()
        for text, fn in (("Reset point", self.reset_selected), ("Add point...", self.add_point),
                         ("Remove point", self.remove_selected), ("Save character...", self.save_dialog)):
            b = QPushButton(text, self)
            b.clicked.connect(lambda _=False, f=fn: f())
            bar.addWidget(b)
        bar.addStretch(1)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        lay.addLayout(bar)
        lay.addWidget(self.table, 1)
        self._filling = False
        controller.documentChanged.connect(self._new_document)
        controller.edited.connect(lambda _c: self.refresh())

    def _new_document(self):
        d = self.c.doc
        self.original = None if d is None else (d.character.point_joint.copy(), d.character.point_offset.copy())
        self.refresh()

    def rows(self) -> list:
        """(name, label, joint, offset (3,) m, is_user_point) per table row."""
        d = self.c.doc
        if d is None:
            return []
        ch = d.character
        out = [(n, point_label(n), JOINT_NAMES[int(ch.point_joint[i])], ch.point_offset[i], False)
               for i, n in enumerate(POINT_NAMES)]
        out += [(p.name, "user point", p.joint, np.asarray(p.offset), True) for p in d.extra_points]
        return out

    def refresh(self) -> None:
        rows = self.rows()
        self._filling = True
        self.table.setRowCount(len(rows))
        for r, (name, label, joint, off, user) in enumerate(rows):
            vals = (name, label, joint) + tuple(f"{1000.0 * v:.1f}" for v in off)
            for col, v in enumerate(vals):
                it = QTableWidgetItem(v)
                if col < 2:
                    it.setFlags(it.flags() & ~Qt.ItemIsEditable)
                self.table.setItem(r, col, it)
        self._filling = False

    def _push(self, make) -> bool:
        try:
            self.c.push(make())
        except (EditError, ValueError) as e:
            self.c.w.statusBar().showMessage(str(e), 6000)
            self.refresh()
            return False
        return True

    def set_point(self, name, joint, offset_mm) -> bool:
        """Move sensitive or user point ``name`` to ``joint`` at ``offset_mm`` (joint frame, mm)."""
        cmd = SetPoint if name in POINT_INDEX else SetExtraPoint
        return self._push(lambda: cmd(self.c.doc, name, joint, np.asarray(offset_mm, float) / 1000.0))

    def _edited(self, item) -> None:
        if self._filling or self.c.doc is None:
            return
        r = item.row()
        name = self.table.item(r, 0).text()
        try:
            off = [float(self.table.item(r, k).text()) for k in (3, 4, 5)]
        except ValueError:
            self.c.w.statusBar().showMessage("offsets are numbers of millimetres", 6000)
            self.refresh()
            return
        self.set_point(name, self.table.item(r, 2).text().strip(), off)

    def reset_selected(self) -> bool:
        r = self.table.currentRow()
        if r < 0 or r >= len(POINT_NAMES) or self.original is None:
            return False
        j, o = self.original
        return self._push(lambda: SetPoint(self.c.doc, POINT_NAMES[r], JOINT_NAMES[int(j[r])], o[r]))

    def add_point(self, name=None, joint="skullbase", offset_mm=(0.0, 0.0, 0.0)) -> bool:
        if name is None:
            name, ok = QInputDialog.getText(self, "Add point", "Name of the new point (on the head):")
            if not ok:
                return False
        return self._push(lambda: AddExtraPoint(self.c.doc, name, joint, np.asarray(offset_mm) / 1000.0))

    def remove_selected(self) -> bool:
        r = self.table.currentRow()
        if r < len(POINT_NAMES):
            self.c.w.statusBar().showMessage("Only user points can be removed", 6000)
            return False
        return self._push(lambda: RemoveExtraPoint(self.c.doc, self.table.item(r, 0).text()))

    def save_character(self, path) -> bool:
        """Write the edited character, its moved and its user points, to ``path``
        (atomic; ``.character.json`` added when missing).  A path inside the installed
        resources is refused."""
        from core.io.userdata import is_installed
        p = character_path(path)
        if is_installed(p.parent):
            self.c.w.error_message(f"{p.parent} holds the installed characters, which are never "
                                   "overwritten: save the character in a folder of yours.")
            return False
        try:
            self.c.doc.character.save(p)
        except Exception as e:
            self.c.w.error(e)
            return False
        self.c.w.statusBar().showMessage(f"Saved {p}", 5000)
        return True

    def save_dialog(self) -> bool:
        d = self.c.doc
        if d is None:
            return False
        path, _ = QFileDialog.getSaveFileName(self, "Save character", str(default_folder(d) / (
            d.character.name + CHARACTER_EXT)), "Characters (*.character.json)")
        return bool(path) and self.save_character(path)


CHARACTER_EXT = ".character.json"


def character_path(path) -> Path:
    """``path`` ending in ``.character.json`` (``.json`` becomes it, else it is added)."""
    p = Path(path)
    if p.name.lower().endswith(CHARACTER_EXT):
        return p
    return p.with_name((p.name[:-5] if p.name.lower().endswith(".json") else p.name) + CHARACTER_EXT)


def default_folder(doc) -> Path:
    """Where *Save character...* starts: the word's folder when the user may write there
    (not the bundled library), else the home folder."""
    from core.io.userdata import is_writable
    folder = Path(doc.path).parent if doc.path else Path.home()
    return folder if is_writable(folder) else Path.home()
