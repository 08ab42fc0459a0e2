"""Scale-normalised per-frame features of a clip, for the recognizer.

For each relation of :data:`core.retarget.analysis.RELATIONS` (two hands,
right hand-head, left hand-head), computed on the clip's own character:

* ``closeness``: g = 1 - exp(-d / s) of the key distance d1 in hand lengths
  of that character (``s`` = :data:`CLOSENESS_SCALE`): 0 when touching, 0.23
  at 5 mm, 0.8 at 3 cm and practically 1 beyond 10 cm on Joe -- the scale of
  "does the hand touch, and where" that carries meaning, independent of the
  character's size; distances between far-apart hands do not count;
* ``key_a`` / ``key_b``: the key pair's point indices (which hand point, which
  head point or which point of the other hand).

Per hand: the 25 finger DOF (radians; hand shape) and the unit directions of
the fingers and of the palm normal in the head frame (orientation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kinematics import forward
from ..retarget.analysis import RELATIONS, analyse
from ..skeleton import JOINT_INDEX, hand_dofs

#: decay length of closeness, hand lengths (1.9 cm on Joe)
CLOSENESS_SCALE = 0.1
_HAND_DOF = np.array(hand_dofs("r") + hand_dofs("l"))
_FINGERS = np.array([0.0, -1.0, 0.0])
_PALM = {"l": np.array([-1.0, 0.0, 0.0]), "r": np.array([1.0, 0.0, 0.0])}


@dataclass
class Features:
    """Features of N frames; relations in ``RELATIONS`` order."""

    closeness: np.ndarray   # (N, 3) in [0, 1)
    key_a: np.ndarray       # (N, 3) int point indices
    key_b: np.ndarray       # (N, 3) int
    shape: np.ndarray       # (N, 50) finger DOF, right then left, radians
    orient: np.ndarray      # (N, 12) fingers and palm directions of right and left hands (head frame)

    @property
    def n(self) -> int:
        return int(self.closeness.shape[0])


def clip_features(clip, character, step: int = 1) -> Features:
    """Features of every ``step``-th frame of ``clip`` on ``character``."""
    dof = clip.dof[::step]
    pose = forward(character, dof)
    h = character.hand_length()
    tr = analyse(pose.points, h)
    d = np.stack([tr[r].d1 for r in RELATIONS], axis=1) / h
    d = np.where(np.isfinite(d), d, 1e3)
    closeness = 1.0 - np.exp(-d / CLOSENESS_SCALE)
    ka = np.stack([tr[r].key_a for r in RELATIONS], axis=1)
    kb = np.stack([tr[r].key_b for r in RELATIONS], axis=1)
    Rh = pose.rotations[:, JOINT_INDEX["skullbase"]]
    ori = []
    for side in ("r", "l"):
        Rw = pose.rotations[:, JOINT_INDEX[f"{side}_wrist"]]
        for loc in (_FINGERS, _PALM[side]):
            ori.append(np.einsum("nji,njk,k->ni", Rh, Rw, loc))
    return Features(closeness=closeness, key_a=ka, key_b=kb, shape=dof[:, _HAND_DOF],
                    orient=np.concatenate(ori, axis=1))
