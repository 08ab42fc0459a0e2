"""Linear blend skinning, vectorised with numpy.

``v_f = sum_k w_k D_{j_k}(f) v_rest`` with ``D_j(f) = G_j(f) G_j(rest)^-1``: the rest
vertices (world) moved by each joint's world matrix relative to its rest matrix.  Works on
any object with ``meshes`` (``vertices``, ``joints``, ``weights``) and ``world``/``joints``
(rest world matrices of the nodes, node index per skin joint), such as a
:class:`core.formats.gltf.reader.Avatar`.
"""

from __future__ import annotations

import numpy as np


def deltas(rest_world, world) -> np.ndarray:
    """(F, J, 4, 4) ``world @ inv(rest_world)`` for world (F, J, 4, 4), rest (J, 4, 4)."""
    return np.asarray(world) @ np.linalg.inv(np.asarray(rest_world))[None]


def blend(vertices, joints, weights, D) -> np.ndarray:
    """(F, V, 3) skinned positions: rest ``vertices`` (V, 3), ``joints``/``weights`` (V, 4),
    per-frame joint deltas ``D`` (F, J, 4, 4)."""
    V = np.asarray(vertices, float)
    M = np.einsum("vk,fvkab->fvab", weights, D[:, joints])        # (F, V, 4, 4)
    return np.einsum("fvab,vb->fva", M[..., :3, :3], V) + M[..., :3, 3]


def skin(avatar, world, frames=None) -> np.ndarray:
    """All meshes of ``avatar`` skinned by the joints' world matrices ``world``
    (F, J, 4, 4) (J: ``avatar.joints``' order): (F', V, 3), the meshes' vertices
    concatenated; ``frames``: which frames (default all)."""
    W = np.asarray(world)
    if frames is not None:
        W = W[list(frames)]
    D = deltas(avatar.world[avatar.joints], W)
    parts = [blend(m.vertices, m.joints, m.weights, D) for m in avatar.meshes]
    return np.concatenate(parts, axis=1) if parts else np.zeros((W.shape[0], 0, 3))
