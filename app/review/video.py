"""The three panes of a word as a video (MP4, H.264 through imageio-ffmpeg), for ELAN's media.

Standard character | target with the joint angles copied | target retargeted,
as in the main window and the paper's Figure 9, rendered off screen frame by
frame at the clip's frame rate.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from core.model.kinematics import forward

from ..character_actor import CharacterActor
from ..viewport import BACKGROUND, CAMERAS, SHIRTS, VIEW_ANGLE

SIZE = (1200, 432)   # pixels; multiples of 16 (H.264 macro blocks)


def _camera(plotter, size):
    view, focal, hw, hh = CAMERAS["three_quarter"]
    v = np.asarray(view, float) / np.linalg.norm(view)
    half_h = 1.15 * max(hh, hw * size[1] / (size[0] / 3))   # room for the pane titles
    for r in plotter.renderers:
        cam = r.camera
        cam.focal_point = focal
        cam.position = tuple(np.asarray(focal) + v * half_h / np.tan(np.radians(VIEW_ANGLE / 2)))
        cam.up = (0.0, 1.0, 0.0)
        cam.view_angle = VIEW_ANGLE


def word_video_steps(path, panes, fps: float, size=SIZE):
    """Write ``panes`` -- ``[(title, Character, dof (N, 70) radians)]`` -- side by side to ``path``.

    A generator: yields ``(done, total)`` frames, returns the path written.
    The file appears only when complete (written next to it, then renamed).
    """
    import imageio_ffmpeg
    import pyvista as pv
    path = Path(path)
    tmp = path.with_name("." + path.name + ".part.mp4")
    pl = pv.Plotter(off_screen=True, shape=(1, len(panes)), window_size=list(size), border=False)
    try:
        actors, poses = [], []
        for k, (title, character, dof) in enumerate(panes):
            pl.subplot(0, k)
            pl.set_background(BACKGROUND)
            pl.add_text(title, position="upper_edge", font_size=10, color=(0.1, 0.1, 0.15))
            actors.append(CharacterActor(pl, character, k, list(SHIRTS.values())[k % len(SHIRTS)]))
            actors[-1].set_markers_visible(False)
            poses.append(forward(character, dof))
        _camera(pl, size)
        n = max(p.points.shape[0] for p in poses)
        writer = imageio_ffmpeg.write_frames(str(tmp), size, fps=float(fps), codec="libx264",
                                             pix_fmt_out="yuv420p", quality=7, macro_block_size=16)
        writer.send(None)
        for i in range(n):
            for a, p in zip(actors, poses):
                f = min(i, p.points.shape[0] - 1)
                a.set_pose(p.rotations[f], p.positions[f], p.points[f])
            for r in pl.renderers:
                r.ResetCameraClippingRange()
            pl.render()
            writer.send(np.ascontiguousarray(pl.screenshot(return_img=True)))
            yield i + 1, n
        writer.close()
        tmp.replace(path)
        return path
    finally:
        pl.close()
        tmp.unlink(missing_ok=True)


def word_panes(clip, source, target, retargeted=None):
    """The three panes of ``clip`` (on ``source``) for ``target``; ``retargeted``: a clip already made."""
    from core.retarget import direct, retarget
    after = retargeted if retargeted is not None else retarget(clip, source, target).clip
    return [(f"{clip.gloss}: standard ({source.name})", source, clip.dof),
            (f"{target.name}: direct copy", target, direct(clip, target).dof),
            (f"{target.name}: retargeted", target, after.dof)]
