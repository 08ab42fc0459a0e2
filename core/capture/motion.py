"""Motion sources that drive the emulators: a clip, a synthetic motion, a held pose.

A source maps time ``t`` (seconds since the emulator started streaming) to
one frame of DOF values ``(70,)`` in radians on the project skeleton.  Every
source starts with ``lead`` seconds of the rest pose, so a capture session can
take its rest-pose tracker alignment before the motion begins.
"""

from __future__ import annotations

import numpy as np

from ..model.skeleton import DIGITS, DOF_INDEX, N_DOF, SIDES


class Motion:
    """Base class: ``dof_at(t) -> (70,)`` radians; rest pose for ``t < lead``."""

    def __init__(self, lead: float = 0.0):
        self.lead = float(lead)

    def dof_at(self, t: float) -> np.ndarray:
        if t < self.lead:
            return np.zeros(N_DOF)
        return self._at(t - self.lead)

    def _at(self, t: float) -> np.ndarray:
        raise NotImplementedError

    def describe(self) -> dict:
        return {"kind": type(self).__name__, "lead_s": self.lead}


class HeldPose(Motion):
    """One pose held forever (calibration poses, tests)."""

    def __init__(self, dof, lead: float = 0.0):
        super().__init__(lead)
        self.dof = np.asarray(dof, dtype=np.float64).reshape(N_DOF).copy()

    def _at(self, t):
        return self.dof


class ClipMotion(Motion):
    """Play a :class:`core.model.clip.Clip`, holding each frame for ``1/fps`` (zero-order hold).

    Holding instead of interpolating means that every device record carries
    exactly one clip frame, so a captured take can be compared with the clip
    within the device resolution.  ``loop`` restarts the clip at its end,
    otherwise the last frame is held.
    """

    def __init__(self, clip, lead: float = 0.0, loop: bool = True):
        super().__init__(lead)
        self.clip, self.loop = clip, loop

    def frame_at(self, t: float) -> int:
        """Index of the clip frame shown at ``t`` (after the lead), or -1 during the lead."""
        if t < self.lead:
            return -1
        i = int(np.floor((t - self.lead) * self.clip.fps + 1e-9))
        n = self.clip.n_frames
        return i % n if self.loop else min(i, n - 1)

    def _at(self, t):
        return self.clip.dof[self.frame_at(t + self.lead)]

    def describe(self) -> dict:
        return {"kind": "clip", "gloss": self.clip.gloss, "path": self.clip.path,
                "fps": self.clip.fps, "frames": self.clip.n_frames, "loop": self.loop,
                "lead_s": self.lead}


class SyntheticMotion(Motion):
    """Smooth signing-like motion of both arms and hands within the default limits.

    Sums of sines (periods 1.3 to 4.1 s): shoulder, elbow and wrist swing, each
    finger curls with its own phase, spreads open and closed.
    """

    def __init__(self, lead: float = 0.0, speed: float = 1.0):
        super().__init__(lead)
        self.speed = float(speed)

    def _at(self, t):
        t = t * self.speed
        d = np.zeros(N_DOF)
        s = np.sin

        def put(name, deg):
            d[DOF_INDEX[name]] = np.radians(deg)

        for k, side in enumerate(SIDES):
            ph = 0.7 * k
            put(f"{side}_shoulder_flexion", 40 + 30 * s(2 * np.pi * t / 4.1 + ph))
            put(f"{side}_shoulder_abduction", 20 + 12 * s(2 * np.pi * t / 3.3 + ph))
            put(f"{side}_shoulder_rotation", 15 * s(2 * np.pi * t / 2.9 + ph))
            put(f"{side}_elbow_flexion", 70 + 35 * s(2 * np.pi * t / 2.3 + ph))
            put(f"{side}_elbow_pronation", 30 * s(2 * np.pi * t / 3.7 + ph))
            put(f"{side}_wrist_flexion", 20 * s(2 * np.pi * t / 1.9 + ph))
            put(f"{side}_wrist_deviation", -5 + 10 * s(2 * np.pi * t / 2.7 + ph))
            for j, dg in enumerate(DIGITS):
                c = 0.5 + 0.5 * s(2 * np.pi * t / 1.7 + 0.6 * j + ph)
                if dg == "thumb":
                    put(f"{side}_thumb1_roll", 5 + 40 * c)
                    put(f"{side}_thumb1_abduction", 10 + 40 * (1 - c))
                    put(f"{side}_thumb2_flexion", 35 * c)
                    put(f"{side}_thumb3_flexion", 50 * c)
                    continue
                put(f"{side}_{dg}1_flexion", 80 * c)
                put(f"{side}_{dg}2_flexion", 95 * c)
                put(f"{side}_{dg}3_flexion", 60 * c)
            spread = 0.5 + 0.5 * s(2 * np.pi * t / 2.1 + ph)
            put(f"{side}_index1_abduction", 15 * spread)
            put(f"{side}_ring1_abduction", 12 * spread)
            put(f"{side}_pinky1_abduction", 22 * spread)
        return d

    def describe(self) -> dict:
        return {"kind": "synthetic", "speed": self.speed, "lead_s": self.lead}
