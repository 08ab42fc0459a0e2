"""One pane, one character: the stimulus of a blind trial.

Every trial is drawn alike whatever its condition: the same shirt colour, the
same background, the same camera, no title and no markers -- only the
character (and so its body shape) differs between targets.  Playback follows
the wall clock at the clip's frame rate (late frames are dropped, the sign is
never slowed down).  The pane is drawn like the main window's viewport: by VTK
straight into a native window (:func:`app.native_view.make_interactor`, with the
same ``SIGNRETARGET_GL_WIDGET=qopengl`` fallback to pyvistaqt's widget).
"""

from __future__ import annotations

import numpy as np
import pyvista as pv
from PySide6.QtCore import QElapsedTimer, QTimer, Signal
from PySide6.QtWidgets import QVBoxLayout, QWidget

from core.model.kinematics import forward

from ..character_actor import CharacterActor
from ..native_view import make_interactor
from ..viewport import BACKGROUND, CAMERAS, VIEW_ANGLE

#: the one shirt colour of every stimulus (neither the viewport's direct nor its retargeted colour)
NEUTRAL_SHIRT = (0.45, 0.47, 0.52)
CAMERA = "three_quarter"
TICK_MS = 15


def add_stimulus_lights(plotter) -> None:
    """The two lights of every stimulus (the plotter is made with ``lighting="none"``)."""
    plotter.add_light(pv.Light(light_type="headlight", intensity=0.55))
    plotter.add_light(pv.Light(position=(-1.0, 1.5, 1.0), light_type="camera light", intensity=0.5))


def place_stimulus_camera(cam, width: int, height: int) -> None:
    """The one camera of every stimulus, framing the signing space in a ``width`` x ``height`` pane."""
    view, focal, hw, hh = CAMERAS[CAMERA]
    v = np.asarray(view, float) / np.linalg.norm(view)
    half_h = max(hh, hw * max(height, 1) / max(width, 1))
    cam.focal_point = focal
    cam.position = tuple(np.asarray(focal) + v * half_h / np.tan(np.radians(VIEW_ANGLE / 2)))
    cam.up = (0.0, 1.0, 0.0)
    cam.view_angle = VIEW_ANGLE


class StimulusView(QWidget):
    """Plays one clip on one character; ``finished`` after each play reaches the last frame."""

    finished = Signal()

    def __init__(self, parent=None):
        super().__init__(parent)
        self.plotter = make_interactor(self, shape=(1, 1), multi_samples=1, lighting="none")
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.addWidget(self.plotter)
        self.plotter.set_background(BACKGROUND)
        add_stimulus_lights(self.plotter)
        self.actor = None
        self.pose = None
        self.fps = 30.0
        self.frame = 0
        self.playing = False
        self._clock = QElapsedTimer()
        self._timer = QTimer(self)
        self._timer.setInterval(TICK_MS)
        self._timer.timeout.connect(self._tick)
        self._place_camera()

    def set_stimulus(self, character, dof: np.ndarray, fps: float) -> None:
        """Load a clip (DOF (N, 70) radians on ``character``) and show its first frame."""
        self.stop()
        if self.actor is None or self.actor.character is not character:
            if self.actor is not None:
                self.actor.remove()
            self.actor = CharacterActor(self.plotter, character, 0, NEUTRAL_SHIRT)
            self.actor.set_markers_visible(False)
        self.pose = forward(character, dof)
        self.fps = float(fps)
        self.show_frame(0)
        self.set_blank(False)

    def play(self) -> None:
        """Play from the first frame."""
        if self.pose is None:
            return
        self.show_frame(0)
        self.playing = True
        self._clock.start()
        self._timer.start()

    def stop(self) -> None:
        self._timer.stop()
        self.playing = False

    def set_blank(self, blank: bool) -> None:
        """Hide the character (pause, between trials) or show it again."""
        if self.actor is not None:
            for a in self.actor.actors:
                a.SetVisibility(not blank)
        self.render()

    def n_frames(self) -> int:
        return 0 if self.pose is None else self.pose.points.shape[0]

    def show_frame(self, i: int) -> None:
        self.frame = min(max(int(i), 0), self.n_frames() - 1)
        p = self.pose
        self.actor.set_pose(p.rotations[self.frame], p.positions[self.frame], p.points[self.frame])
        self.render()

    def _tick(self) -> None:
        due = int(self._clock.elapsed() * self.fps / 1000.0)
        last = self.n_frames() - 1
        self.show_frame(min(due, last))
        if due >= last:
            self.stop()
            self.finished.emit()

    def _place_camera(self) -> None:
        place_stimulus_camera(self.plotter.renderer.camera, self.plotter.width(), self.plotter.height())

    def resizeEvent(self, event):
        super().resizeEvent(event)
        self._place_camera()
        self.render()

    def render(self) -> None:
        self.plotter.renderer.ResetCameraClippingRange()
        self.plotter.render()

    def grab_image(self) -> np.ndarray:
        """The pane as an RGB image (H, W, 3) uint8."""
        self.render()
        return self.plotter.screenshot(None, return_img=True)

    def close_plotter(self) -> None:
        self.stop()
        if self.actor is not None:
            self.actor.remove()
            self.actor = None
        self.plotter.close()
