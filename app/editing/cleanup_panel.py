"""The Cleanup panel: the filters of :mod:`core.editing.filters` with a before/after preview.

Left, the steps in the order they run -- trim, fill gaps, despike (Hampel),
low-pass (zero-phase Butterworth, Hz), Savitzky-Golay (window, order),
resample (fps) -- each ticked on with its parameters; the DOF whose curves are
previewed (it follows the curve editor's current DOF; *Largest change* jumps
to the DOF the recipe changes most) and *Apply*.  In the middle, a summary of
what changes (:class:`core.editing.cleanup.CleanupPreview`: gap frames filled,
samples despiked, samples clamped, the joints with the largest RMS change, the contact
distances before and after on the frames that have contacts).  *Keep the contacts* (on
by default) holds the source's contacts through the smoothing (:mod:`core.editing.contacts`).
Right, the preview (pyqtgraph): the selected DOF before (grey) and after (blue), in
degrees over the clip's frames, with the joint-limit band.

The preview is computed in a worker thread a moment after the last change of
a parameter (a newer request replaces a waiting one, a stale result is
dropped), so typing never waits on the filters.  *Apply* is one undoable
command (:class:`core.editing.ApplyFilter` with the recipe).
"""

from __future__ import annotations

import threading

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtWidgets import (QCheckBox, QComboBox, QDoubleSpinBox, QFormLayout, QFrame,
                               QHBoxLayout, QLabel, QPushButton, QScrollArea, QSpinBox, QSplitter,
                               QVBoxLayout, QWidget)

from core.editing import ApplyFilter, EditError
from core.editing.cleanup import preview, recipe_fn
from core.editing.filters import FilterError, Recipe
from core.model.frames import index, number
from core.model.skeleton import DOF_INDEX, DOF_NAMES

from .curve_editor import angle_plot

#: the preview starts this long after the last parameter change
PREVIEW_AFTER_MS = 120
BEFORE_PEN = pg.mkPen(120, 120, 120, width=3)
AFTER_PEN = pg.mkPen(31, 119, 180, width=2)


class CleanupPanel(QWidget):
    """Cleanup of ``controller.doc``'s clip (``controller`` an EditingController).

    Signals: ``previewReady(object)`` with the :class:`CleanupPreview` shown (or
    None when the recipe is refused), in the GUI thread.
    """

    previewReady = Signal(object)
    _computed = Signal(int, object, str)     # generation, preview or None, error (worker thread)

    def __init__(self, controller, parent=None):
        super().__init__(parent)
        self.c = controller
        self.result = None          # the CleanupPreview on show, for the current document state
        self._gen = 0
        self._shown = -1            # the generation of what is on show
        self._busy = False
        self._pending = None
        self._timer = QTimer(self, singleShot=True, interval=PREVIEW_AFTER_MS)
        self._timer.timeout.connect(self.request_preview)
        self._computed.connect(self._on_computed, Qt.QueuedConnection)
        self._build()
        controller.documentChanged.connect(self._new_document)
        controller.edited.connect(lambda _cmd: self._changed())
        curves = getattr(controller, "curves", None)
        if curves is not None:
            curves.tree.currentItemChanged.connect(lambda *_: self._follow_curves())

    # ---- layout ------------------------------------------------------------------
    def _build(self) -> None:
        form = QFormLayout()
        self.steps = {}
        self.trim_a = QSpinBox(self, objectName="trimStart", minimum=1, maximum=1)   # frame numbers
        self.trim_b = QSpinBox(self, objectName="trimEnd", minimum=1, maximum=1)     # from 1
        self.cutoff = QDoubleSpinBox(self, objectName="lowpassHz", minimum=0.1, maximum=14.9,
                                     value=6.0, singleStep=0.5, decimals=1, suffix=" Hz")
        self.sg_window = QSpinBox(self, objectName="savgolWindow", minimum=3, maximum=301, value=7,
                                  singleStep=2)
        self.sg_order = QSpinBox(self, objectName="savgolOrder", minimum=0, maximum=10, value=2)
        self.fps = QDoubleSpinBox(self, objectName="resampleFps", minimum=1.0, maximum=1000.0,
                                  value=60.0, decimals=1, suffix=" fps")
        rows = [("trim", "Trim frames", (self.trim_a, QLabel("to"), self.trim_b)),
                ("fill_gaps", "Fill gaps", ()), ("despike", "Despike (Hampel)", ()),
                ("lowpass", "Low-pass", (self.cutoff,)),
                ("savgol", "Savitzky-Golay", (QLabel("window"), self.sg_window, QLabel("order"), self.sg_order)),
                ("resample", "Resample", (self.fps,))]
        for key, text, widgets in rows:
            box = QCheckBox(text, self, objectName=f"step_{key}")
            box.toggled.connect(self._changed)
            self.steps[key] = box
            line = QHBoxLayout()
            for wdg in widgets:
                line.addWidget(wdg)
                if hasattr(wdg, "valueChanged"):
                    wdg.valueChanged.connect(self._param_changed(key))
            line.addStretch(1)
            form.addRow(box, line)
        self.keep = QCheckBox("Keep the contacts", self, objectName="keepContacts", checked=True)
        self.keep.setToolTip("On the frames where a hand touches the other hand or the head, the "
                             "joints between the two points keep their values through the "
                             "low-pass and Savitzky-Golay (ramping over 0.1 s)")
        self.keep.toggled.connect(self._changed)
        form.addRow(self.keep)
        self.dof = QComboBox(self, objectName="previewDof")
        self.dof.addItems(DOF_NAMES)
        self.dof.setCurrentIndex(DOF_INDEX["r_elbow_flexion"])
        self.dof.currentIndexChanged.connect(lambda _i: self._draw())
        self.largest = QPushButton("Largest change", self, objectName="largestChange")
        self.largest.clicked.connect(self.show_largest_change)
        line = QHBoxLayout()
        line.addWidget(self.dof, 1)
        line.addWidget(self.largest)
        form.addRow("Preview DOF", line)
        self.apply_b = QPushButton("Apply", self, objectName="applyCleanup")
        self.apply_b.clicked.connect(self.apply)
        self.summary = QLabel("", self, objectName="cleanupSummary", wordWrap=True)
        self.summary.setTextInteractionFlags(Qt.TextSelectableByMouse)
        self.summary.setAlignment(Qt.AlignLeft | Qt.AlignTop)
        left = QWidget(self)
        col = QVBoxLayout(left)
        col.setContentsMargins(0, 0, 0, 0)
        col.addLayout(form)
        col.addWidget(self.apply_b)
        col.addStretch(1)
        scroll = QScrollArea(self, widgetResizable=True, frameShape=QFrame.NoFrame)
        scroll.setWidget(self.summary)        # a short dock scrolls the summary, never cuts it
        split = QSplitter(self)               # steps | what changes | the curves
        for wdg in (left, scroll, self._plot()):
            split.addWidget(wdg)
        split.setSizes([330, 280, 700])
        split.setStretchFactor(2, 1)          # the plot takes the room a wider window gives
        lay = QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        lay.addWidget(split)
        self._enable()

    def _plot(self):
        self.plot, self.band = angle_plot(self, "cleanupPlot")
        self.plot.setMinimumSize(240, 110)     # never a sliver: the dock scrolls instead (issue 24.2)
        self.before_curve = self.plot.plot([], [], pen=BEFORE_PEN, name="before")
        self.after_curve = self.plot.plot([], [], pen=AFTER_PEN, name="after")
        return self.plot

    def _param_changed(self, key):
        """A parameter of step ``key`` changed: tick the step (typing a value means it)."""
        def changed(_v):
            if not self.steps[key].isChecked():
                self.steps[key].setChecked(True)      # emits toggled -> _changed
            else:
                self._changed()
        return changed

    # ---- state -------------------------------------------------------------------
    @property
    def doc(self):
        return self.c.doc

    def recipe(self) -> Recipe:
        """The recipe the ticked steps and their parameters make."""
        on = {k: b.isChecked() for k, b in self.steps.items()}
        return Recipe(trim=(index(self.trim_a.value()), index(self.trim_b.value())) if on["trim"] else None,
                      fill_gaps=on["fill_gaps"], despike=on["despike"],
                      lowpass_hz=self.cutoff.value() if on["lowpass"] else None,
                      savgol=(self.sg_window.value(), self.sg_order.value()) if on["savgol"] else None,
                      resample_fps=self.fps.value() if on["resample"] else None,
                      keep_contacts=self.keep.isChecked())

    def set_step(self, key: str, on: bool = True, **params) -> None:
        """Tick step ``key`` (trim, fill_gaps, despike, lowpass, savgol, resample) with its
        parameters: ``start``/``end`` (frame numbers from 1, as shown), ``hz``,
        ``window``/``order``, ``fps``."""
        widgets = {"start": self.trim_a, "end": self.trim_b, "hz": self.cutoff,
                   "window": self.sg_window, "order": self.sg_order, "fps": self.fps}
        for name, v in params.items():
            widgets[name].setValue(v)
        self.steps[key].setChecked(on)

    def preview_dof(self) -> int:
        return self.dof.currentIndex()

    def _new_document(self) -> None:
        self._fit_ranges()
        self._changed()

    def _fit_ranges(self) -> None:
        """Trim range and cut-off bounds to the clip (whole clip after a length change)."""
        d = self.doc
        if d is None or self.trim_b.maximum() == number(d.clip.n_frames - 1):
            return
        n = d.clip.n_frames
        for box, v in ((self.trim_a, number(0)), (self.trim_b, number(n - 1))):
            box.blockSignals(True)
            box.setMaximum(number(n - 1))
            box.setValue(v)
            box.blockSignals(False)
        self.cutoff.setMaximum(max(0.1, d.clip.fps / 2.0 - 0.1))

    def _follow_curves(self) -> None:
        cur = getattr(self.c.curves, "current", None)
        if cur is not None and cur != self.dof.currentIndex():
            self.dof.setCurrentIndex(cur)

    def _changed(self, *_):
        """The recipe or the document changed: the shown preview is stale."""
        self._fit_ranges()
        self.result = None
        self._gen += 1
        self._enable()
        self._timer.start()

    def _enable(self) -> None:
        ok = self.doc is not None and self.result is not None and self.result.changed
        self.apply_b.setEnabled(ok)
        self.largest.setEnabled(self.result is not None)

    # ---- preview (worker thread) ----------------------------------------------------
    def request_preview(self) -> None:
        """Compute the preview of the current recipe on the document (in a thread)."""
        d = self.doc
        if d is None:
            return
        job = (self._gen, d.clip.copy(), d.limits.copy(), self.recipe(), d.character.copy())
        if self._busy:
            self._pending = job
            return
        self._start(job)

    def _start(self, job) -> None:
        self._busy = True
        threading.Thread(target=self._work, args=job, daemon=True, name="cleanup-preview").start()

    def _work(self, gen, clip, limits, recipe, character) -> None:
        try:
            result, error = preview(clip, limits, recipe, character), ""
            result.changed   # noqa: B018 - compared here, not on the GUI thread (long clips)
        except (FilterError, EditError, ValueError) as e:
            result, error = None, str(e)
        except Exception as e:   # noqa: BLE001 -- a filter fault must not kill the panel
            result, error = None, f"cleanup failed: {e}"
        try:
            self._computed.emit(gen, result, error)
        except RuntimeError:     # the panel went with its window while this ran
            pass

    def _on_computed(self, gen, result, error) -> None:
        self._busy = False
        if self._pending is not None:
            job, self._pending = self._pending, None
            self._start(job)
        if gen != self._gen:
            return                    # a later change is on its way
        self._shown = gen
        self.result = result
        if result is None:
            self.summary.setText(f"<span style='color:#b00'>{error}</span>")
        elif not result.recipe.steps():
            self.summary.setText("Tick a step to see what it changes.")
        else:
            self.summary.setText("<br>".join(result.lines()))
        self._enable()
        self._draw()
        self.previewReady.emit(result)

    def wait_idle(self) -> bool:
        """True when what is on show (preview or refusal) is for the current recipe and
        document."""
        return self._shown == self._gen and not self._timer.isActive() and not self._busy

    # ---- drawing and actions ---------------------------------------------------------
    def _draw(self) -> None:
        d, r, i = self.doc, self.result, self.preview_dof()
        if d is None:
            return
        self.before_curve.setData(np.arange(d.clip.n_frames) + number(0), np.degrees(d.clip.dof[:, i]))
        if r is not None:
            self.after_curve.setData(np.asarray(r.after_x) + number(0), np.degrees(r.after.dof[:, i]))
        else:
            self.after_curve.setData([], [])
        lo, hi = np.degrees(d.limits[i])
        self.band.setRegion((lo, hi))
        self.plot.setLabel("left", DOF_NAMES[i], units="deg")

    def curves(self, i: int | None = None) -> tuple:
        """(before (x, y), after (x, y)) as drawn for DOF ``i`` (default: the previewed one),
        degrees over frames."""
        if i is not None and i != self.preview_dof():
            self.dof.setCurrentIndex(i)
        return tuple(tuple(np.asarray(a) for a in c.getData())
                     for c in (self.before_curve, self.after_curve))

    def show_largest_change(self) -> None:
        if self.result is not None and self.result.max_change[1]:
            self.dof.setCurrentIndex(DOF_INDEX[self.result.max_change[1]])

    def apply(self) -> bool:
        """Apply the previewed recipe as one undoable command."""
        r = self.result
        if self.doc is None or r is None or not r.changed:
            return False
        text = "Clean up: " + ", ".join(r.recipe.steps())
        try:
            self.c.push(ApplyFilter(self.doc, recipe_fn(r.recipe, self.doc.character.copy()), text))
        except (EditError, FilterError) as e:
            self.c.w.statusBar().showMessage(str(e), 6000)
            return False
        self.c.w.statusBar().showMessage(text, 5000)
        return True
