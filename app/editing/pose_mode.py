"""Pose mode in the viewport: pick a joint on the standard character, rotate it, drag a hand.

Edit > Pose mode (P, toolbar *Pose*) turns the standard pane's left mouse
button into a posing tool; presses that miss the body, and the other panes,
still turn the camera.

* **Click** on the body: the joint that moves that part is selected (tinted
  orange) and its DOF appear in the Pose panel.
* **Drag** on the body: the chosen DOF follows the horizontal mouse motion
  (:data:`.pose_drag.DEG_PER_PX`; Shift: a tenth of it).
* **Drag** on a finger or the palm: the fingertip or the wrist follows the
  mouse in the view plane by the arm IK (:func:`core.editing.pose.drag_point`);
  Ctrl+drag on an arm drags its wrist.
* **Up / Down** nudge the chosen DOF by :data:`NUDGE_DEG` (Shift: 10 times).

Every change is a command keyed at the timeline's frame; the steps of one drag,
and a series of nudges or spin-box steps of one DOF, are one undo step.  The
retargeting of the edit runs in the controller's background worker.
"""

from __future__ import annotations

import itertools
import time

import numpy as np
from PySide6.QtCore import QEvent, QObject, Qt
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QDockWidget

from core.editing import EditError
from core.editing.pose import editable_joint, hand_point, key_pose, nudge_dof, set_dof
from core.model.character import point_label
from core.model.kinematics import forward
from core.model.skeleton import JOINT_DOFS, JOINT_NAMES

from . import pose_pick
from .pose_drag import Drag, TargetMarker, hand_effector
from .pose_panel import PosePanel, joint_label
from .pose_points import add_pick_button, place_point

NUDGE_DEG = 1.0           # Up / Down; Shift: 10 times
HOVER_MS = 60             # the body under a resting cursor is picked at most this often
SERIES_GAP_S = 1.0        # nudges further apart than this are separate undo steps
HIGHLIGHT = np.array([255, 140, 0], np.uint8)

NUDGES = [("pose_up", "Nudge joint &up", "Up", 1.0), ("pose_down", "Nudge joint &down", "Down", -1.0),
          ("pose_up10", "Nudge joint up x10", "Shift+Up", 10.0),
          ("pose_down10", "Nudge joint down x10", "Shift+Down", -10.0)]


class PoseMode(QObject):
    """Pose mode of a window's viewport, over the editing controller ``controller``."""

    def __init__(self, controller):
        super().__init__(controller)
        self.c, self.w = controller, controller.w
        self.vp = self.w.viewport
        self.joint: str | None = None
        self.col: int | None = None
        self.point_to_pick: str | None = None     # armed by the point editor's "Pick on body"
        self._drag = None
        self._ids = itertools.count()
        self._series = (None, 0.0)
        self._tinted = None                       # (body, joint, rows, original rgb)
        self._hover_t = 0.0
        self.original = None
        self.target_marker = TargetMarker(self.vp.plotter.renderers[0])
        self.panel = PosePanel(self.w)
        self.dock = self._dock()
        self.action = self._actions()
        self.panel.valueTyped.connect(self.type_value)
        self.panel.dofChosen.connect(self.choose_dof)
        self.panel.resetRequested.connect(self.reset_joint)
        controller.edited.connect(lambda _cmd: self.refresh())
        controller.documentChanged.connect(self._new_document)
        self.w.timeline.frameChanged.connect(lambda _f: self.refresh())
        self.vp.plotter.installEventFilter(self)

    # ---- setup -----------------------------------------------------------------------
    def _dock(self) -> QDockWidget:
        dock = QDockWidget("Pose", self.w, objectName="poseDock")
        dock.setWidget(self.panel)
        self.w.addDockWidget(Qt.BottomDockWidgetArea, dock)
        self.w.tabifyDockWidget(self.c.curves_dock, dock)
        self.w.diagnostics_dock.raise_()
        return dock

    def _actions(self) -> QAction:
        a = QAction("&Pose mode", self.w, objectName="action_pose_mode", checkable=True)
        a.setShortcut(QKeySequence("P"))
        a.setIconText("Pose")
        a.setToolTip("Pose the standard character in the viewport: click a joint, drag to rotate it, "
                     "drag a fingertip or the palm to move the hand (P)")
        a.toggled.connect(self.set_enabled)
        self.c.edit_menu.addSeparator()
        self.c.edit_menu.addAction(a)
        nudge = self.c.edit_menu.addMenu("Nudge &joint")
        acts = {"pose_mode": a}
        for name, text, key, steps in NUDGES:
            n = QAction(text, self.w, objectName=f"action_{name}", enabled=False)
            n.setShortcut(QKeySequence(key))
            n.triggered.connect(lambda _=False, s=steps: self.nudge(s))
            nudge.addAction(n)
            acts[name] = n
        for b in acts.values():
            self.w.addAction(b)
        self.w.actions_by_name.update(acts)
        self.w.toolbar.addSeparator()
        self.w.toolbar.addAction(a)
        return a

    def set_enabled(self, on: bool) -> None:
        """Turn pose mode on or off (the toolbar button and Edit > Pose mode)."""
        self.action.setChecked(bool(on))
        self.vp.plotter.setCursor(Qt.CrossCursor if on else Qt.ArrowCursor)
        if on:
            self.dock.show()
            self.dock.raise_()
            self.w.statusBar().showMessage("Pose mode: click a joint of the standard character", 6000)
        else:
            self.select(None)
        self._update_actions()

    @property
    def enabled(self) -> bool:
        return self.action.isChecked()

    @property
    def radius(self) -> int:
        """Frames on either side a change fades into (the panel's Blend)."""
        return self.panel.blend.value()

    def _update_actions(self) -> None:
        on = self.enabled and self.col is not None and self.c.doc is not None
        for name, *_ in NUDGES:
            self.w.actions_by_name[name].setEnabled(on)

    # ---- selection and display -------------------------------------------------------
    def select(self, joint: str | None, col: int | None = None) -> None:
        """Select ``joint`` (one with DOF, or None) and its DOF ``col`` (default: its first)."""
        doc = self.c.doc
        if doc is None or (joint is not None and not JOINT_DOFS[joint]):
            joint = None
        self.joint = joint
        self.col = None if joint is None else (col if col in JOINT_DOFS[joint] else JOINT_DOFS[joint][0])
        self.panel.set_joint(joint, None if doc is None else doc.limits)
        if self.col is not None:
            self.panel.choose(self.col)
        self._series = (None, 0.0)
        self.refresh()

    def _new_document(self) -> None:
        doc = self.c.doc
        self.original = None if doc is None else doc.clip.dof.copy()   # for Reset joint
        self.select(self.joint, self.col)

    def choose_dof(self, col: int) -> None:
        if self.joint is not None and col in JOINT_DOFS[self.joint]:
            self.col = col
            self._series = (None, 0.0)

    def refresh(self) -> None:
        """Show the selected joint's values at the current frame and its highlight."""
        doc = self.c.doc
        if self.joint is not None and doc is not None:
            f = self.frame()
            self.panel.show_values(f, doc.clip.dof[f])
        self._highlight()
        self._update_actions()

    def points(self) -> np.ndarray:
        """The sensitive points (55, 3) of the document's pose at the current frame, by
        forward kinematics in the character's frame (no root motion)."""
        doc = self.c.doc
        return forward(doc.character, doc.clip.dof[self.frame()][None]).points[0]

    def frame(self) -> int:
        doc = self.c.doc
        return min(max(self.w.timeline.frame, 0), doc.clip.n_frames - 1)

    def _highlight(self) -> None:
        """Tint the body parts the selected joint moves (the source pane's actor)."""
        actor = self.vp.actors["source"]
        body = None if actor is None else actor.body
        if self._tinted is not None and self._tinted[:2] == (body, self.joint):
            return                             # already tinted (frames only move vertices)
        if self._tinted is not None:
            old, _joint, rows, rgb = self._tinted
            if old is body:
                old.mesh.point_data["rgb"][rows] = rgb
                old.mesh.GetPointData().GetArray("rgb").Modified()
            self._tinted = None
        if body is None or self.joint is None:
            self.vp.request_render()
            return
        rows = np.concatenate([np.arange(a, b) for j, a, b in body.ranges
                               if editable_joint(JOINT_NAMES[j]) == self.joint] or [np.arange(0)])
        self._tinted = (body, self.joint, rows, body.mesh.point_data["rgb"][rows].copy())
        body.mesh.point_data["rgb"][rows] = HIGHLIGHT
        body.mesh.GetPointData().GetArray("rgb").Modified()
        self.vp.request_render()

    # ---- edits -------------------------------------------------------------------------
    def _push(self, make) -> object | None:
        if self.c.doc is None:
            return None
        try:
            return self.c.push(make())
        except (EditError, ValueError) as e:
            self.w.statusBar().showMessage(str(e), 6000)
            return None

    def _series_id(self):
        """One merge id for a run of nudges / typed steps of one DOF at one frame."""
        key, t = self._series
        now = time.monotonic()
        want = (self.col, self.frame())
        if key is None or key[:2] != want or now - t > SERIES_GAP_S:
            self.c.doc.stack.end_merge()
            key = want + (next(self._ids),)
        self._series = (key, now)
        return ("pose-series",) + key

    def nudge(self, steps: float) -> None:
        """Change the chosen DOF by ``steps`` x :data:`NUDGE_DEG` at the current frame."""
        if self.col is None or self.c.doc is None:
            return
        col, f = self.col, self.frame()
        self._push(lambda: nudge_dof(self.c.doc, f, col, np.radians(NUDGE_DEG * steps), self._series_id(),
                                     self.radius))

    def type_value(self, col: int, value: float) -> None:
        """A value typed or stepped in the Pose panel (radians)."""
        if self.c.doc is None:
            return
        self.col = col
        self.panel.choose(col)
        f = self.frame()
        self._push(lambda: set_dof(self.c.doc, f, col, value, self._series_id(), self.radius))

    def reset_joint(self) -> None:
        """Key the selected joint's DOF back to the opened word's values at this frame."""
        doc = self.c.doc
        if self.joint is None or doc is None:
            return
        if self.original is None or self.original.shape != doc.clip.dof.shape:
            self.w.statusBar().showMessage("The word's frames changed since it was opened: "
                                           "use Undo instead", 6000)
            return
        f, cols = self.frame(), JOINT_DOFS[self.joint]

        def make():
            from core.editing.names import joint_name
            cmd = key_pose(doc, f, cols, self.original[f, cols], self.radius)
            cmd.text = f"Reset {joint_name(self.joint)}"
            return cmd
        self._push(make)

    # ---- mouse -------------------------------------------------------------------------
    def eventFilter(self, obj, ev) -> bool:
        t = ev.type()
        if t == QEvent.MouseButtonPress and ev.button() == Qt.LeftButton:
            return self._press(ev)
        if t == QEvent.MouseMove and self._drag is not None:
            self._move(ev)
            return True
        if t == QEvent.MouseMove and ev.buttons() == Qt.NoButton and self.enabled:
            self._hover(ev)
        if t == QEvent.MouseButtonRelease and self._drag is not None and ev.button() == Qt.LeftButton:
            self._release()
            return True
        return False

    def _press(self, ev) -> bool:
        if self.c.doc is None or not (self.enabled or self.point_to_pick):
            return False
        x, y = pose_pick.display_xy(self.vp, ev.position().x(), ev.position().y())
        hit = pose_pick.pick_body(self.vp, x, y, self.points())
        if hit is None:
            return False                       # the camera turns
        if self.point_to_pick:
            place_point(self, hit)
            return True
        mods = ev.modifiers()
        eff = hand_effector(hit.part)
        if mods & Qt.ControlModifier and hit.part.startswith(("l_", "r_")):
            eff = (hit.part[0], "wrist")
        elif mods & Qt.ShiftModifier:
            eff = None                         # Shift on a hand: rotate its joint instead
        self.select(editable_joint(hit.part), self.col)
        if self.joint is not None:
            self.w.statusBar().showMessage(f"Selected the {joint_label(self.joint)}", 4000)
        self._drag = Drag(self, hit, eff, (x, y), next(self._ids))
        return True

    def _move(self, ev) -> None:
        x, y = pose_pick.display_xy(self.vp, ev.position().x(), ev.position().y())
        self._drag.move(x, y, bool(ev.modifiers() & Qt.ShiftModifier))

    def _hover(self, ev) -> None:
        """Say what a press would do on the body part under the resting cursor."""
        now = time.monotonic()
        if self.c.doc is None or now - self._hover_t < HOVER_MS / 1000.0:
            return
        self._hover_t = now
        xy = pose_pick.display_xy(self.vp, ev.position().x(), ev.position().y())
        hit = pose_pick.pick_body(self.vp, *xy, self.points())
        self.vp.plotter.setCursor(Qt.CrossCursor if hit is None else Qt.PointingHandCursor)
        if hit is not None:
            self.w.statusBar().showMessage(hover_text(hit.part), 2000)

    def _release(self) -> None:
        self.target_marker.hide()
        self.vp.request_render()
        drag, self._drag = self._drag, None
        if drag.active and self.c.doc is not None:
            self.c.doc.stack.end_merge()
        self._series = (None, 0.0)


def hover_text(part: str) -> str:
    """What the status bar says over body part ``part`` in pose mode."""
    joint = editable_joint(part)
    if joint is None:
        return "The pelvis is fixed"
    eff = hand_effector(part)
    if eff is not None:
        return (f"{joint_label(joint)}: click to select, drag to move the "
                f"{point_label(hand_point(*eff))} (Shift+drag: turn the joint)")
    return f"{joint_label(joint)}: click to select, drag to turn it (Ctrl+drag on an arm: move the wrist)"


def install_pose_mode(controller) -> PoseMode:
    """Add pose mode (Edit menu, toolbar, Pose dock, viewport picking) to the controller's
    window, and *Pick on body* to its Sensitive points panel."""
    mode = PoseMode(controller)
    add_pick_button(controller.points, mode)
    return mode
