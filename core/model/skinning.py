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
    """Rest ``vertices`` (V, 3) with ``joints``/``weights`` (V, 4) skinned again and again.

    ``v_f = sum_k w_k [R_k | t_k] (v, 1)`` is linear in the joints' 3x4 matrices, so the
    weights times the homogeneous rest vertex are laid out once as one sparse (V, 4J)
    matrix (zero weights left out) and a frame is a single sparse product with the
    (4J, 3) stack of the transposed matrices: about a third of the time of blending each
    vertex's matrix and then applying it (a 30,000-triangle avatar in well under 1 ms)."""

    def __init__(self, vertices, joints, weights, n_joints=None):
        from scipy import sparse
        self.V = np.asarray(vertices, float)
        joints = np.asarray(joints, dtype=np.int64)
        weights = np.asarray(weights, float)
        n = len(self.V)
        K = int(n_joints if n_joints is not None else (joints.max() + 1 if joints.size else 1))
        self.n_joints = K
        keep = weights != 0
        vert = np.broadcast_to(np.arange(n)[:, None], joints.shape)[keep]
        Vh = np.hstack([self.V, np.ones((n, 1))])
        rows = np.repeat(vert, 4)
        cols = (joints[keep][:, None] * 4 + np.arange(4)).ravel()
        vals = (weights[keep][:, None] * Vh[vert]).ravel()
        self.Q = sparse.csr_matrix((vals, (rows, cols)), shape=(n, 4 * K))

    def pose(self, D) -> np.ndarray:
        """(V, 3) for one frame's joint deltas ``D`` (J, 4, 4)."""
        D = np.asarray(D, float)[: self.n_joints, :3, :]
        return np.asarray(self.Q @ D.transpose(0, 2, 1).reshape(-1, 3))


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
