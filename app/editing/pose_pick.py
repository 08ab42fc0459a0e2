"""Picking on the standard pane's body: Qt pixels -> VTK pick -> the character's world frame.

The viewport draws a character moved rigidly from the coordinates of
``core.model.kinematics.forward`` (shifted so the shoulders sit at the origin,
and by whatever root motion the pane shows); :func:`drawn_frame` recovers that
rigid transform from the drawn and the computed sensitive points, so a picked
point goes back to the character's frame whatever the viewport adds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from vtkmodules.vtkRenderingCore import vtkCellPicker

from core.model.skeleton import JOINT_NAMES

PICK_TOLERANCE = 0.0005   # of the render window's diagonal
FIT_TOLERANCE = 1e-3      # m: drawn points further than this from the motion's are another pose


@dataclass
class Hit:
    """A point picked on a character's body: ``drawn`` (3,) in the pane's coordinates,
    ``world`` (3,) in the character's (forward-kinematics) frame, metres, and the
    joint of the body part that was hit."""

    drawn: np.ndarray
    world: np.ndarray
    part: str


def rigid_fit(src: np.ndarray, dst: np.ndarray) -> tuple:
    """Rotation R (3, 3) and translation t (3,) with ``dst ~ src @ R.T + t`` (Kabsch)."""
    cs, cd = src.mean(0), dst.mean(0)
    U, _, Vt = np.linalg.svd((src - cs).T @ (dst - cd))
    d = np.sign(np.linalg.det(Vt.T @ U.T))
    R = Vt.T @ np.diag([1.0, 1.0, d]) @ U.T
    return R, cd - cs @ R.T


def drawn_frame(viewport, role: str = "source") -> tuple:
    """(R, t) taking the character's world frame to what the pane of ``role`` draws now."""
    actor, pose = viewport.actors[role], viewport.poses[role]
    k = min(max(viewport.frame, 0), pose.points.shape[0] - 1)
    return rigid_fit(pose.points[k], actor.points)


def shows_motion(viewport, role: str = "source") -> bool:
    """Whether the pane of ``role`` draws its motion's current frame (not, say, a live
    capture pose shown over it), so that picks map back to that motion."""
    actor, pose = viewport.actors[role], viewport.poses[role]
    if actor is None or pose is None:
        return False
    k = min(max(viewport.frame, 0), pose.points.shape[0] - 1)
    R, t = rigid_fit(pose.points[k], actor.points)
    return float(np.abs(pose.points[k] @ R.T + t - actor.points).max()) <= FIT_TOLERANCE


def to_world(viewport, drawn, role="source") -> np.ndarray:
    R, t = drawn_frame(viewport, role)
    return (np.asarray(drawn, float) - t) @ R


def to_drawn(viewport, world, role="source") -> np.ndarray:
    R, t = drawn_frame(viewport, role)
    return np.asarray(world, float) @ R.T + t


def display_xy(viewport, qt_x: float, qt_y: float) -> tuple:
    """VTK display coordinates (device pixels, y up) of a point of the plotter widget."""
    p = viewport.plotter
    s = p.devicePixelRatioF()
    return round(qt_x * s), round((p.height() - qt_y - 1) * s)


def qt_xy(viewport, drawn) -> tuple:
    """Where the drawn point (3,) of the standard pane shows on the plotter widget (Qt pixels)."""
    ren = viewport.plotter.renderers[0]
    ren.SetWorldPoint(*np.asarray(drawn, float), 1.0)
    ren.WorldToDisplay()
    x, y, _ = ren.GetDisplayPoint()
    p = viewport.plotter
    s = p.devicePixelRatioF()
    return x / s, p.height() - 1 - y / s


def in_source_pane(viewport, x: int, y: int) -> bool:
    """Whether display point (x, y) lies in the standard (editable) pane."""
    ren = viewport.plotter.iren.interactor.FindPokedRenderer(x, y)
    return ren is viewport.plotter.renderers[0] and viewport.actors["source"] is not None


def pick_body(viewport, x: int, y: int) -> Hit | None:
    """The standard character's body under display point (x, y), or None."""
    actor = viewport.actors["source"]
    if not (in_source_pane(viewport, x, y) and shows_motion(viewport)):
        return None
    picker = vtkCellPicker()
    picker.SetTolerance(PICK_TOLERANCE)
    picker.PickFromListOn()
    picker.AddPickList(actor.body.actor)
    if not picker.Pick(x, y, 0.0, viewport.plotter.renderers[0]) or picker.GetCellId() < 0:
        return None
    cell = actor.body.mesh.GetCell(picker.GetCellId())
    vertex = cell.GetPointId(0)
    part = next(j for j, a, b in actor.body.ranges if a <= vertex < b)
    drawn = np.asarray(picker.GetPickPosition(), float)
    return Hit(drawn, to_world(viewport, drawn), JOINT_NAMES[part])


def view_plane_point(viewport, x: int, y: int, through: np.ndarray) -> np.ndarray:
    """Where the ray under display point (x, y) of the standard pane meets the plane
    through ``through`` (drawn, (3,)) facing the camera."""
    ren = viewport.plotter.renderers[0]
    ends = []
    for z in (0.0, 1.0):
        ren.SetDisplayPoint(float(x), float(y), z)
        ren.DisplayToWorld()
        w = np.asarray(ren.GetWorldPoint(), float)
        ends.append(w[:3] / w[3])
    cam = ren.GetActiveCamera()
    n = np.asarray(cam.GetDirectionOfProjection(), float)
    d = ends[1] - ends[0]
    t = float(np.dot(through - ends[0], n) / np.dot(d, n))
    return ends[0] + t * d
