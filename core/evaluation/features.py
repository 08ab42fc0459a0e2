"""Per-frame features of a clip for the recognizer, each on the scale of the body part it concerns.

For each relation of :data:`core.retarget.analysis.RELATIONS` (two hands,
right hand-head, left hand-head), computed on the clip's own character:

* ``closeness``: g = 1 - exp(-d / s) of the key distance d1 in the unit of
  the relation (:func:`relation_units`): hand lengths for the two hands,
  *head radii* (the mean radius of the head ellipsoid) for a hand and the
  head.  ``s`` = :data:`CLOSENESS_SCALE` hand lengths (1.9 cm on Joe) or
  :data:`HEAD_CLOSENESS_SCALE` head radii (1.9 cm on Joe): 0 when touching,
  0.23 at 5 mm, 0.8 at 3 cm and practically 1 beyond 10 cm on Joe.  How far
  a finger stops from the forehead is judged against the size of the head,
  not of the hand: a child's hand is two thirds of Joe's, her head 94 % of
  his, and the engine keeps the key vector in metres; measured in hand
  lengths a 3 cm near miss on her looked like a 4.5 cm one on Joe.
* ``key_a`` / ``key_b``: the key pair's point indices (which hand point, which
  head point or which point of the other hand).

Per hand: the 25 finger DOF (radians; hand shape) and the unit directions of
the fingers and of the palm normal in the head frame (orientation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.kinematics import forward
from ..retarget.analysis import RELATIONS, analyse
from ..model.skeleton import JOINT_INDEX, hand_dofs
from .kernels import relative_direction

#: decay length of closeness between the hands, hand lengths (1.9 cm on Joe)
CLOSENESS_SCALE = 0.1
#: decay length of closeness of a hand to the head, mean head radii (1.9 cm on Joe)
HEAD_CLOSENESS_SCALE = 0.19
_HAND_DOF = np.array(hand_dofs("r") + hand_dofs("l"))
_FINGERS = np.array([0.0, -1.0, 0.0])
_PALM = {"l": np.array([-1.0, 0.0, 0.0]), "r": np.array([1.0, 0.0, 0.0])}
FIELDS = ("closeness", "key_a", "key_b", "shape", "orient")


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


def relation_units(character) -> np.ndarray:
    """(3,) metres per unit of each relation, ``RELATIONS`` order, times its decay length.

    Two hands: CLOSENESS_SCALE hand lengths; a hand and the head:
    HEAD_CLOSENESS_SCALE mean head radii.
    """
    head = float(np.mean(character.body["head"]["radii"]))
    h = character.hand_length()
    return np.array([CLOSENESS_SCALE * h, HEAD_CLOSENESS_SCALE * head, HEAD_CLOSENESS_SCALE * head])


def clip_features(clip, character, step: int = 1) -> Features:
    """Features of every ``step``-th frame of ``clip`` on ``character``."""
    dof = clip.dof[::step]
    pose = forward(character, dof)
    return pose_features(dof, pose, analyse(pose.points, character.hand_length()), character)


def pose_features(dof, pose, tracks, character, step: int = 1, units=None) -> Features:
    """:func:`clip_features` from the clip's pose on ``character`` (``forward``) and its
    analysis (``analyse``, any influence: only key pairs and d1 are used), every
    ``step``-th frame, when the caller has them already; ``units``: the character's
    :func:`relation_units`, when the caller has them."""
    sl = slice(None, None, step)
    units = units if units is not None else relation_units(character)
    d = np.stack([tr.d1[sl] for tr in (tracks[r] for r in RELATIONS)], axis=1) / units
    d = np.where(np.isfinite(d), d, 1e4)
    ka = np.stack([tracks[r].key_a[sl] for r in RELATIONS], axis=1)
    kb = np.stack([tracks[r].key_b[sl] for r in RELATIONS], axis=1)
    rot = pose.rotations[sl]
    Rh = rot[:, JOINT_INDEX["skullbase"]]
    ori = []
    for side in ("r", "l"):
        Rw = rot[:, JOINT_INDEX[f"{side}_wrist"]]
        for loc in (_FINGERS, _PALM[side]):
            ori.append(relative_direction(Rh, Rw, loc))
    return Features(closeness=1.0 - np.exp(-d), key_a=ka, key_b=kb,
                    shape=dof[sl][:, _HAND_DOF], orient=np.concatenate(ori, axis=1))
