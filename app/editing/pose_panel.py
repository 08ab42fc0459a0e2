"""The Pose panel: the selected joint's DOF at the current frame, typed in degrees.

One row per DOF of the joint picked in pose mode: a radio button choosing the
DOF that the arrow keys and a mouse drag change, its name and limits, and a
spin box in degrees whose range is the character's joint limits.  A typed value
is keyed at the current frame through :func:`core.editing.pose.set_dof`.
"""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import Signal
from PySide6.QtWidgets import (QButtonGroup, QDoubleSpinBox, QGridLayout, QHBoxLayout, QLabel,
                               QPushButton, QRadioButton, QSpinBox, QVBoxLayout, QWidget)

from core.model.skeleton import DOFS, JOINT_DOFS

HELP = ("Pose mode (P): click a joint on the standard character to select it; drag on the "
        "body to rotate the chosen DOF, drag a fingertip or the palm to move the hand by IK "
        "(Ctrl+drag on the arm: the wrist); Up/Down nudge the chosen DOF by 1 degree "
        "(Shift: 10).  Every change is keyed at the current frame and, with Blend, faded into "
        "the frames around it.")


BODY_LABELS = {"HumanoidRoot": "pelvis", "vl1": "chest", "vc7": "neck", "skullbase": "head"}
PHALANX = {"1": "base joint", "2": "middle joint", "3": "end joint"}


def joint_label(joint: str) -> str:
    """'right elbow', 'left index finger, middle joint', 'chest' for a joint name."""
    if joint in BODY_LABELS:
        return BODY_LABELS[joint]
    side, _, rest = joint.partition("_")
    side = {"l": "left", "r": "right"}[side]
    if rest[-1] in PHALANX:
        digit = rest[:-1]
        return f"{side} {digit}{'' if digit == 'thumb' else ' finger'}, {PHALANX[rest[-1]]}"
    return f"{side} {rest}"


def dof_label(col: int) -> str:
    """'flexion' for ``r_elbow_flexion`` (the joint is the panel's title)."""
    d = DOFS[col]
    return d.name[len(d.joint) + 1:].replace("_", " ")


class PosePanel(QWidget):
    """Shows and edits the DOF of one joint.

    Signals: ``valueTyped(int, float)`` (DOF index, radians) when a value is typed
    or stepped in a spin box; ``dofChosen(int)`` when another DOF is chosen;
    ``resetRequested()`` by *Reset joint*.
    """

    valueTyped = Signal(int, float)
    dofChosen = Signal(int)
    resetRequested = Signal()

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setObjectName("posePanel")
        self.title = QLabel("No joint selected", self, objectName="poseJoint")
        self.title.setWordWrap(True)
        hint = QLabel(HELP, self)
        hint.setWordWrap(True)
        hint.setStyleSheet("color: #555;")
        self.grid = QGridLayout()
        self.blend = QSpinBox(self, objectName="poseBlend")
        self.blend.setRange(0, 60)
        self.blend.setPrefix("+/- ")
        self.blend.setSuffix(" frames")
        self.blend.setToolTip("Fade each pose change into this many frames on either side "
                              "(0: the current frame only)")
        row = QHBoxLayout()
        row.addWidget(QLabel("Blend into", self))
        row.addWidget(self.blend)
        self.reset = QPushButton("Reset joint", self, objectName="poseReset")
        self.reset.setToolTip("Put the selected joint back as it was at this frame when the word "
                              "was opened (blended like any change)")
        self.reset.clicked.connect(self.resetRequested.emit)
        row.addWidget(self.reset)
        row.addStretch(1)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        lay.addWidget(self.title)
        lay.addLayout(self.grid)
        lay.addLayout(row)
        lay.addWidget(hint)
        lay.addStretch(1)
        self.group = QButtonGroup(self)
        self.group.idClicked.connect(self.dofChosen.emit)
        self.spins: dict[int, QDoubleSpinBox] = {}
        self.joint = None
        self._filling = False

    def set_joint(self, joint, limits) -> None:
        """Rows for the DOF of ``joint`` (None: none), ranges from ``limits`` (n_dof, 2) rad."""
        for b in self.group.buttons():
            self.group.removeButton(b)
        while self.grid.count():
            old = self.grid.takeAt(0).widget()
            old.hide()                 # gone now, deleted when the event loop next runs
            old.deleteLater()
        self.spins = {}
        self.joint = joint
        if joint is None:
            self.title.setText("No joint selected")
            return
        for row, col in enumerate(JOINT_DOFS[joint]):
            lo, hi = np.degrees(limits[col])
            rb = QRadioButton(dof_label(col), self, objectName=f"poseDof_{DOFS[col].name}")
            self.group.addButton(rb, col)
            spin = QDoubleSpinBox(self, objectName=f"poseValue_{DOFS[col].name}")
            spin.setRange(lo, hi)
            spin.setDecimals(1)
            spin.setSingleStep(1.0)
            spin.setSuffix(" deg")
            spin.setKeyboardTracking(False)        # a typed value counts when it is entered
            spin.valueChanged.connect(lambda v, c=col: self._typed(c, v))
            spin.setMinimumWidth(110)
            self.grid.addWidget(rb, row, 0)
            self.grid.addWidget(spin, row, 1)
            self.grid.addWidget(QLabel(f"limits {lo:.0f} to {hi:.0f} deg", self), row, 2)
            self.spins[col] = spin
        self.grid.setColumnStretch(3, 1)

    def choose(self, col: int) -> None:
        b = self.group.button(col)
        if b is not None:
            b.setChecked(True)

    def show_values(self, frame: int, q) -> None:
        """Show pose ``q`` (n_dof,) radians of 0-based ``frame`` (shown 1-based, as the timeline)."""
        self.title.setText(f"<b>{joint_label(self.joint)}</b> ({self.joint}) at frame {frame + 1}")
        self._filling = True
        for col, spin in self.spins.items():
            spin.setValue(float(np.degrees(q[col])))
        self._filling = False

    def _typed(self, col: int, degrees: float) -> None:
        if not self._filling:
            self.valueTyped.emit(col, float(np.radians(degrees)))
