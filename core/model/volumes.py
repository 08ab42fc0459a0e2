"""Body volumes of a character and the probes that can enter them
(how deep they do: :mod:`core.evaluation.penetration`).

Volumes (the shapes ``app/body_mesh.py`` draws, simplified):

* **head**: the head ellipsoid (``Character.body['head']``, skullbase frame);
* **torso**: the chest as the viewport draws it, a rounded box
  (superellipsoid |x/a|^e + |y/b|^e + |z/c|^e = 1, e = 2 / :data:`ROUNDNESS`;
  ``body['torso']`` width x depth, from below the chest joint ``vl1`` to
  just above the shoulders) riding on ``vl1``.

Probes: the 22 sensitive points of each hand and samples along every finger
segment (wrist to first joint, joint to joint, last joint to the fingertip
point; at 0, 1/3 and 2/3 of each), so a finger that passes through the head
between its sensitive points is seen.  Depth: metres along the ray from the
centre of the volume (the ellipsoid's or the rounded box's).
"""

from __future__ import annotations

import numpy as np

from .character import HAND_SET, POINT_INDEX
from .kinematics import rest_points
from .skeleton import JOINT_INDEX

_FINGERS = ("thumb", "index", "middle", "ring", "pinky")
#: roundness of the chest box (app/body_mesh.py draws it with 0.55)
ROUNDNESS = 0.55
#: where along the forearm (elbow 0 .. wrist 1) its depth in the chest is sampled
FOREARM_SAMPLES = (1.0 / 3.0, 2.0 / 3.0, 1.0)
_SAMPLES = (0.0, 1.0 / 3.0, 2.0 / 3.0)


def _segments(side: str) -> list:
    """(from, to) of every finger segment: ("j", joint) or ("p", point) ends."""
    out = []
    for k, f in enumerate(_FINGERS):
        chain = [("j", f"{side}_wrist")] + [("j", f"{side}_{f}{i}") for i in (1, 2, 3)]
        chain.append(("p", f"{side}_carpal_distal_phalanx_{k + 1}_tip"))
        out += list(zip(chain[:-1], chain[1:]))
    return out


def _probe_index():
    """Indices into [joint positions, sensitive points] of every finger segment's two ends,
    both hands, in :func:`_segments` order (joints first, then points offset by the joints)."""
    ends = []
    for side in ("l", "r"):
        for seg in _segments(side):
            ends.append([JOINT_INDEX[n] if k == "j" else len(JOINT_INDEX) + POINT_INDEX[n] for k, n in seg])
    a, b = np.array(ends).T
    return a, b


_SEG_A, _SEG_B = _probe_index()
_HANDS = np.concatenate([HAND_SET["l"], HAND_SET["r"]])


def hand_probes(pose) -> np.ndarray:
    """(N, P, 3) probe points of both hands: sensitive points and finger segment samples
    (every segment's samples together, :data:`_SAMPLES`), metres."""
    x = np.concatenate([pose.positions, pose.points], axis=1)
    pa, pb = x[:, _SEG_A, None], x[:, _SEG_B, None]                   # (N, S, 1, 3)
    t = np.asarray(_SAMPLES)[:, None]
    seg = (pa + t * (pb - pa)).reshape(x.shape[0], -1, 3)
    return np.concatenate([pose.points[:, _HANDS], seg], axis=1)


def torso_box(character):
    """Centre (3,) in the vl1 joint's frame at rest, and half extents (3,), metres."""
    from .kinematics import forward
    P = forward(character, np.zeros((1, 70)), joints_only=True).positions[0]
    pts = rest_points(character)
    J = JOINT_INDEX
    stature = float(pts[POINT_INDEX["skull_vertex_pt"]][1])
    scale = stature / 1.75 if stature > 0.3 else 1.0
    torso = character.body.get("torso", {})
    sl, sr = P[J["l_shoulder"]], P[J["r_shoulder"]]
    sw = float(np.linalg.norm(sl - sr))
    width = float(torso.get("width", 1.05 * sw))
    depth = float(torso.get("depth", 0.125 * stature))
    root, chest = P[J["HumanoidRoot"]], P[J["vl1"]]
    belly = max(chest[1] - root[1], 0.05)
    top, bottom = 0.5 * (sl[1] + sr[1]) + 0.025 * scale, chest[1] - 0.45 * belly
    centre = np.array([0.0, 0.5 * (top + bottom), 0.5 * (sl[2] + sr[2])])
    return centre - chest, np.array([0.5 * width, 0.5 * (top - bottom), 0.5 * depth])


def rounded_box_depth(x, half, roundness: float = ROUNDNESS) -> np.ndarray:
    """How deep points ``x`` (..., 3), in the box's frame, lie inside the rounded box, along the ray from its centre.

    Only points inside the box's bounding box (|x| < half on every axis) can be
    inside the rounded box; the others are 0 without the powers.
    """
    x = np.asarray(x, dtype=np.float64)
    out = np.zeros(x.shape[:-1])
    inside = np.all(np.abs(x) < half, axis=-1)
    xi = x[inside]
    F = np.sum(np.abs(xi / half) ** (2.0 / roundness), axis=-1)
    s = F ** (roundness / 2.0)                      # F(t x) = t^(2/r) F(x): the surface is at t = 1 / s
    r = np.linalg.norm(xi, axis=-1)
    out[inside] = np.where(s < 1.0, r * (1.0 / np.maximum(s, 1e-9) - 1.0), 0.0)
    return out
