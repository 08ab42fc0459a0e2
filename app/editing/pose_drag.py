"""One press-move-release on the standard character in pose mode (see :mod:`.pose_mode`).

A drag either turns the chosen DOF of the pressed joint with the horizontal mouse
motion, or moves a hand point by the arm IK: the point follows the mouse in the
plane through the grabbed spot facing the camera, and a yellow ball marks where
the mouse asks it to be (apart from the hand when the target is out of reach).
"""

from __future__ import annotations

import numpy as np
import pyvista as pv
from vtkmodules.vtkRenderingCore import vtkActor, vtkPolyDataMapper

from core.editing.pose import drag_point, hand_point, set_dof
from core.model.character import POINT_INDEX
from core.model.skeleton import DIGITS

from . import pose_pick

DEG_PER_PX = 0.5          # a rotating drag: degrees per pixel of horizontal motion
DRAG_START_PX = 3         # a press that moves less than this is a click
TARGET_RADIUS = 0.008     # m, the ball at an IK drag's target
TARGET_COLOUR = (1.0, 0.85, 0.0)


def hand_effector(part: str) -> tuple | None:
    """(side, point) an IK drag on body part ``part`` moves: the digit's tip for a
    finger, the wrist for the palm; None off the hands."""
    side, _, rest = part.partition("_")
    if side not in ("l", "r"):
        return None
    if rest == "wrist":
        return side, "wrist"
    for k, d in enumerate(DIGITS, 1):
        if rest.startswith(d):
            return side, f"carpal_distal_phalanx_{k}_tip"
    return None


class TargetMarker:
    """The ball at an IK drag's target in the standard pane (hidden between drags)."""

    def __init__(self, renderer):
        self.sphere = pv.Sphere(radius=TARGET_RADIUS, theta_resolution=16, phi_resolution=12)
        self.centre = np.zeros(3)
        self.shape = np.asarray(self.sphere.points).copy()
        mapper = vtkPolyDataMapper()
        mapper.SetInputData(self.sphere)
        self.actor = vtkActor()
        self.actor.SetMapper(mapper)
        self.actor.GetProperty().SetColor(*TARGET_COLOUR)
        self.actor.SetVisibility(False)
        self.actor.PickableOff()
        self.renderer = renderer
        renderer.AddActor(self.actor)

    def show(self, drawn) -> None:
        self.sphere.points = self.shape + np.asarray(drawn, float)
        self.actor.SetVisibility(True)

    def hide(self) -> None:
        self.actor.SetVisibility(False)


class Drag:
    """One press-move-release on the body: rotates a DOF or drags a hand point by IK."""

    def __init__(self, mode, hit, effector, xy, ident):
        self.m, self.hit, self.effector, self.xy0 = mode, hit, effector, xy
        self.id = ("pose-drag", ident)
        self.active = False
        self.col = mode.col
        doc, f = mode.c.doc, mode.frame()
        self.frame = f
        self.base = doc.clip.dof.copy()        # what the drag's steps are measured from
        self.start_value = None if self.col is None else float(doc.clip.dof[f, self.col])
        if effector is not None:
            side, point = effector
            k = POINT_INDEX[hand_point(side, point)]
            self.start_effector = pose_pick.to_drawn(mode.vp, mode.vp.poses["source"].points[f, k])

    def move(self, x: int, y: int, fine: bool) -> None:
        dx, dy = x - self.xy0[0], y - self.xy0[1]
        if not self.active and max(abs(dx), abs(dy)) < DRAG_START_PX:
            return
        self.active = True
        doc, vp = self.m.c.doc, self.m.vp
        if self.effector is not None:
            grab = pose_pick.view_plane_point(vp, x, y, self.hit.drawn)
            target = pose_pick.to_world(vp, self.start_effector + grab - self.hit.drawn)
            side, point = self.effector
            self.m.target_marker.show(pose_pick.to_drawn(vp, target))
            cmd = self.m._push(lambda: drag_point(doc, self.frame, side, point, target, self.id,
                                                  self.m.radius, self.base))
            if cmd is not None and not cmd.reached:
                self.m.w.statusBar().showMessage(f"Out of reach within the joint limits: "
                                                 f"{100 * cmd.error:.1f} cm short", 3000)
        elif self.col is not None:
            value = self.start_value + np.radians(dx * DEG_PER_PX * (0.1 if fine else 1.0))
            self.m._push(lambda: set_dof(doc, self.frame, self.col, value, self.id, self.m.radius, self.base))
