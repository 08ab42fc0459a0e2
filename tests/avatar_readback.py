"""Test-side reading of an exported glTF animation with pygltflib: node world matrices per
frame (the keys, LINEAR channels sampled at their own times)."""

from __future__ import annotations

import numpy as np
import pygltflib as G


def _acc(g, blob, k):
    a = g.accessors[k]
    v = g.bufferViews[a.bufferView]
    n = {"SCALAR": 1, "VEC3": 3, "VEC4": 4, "MAT4": 16}[a.type]
    off = (v.byteOffset or 0) + (a.byteOffset or 0)
    return np.frombuffer(blob, "<f4", a.count * n, off).reshape(a.count, n).astype(float)


def _q(q):
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def animated_world(path, animation=0):
    """(node names, world matrices (F, nodes, 4, 4)) of ``path``'s animation's keys."""
    g = (G.GLTF2().load_json(str(path)) if str(path).lower().endswith(".gltf")
         else G.GLTF2().load_binary(str(path)))
    blob = g.binary_blob()
    N = len(g.nodes)
    an = g.animations[animation]
    F = len(_acc(g, blob, an.samplers[0].input))
    T = np.zeros((F, N, 3))
    R = np.tile(np.eye(3), (F, N, 1, 1))
    S = np.ones((F, N, 3))
    for i, nd in enumerate(g.nodes):
        if nd.matrix:
            M = np.array(nd.matrix).reshape(4, 4).T
            T[:, i] = M[:3, 3]
            s = np.linalg.norm(M[:3, :3], axis=0)
            R[:, i] = M[:3, :3] / s
            S[:, i] = s
            continue
        if nd.translation:
            T[:, i] = nd.translation
        if nd.rotation:
            R[:, i] = _q(nd.rotation)
        if nd.scale:
            S[:, i] = nd.scale
    for ch in an.channels:
        out = _acc(g, blob, an.samplers[ch.sampler].output)
        k = ch.target.node
        if ch.target.path == "translation":
            T[:, k] = out
        elif ch.target.path == "rotation":
            R[:, k] = np.stack([_q(q / np.linalg.norm(q)) for q in out])
        elif ch.target.path == "scale":
            S[:, k] = out
    L = np.zeros((F, N, 4, 4))
    L[..., :3, :3] = R * S[..., None, :]
    L[..., :3, 3] = T
    L[..., 3, 3] = 1
    parent = {c: i for i, nd in enumerate(g.nodes) for c in (nd.children or [])}
    W = np.zeros_like(L)
    done = set()

    def world(i):
        if i in done:
            return W[:, i]
        p = parent.get(i)
        W[:, i] = L[:, i] if p is None else world(p) @ L[:, i]
        done.add(i)
        return W[:, i]

    for i in range(N):
        world(i)
    return [nd.name for nd in g.nodes], W
