"""Blind stimuli rendered off screen to H.264 MP4, for the web export of a study.

Each stimulus is drawn exactly like the desktop trial window
(:mod:`app.review.stimulus_view`): one character, the neutral shirt, the
viewport's background, the same lights and camera, no title, no markers.

:func:`render_steps` is the renderer :func:`core.review.web.export_steps`
takes (the GUI passes it directly).  ``python -m app.review.web_render JOB.npz``
runs it for the command line, which cannot import the GUI stack (core never
imports app): ``core.review.web.subprocess_renderer`` writes the job file and
reads the progress lines ``progress DONE TOTAL`` this prints.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from core.model.characters import get_character
from core.model.kinematics import forward

from ..character_actor import CharacterActor
from ..viewport import BACKGROUND
from .stimulus_view import NEUTRAL_SHIRT, add_stimulus_lights, place_stimulus_camera


def frame_indices(n: int, clip_fps: float, fps: float | None) -> tuple:
    """``(source frame per video frame, video fps)``: ``fps`` below the clip's drops frames, the
    sign keeps its speed."""
    out_fps = float(clip_fps) if not fps or fps >= clip_fps else float(fps)
    m = max(1, int(round((n - 1) * out_fps / clip_fps)) + 1)
    return np.minimum(np.round(np.arange(m) * clip_fps / out_fps).astype(int), n - 1), out_fps


def render_steps(jobs, folder, size=(640, 480), fps=None):
    """Render ``jobs`` -- ``[{"name": "t001.mp4", "character": NAME, "dof": (N, 70), "fps": F}]``
    -- into ``folder``; yields ``(frames done, frames total)``.

    Each file is written beside its name and renamed when complete.
    """
    import imageio_ffmpeg
    import pyvista as pv
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    size = (int(size[0]), int(size[1]))
    plan = [(j, *frame_indices(len(j["dof"]), float(j["fps"]), fps)) for j in jobs]
    total, done = sum(len(idx) for _j, idx, _f in plan), 0
    pl = pv.Plotter(off_screen=True, window_size=list(size), lighting="none", border=False)
    actor, shown = None, None
    try:
        pl.set_background(BACKGROUND)
        add_stimulus_lights(pl)
        place_stimulus_camera(pl.renderer.camera, *size)
        for job, idx, out_fps in sorted(plan, key=lambda p: p[0]["character"]):
            character = get_character(job["character"])
            if shown != character.name:
                if actor is not None:
                    actor.remove()
                actor = CharacterActor(pl, character, 0, NEUTRAL_SHIRT)
                actor.set_markers_visible(False)
                shown = character.name
            pose = forward(character, np.asarray(job["dof"], float))
            path = folder / job["name"]
            tmp = path.with_name("." + path.name + ".part.mp4")
            writer = imageio_ffmpeg.write_frames(
                str(tmp), size, fps=out_fps, codec="libx264", pix_fmt_out="yuv420p", quality=7,
                macro_block_size=16, output_params=["-profile:v", "main", "-movflags", "+faststart"])
            try:
                writer.send(None)
                for f in idx:
                    actor.set_pose(pose.rotations[f], pose.positions[f], pose.points[f])
                    pl.renderer.ResetCameraClippingRange()
                    pl.render()
                    writer.send(np.ascontiguousarray(pl.screenshot(return_img=True)))
                    done += 1
                    yield done, total
                writer.close()
                tmp.replace(path)
            finally:
                tmp.unlink(missing_ok=True)
    finally:
        if actor is not None:
            actor.remove()
        pl.close()


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if len(argv) != 1:
        print("usage: python -m app.review.web_render JOB.npz", file=sys.stderr)
        return 2
    with np.load(argv[0], allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        jobs = [{**j, "dof": z[j["key"]]} for j in meta["jobs"]]
    for done, total in render_steps(jobs, meta["folder"], meta["size"], meta.get("fps")):
        print(f"progress {done} {total}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
