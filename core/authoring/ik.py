"""Placing a named sensitive point of a hand at a world target (authoring IK).

Authoring uses the engine's own analytic arm IK,
:func:`core.retarget.armik.reach`: ``reach(character, q, side, point, target,
hand_rotation=None) -> (q_new, ok)`` with ``q`` (70,) radians, ``point`` a
sensitive point of that side's hand, ``target`` world xyz in metres and
``hand_rotation`` the desired world rotation of the wrist frame (3x3, columns
= the wrist frame's axes in world coordinates).  This module adds
:func:`hand_rotation`, which builds that rotation from where the fingers
point and which way the palm faces.
"""

from __future__ import annotations

import numpy as np

from ..retarget.armik import reach
from ..model.transforms import normalize

#: local axes of the wrist frame: fingers point along -Y; the palm faces -X (left) / +X (right)
FINGERS_LOCAL = np.array([0.0, -1.0, 0.0])
PALM_LOCAL = {"l": np.array([-1.0, 0.0, 0.0]), "r": np.array([1.0, 0.0, 0.0])}


def hand_rotation(side: str, fingers, palm) -> np.ndarray:
    """World rotation of the wrist frame with the fingers along ``fingers`` and the palm facing ``palm``.

    Both are world directions (need not be unit or orthogonal; ``palm`` is
    orthogonalised against ``fingers``).  E.g. ``hand_rotation('r', (0, 1, 0),
    (0, 0, 1))``: right hand, fingers up, palm facing forward (+Z).
    """
    f = normalize(np.asarray(fingers, dtype=np.float64))
    p = np.asarray(palm, dtype=np.float64)
    p = normalize(p - np.dot(p, f) * f)
    world = np.stack([f, p, np.cross(f, p)], axis=1)
    fl, pl = FINGERS_LOCAL, PALM_LOCAL[side]
    local = np.stack([fl, pl, np.cross(fl, pl)], axis=1)
    return world @ local.T


__all__ = ["reach", "hand_rotation", "FINGERS_LOCAL", "PALM_LOCAL"]
