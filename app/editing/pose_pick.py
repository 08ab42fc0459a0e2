"""Picking on the standard pane's body: Qt pixels -> VTK pick -> the character's world frame.

The viewport draws a character moved rigidly from the coordinates of
``core.model.kinematics.forward`` (shifted so the shoulders sit at the origin,
and by the clip's root motion when the pane shows it); :func:`drawn_frame`
recovers that rigid transform from the drawn sensitive points and those the
document's pose gives by forward kinematics, so a picked point goes back to the
character's frame whatever the viewport adds.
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


def drawn_frame(viewport, points, role: str = "source") -> tuple:
    """(R, t, residual) taking the character's world frame to what the pane of ``role``
    draws now; ``points`` (55, 3) are the sensitive points of the shown pose by
    ``core.model.kinematics.forward`` (no root motion); ``residual`` (m) is the
    largest distance left between them and the drawn ones."""
    drawn = viewport.actors[role].points
    R, t = rigid_fit(points, drawn)
    return R, t, float(np.abs(points @ R.T + t - drawn).max())


def shows_motion(viewport, points, role: str = "source") -> bool:
    """Whether the pane of ``role`` draws the pose whose sensitive points are ``points``
    (not, say, a live capture pose shown over it), so that picks map back to it."""
    if viewport.actors[role] is None:
        return False
    return drawn_frame(viewport, points, role)[2] <= FIT_TOLERANCE


def to_world(viewport, points, drawn, role="source") -> np.ndarray:
    """A drawn point (3,) in the character's world frame (see :func:`drawn_frame`)."""
    R, t, _ = drawn_frame(viewport, points, role)
    return (np.asarray(drawn, float) - t) @ R


def to_drawn(viewport, points, world, role="source") -> np.ndarray:
    """A point (3,) of the character's world frame where the pane draws it."""
    R, t, _ = drawn_frame(viewport, points, role)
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


def pick_body(viewport, x: int, y: int, points) -> Hit | None:
    """The standard character's body under display point (x, y), or None; ``points``
    (55, 3): the sensitive points of the pose it should show (:func:`drawn_frame`)."""
    actor = viewport.actors["source"]
    if not (in_source_pane(viewport, x, y) and shows_motion(viewport, points)):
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
    return Hit(drawn, to_world(viewport, points, drawn), JOINT_NAMES[part])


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
