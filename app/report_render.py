"""Off-screen rendering of key frames for the evaluation report (the paper's Figure 9 layout).

``render_panels(panels, size)`` draws each ``(title, character, dof)`` panel
side by side with :class:`pyvista.Plotter` (``off_screen=True``) using the
shaded body meshes of :mod:`app.body_mesh`, and returns the PNG bytes.  The
core CLI cannot import this module (core never imports the app); the
launcher registers it as ``core.cli.cmd_evaluate.RENDERER``.  pyvista (and
the body meshes built on it) are imported on the first call, so registering
the renderer costs the command line nothing.
"""

from __future__ import annotations

import io

import numpy as np

from core.model.kinematics import forward
from core.model.skeleton import JOINT_INDEX

SHIRTS = ((0.35, 0.45, 0.65), (0.60, 0.40, 0.35), (0.35, 0.60, 0.40))


def _posed(character, dof, shirt):
    """The body meshes of ``character`` posed by one frame of DOF (70,), radians, world metres."""
    from .body_mesh import body_parts

    pose = forward(character, np.asarray(dof, dtype=np.float64)[None])
    meshes = []
    for j, mesh in body_parts(character, shirt).items():
        m = np.eye(4)
        m[:3, :3] = pose.rotations[0, j]
        m[:3, 3] = pose.positions[0, j]
        meshes.append(mesh.transform(m, inplace=False))
    head = pose.positions[0, JOINT_INDEX["skullbase"]]
    return meshes, head


def render_panels(panels, size=(1200, 420)) -> bytes:
    """PNG bytes of the panels ``[(title, character, dof)]`` side by side, upper body from the front."""
    import pyvista as pv

    n = len(panels)
    pl = pv.Plotter(off_screen=True, shape=(1, n), window_size=list(size), border=False)
    try:
        for k, (title, character, dof) in enumerate(panels):
            pl.subplot(0, k)
            pl.set_background("white")
            meshes, head = _posed(character, dof, SHIRTS[k % len(SHIRTS)])
            for m in meshes:
                pl.add_mesh(m, scalars="rgb", rgb=True, smooth_shading=True, specular=0.15)
            pl.add_text(str(title), font_size=9, color="black", position="upper_edge")
            scale = head[1] / 1.56
            focus = head - np.array([0.0, 0.20, -0.1]) * scale
            dist = 1.45 * scale
            pl.camera.focal_point = tuple(focus)
            pl.camera.position = tuple(focus + np.array([0.3, 0.1, 1.0]) * dist)
            pl.camera.up = (0.0, 1.0, 0.0)
            pl.camera.view_angle = 30.0
        img = pl.screenshot(return_img=True)
    finally:
        pl.close()
    from PIL import Image
    buf = io.BytesIO()
    Image.fromarray(img).save(buf, format="PNG")
    return buf.getvalue()
