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


class Skinner:
    """Rest ``vertices`` (V, 3) with ``joints``/``weights`` (V, 4) skinned again and again:
    the weights as a sparse (V, J) matrix, so a frame is one sparse product giving every
    vertex's blended 3x4 matrix, then one matrix-vector product per vertex."""

    def __init__(self, vertices, joints, weights, n_joints=None):
        from scipy import sparse
        self.V = np.asarray(vertices, float)
        joints = np.asarray(joints, dtype=np.int64)
        weights = np.asarray(weights, float)
        n = len(self.V)
        K = int(n_joints if n_joints is not None else (joints.max() + 1 if joints.size else 1))
        rows = np.repeat(np.arange(n), joints.shape[1])
        self.S = sparse.csr_matrix((weights.ravel(), (rows, joints.ravel())), shape=(n, K))

    def pose(self, D) -> np.ndarray:
        """(V, 3) for one frame's joint deltas ``D`` (J, 4, 4)."""
        D = np.asarray(D)
        M = np.asarray(self.S @ D[: self.S.shape[1], :3, :].reshape(-1, 12)).reshape(-1, 3, 4)
        return np.einsum("vij,vj->vi", M[..., :3], self.V) + M[..., 3]


def blend(vertices, joints, weights, D) -> np.ndarray:
    """(F, V, 3) skinned positions: rest ``vertices`` (V, 3), ``joints``/``weights`` (V, 4),
    per-frame joint deltas ``D`` (F, J, 4, 4)."""
    D = np.asarray(D)
    sk = Skinner(vertices, joints, weights, D.shape[1])
    return np.stack([sk.pose(d) for d in D]) if len(D) else np.zeros((0, len(sk.V), 3))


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
