"""Simulated "raw capture" versions of clips: glove and tracker noise, drift, dropped samples.

What a data glove plus position tracker delivers before cleanup (Ge et al.
2005, section 3: "the captured data usually have many noises"), simulated on
an authored clip, seeded so that the output is reproducible:

* tracker (shoulder, elbow, wrist DOF): white noise (``tracker_noise_deg``)
  and a slow drift, a random walk smoothed over about half a second and
  scaled to at most ``tracker_drift_deg``;
* glove (the 25 finger DOF of each hand): a per-sensor gain error
  (``glove_gain``) and offset (``glove_offset_deg``), white noise
  (``glove_noise_deg``) and quantisation to ``glove_step_deg`` (an 8-bit
  sensor over its range);
* dropped samples: about ``drop_rate`` of the frames, singly and in short
  bursts, repeat the last good sample (sample-and-hold, as drivers do); their
  indices are listed in ``extra["raw"]["dropped_frames"]`` (at least one
  dropout per clip).

Raw clips may leave the joint limits; that is what cleanup tools are for.
"""

from __future__ import annotations

import zlib
from dataclasses import asdict, dataclass

import numpy as np

from ..model.clip import Clip
from ..model.skeleton import DOF_NAMES, hand_dofs


@dataclass(frozen=True)
class RawNoise:
    """Parameters of the simulated capture noise (degrees, fractions)."""

    tracker_noise_deg: float = 0.6
    tracker_drift_deg: float = 2.5
    glove_noise_deg: float = 2.0
    glove_gain: float = 0.08
    glove_offset_deg: float = 4.0
    glove_step_deg: float = 1.0
    drop_rate: float = 0.04


def seed_for(gloss: str) -> int:
    """The stable seed of a word's raw version (CRC-32 of its gloss)."""
    return zlib.crc32(gloss.encode("utf-8"))


def raw_capture(clip: Clip, noise: RawNoise = RawNoise(), seed: int | None = None) -> Clip:
    """A noisy, drifting copy of ``clip`` with dropped samples, as a glove and tracker would record it."""
    seed = seed_for(clip.gloss) if seed is None else seed
    rng = np.random.default_rng(seed)
    n = clip.n_frames
    q = np.degrees(clip.dof)
    out = q.copy()
    hand = np.array(hand_dofs("l") + hand_dofs("r"))
    arm = np.array([i for i, d in enumerate(DOF_NAMES)
                    if d[:2] in ("l_", "r_") and any(k in d for k in ("shoulder", "elbow", "wrist"))])
    # tracker: white noise + smoothed random-walk drift
    walk = np.cumsum(rng.normal(size=(n, arm.size)), axis=0)
    k = max(1, int(round(0.5 * clip.fps)))
    kernel = np.ones(k) / k
    walk = np.apply_along_axis(lambda c: np.convolve(c, kernel, mode="same"), 0, walk)
    peak = np.maximum(np.abs(walk).max(axis=0), 1e-9)
    drift = walk / peak * noise.tracker_drift_deg * rng.uniform(0.3, 1.0, size=arm.size)
    out[:, arm] += drift + rng.normal(scale=noise.tracker_noise_deg, size=(n, arm.size))
    # glove: gain, offset, noise, quantisation
    gain = 1.0 + rng.uniform(-noise.glove_gain, noise.glove_gain, size=hand.size)
    offset = rng.uniform(-noise.glove_offset_deg, noise.glove_offset_deg, size=hand.size)
    g = out[:, hand] * gain + offset + rng.normal(scale=noise.glove_noise_deg, size=(n, hand.size))
    out[:, hand] = np.round(g / noise.glove_step_deg) * noise.glove_step_deg
    # dropped samples: sample-and-hold, singles and bursts of 2-4 frames
    dropped = set()
    f = 1
    while f < n:
        if rng.random() < noise.drop_rate:
            length = 1 if rng.random() < 0.6 else int(rng.integers(2, 5))
            dropped.update(range(f, min(n, f + length)))
            f += length
        f += 1
    if not dropped and n > 2:          # every raw clip shows at least one dropout
        f = int(rng.integers(1, n - 1))
        dropped.update(range(f, min(n, f + 2)))
    for f in sorted(dropped):
        out[f] = out[f - 1]
    raw = clip.copy(dof=np.radians(out), provenance={
        "kind": "captured", "simulated": True, "from": clip.gloss,
        "generator": "core.authoring.raw", "parent": clip.provenance})
    raw.extra = {"raw": {"seed": int(seed), "noise": asdict(noise),
                         "dropped_frames": sorted(dropped)}}
    return raw
