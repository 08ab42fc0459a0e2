"""The curve editor dock: DOF curves over time, keys dragged and edited, ranges copied,
pasted, mirrored, retimed and interpolated -- each interaction one core command.

Left, the DOF tree grouped by body / side / joint (tick a DOF to plot it; the
selected one is the *current* curve, drawn with its keys and its joint-limit
band).  Right, a pyqtgraph plot in degrees over frame numbers (from 1, as the
timeline) with the timeline's frame as a vertical line: a click seeks there
(the line can be dragged too, except where a key lies under it: the key takes the
mouse); dragging a key of the current curve moves it (all keys of the selected
range move together) as one undo step; dragging elsewhere selects a frame range
for the buttons (shaded; none until one is dragged, the buttons then act on the
current frame); the middle button pans, the right one zooms.
"""

from __future__ import annotations

import itertools

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QKeySequence, QShortcut
from PySide6.QtWidgets import (QComboBox, QDoubleSpinBox, QHBoxLayout, QLabel, QPushButton,
                               QSplitter, QTreeWidget, QTreeWidgetItem, QVBoxLayout, QWidget)

from core.editing import (DeleteKeys, EditError, Interpolate, Mirror, Paste, ScaleTiming, SetKeys,
                          copy_range)
from core.model.frames import index, number, span_text
from core.model.skeleton import DIGITS, DOFS, JOINT_DOFS

PICK_PX = 12          # how close (pixels) a press must be to a key to grab it
COLOURS = [(31, 119, 180), (214, 39, 40), (44, 160, 44), (148, 103, 189), (255, 127, 14),
           (23, 190, 207), (140, 86, 75), (227, 119, 194)]


def dof_groups():
    """[(group label, [(joint label, [dof index, ...]), ...])] for the tree."""
    body = [(j, JOINT_DOFS[j]) for j in ("vl1", "skullbase")]
    out = [("Body", body)]
    for side, label in (("l", "Left"), ("r", "Right")):
        arm = [(f"{side}_{j}", JOINT_DOFS[f"{side}_{j}"]) for j in ("shoulder", "elbow", "wrist")]
        hand = [(f"{side}_{d}{k}", JOINT_DOFS[f"{side}_{d}{k}"]) for d in DIGITS for k in (1, 2, 3)]
        out += [(f"{label} arm", arm), (f"{label} hand", hand)]
    return out


def angle_plot(parent, object_name: str, view_box=None):
    """A white plot of joint angles (degrees) over frames, with a grid, a legend and a
    hidden-until-set band for the joint limits behind the curves; ``(plot, band)``."""
    plot = pg.PlotWidget(parent, viewBox=view_box, background="w", objectName=object_name)
    plot.setLabel("bottom", "frame")
    plot.setLabel("left", "angle", units="deg")
    plot.showGrid(x=True, y=True, alpha=0.2)
    plot.addLegend(offset=(5, 5))
    band = pg.LinearRegionItem(orientation="horizontal", movable=False,
                               brush=pg.mkBrush(60, 160, 90, 28), pen=pg.mkPen(60, 140, 80, 120))
    band.setZValue(-20)
    plot.addItem(band)
    return plot, band


class _KeyViewBox(pg.ViewBox):
    """A ViewBox that lets the editor grab keys (drag) and seek (click) before panning."""

    def __init__(self, editor):
        super().__init__()
        self.editor = editor

    def mouseClickEvent(self, ev):
        if ev.button() == Qt.LeftButton:
            ev.accept()
            self.editor.seek(self.mapSceneToView(ev.scenePos()).x())
            return
        super().mouseClickEvent(ev)

    def mouseDragEvent(self, ev, axis=None):
        if ev.button() == Qt.LeftButton and axis is None and (self.editor.drag(ev, self)
                                                              or self.editor.drag_range(ev, self)):
            return
        super().mouseDragEvent(ev, axis)


class _FrameLine(pg.InfiniteLine):
    """The current-frame line: dragged to scrub, except where a key of the current curve
    lies under the mouse (the key is dragged then, not the line)."""

    def __init__(self, editor):
        super().__init__(number(0), angle=90, movable=True, pen=pg.mkPen(200, 40, 40, width=2))
        self.editor = editor

    def _on_key(self, scene_pos) -> bool:
        return self.editor.key_near(scene_pos, self.editor.vb) is not None

    def hoverEvent(self, ev):
        if not ev.isExit() and self._on_key(ev.scenePos()):
            self.setMouseHover(False)        # no drag claimed: the view box gets it
            return
        super().hoverEvent(ev)

    def mouseDragEvent(self, ev):
        if ev.isStart() and self._on_key(ev.buttonDownScenePos()):
            ev.ignore()
            return
        super().mouseDragEvent(ev)


class CurveEditor(QWidget):
    """Curves of the open document; edits go to ``controller`` (an EditingController)."""

    seekRequested = Signal(int)

    def __init__(self, controller, parent=None):
        super().__init__(parent)
        self.c = controller
        self.plotted: dict[int, pg.PlotDataItem] = {}
        self.current: int | None = None
        self.clipboard = None
        self._drag = None
        self._range_from = None          # the frame index a range drag started at
        self._has_range = False          # a range is selected (the region shown)
        self._drags = itertools.count()
        self._build()
        controller.documentChanged.connect(self.clear_range)
        controller.documentChanged.connect(self.refresh)
        controller.edited.connect(lambda _cmd: self.refresh())

    # ---- layout ------------------------------------------------------------------
    def _build(self):
        self.tree = QTreeWidget(self, objectName="dofTree")
        self.tree.setHeaderLabels(["DOF"])
        for group, joints in dof_groups():
            g = QTreeWidgetItem(self.tree, [group])
            for joint, cols in joints:
                j = QTreeWidgetItem(g, [joint])
                for i in cols:
                    it = QTreeWidgetItem(j, [DOFS[i].name.split("_", 1 if joint in ("vl1", "skullbase") else 2)[-1]])
                    it.setData(0, Qt.UserRole, i)
                    it.setCheckState(0, Qt.Unchecked)
                    it.setToolTip(0, DOFS[i].name)
        self.tree.itemChanged.connect(self._on_check)
        self.tree.currentItemChanged.connect(lambda it, _old: self._on_current(it))
        self.vb = _KeyViewBox(self)
        self.plot, self.band = angle_plot(self, "curvePlot", view_box=self.vb)
        self.band.hide()
        self.region = pg.LinearRegionItem(values=(number(0), number(0)), brush=pg.mkBrush(80, 120, 220, 40))
        self.region.setZValue(-10)
        self.region.hide()               # no range until one is selected
        self.plot.addItem(self.region)
        self.frame_line = _FrameLine(self)
        self.frame_line.sigDragged.connect(lambda ln: self.seek(ln.value()))
        self.plot.addItem(self.frame_line)
        split = QSplitter(self)
        split.addWidget(self.tree)
        split.addWidget(self._right())
        self.tree.setMinimumWidth(120)
        split.setSizes([220, 800])
        lay = QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        lay.addWidget(split)
        for key, fn in ((QKeySequence.Copy, self.copy), (QKeySequence.Paste, self.paste),
                        (QKeySequence.Delete, self.delete_keys), ("Ctrl+M", self.mirror)):
            sc = QShortcut(QKeySequence(key), self, context=Qt.WidgetWithChildrenShortcut)
            sc.activated.connect(fn)

    def _right(self):
        w = QWidget(self)
        self.range_label = QLabel("no range", w)
        self.method = QComboBox(w, objectName="interpMethod")
        self.method.addItems(["linear", "cubic"])
        self.factor = QDoubleSpinBox(w, objectName="timingFactor", minimum=0.1, maximum=10.0,
                                     value=1.5, singleStep=0.1, decimals=2)
        self.value = QDoubleSpinBox(w, objectName="keyValue", minimum=-360.0, maximum=360.0,
                                    decimals=2, suffix=" deg")
        buttons = [("Set key", self.set_key_value), ("Delete keys", self.delete_keys),
                   ("Interpolate", self.interpolate), ("Copy", self.copy), ("Paste", self.paste),
                   ("Mirror L/R", self.mirror), ("Scale timing", self.scale_timing)]
        self.buttons = {}
        for text, fn in buttons:
            b = QPushButton(text, w)
            b.clicked.connect(lambda _=False, f=fn: f())
            self.buttons[text] = b
        b = self.buttons
        rows = [(self.value, b["Set key"], self.range_label, b["Delete keys"], self.method, b["Interpolate"]),
                (b["Copy"], b["Paste"], b["Mirror L/R"], self.factor, b["Scale timing"])]
        bars = []
        for row in rows:        # two short rows: the dock must not widen the window
            bar = QHBoxLayout()
            for x in row:
                bar.addWidget(x)
            bar.addStretch(1)
            bars.append(bar)
        lay = QVBoxLayout(w)
        lay.setContentsMargins(0, 0, 0, 0)
        for bar in bars:
            lay.addLayout(bar)
        lay.addWidget(self.plot, 1)
        self.region.sigRegionChanged.connect(self._update_range_label)
        return w

    # ---- state -------------------------------------------------------------------
    @property
    def doc(self):
        return self.c.doc

    def frame(self) -> int:
        return int(self.c.w.timeline.frame)

    def has_range(self) -> bool:
        """Whether a frame range is selected."""
        return self._has_range

    def selected_range(self) -> tuple:
        """The selected frames (start, end) as indices from 0, inclusive, inside the clip
        (the current frame alone when no range is selected)."""
        n = self.doc.clip.n_frames
        if not self._has_range:
            f = min(max(self.frame(), 0), n - 1)
            return f, f
        a, b = (index(round(v)) for v in self.region.getRegion())
        a, b = min(a, b), max(a, b)
        return max(0, min(a, n - 1)), max(0, min(b, n - 1))

    def set_range(self, a: int, b: int) -> None:
        """Select frames ``a..b`` (indices from 0; shown as frame numbers from 1)."""
        self.region.setRegion((number(a), number(b)))
        self._has_range = True
        self.region.show()
        self._update_range_label()

    def clear_range(self) -> None:
        """No range selected (a new document)."""
        self._has_range = False
        self.region.hide()
        self._update_range_label()

    def _update_range_label(self):
        if self.doc is None or not self._has_range:
            self.range_label.setText("no range")
        else:
            a, b = self.selected_range()
            self.range_label.setText(f"frames {span_text(a, b)}")

    def show_dof(self, i: int, current: bool = True) -> None:
        """Plot DOF ``i`` (tick it in the tree); ``current``: make it the edited curve."""
        it = self._item(i)
        it.setCheckState(0, Qt.Checked)
        if current:
            self.tree.setCurrentItem(it)

    def _item(self, i):
        for it in self._leaves():
            if it.data(0, Qt.UserRole) == i:
                return it
        raise KeyError(i)

    def _leaves(self):
        stack = [self.tree.topLevelItem(k) for k in range(self.tree.topLevelItemCount())]
        while stack:
            it = stack.pop()
            if it.childCount() == 0:
                yield it
            stack += [it.child(k) for k in range(it.childCount())]

    def _on_check(self, item, _col):
        i = item.data(0, Qt.UserRole)
        if i is None:
            return
        if item.checkState(0) == Qt.Checked and i not in self.plotted:
            colour = COLOURS[len(self.plotted) % len(COLOURS)]
            self.plotted[i] = self.plot.plot([], [], pen=pg.mkPen(colour, width=2), name=DOFS[i].name)
            if self.current is None:
                self.current = i
        elif item.checkState(0) != Qt.Checked and i in self.plotted:
            self.plot.removeItem(self.plotted.pop(i))
            if self.current == i:
                self.current = next(iter(self.plotted), None)
        self.refresh()

    def _on_current(self, item):
        i = item.data(0, Qt.UserRole) if item is not None else None
        if i is not None:
            if item.checkState(0) != Qt.Checked:
                item.setCheckState(0, Qt.Checked)
            self.current = i
            self.refresh()

    def refresh(self) -> None:
        """Redraw the curves, keys, limit band and frame line from the document."""
        d = self.doc
        if d is None:
            return
        x = np.arange(d.clip.n_frames) + number(0)          # frame numbers from 1
        for i, item in self.plotted.items():
            y = np.degrees(d.clip.dof[:, i])
            cur = i == self.current
            item.setData(x, y, symbol="o" if cur else None, symbolSize=6,
                         symbolBrush=item.opts["pen"].color() if cur else None)
        if self.current is not None:
            lo, hi = np.degrees(d.limits[self.current])
            self.band.setRegion((lo, hi))
            self.band.show()
            self.value.setValue(float(np.degrees(d.clip.dof[min(self.frame(), d.clip.n_frames - 1),
                                                             self.current])))
        else:
            self.band.hide()
        self.frame_line.setValue(number(self.frame()))
        self.region.setBounds((number(0), number(max(d.clip.n_frames - 1, 0))))
        self._update_range_label()

    def set_frame(self, i: int) -> None:
        """The timeline shows frame index ``i`` (drawn at frame number ``i + 1``)."""
        self.frame_line.setValue(number(i))
        if self.doc is not None and self.current is not None:
            self.value.setValue(float(np.degrees(self.doc.clip.dof[min(i, self.doc.clip.n_frames - 1),
                                                                   self.current])))

    # ---- interactions (one core command each) ----------------------------------------
    def seek(self, x: float) -> None:
        """Seek to the frame drawn at ``x`` (a frame number from 1)."""
        if self.doc is not None:
            f = min(max(index(round(x)), 0), self.doc.clip.n_frames - 1)
            self.seekRequested.emit(f)

    def _push(self, make):
        if self.doc is None:
            return None
        try:
            return self.c.push(make())
        except EditError as e:
            self.c.w.statusBar().showMessage(str(e), 6000)
            return None

    def _cols(self):
        """The DOF a range command acts on: the plotted ones (the current first)."""
        return sorted(self.plotted) if self.plotted else None

    def key_near(self, scene_pos, vb):
        """The frame of the current curve's key within PICK_PX of ``scene_pos``, or None."""
        if self.doc is None or self.current is None:
            return None
        y = np.degrees(self.doc.clip.dof[:, self.current])
        pts = [vb.mapViewToScene(pg.Point(float(number(f)), float(v))) for f, v in enumerate(y)]
        d = [np.hypot(p.x() - scene_pos.x(), p.y() - scene_pos.y()) for p in pts]
        k = int(np.argmin(d))
        return k if d[k] <= PICK_PX else None

    def drag(self, ev, vb) -> bool:
        """Drag a key (and the other keys of the selected range with it) vertically."""
        if ev.isStart():
            k = self.key_near(ev.buttonDownScenePos(), vb)
            if k is None:
                return False
            a, b = self.selected_range()
            frames = np.arange(a, b + 1) if a <= k <= b and b > a else np.array([k])
            self._drag = (k, frames, self.doc.clip.dof[frames, self.current].copy(),
                          ("curve-drag", next(self._drags)))
        if self._drag is None:
            return False
        ev.accept()
        k, frames, start, mid = self._drag
        y0 = np.radians(vb.mapSceneToView(ev.buttonDownScenePos()).y())
        y1 = np.radians(vb.mapSceneToView(ev.scenePos()).y())
        self._push(lambda: SetKeys(self.doc, frames, [self.current], (start + (y1 - y0))[:, None],
                                   merge_id=mid))
        if ev.isFinish():
            self._drag = None
            self.doc.stack.end_merge()
        return True

    def drag_range(self, ev, vb) -> bool:
        """Select a frame range by dragging over the plot (not on a key): it starts at the
        frame pressed and follows the mouse."""
        if self.doc is None:
            return False
        n = self.doc.clip.n_frames
        at = lambda p: min(max(index(round(vb.mapSceneToView(p).x())), 0), n - 1)   # noqa: E731
        if ev.isStart():
            self._range_from = at(ev.buttonDownScenePos())
        if self._range_from is None:
            return False
        ev.accept()
        a, b = self._range_from, at(ev.scenePos())
        self.set_range(min(a, b), max(a, b))
        if ev.isFinish():
            self._range_from = None
        return True

    def set_key_value(self, value_deg: float | None = None) -> None:
        """Key the current DOF at the current frame to the typed value (degrees)."""
        if self.current is None:
            return
        v = self.value.value() if value_deg is None else value_deg
        self._push(lambda: SetKeys(self.doc, [self.frame()], [self.current], [np.radians(v)]))

    def delete_keys(self) -> None:
        """Delete the keys of the selected range (of the plotted DOF): re-interpolated."""
        a, b = self.selected_range()
        frames = np.arange(a, b + 1)
        self._push(lambda: DeleteKeys(self.doc, frames, self._cols(), self.method.currentText()))

    def interpolate(self) -> None:
        a, b = self.selected_range()
        self._push(lambda: Interpolate(self.doc, a, b, self._cols(), self.method.currentText()))

    def copy(self) -> None:
        if self.doc is not None:
            a, b = self.selected_range()
            self.clipboard = copy_range(self.doc, a, b, self._cols())
            self.c.w.statusBar().showMessage(f"Copied frames {span_text(a, b)}", 4000)

    def paste(self) -> None:
        if self.clipboard is not None:
            self._push(lambda: Paste(self.doc, self.frame(), self.clipboard))

    def mirror(self) -> None:
        a, b = self.selected_range()
        self._push(lambda: Mirror(self.doc, a, b))

    def scale_timing(self) -> None:
        a, b = self.selected_range()
        self._push(lambda: ScaleTiming(self.doc, a, b, self.factor.value()))
