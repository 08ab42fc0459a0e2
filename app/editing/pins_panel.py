"""The contact-pins panel and the pin bars drawn over the timeline.

A pin "right index fingertip on chin, frames 12-30" (frame numbers from 1, as on the
timeline: the table shows and takes them so) is made from the current
frame's key pair (*Pin current pair*, over the selected curve range or a few
frames around the current one) or from two points picked in the lists; the
table edits a pin's frames and weight (each change one EditPin command).
"""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtGui import QColor, QPainter
from PySide6.QtWidgets import (QComboBox, QHBoxLayout, QPushButton, QStyle, QStyleOptionSlider,
                               QTableWidget, QTableWidgetItem, QVBoxLayout, QWidget)

from core.editing.names import point_name
from core.model.character import POINT_NAMES, point_label
from core.model.clip import ContactPin
from core.editing import AddPin, EditError, EditPin, RemovePin
from core.editing.pins import pin_from_frame
from core.model.frames import index, number

COLUMNS = ("name", "point a", "point b", "start", "end", "weight")
AROUND = 5     # frames either side of the current one for a pin without a selected range


class PinsPanel(QWidget):
    """Lists the document's pins; adds, edits and removes them through ``controller``."""

    def __init__(self, controller, parent=None):
        super().__init__(parent)
        self.c = controller
        self.table = QTableWidget(0, len(COLUMNS), self, objectName="pinsTable")
        self.table.setHorizontalHeaderLabels(COLUMNS)
        self.table.itemChanged.connect(self._edited)
        self.a = QComboBox(self, objectName="pinA")
        self.b = QComboBox(self, objectName="pinB")
        self._fill_points(POINT_NAMES)
        self.b.setCurrentIndex(POINT_NAMES.index("menton_pt"))
        self.a.setCurrentIndex(POINT_NAMES.index("r_carpal_distal_phalanx_2_tip"))
        buttons = QHBoxLayout()
        for text, fn in (("Pin current pair", self.pin_current_pair), ("Pin these points", self.pin_points),
                         ("Remove", self.remove_selected)):
            b = QPushButton(text, self)
            b.clicked.connect(lambda _=False, f=fn: f())
            buttons.addWidget(b)
        picks = QHBoxLayout()
        picks.addWidget(self.a)
        picks.addWidget(self.b)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        lay.addLayout(picks)
        lay.addLayout(buttons)
        lay.addWidget(self.table, 1)
        controller.documentChanged.connect(self.refresh)
        controller.edited.connect(lambda _c: self.refresh())
        self._filling = False

    def frames(self) -> tuple:
        """The frames a new pin covers: the curve editor's selected range when it has
        one, else a few frames around the current frame."""
        n, f = self.c.doc.clip.n_frames, int(self.c.w.timeline.frame)
        a, b = self.c.curves.selected_range()
        if b > a:
            return a, b
        return max(0, f - AROUND), min(n - 1, f + AROUND)

    def _push(self, make) -> bool:
        if self.c.doc is None:
            return False
        try:
            self.c.push(make())
        except EditError as e:
            self.c.w.statusBar().showMessage(str(e), 6000)
            return False
        return True

    def pin_current_pair(self) -> bool:
        r = self.c.session.result
        if r is None:
            self.c.w.statusBar().showMessage("Wait for the retargeting: it finds the key pairs", 6000)
            return False
        s, e = self.frames()
        f = min(int(self.c.w.timeline.frame), r.clip.n_frames - 1)
        return self._push(lambda: AddPin(self.c.doc, pin_from_frame(r.frame_info(f), s, e)))

    def pin_points(self) -> bool:
        s, e = self.frames()
        a, b = self.a.currentData(), self.b.currentData()
        return self._push(lambda: AddPin(self.c.doc, ContactPin(
            a, b, s, e, 1.0, f"{point_label(a)} on {point_label(b)}")))

    def remove_selected(self) -> bool:
        row = self.table.currentRow()
        return row >= 0 and self._push(lambda: RemovePin(self.c.doc, row))

    def _fill_points(self, names) -> None:
        """The point lists: the 55 sensitive points, then the character's user points."""
        for box in (self.a, self.b):
            keep = box.currentData()
            box.blockSignals(True)
            box.clear()
            for n in names:
                box.addItem(point_label(n) if n in POINT_NAMES else f"user point {n}", n)
            if keep in names:
                box.setCurrentIndex(list(names).index(keep))
            box.blockSignals(False)

    def refresh(self) -> None:
        d = self.c.doc
        names = POINT_NAMES + tuple(p.name for p in (d.extra_points if d is not None else []))
        if self.a.count() != len(names) or any(self.a.itemData(k) != n for k, n in enumerate(names)):
            self._fill_points(names)
        pins = d.clip.pins if d is not None else []
        self._filling = True
        self.table.setRowCount(len(pins))
        for r, p in enumerate(pins):
            for col, v in enumerate((p.name, p.a, p.b, number(p.start), number(p.end), p.weight)):
                it = QTableWidgetItem(point_name(v) if col in (1, 2) else str(v))
                if col in (1, 2):
                    it.setFlags(it.flags() & ~Qt.ItemIsEditable)
                    it.setToolTip(v)
                self.table.setItem(r, col, it)
        self._filling = False
        self.c.pin_bars.update()

    def _edited(self, item) -> None:
        if self._filling or self.c.doc is None:
            return
        r = item.row()
        old = self.c.doc.clip.pins[r]
        cell = lambda k: self.table.item(r, k).text()   # noqa: E731
        try:
            new = ContactPin(old.a, old.b, index(cell(3)), index(cell(4)), float(cell(5)), cell(0))
        except ValueError:
            self.c.w.statusBar().showMessage("start and end are frames, weight a number", 6000)
            self.refresh()
            return
        if not self._push(lambda: EditPin(self.c.doc, r, new)):
            self.refresh()


class PinBars(QWidget):
    """Bars under the timeline's slider, one per pin over its frames (mouse passes through)."""

    def __init__(self, controller, slider):
        super().__init__(slider)
        self.c, self.slider = controller, slider
        self.setAttribute(Qt.WA_TransparentForMouseEvents)
        self.setObjectName("pinBars")
        slider.installEventFilter(self)
        self.setGeometry(slider.rect())

    def eventFilter(self, obj, ev):
        if ev.type() == ev.Type.Resize:
            self.setGeometry(self.slider.rect())
        return False

    def spans(self) -> list:
        """(x0, x1) pixel spans of the pins along the slider."""
        d = self.c.doc
        if d is None or not d.clip.pins:
            return []
        opt = QStyleOptionSlider()
        self.slider.initStyleOption(opt)
        groove = self.slider.style().subControlRect(QStyle.CC_Slider, opt, QStyle.SC_SliderGroove, self.slider)
        n = max(d.clip.n_frames - 1, 1)
        x = lambda f: groove.left() + groove.width() * f / n    # noqa: E731
        return [(int(x(p.start)), max(int(x(p.end)), int(x(p.start)) + 2)) for p in d.clip.pins]

    def paintEvent(self, _ev):
        spans = self.spans()
        if not spans:
            return
        p = QPainter(self)
        p.setPen(Qt.NoPen)
        p.setBrush(QColor(230, 120, 20, 200))
        h = self.height()
        for k, (x0, x1) in enumerate(spans):
            p.drawRect(x0, h - 4 - 3 * (k % 2), x1 - x0, 3)
        p.end()
