"""A synthetic sign-like clip (right index finger to the eye) for the benchmark and screenshots.

Used when no sign library is installed; it is authored motion, not captured
data, and says so in its provenance.
"""

from __future__ import annotations

import numpy as np

from core.model.clip import Clip
from core.model.skeleton import N_DOF, dof

#: keyframes: time fraction -> {DOF name: degrees}
_KEYS = [
    (0.0, {}),
    (0.45, {"r_shoulder_flexion": 55, "r_shoulder_abduction": 12, "r_shoulder_rotation": 35,
            "r_elbow_flexion": 125, "r_elbow_pronation": -20, "r_wrist_flexion": 10,
            "l_shoulder_flexion": 25, "l_elbow_flexion": 80, "l_shoulder_rotation": 30}),
    (0.7, {"r_shoulder_flexion": 62, "r_shoulder_abduction": 15, "r_shoulder_rotation": 40,
           "r_elbow_flexion": 135, "r_elbow_pronation": -25, "r_wrist_flexion": 15,
           "l_shoulder_flexion": 25, "l_elbow_flexion": 85, "l_shoulder_rotation": 30}),
    (1.0, {}),
]
_FIST = {f"r_{d}{k}_flexion": a for d in ("middle", "ring", "pinky") for k, a in ((1, 80), (2, 95), (3, 60))}
_FIST.update({"r_thumb1_flexion": 30, "r_thumb2_flexion": 30, "r_thumb3_flexion": 40, "r_thumb1_abduction": 20})


def demo_clip(n_frames: int = 90, fps: float = 30.0) -> Clip:
    """Right hand raised to the face, index finger pointing at the eye, and back down."""
    t = np.linspace(0.0, 1.0, n_frames)
    q = np.zeros((n_frames, N_DOF))
    names = sorted({k for _, d in _KEYS for k in d})
    for name in names:
        xs = [k for k, _ in _KEYS]
        ys = [d.get(name, 0.0) for _, d in _KEYS]
        q[:, dof(name)] = np.radians(np.interp(t, xs, ys))
    ramp = np.clip(np.interp(t, [0.0, 0.3, 0.8, 1.0], [0.0, 1.0, 1.0, 0.0]), 0, 1)
    for name, deg in _FIST.items():
        q[:, dof(name)] = np.radians(deg) * ramp
    # smooth the keyframe corners
    kernel = np.hanning(9)
    kernel /= kernel.sum()
    pad = np.pad(q, ((4, 4), (0, 0)), mode="edge")
    q = np.stack([np.convolve(pad[:, c], kernel, mode="valid") for c in range(N_DOF)], axis=1)
    return Clip(dof=q, fps=fps, gloss="DEMO-EYE", meaning="pointing at the eye (synthetic demo)",
                contact_class="hand-head", character="Joe",
                provenance={"kind": "authored", "note": "synthetic demo clip from app.demo_clip"})
