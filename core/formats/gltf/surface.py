"""The sensitive points on an avatar's real surface.

Each body part's triangles (those whose three vertices are weighted mostly to the part's
bones) are turned into the character's rest pose (the rig's rest alignment, as for the
bones); then

* head: the nose tip is the most forward head vertex near the midline, the head top the
  highest; eyes come from the VRM eye bones (placed by the import) or, like the forehead,
  ears, mouth, chin and cheeks, from a ray from the head's centre through the template
  point to the outermost surface it meets;
* hands: the fingertips are the farthest vertices along each distal bone (the import's End
  Sites); pads and knuckles are the outermost surface on a ray from the bone's axis towards
  the palm (pads) or the back of the hand (knuckles).

A point whose ray meets no surface keeps its template position; ``ch.body["surface"]``
lists what was placed from the mesh.
"""

from __future__ import annotations

import numpy as np

from ...model.character import POINT_INDEX
from ...model.skeleton import DIGITS, JOINT_INDEX
from .convert import descendants, owned

HEAD_RAY_POINTS = ("glabella_pt", "l_tragion_pt", "r_tragion_pt", "stomion_pt", "menton_pt",
                   "l_cheek_pt", "r_cheek_pt", "l_eye_pt", "r_eye_pt")
#: "near the midline": within this fraction of the head's width
MIDLINE = 0.12


def _triangles(av, node_set) -> np.ndarray:
    """(T, 3, 3) rest triangles (world, file axes) whose vertices the nodes own."""
    out = []
    for m, own in zip(av.meshes, owned(av, node_set)):
        t = m.triangles[own[m.triangles].all(1)]
        if len(t):
            out.append(m.vertices[t])
    return np.concatenate(out) if out else np.zeros((0, 3, 3))


def ray_hits(o, d, tri) -> np.ndarray:
    """Distances t > 0 along the ray o + t d (d unit) to the triangles it meets (Moller-Trumbore)."""
    if not len(tri):
        return np.zeros(0)
    e1 = tri[:, 1] - tri[:, 0]
    e2 = tri[:, 2] - tri[:, 0]
    p = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, p)
    ok = np.abs(det) > 1e-14
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = o - tri[:, 0]
    u = np.einsum("ij,ij->i", s, p) * inv
    q = np.cross(s, e1)
    v = (q @ d) * inv
    t = np.einsum("ij,ij->i", e2, q) * inv
    hit = ok & (u >= -1e-9) & (v >= -1e-9) & (u + v <= 1 + 1e-9) & (t > 1e-9)
    return t[hit]


def _outer(o, d, tri):
    d = d / np.linalg.norm(d)
    t = ray_hits(o, d, tri)
    return None if not len(t) else o + d * float(t.max())


def place_on_surface(ch, av, rig, sk) -> None:
    """Move ``ch``'s head and hand points onto the avatar's mesh (see module docstring)."""
    if not av.meshes:
        return
    from ...skeletons.align import alignments
    A = alignments(ch, sk)
    C = sk.axes.C
    cr = ch.rest_joint_positions()
    placed = []

    def part(role, nodes):
        """Triangles of ``nodes`` in the character's rest pose, relative to ``role``'s joint
        (the point offset frame)."""
        tri = _triangles(av, nodes) @ C.T * sk.scale
        b = sk.idx[role]
        return (tri - sk.rest[b]) @ A.get(role, np.eye(3))   # A^T applied to row vectors

    def set_point(name, joint, off):
        k = POINT_INDEX[name]
        ch.point_joint[k] = JOINT_INDEX[joint]
        ch.point_offset[k] = off
        placed.append(name)

    # ---- head -----------------------------------------------------------------
    hb = sk.idx["skullbase"]
    head = part("skullbase", descendants(av, rig.nodes[hb]))
    if len(head):
        V = head.reshape(-1, 3)
        width = float(np.ptp(V[:, 0])) or 1e-3
        centre = (V.min(0) + V.max(0)) / 2
        mid = np.abs(V[:, 0] - centre[0]) <= MIDLINE * width
        face = V[mid]
        for name, axis in (("pronasale_pt", 2), ("skull_vertex_pt", 1)):
            # the most forward (highest) vertex near the midline, or where the ray from the
            # centre meets the surface when that is farther (a coarse mesh has no vertex there)
            cands = [face[np.argmax(face[:, axis])]] if len(face) else []
            o = centre.copy()
            if axis == 2:
                o[1] = ch.point_offset[POINT_INDEX[name]][1]
            d = np.zeros(3)
            d[axis] = 1.0
            hit = _outer(o, d, head)
            if hit is not None:
                cands.append(hit)
            if cands:
                set_point(name, "skullbase", max(cands, key=lambda v: v[axis]))
        have_eyes = "l_eye" in sk.idx and "r_eye" in sk.idx
        for name in HEAD_RAY_POINTS:
            if have_eyes and name in ("l_eye_pt", "r_eye_pt"):
                continue
            k = POINT_INDEX[name]
            if ch.point_joint[k] != JOINT_INDEX["skullbase"]:
                continue
            p = ch.point_offset[k]
            hit = _outer(centre, p - centre, head) if np.linalg.norm(p - centre) > 1e-9 else None
            if hit is not None:
                set_point(name, "skullbase", hit)
    # ---- hands ----------------------------------------------------------------
    for s in "lr":
        sx = 1.0 if s == "l" else -1.0
        palmar = np.array([-sx, 0.0, 0.0])
        for k, d in enumerate(DIGITS, start=1):
            j3 = f"{s}_{d}3"
            j1 = f"{s}_{d}1"
            if j3 not in sk.idx:
                continue
            tri = part(j3, descendants(av, rig.nodes[sk.idx[j3]]))
            tip_name = f"{s}_carpal_distal_phalanx_{k}_tip"
            tip = ch.point_offset[POINT_INDEX[tip_name]]
            if ch.point_joint[POINT_INDEX[tip_name]] == JOINT_INDEX[j3] and len(tri):
                pad_dir = np.array([-0.6 * sx, 0.0, -0.8]) if d == "thumb" else palmar
                hit = _outer(0.55 * tip, pad_dir, tri)
                if hit is not None:
                    set_point(f"{s}_distal_phalanx_{k}_pad_pt", j3, hit)
            if d != "thumb" and j1 in sk.idx:
                wrist = f"{s}_wrist"
                nodes = [rig.nodes[sk.idx[j1]], rig.nodes[sk.idx[wrist]]]
                tri = part(wrist, nodes)
                o = ch.offsets[JOINT_INDEX[j1]]
                hit = _outer(o, -palmar, tri)
                if hit is not None:
                    set_point(f"{s}_metacarpal_phalanx_{k}_pt", wrist, hit)
    ch.body["surface"] = sorted(placed)
    fit_volumes(ch, av, rig, sk, part)
    del cr


#: fewest vertices a part needs for its volume to be fitted
MIN_VOLUME_VERTICES = 8


def fit_volumes(ch, av, rig, sk, part) -> None:
    """The engine's body volumes (:mod:`core.model.volumes`) fitted to the mesh: the head
    ellipsoid's centre and radii from the head's extent (skull-base frame), the torso's
    width and depth from the spine bones' triangles (not the arms, neck or head)."""
    fitted = []
    node = {r: rig.nodes[b] for r, b in sk.idx.items() if rig.nodes[b] >= 0}
    head = part("skullbase", descendants(av, node["skullbase"]))
    if head.size >= 3 * MIN_VOLUME_VERTICES:
        V = head.reshape(-1, 3)
        lo, hi = V.min(0), V.max(0)
        ch.body["head"] = {"centre": [round(float(v), 6) for v in (lo + hi) / 2],
                           "radii": [round(float(v), 6) for v in (hi - lo) / 2]}
        fitted.append("head")
    if "vl1" in node:
        stop = set()
        for r in ("l_shoulder", "r_shoulder", "vc7", "skullbase"):
            if r in node:
                stop |= set(descendants(av, node[r]))
        nodes = (set(descendants(av, node["vl1"])) - stop) | {node["HumanoidRoot"]}
        torso = part("vl1", nodes)
        if torso.size >= 3 * MIN_VOLUME_VERTICES:
            V = torso.reshape(-1, 3)
            t = dict(ch.body.get("torso", {}))
            t["width"] = round(float(np.ptp(V[:, 0])), 6)
            t["depth"] = round(float(np.ptp(V[:, 2])), 6)
            ch.body["torso"] = t
            fitted.append("torso")
    ch.body["volumes_from_mesh"] = fitted
