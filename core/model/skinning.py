"""Linear blend skinning, vectorised with numpy.

The glTF skinning ``v_f = sum_k w_k G_k(f) IBM_k v_bind`` (the bind-space vertex, each
influence's joint world matrix ``G_k(f)`` and inverse bind matrix ``IBM_k``) written on the
rest pose: with ``D_k(f) = G_k(f) G_k(rest)^-1`` (:func:`deltas`) and ``u_k = G_k(rest)
IBM_k v_bind``, where influence k alone puts the vertex in the rest pose,
``v_f = sum_k w_k D_k(f) u_k``.  The rest vertex is ``v_rest = sum_k w_k u_k``; where the bind
pose is the rest pose (``G_k(rest) IBM_k`` the same for a vertex's influences) every
``u_k`` is ``v_rest`` and the blend is ``(sum_k w_k D_k(f)) v_rest``, one blended 3x4 matrix
per vertex.  Elsewhere (an avatar whose hands are bound in another pose than its rest) each
influence keeps its own ``u_k`` in :class:`Skinner`'s one sparse product, at no extra cost
per frame.  Works on any object with ``meshes`` (``vertices``, ``joints``, ``weights`` and,
optionally, ``bound``: the ``u_k``, (V, 4, 3)) and ``world``/``joints`` (rest world
matrices of the nodes, node index per skin joint), such as a
:class:`core.formats.gltf.reader.Avatar`.
"""

from __future__ import annotations

import numpy as np

#: influences whose rest position is within this fraction of the mesh's extent of the
#: blended rest vertex are taken as equal to it (float32 inverse bind matrices of a mesh
#: bound in its rest pose differ by rounding, about 1e-7 of it)
BIND_TOL = 1e-6


def deltas(rest_world, world) -> np.ndarray:
    """(F, J, 4, 4) ``world @ inv(rest_world)`` for world (F, J, 4, 4), rest (J, 4, 4)."""
    return np.asarray(world) @ np.linalg.inv(np.asarray(rest_world))[None]


class Skinner:
    """Rest ``vertices`` (V, 3) with ``joints``/``weights`` (V, 4) skinned again and again.

    ``v_f = sum_k w_k [R_k | t_k] (u_k, 1)`` is linear in the joints' 3x4 matrices, so the
    weights times each influence's homogeneous rest position are laid out once as one
    sparse (V, 4J) matrix (zero weights left out) and a frame is a single sparse product
    with the (4J, 3) stack of the transposed matrices: about a third of the time of
    blending each vertex's matrix and then applying it (a 30,000-triangle avatar in well
    under 1 ms).

    ``bound`` (V, 4, 3), optional: per influence, where its joint alone puts the vertex in
    the rest pose (``G_k(rest) IBM_k v_bind``, in the same axes as ``vertices``, as
    :attr:`core.formats.gltf.reader.Mesh.bound`); None: the bind pose is the rest pose.
    Where it differs from the vertex, a second sparse product per frame adds
    ``sum_k w_k R_k (u_k - v)`` (see the module docstring), so the result is the glTF
    skinning."""

    def __init__(self, vertices, joints, weights, n_joints=None, bound=None):
        from scipy import sparse
        self.V = np.asarray(vertices, float)
        joints = np.asarray(joints, dtype=np.int64)
        weights = np.asarray(weights, float)
        n = len(self.V)
        K = int(n_joints if n_joints is not None else (joints.max() + 1 if joints.size else 1))
        self.n_joints = K
        U = np.broadcast_to(self.V[:, None, :], joints.shape + (3,))
        self.B = None          # (vertex, influence) indices whose rest position is their own
        if bound is not None and n:
            bound = np.asarray(bound, float)
            d = bound - self.V[:, None, :]                               # (V, 4, 3)
            extent = float(np.ptp(self.V, axis=0).max()) if n > 1 else 0.0
            tol = BIND_TOL * max(extent, float(np.abs(self.V).max()), 1e-12)
            differs = (np.abs(d).max(axis=2) > tol) & (weights != 0)
            if differs.any():
                U = np.where(differs[..., None], bound, U)
                self.B = np.nonzero(differs)
        vert, inf = np.nonzero(weights != 0)
        Uh = np.hstack([U[vert, inf], np.ones((len(vert), 1))])
        rows = np.repeat(vert, 4)
        cols = (joints[vert, inf][:, None] * 4 + np.arange(4)).ravel()
        vals = (weights[vert, inf][:, None] * Uh).ravel()
        self.Q = sparse.csr_matrix((vals, (rows, cols)), shape=(n, 4 * K))

    def pose(self, D) -> np.ndarray:
        """(V, 3) for one frame's joint deltas ``D`` (J, 4, 4)."""
        D = np.asarray(D, float)[: self.n_joints, :3, :]
        return np.asarray(self.Q @ D.transpose(0, 2, 1).reshape(-1, 3))


def blend(vertices, joints, weights, D, bound=None) -> np.ndarray:
    """(F, V, 3) skinned positions: rest ``vertices`` (V, 3), ``joints``/``weights`` (V, 4),
    per-frame joint deltas ``D`` (F, J, 4, 4); ``bound`` as for :class:`Skinner`."""
    D = np.asarray(D)
    sk = Skinner(vertices, joints, weights, D.shape[1], bound)
    return np.stack([sk.pose(d) for d in D]) if len(D) else np.zeros((0, len(sk.V), 3))


def skin(avatar, world, frames=None) -> np.ndarray:
    """All meshes of ``avatar`` skinned by the joints' world matrices ``world``
    (F, J, 4, 4) (J: ``avatar.joints``' order): (F', V, 3), the meshes' vertices
    concatenated; ``frames``: which frames (default all).  The glTF skinning
    ``sum_k w_k G_k IBM_k v_bind`` of each mesh, whatever its bind pose."""
    W = np.asarray(world)
    if frames is not None:
        W = W[list(frames)]
    D = deltas(avatar.world[avatar.joints], W)
    parts = [blend(m.vertices, m.joints, m.weights, D, getattr(m, "bound", None))
             for m in avatar.meshes]
    return np.concatenate(parts, axis=1) if parts else np.zeros((W.shape[0], 0, 3))
