"""An avatar's skeleton as an import skeleton, and the character built from it.

The skinned joints (and the VRM humanoid's nodes) become a :class:`~core.formats.bvh.reader.Bvh`
hierarchy in the rest pose (offsets = world rest positions' differences, the file's axes,
metres) with End Sites at the mesh's extremities, so the mapping (the VRM humanoid, else
the name tables, else the tree), the axes (Y-up +Z-forward, or VRM 0.x's -Z, found from
the rest pose), the character (:func:`core.skeletons.character.third_party_character`)
and the writing on the avatar's own skeleton (:mod:`core.skeletons.rig`) are the BVH
rig's.  :mod:`.surface` then moves the sensitive points onto the mesh.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from ...errors import FormatError
from ...model.skeleton import JOINT_NAMES
from ..bvh import reader as B
from .reader import Avatar, read_avatar

#: name of the End Site-like joint added above the head at the top of the head's mesh
HEAD_TOP = "__head_top__"
#: name of the joint added above several top-level joints
ROOT = "__avatar_root__"
#: a vertex belongs to a bone when at least this much of its weight is that bone's
OWN_WEIGHT = 0.5

_ROT = ("Zrotation", "Xrotation", "Yrotation")


@dataclass
class Rig:
    """An avatar's skeleton: ``bvh`` (one joint per skeleton node, plus :data:`HEAD_TOP`),
    ``nodes`` (per bvh joint, the node index, -1 for added joints) and the ``mapping``
    override (role -> joint name) given to the import, None to detect it."""

    avatar: Avatar
    bvh: B.Bvh
    nodes: list
    mapping: dict | None


def _vrm_table() -> dict:
    from ...skeletons.names import HERE
    with open(HERE / "vrm.json", encoding="utf-8") as fh:
        return json.load(fh)


def vrm_mapping(av: Avatar) -> dict:
    """Role -> node name from the VRM humanoid bones (the vrm name table's candidates)."""
    t = _vrm_table()
    out = {}
    for role, cands in t.get("body", {}).items():
        for c in cands:
            if c in av.humanoid:
                out[role] = av.names[av.humanoid[c]]
                break
    for role, cands in t.get("side", {}).items():
        for s, word, other in (("l", "left", "Left"), ("r", "right", "Right")):
            for c in cands:
                cc = c.replace("left", word).replace("Left", other)
                if cc in av.humanoid:
                    out[f"{s}_{role}"] = av.names[av.humanoid[cc]]
                    break
    return out


def _skeleton_nodes(av: Avatar) -> list:
    """Nodes of the skeleton in depth-first order: skinned joints, humanoid nodes, and the
    nodes between two of them."""
    S = set(av.joints) | set(av.humanoid.values())
    if not S:
        raise FormatError("not a humanoid avatar: no skin and no VRM humanoid", av.path)
    keep = set(S)
    for n in S:                          # intermediate nodes between two members
        chain, p = [], av.parent[n]
        while p >= 0:
            if p in S:
                keep.update(chain)
                break
            chain.append(p)
            p = av.parent[p]
    kids = {}
    for i, p in enumerate(av.parent):
        kids.setdefault(int(p), []).append(i)
    order, stack = [], [r for r in kids.get(-1, [])][::-1]
    while stack:
        i = stack.pop()
        if i in keep:
            order.append(i)
        stack.extend(kids.get(i, [])[::-1])
    return order


def owned(av: Avatar, joint_nodes) -> list:
    """Per mesh of ``av``, which of its vertices are weighted mostly (:data:`OWN_WEIGHT`)
    to any of ``joint_nodes`` (node indices): a boolean mask each."""
    where = {n: k for k, n in enumerate(av.joints)}
    ks = [where[n] for n in joint_nodes if n in where]
    masks = []
    for m in av.meshes:
        w = np.zeros(len(m.vertices))
        for k in ks:
            w += np.where(m.joints == k, m.weights, 0.0).sum(1)
        masks.append(w >= OWN_WEIGHT)
    return masks


def _owned(av: Avatar, joint_nodes) -> np.ndarray:
    """Rest vertices (world) weighted mostly to any of ``joint_nodes``."""
    pts = [m.vertices[own] for m, own in zip(av.meshes, owned(av, joint_nodes))]
    return np.concatenate(pts) if pts else np.zeros((0, 3))


def descendants(av: Avatar, n: int) -> list:
    out, todo = [], [n]
    while todo:
        i = todo.pop()
        out.append(i)
        todo.extend(int(c) for c in np.nonzero(av.parent == i)[0])
    return out


def _tip(av: Avatar, n: int):
    """World rest position of the far end of a leaf bone: the farthest of its own vertices
    along the bone (from its parent), else its first child node, else None."""
    p = av.world[n, :3, 3]
    par = av.parent[n]
    d = p - av.world[par, :3, 3] if par >= 0 else np.array([0.0, 1.0, 0.0])
    L = np.linalg.norm(d)
    pts = _owned(av, [n]) if av.meshes else np.zeros((0, 3))
    if len(pts) and L > 1e-9:
        u = d / L
        along = (pts - p) @ u
        if along.max() > 1e-4:
            # the vertices nearest the bone's axis among the farthest ones
            far = along >= along.max() - 0.1 * max(along.max(), 1e-6)
            c = pts[far]
            side = np.linalg.norm((c - p) - np.outer((c - p) @ u, u), axis=1)
            q = c[np.argmin(side)]
            return p + u * float((q - p) @ u)
    kids = np.nonzero(av.parent == n)[0]
    if len(kids):
        return av.world[int(kids[0]), :3, 3]
    return None


def _head_top(av: Avatar, head: int):
    """The top of the head's mesh (vertices owned by the head and the bones below it),
    straight above the head joint; None without a mesh."""
    pts = _owned(av, descendants(av, head)) if av.meshes else np.zeros((0, 3))
    if not len(pts):
        return None
    return pts


def build_rig(av: Avatar) -> Rig:
    """The avatar's :class:`Rig`."""
    order = _skeleton_nodes(av)
    pos = av.world[:, :3, 3]
    mapping = vrm_mapping(av) if av.humanoid else None
    tops = [n for n in order if not any(a in order for a in _ancestors(av, n))]
    joints, nodes, at = [], [], {}
    if len(tops) > 1:
        joints.append(B.BvhJoint(ROOT, -1, np.zeros(3), ("Xposition", "Yposition", "Zposition")
                                 + _ROT))
        nodes.append(-1)
    for n in order:
        par = next((a for a in _ancestors(av, n) if a in at), None)
        if par is None:
            pi = 0 if len(tops) > 1 else -1
            off = pos[n] if pi < 0 else pos[n]
            ch = ("Xposition", "Yposition", "Zposition") + _ROT
        else:
            pi = at[par]
            off = pos[n] - pos[par]
            ch = _ROT
        at[n] = len(joints)
        joints.append(B.BvhJoint(av.names[n], pi, np.asarray(off, float), ch))
        nodes.append(n)
    for k, n in enumerate(nodes):
        if n >= 0 and not any(j.parent == k for j in joints):
            t = _tip(av, n)
            if t is not None and np.linalg.norm(t - pos[n]) > 1e-6:
                joints[k].end_site = t - pos[n]
    head = _head_node(av, mapping, joints, nodes)
    if head is not None:
        pts = _head_top(av, head)
        hp = pos[head]
        if pts is not None:
            up = _up(av, joints, nodes, head)
            top = hp + up * max(float(((pts - hp) @ up).max()), 0.02)
            k = at[head] + 1                    # the head's first child: depth-first order kept
            for j in joints:
                if j.parent >= k:
                    j.parent += 1
            joints.insert(k, B.BvhJoint(HEAD_TOP, at[head], top - hp, _ROT))
            nodes.insert(k, -1)
            mapping = dict(mapping or {})
            mapping["head_top"] = HEAD_TOP
    nch = sum(len(j.channels) for j in joints)
    bvh = B.Bvh(joints=joints, frames=np.zeros((1, nch)), frame_time=1 / 30, path=av.path)
    return Rig(av, bvh, nodes, mapping)


def _ancestors(av, n):
    p = av.parent[n]
    while p >= 0:
        yield int(p)
        p = av.parent[p]


def _up(av, joints, nodes, head):
    """Unit up vector of the avatar (hips -> head), in the file's axes."""
    hips = nodes[0] if nodes[0] >= 0 else nodes[1]
    v = av.world[head, :3, 3] - av.world[hips, :3, 3]
    n = np.linalg.norm(v)
    return v / n if n > 1e-9 else np.array([0.0, 1.0, 0.0])


def _head_node(av, mapping, joints, nodes):
    """The head's node: the mapping's, else the name tables' (the import would find the
    same), else None (the import maps the tree)."""
    if mapping and mapping.get("skullbase"):
        return av.names.index(mapping["skullbase"])
    from ...skeletons.conventions import by_names
    m, _ = by_names([j.name for j in joints])
    if m is not None and m.joints.get("skullbase"):
        return av.names.index(m.joints["skullbase"])
    from ...skeletons.model import detect_mapping
    nch = sum(len(j.channels) for j in joints)
    try:
        m = detect_mapping(B.Bvh(joints=joints, frames=np.zeros((1, nch)), frame_time=1 / 30))
    except FormatError:
        return None
    h = m.joints.get("skullbase")
    return av.names.index(h) if h else None


def import_rig(rig: Rig):
    """The :class:`~core.skeletons.model.ImportSkeleton` of a rig (metres)."""
    from ...skeletons.model import import_skeleton, read_mapping_file, side_mapping
    mapping = dict(rig.mapping or {})
    side = side_mapping(rig.avatar.path)          # AVATAR.mapping.json beside the avatar
    try:
        if side is not None:
            mapping.update(read_mapping_file(side, rig.bvh.names))
        return import_skeleton(rig.bvh, "m", mapping or None)
    except FormatError as e:
        raise FormatError(f"not a humanoid avatar: {e.message}", rig.avatar.path) from None


def character_from_avatar(path, name=None, surface=True):
    """A :class:`~core.model.character.Character` from an avatar file's skeleton and mesh."""
    from pathlib import Path
    from ...skeletons.character import third_party_character
    av = read_avatar(path)
    rig = build_rig(av)
    sk = import_rig(rig)
    nm = name or Path(path).name.split(".")[0]
    try:
        ch = third_party_character(sk, nm)
    except FormatError as e:
        raise FormatError(e.message, path) from None
    ch.description = f"built from the avatar {Path(path).name}"
    if surface:
        from .surface import place_on_surface
        place_on_surface(ch, av, rig, sk)
    ch.source = str(path)
    return ch


__all__ = ["Rig", "build_rig", "import_rig", "character_from_avatar", "vrm_mapping", "JOINT_NAMES"]
