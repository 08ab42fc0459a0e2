"""Root motion: the pelvis's translation and rotation, kept beside the 70 DOF in ``Clip.root``.

``Clip.root`` is None (the pelvis stands still, as in every clip made here)
or an (N, 6) array: columns 0-2 the pelvis displacement in metres, in our
world axes (Y up, facing +Z), from its rest position ``character.offsets[0]``;
columns 3-5 the pelvis world rotation as a rotation vector (radians).  The
world position of any point ``p`` computed by :func:`core.model.kinematics.forward`
(which keeps the pelvis fixed) is then::

    R(root[:, 3:]) @ (p - offsets[0]) + offsets[0] + root[:, :3]

(:func:`apply_root`).  For an imported third-party BVH the displacement is
taken from the first frame (a take that starts 3 m from the origin starts at
our rest place); for our own files from the rest position, as written.
Retargeting scales the displacement by the ratio of the target's hip height to
the source's (a step stays a step for a taller or shorter character) and keeps
the rotation (:func:`carry_root`).
"""

from __future__ import annotations

import numpy as np

from .characters import get_character
from .transforms import matrix_from_rotvec, rotvec_from_matrix

#: below this (metres / radians) on every frame the root is "not moving" and stored as None
STILL = 1e-9


def root_from_world(R, X, ref=None):
    """(N, 6) root motion from pelvis world rotations R (N, 3, 3) and positions X (N, 3),
    metres; displacement from ``ref`` (default: the first frame).  None when still."""
    X = np.asarray(X, float)
    t = X - (X[0] if ref is None else np.asarray(ref, float))
    rv = rotvec_from_matrix(np.asarray(R, float)).reshape(-1, 3)
    if np.abs(t).max(initial=0.0) < STILL and np.abs(rv).max(initial=0.0) < STILL:
        return None
    return np.concatenate([t, rv], axis=1)


def root_summary(root) -> dict | None:
    """Largest displacement (m) and turn (degrees) of a root track, for reports."""
    if root is None:
        return None
    return {"max_translation_m": round(float(np.linalg.norm(root[:, :3], axis=1).max()), 5),
            "max_rotation_deg": round(float(np.degrees(np.linalg.norm(root[:, 3:], axis=1).max())), 3)}


def root_transform(root, n: int) -> tuple:
    """(R (N, 3, 3), t (N, 3)) of a root track (identity and zero when None)."""
    if root is None:
        return np.broadcast_to(np.eye(3), (n, 3, 3)), np.zeros((n, 3))
    return matrix_from_rotvec(root[:, 3:]).reshape(-1, 3, 3), root[:, :3]


def apply_root(root, positions, pelvis) -> np.ndarray:
    """World positions (N, K, 3) of points computed with the pelvis fixed at ``pelvis`` (3,)."""
    P = np.asarray(positions, float)
    R, t = root_transform(root, P.shape[0])
    return np.einsum("nab,nkb->nka", R, P - pelvis) + pelvis + t[:, None]


def hip_height(character) -> float:
    """Pelvis height above the floor (m): the root offset's vertical component."""
    return float(character.offsets[0][1])


def carry_root(clip, source_clip, source, target):
    """Give ``clip`` (retargeted onto ``target``) the source clip's root motion, the
    displacement scaled by ``hip_height(target) / hip_height(source)``.  Returns ``clip``.

    ``source`` and ``target``: characters, or names/files for
    :func:`core.model.characters.get_character`.  Called by :func:`core.retarget.retarget_steps`
    (so :func:`core.retarget.retarget` and the app keep root motion)."""
    root = getattr(source_clip, "root", None)
    if root is None or clip.n_frames != root.shape[0]:
        return clip
    hs, ht = (hip_height(c if hasattr(c, "offsets") else get_character(c)) if c is not None else 0.0
              for c in (source, target))
    k = ht / hs if hs > 1e-6 and ht > 1e-6 else 1.0
    out = root.copy()
    out[:, :3] *= k
    clip.root = out
    return clip
