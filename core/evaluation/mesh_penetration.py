"""Contacts and penetration on an avatar's own mesh: how deep the hand points enter the
avatar's head and torso surface, frame by frame.

The head's triangles (those skinned mostly to the head bone and the bones below it) and
the torso's (the spine bones, not the arms, neck or head) are posed per frame by linear
blend skinning (:mod:`core.model.skinning`) with the joint matrices of the clip on the
avatar (:func:`core.formats.gltf.export.node_matrices`, the ones the exported animation
holds).  The signed distance of a point: its distance to the nearest triangle, negative
outside; inside is where the generalised winding number (the solid angle the surface
subtends, over 4 pi) is above one half, so a part that is not quite closed (a head open at
the neck) still has an inside.  Depths in metres, positive inside.
"""

from __future__ import annotations

import numpy as np

from ..model.character import HAND_SET
from ..model.kinematics import forward
from ..model.root import apply_root
from ..model.skinning import blend, deltas

#: a hand point deeper than this (m) in a volume makes the frame a penetrating one
DEPTH_THRESHOLD = 0.005


def point_triangle_distance(P, A, B, C) -> np.ndarray:
    """(M, T) distances of points P (M, 3) to triangles (T, 3) each of A, B, C."""
    P = P[:, None, :]
    ab, ac = B - A, C - A
    n = np.cross(ab, ac)
    nn = np.einsum("ij,ij->i", n, n)
    nn = np.where(nn > 1e-30, nn, 1e-30)
    ap = P - A
    # projection's barycentrics
    d = np.einsum("mtj,tj->mt", ap, n) / nn
    Q = P - d[..., None] * n
    def bary_inside(Q):
        v0, v1, v2 = ab, ac, Q - A
        d00 = np.einsum("ij,ij->i", v0, v0)
        d01 = np.einsum("ij,ij->i", v0, v1)
        d11 = np.einsum("ij,ij->i", v1, v1)
        d20 = np.einsum("mtj,tj->mt", v2, v0)
        d21 = np.einsum("mtj,tj->mt", v2, v1)
        den = d00 * d11 - d01 * d01
        den = np.where(np.abs(den) > 1e-30, den, 1e-30)
        v = (d11 * d20 - d01 * d21) / den
        w = (d00 * d21 - d01 * d20) / den
        return (v >= 0) & (w >= 0) & (v + w <= 1)
    inside = bary_inside(Q)
    plane = np.abs(d) * np.sqrt(nn)

    def seg(a, b):
        ab_ = b - a
        L = np.einsum("ij,ij->i", ab_, ab_)
        L = np.where(L > 1e-30, L, 1e-30)
        t = np.clip(np.einsum("mtj,tj->mt", P - a, ab_) / L, 0, 1)
        return np.linalg.norm(P - (a + t[..., None] * ab_), axis=-1)

    edges = np.minimum(np.minimum(seg(A, B), seg(B, C)), seg(C, A))
    return np.where(inside, plane, edges)


def winding_number(P, A, B, C) -> np.ndarray:
    """(M,) generalised winding numbers of points P (M, 3) for the triangles A, B, C (T, 3)
    (van Oosterom and Strackee's solid angle)."""
    a, b, c = A[None] - P[:, None], B[None] - P[:, None], C[None] - P[:, None]
    la, lb, lc = (np.linalg.norm(v, axis=-1) for v in (a, b, c))
    det = np.einsum("mtj,mtj->mt", a, np.cross(b, c))
    den = (la * lb * lc + np.einsum("mtj,mtj->mt", a, b) * lc
           + np.einsum("mtj,mtj->mt", b, c) * la + np.einsum("mtj,mtj->mt", c, a) * lb)
    return (2.0 * np.arctan2(det, den)).sum(axis=1) / (4.0 * np.pi)


def signed_depth(P, tri) -> np.ndarray:
    """(M,) depth of points P (M, 3) inside the surface ``tri`` (T, 3, 3): the distance to
    the nearest triangle, positive inside, negative outside."""
    if not len(tri):
        return np.full(len(P), -np.inf)
    A, B, C = tri[:, 0], tri[:, 1], tri[:, 2]
    dist = point_triangle_distance(P, A, B, C).min(axis=1)
    inside = np.abs(winding_number(P, A, B, C)) > 0.5
    return np.where(inside, dist, -dist)


class AvatarBody:
    """An avatar's head and torso surfaces, posed by a clip on its character."""

    def __init__(self, avatar, character):
        from ..formats.gltf.convert import build_rig, descendants, import_rig
        from ..formats.gltf.reader import read_avatar
        self.av = av = read_avatar(avatar) if isinstance(avatar, (str, bytes)) or hasattr(
            avatar, "__fspath__") else avatar
        self.character = character
        self.rig = build_rig(av)
        self.sk = sk = import_rig(self.rig)
        node = {r: self.rig.nodes[b] for r, b in sk.idx.items() if self.rig.nodes[b] >= 0}
        head = set(descendants(av, node["skullbase"]))
        spine_top = node.get("vl1")
        stop = set()
        for r in ("l_shoulder", "r_shoulder", "vc7", "skullbase"):
            if r in node:
                stop |= set(descendants(av, node[r]))
        torso = set(descendants(av, spine_top)) - stop if spine_top is not None else set()
        torso.add(node["HumanoidRoot"])
        parts = {"head": self._part(head), "torso": self._part(torso)}
        #: per part (vertices, joints, weights, triangles), None where it has no triangle
        self.parts = {k: None if p is None else p[:4] for k, p in parts.items()}
        #: per part its vertices' per-influence rest positions (the glTF skinning's bind)
        self.bound = {k: None if p is None else p[4] for k, p in parts.items()}

    def _part(self, nodes):
        """(vertices, joints, weights, triangles, bound) of the triangles the nodes own
        (``bound``: :attr:`core.formats.gltf.reader.Mesh.bound`, the glTF skinning's)."""
        from ..formats.gltf.convert import owned
        av = self.av
        V, J, W, T, U, base = [], [], [], [], [], 0
        for m, own in zip(av.meshes, owned(av, nodes)):
            t = m.triangles[own[m.triangles].all(1)]
            if not len(t):
                continue
            used = np.unique(t)
            remap = np.full(len(m.vertices), -1)
            remap[used] = np.arange(len(used)) + base
            V.append(m.vertices[used])
            J.append(m.joints[used])
            W.append(m.weights[used])
            U.append(m.bound[used] if getattr(m, "bound", None) is not None
                     else np.repeat(m.vertices[used][:, None], m.joints.shape[1], axis=1))
            T.append(remap[t])
            base += len(used)
        if not V:
            return None
        return (np.concatenate(V), np.concatenate(J), np.concatenate(W), np.concatenate(T),
                np.concatenate(U))

    def joint_world(self, clip) -> np.ndarray:
        """(N, J, 4, 4) world matrices of the skin's joints for ``clip``."""
        from ..formats.gltf.export import node_matrices
        nodes, G = node_matrices(clip, self.character, self.av, self.rig, self.sk)
        where = {int(n): k for k, n in enumerate(nodes)}
        return G[:, [where[n] for n in self.av.joints]]

    def hand_points(self, clip) -> np.ndarray:
        """(N, 44, 3) hand sensitive points of ``clip`` on the character, in the avatar's
        file axes (the frame its mesh is posed in)."""
        ch = self.character
        pose = forward(ch, clip.dof)
        pts = pose.points[:, np.concatenate([HAND_SET["l"], HAND_SET["r"]])]
        if clip.root is not None:
            pts = apply_root(clip.root, pts, ch.offsets[0])
        raw = self.rig.bvh.rest_positions()
        hips = raw[self.sk.idx["HumanoidRoot"]]
        return (pts - ch.offsets[0]) @ self.sk.axes.C + hips

    def depths(self, clip, points=None) -> dict:
        """{'head': (N, P), 'torso': (N, P)} signed depths (m) of the hand points (or of
        ``points`` (N, P, 3), file axes) in the posed surfaces; missing parts: -inf."""
        X = self.hand_points(clip) if points is None else np.asarray(points, float)
        D = deltas(self.av.world[self.av.joints], self.joint_world(clip))
        out = {}
        for name, part in self.parts.items():
            if part is None:
                out[name] = np.full(X.shape[:2], -np.inf)
                continue
            V, J, W, T = part
            posed = blend(V, J, W, D, self.bound[name])    # (N, V, 3)
            out[name] = np.stack([signed_depth(X[f], posed[f][T]) for f in range(len(X))])
        return out


def summary(depths: dict, threshold: float = DEPTH_THRESHOLD) -> dict:
    """Per part: frames with a hand point deeper than ``threshold`` and the deepest (mm)."""
    out = {}
    for name, d in depths.items():
        m = d.max(axis=1) if d.size else np.zeros(0)
        m = np.where(np.isfinite(m), m, -np.inf)
        out[name] = {"frames_over": int((m > threshold).sum()),
                     "max_depth_mm": round(float(max(m.max(initial=-np.inf), 0.0)) * 1000, 3)}
    return out


def mesh_penetration(library, avatar, source=None, progress=None) -> dict:
    """Every word of ``library`` on the avatar, direct copy (before) and retargeted (after):
    penetrating frames and the deepest hand point in the avatar's head and torso mesh."""
    from ..formats import load_character as get_character   # the registry reads avatars
    from ..retarget import direct, retarget
    ch = get_character(str(avatar))
    body = AvatarBody(str(avatar), ch)
    src = source or get_character(library.character)
    words, tot = [], {w: {p: [0, 0.0] for p in body.parts} for w in ("before", "after")}
    for _, clip in library.clips():
        if progress:
            progress(f"mesh penetration: {clip.gloss} on {ch.name}")
        row = {"gloss": clip.gloss}
        try:
            after = retarget(clip, src, ch).clip
        except Exception as e:  # noqa: BLE001 - one word the engine fails on is reported, not fatal
            row["error"] = f"{type(e).__name__}: {str(e)[:160]}"
            words.append(row)
            continue
        for when, c in (("before", direct(clip, ch)), ("after", after)):
            s = summary(body.depths(c))
            row[when] = s
            for p, v in s.items():
                tot[when][p][0] += v["frames_over"]
                tot[when][p][1] = max(tot[when][p][1], v["max_depth_mm"])
        words.append(row)
    return {"avatar": str(avatar), "name": ch.name, "threshold_mm": DEPTH_THRESHOLD * 1000,
            "failed_words": [w["gloss"] for w in words if "error" in w],
            "total": {w: {p: {"frames_over": v[0], "max_depth_mm": v[1]} for p, v in d.items()}
                      for w, d in tot.items()},
            "words": words}
