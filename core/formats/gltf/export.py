"""A clip on an avatar, written as glTF 2.0 animation (``.glb``: the avatar and one animation)
or as VRM Animation (``.vrma``, ``VRMC_vrm_animation``, for VRM avatars).

The clip is played on the character built from the avatar (:mod:`.convert`); each mapped
skeleton joint gets the world rotation of its project joint times the inverse of the rest
alignment, as on a BVH rig (:mod:`core.skeletons.rig`), every other joint keeps its rest
relative to its parent, and the hips carry the root translation.  With ``D_j`` the world
rotation relative to the rest pose (the file's axes) and ``G_j`` the node's rest world
matrix, the node's world matrix is ``[D_j G_j[:3,:3], p_j]`` and its channels the TRS of
``G_parent^-1`` times that, in the avatar's own node space (rest rotations, scales and all).
"""

from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np

from ...errors import FormatError
from ...io.atomic import write_bytes_atomic
from ...model.root import root_transform
from .convert import build_rig, import_rig
from .reader import Avatar, matrix_to_quat, read_avatar, read_document


def node_matrices(clip, character, av: Avatar, rig=None, sk=None) -> tuple:
    """(skeleton node indices (K,), world matrices (N, K, 4, 4)) of ``clip`` on the avatar."""
    from ...skeletons.rig import _world_rotations
    rig = rig or build_rig(av)
    sk = sk or import_rig(rig)
    Wours = _world_rotations(clip, character, sk)
    C, n = sk.axes.C, clip.n_frames
    _, t = root_transform(clip.root, n)
    hips = sk.idx["HumanoidRoot"]
    bvh = rig.bvh
    raw = bvh.rest_positions()
    W = [None] * len(bvh.joints)
    P = [None] * len(bvh.joints)
    eye = np.broadcast_to(np.eye(3), (n, 3, 3))
    for i, j in enumerate(bvh.joints):
        Wp = W[j.parent] if j.parent >= 0 else eye
        W[i] = C.T @ Wours[i] @ C if Wours[i] is not None else Wp
        if i == hips:
            P[i] = raw[i] + t @ C
        elif j.parent >= 0:
            P[i] = P[j.parent] + np.einsum("nab,b->na", Wp, j.offset)
        else:
            P[i] = np.broadcast_to(raw[i], (n, 3))
    nodes, mats = [], []
    for i, node in enumerate(rig.nodes):
        if node < 0:
            continue
        M = np.zeros((n, 4, 4))
        M[:, :3, :3] = W[i] @ av.world[node, :3, :3]
        M[:, :3, 3] = P[i]
        M[:, 3, 3] = 1.0
        nodes.append(node)
        mats.append(M)
    return np.array(nodes, dtype=np.int64), np.stack(mats, axis=1)


def local_trs(av: Avatar, nodes, G) -> tuple:
    """(translations (N, K, 3), quaternions xyzw (N, K, 4), scales (N, K, 3)): the nodes'
    local TRS from their world matrices ``G`` (N, K, 4, 4); a parent outside ``nodes`` keeps
    its rest world matrix."""
    where = {int(nd): k for k, nd in enumerate(nodes)}
    n, K = G.shape[:2]
    L = np.empty_like(G)
    for k, nd in enumerate(nodes):
        p = int(av.parent[nd])
        if p in where:
            Gp = G[:, where[p]]
        elif p >= 0:
            Gp = np.broadcast_to(av.world[p], (n, 4, 4))
        else:
            Gp = np.broadcast_to(np.eye(4), (n, 4, 4))
        L[:, k] = np.linalg.inv(Gp) @ G[:, k]
    T = L[..., :3, 3]
    A = L[..., :3, :3]
    S = np.linalg.norm(A, axis=-2)
    R = A / S[..., None, :]
    det = np.linalg.det(R)
    S = np.where(det[..., None] < 0, -S, S)
    R = np.where(det[..., None, None] < 0, -R, R)
    Q = matrix_to_quat(R)
    for k in range(K):                     # one hemisphere from frame to frame
        for f in range(1, n):
            if Q[f, k] @ Q[f - 1, k] < 0:
                Q[f, k] = -Q[f, k]
    return T, Q, S


def _pad(b: bytes, fill=b"\x00") -> bytes:
    return b + fill * (-len(b) % 4)


def _merged(raw, buffers) -> tuple:
    """One binary blob holding every buffer (aligned), and the buffer views moved onto it."""
    blob, starts = b"", []
    for b in buffers:
        blob += b"\x00" * (-len(blob) % 16)
        starts.append(len(blob))
        blob += b
    for v in raw.get("bufferViews") or []:
        v["byteOffset"] = int(v.get("byteOffset", 0)) + starts[v.get("buffer", 0)]
        v["buffer"] = 0
    return bytearray(blob)


class _Writer:
    """Appends accessors to a glTF JSON dict and its blob."""

    def __init__(self, raw, blob):
        self.raw, self.blob = raw, blob
        raw.setdefault("accessors", [])
        raw.setdefault("bufferViews", [])

    def add(self, a: np.ndarray, tp: str, minmax=False) -> int:
        a = np.ascontiguousarray(a, dtype="<f4")
        self.blob += b"\x00" * (-len(self.blob) % 16)
        self.raw["bufferViews"].append({"buffer": 0, "byteOffset": len(self.blob),
                                        "byteLength": a.nbytes})
        self.blob += a.tobytes()
        acc = {"bufferView": len(self.raw["bufferViews"]) - 1, "componentType": 5126,
               "count": int(a.shape[0]), "type": tp}
        if minmax:
            acc["min"] = [float(x) for x in np.atleast_1d(a.min(0))]
            acc["max"] = [float(x) for x in np.atleast_1d(a.max(0))]
        self.raw["accessors"].append(acc)
        return len(self.raw["accessors"]) - 1


def _animation(w: _Writer, name, fps, nodes, T, Q, S, which=None, translate=None) -> dict:
    n = T.shape[0]
    times = w.add((np.arange(n) / fps)[:, None], "SCALAR", minmax=True)
    samplers, channels = [], []
    for k, nd in enumerate(nodes):
        if which is not None and nd not in which:
            continue
        for path, data, tp in (("translation", T[:, k], "VEC3"), ("rotation", Q[:, k], "VEC4"),
                               ("scale", S[:, k], "VEC3")):
            if which is not None and path == "scale":
                continue
            if which is not None and path == "translation" and nd != translate:
                continue
            samplers.append({"input": times, "output": w.add(data, tp),
                             "interpolation": "LINEAR"})
            channels.append({"sampler": len(samplers) - 1,
                             "target": {"node": int(nd), "path": path}})
    return {"name": name or "word", "samplers": samplers, "channels": channels}


def glb_bytes(raw: dict, blob) -> bytes:
    """A GLB container of a glTF JSON dict and its binary blob."""
    raw["buffers"] = [{"byteLength": len(blob)}]
    js = _pad(json.dumps(raw, separators=(",", ":"), allow_nan=False).encode("utf-8"), b" ")
    bn = _pad(bytes(blob))
    total = 12 + 8 + len(js) + 8 + len(bn)
    return (struct.pack("<4sII", b"glTF", 2, total) + struct.pack("<II", len(js), 0x4E4F534A)
            + js + struct.pack("<II", len(bn), 0x004E4942) + bn)


def _check(clip, character, avatar):
    if avatar is None:
        raise FormatError("a .glb/.vrma output needs an avatar target (--target AVATAR.glb, "
                          ".gltf or .vrm) to write the animation on")
    if not np.all(np.isfinite(clip.dof)):
        raise FormatError("the clip holds non-finite angles")


def write_glb(path, clip, character, avatar) -> list:
    """The avatar with ``clip`` as its one animation, as ``.glb``, atomically; notes."""
    _check(clip, character, avatar)
    av = read_avatar(avatar)
    p, _, raw, buffers = read_document(avatar)
    nodes, G = node_matrices(clip, character, av)
    T, Q, S = local_trs(av, nodes, G)
    notes = []
    if raw.get("animations"):
        notes.append(f"the avatar's own {len(raw['animations'])} animation(s) are replaced "
                     "by the word's")
    for im in raw.get("images") or []:
        if isinstance(im.get("uri"), str) and not im["uri"].startswith("data:"):
            notes.append(f"image {im['uri']!r} stays an external file next to the avatar")
    blob = _merged(raw, buffers)
    w = _Writer(raw, blob)
    raw["animations"] = [_animation(w, clip.gloss, clip.fps, nodes, T, Q, S)]
    raw.setdefault("asset", {})["generator"] = "SignRetarget"
    write_bytes_atomic(path, glb_bytes(raw, w.blob))
    return notes


#: humanoid bones VRMC_vrm_animation leaves out (the eyes are its lookAt's)
VRMA_NO_BONES = ("leftEye", "rightEye")


def write_vrma(path, clip, character, avatar) -> list:
    """``clip`` as a VRM Animation (``VRMC_vrm_animation`` 1.0) on a VRM avatar's humanoid.

    The file holds the humanoid bones only (the eyes left to lookAt, as the specification
    asks), each under its nearest humanoid ancestor, with rotations and translations (no
    scales) from the world matrices: a player that maps each bone's local rotation through
    the humanoid parent's rest (three-vrm, UniVRM) then plays what a node hierarchy would,
    whatever non-humanoid nodes the avatar has between its bones.  The rest pose is the
    avatar's, facing +Z as the VRM T-pose (a VRM 0.x avatar, facing -Z, turned 180 degrees
    about Y: its players turn it back)."""
    _check(clip, character, avatar)
    av = read_avatar(avatar)
    if not av.vrm:
        raise FormatError("a .vrma output needs a VRM avatar (.vrm) target", avatar)
    rig = build_rig(av)
    sk = import_rig(rig)
    nodes, G = node_matrices(clip, character, av, rig, sk)
    where = {int(nd): k for k, nd in enumerate(nodes)}
    bones = {int(nd) for b, nd in av.humanoid.items() if b not in VRMA_NO_BONES and int(nd) in where}
    keep = [int(nd) for nd in nodes if int(nd) in bones]       # depth-first: parents first
    new = {nd: k for k, nd in enumerate(keep)}

    def up(nd):
        p = int(av.parent[nd])
        while p >= 0 and p not in new:
            p = int(av.parent[p])
        return p

    turn = np.diag([-1.0, 1.0, -1.0, 1.0]) if av.vrm == "0.x" else np.eye(4)

    def frames(M):                        # world matrices -> (rotations, positions), turned
        M = turn @ M
        A = M[..., :3, :3]
        return A / np.linalg.norm(A, axis=-2)[..., None, :], M[..., :3, 3]

    Rr, tr = frames(av.world[keep])
    Ra, ta = frames(G[:, [where[nd] for nd in keep]])
    n, K = G.shape[0], len(keep)
    T, R = np.empty((n, K, 3)), np.empty((n, K, 3, 3))
    out_nodes = []
    for k, nd in enumerate(keep):
        p = up(nd)
        if p < 0:
            rR, rt, T[:, k], R[:, k] = Rr[k], tr[k], ta[:, k], Ra[:, k]
        else:
            j = new[p]
            rR, rt = Rr[j].T @ Rr[k], Rr[j].T @ (tr[k] - tr[j])
            R[:, k] = np.swapaxes(Ra[:, j], -1, -2) @ Ra[:, k]
            T[:, k] = np.einsum("nba,nb->na", Ra[:, j], ta[:, k] - ta[:, j])
        out_nodes.append({"name": av.names[nd], "translation": [float(x) for x in rt],
                          "rotation": [float(x) for x in matrix_to_quat(rR)],
                          "children": [new[c] for c in keep if up(c) == nd]})
    Q = matrix_to_quat(R)
    for k in range(K):                     # one hemisphere from frame to frame
        for f in range(1, n):
            if Q[f, k] @ Q[f - 1, k] < 0:
                Q[f, k] = -Q[f, k]
    roots = [new[nd] for nd in keep if up(nd) < 0]
    human = {b: {"node": new[int(nd)]} for b, nd in av.humanoid.items() if int(nd) in new}
    raw = {"asset": {"version": "2.0", "generator": "SignRetarget"},
           "extensionsUsed": ["VRMC_vrm_animation"],
           "extensions": {"VRMC_vrm_animation": {"specVersion": "1.0",
                                                 "humanoid": {"humanBones": human}}},
           "nodes": out_nodes, "scenes": [{"nodes": roots}], "scene": 0}
    w = _Writer(raw, bytearray())
    raw["animations"] = [_animation(w, clip.gloss, clip.fps, list(range(K)), T, Q,
                                    np.ones((n, K, 3)), which=set(range(K)),
                                    translate=new[int(av.humanoid["hips"])])]
    write_bytes_atomic(path, glb_bytes(raw, w.blob))
    return []


def export_words(folder, character, avatar) -> list:
    """Beside every clip (``*.sgclip``) of a retargeted library ``folder``, the word on the
    avatar: ``WORD.glb`` (and ``WORD.vrma`` for a VRM avatar).  Returns the paths written."""
    from ...model.clip import load_clip
    av = read_avatar(avatar)
    out = []
    for clip_path in sorted(Path(folder).glob("*.sgclip")):
        clip = load_clip(clip_path)
        stem = clip_path.name[: -len(".sgclip")]
        g = clip_path.with_name(stem + ".glb")
        write_glb(g, clip, character, avatar)
        out.append(g)
        if av.vrm:
            v = clip_path.with_name(stem + ".vrma")
            write_vrma(v, clip, character, avatar)
            out.append(v)
    return out


def write_bvh_on_avatar(path, clip, character, avatar) -> list:
    """``clip`` as BVH on the avatar's own skeleton (its node names, tree and rest pose,
    metres, the file's axes), atomically, through :func:`core.skeletons.rig.bvh_on_rig`."""
    from ...skeletons.rig import bvh_on_rig
    from ..bvh import reader as B
    from .convert import HEAD_TOP
    av = read_avatar(avatar)
    rig = build_rig(av)
    sk = import_rig(rig)
    mapping = {r: rig.bvh.names[b] for r, b in sk.idx.items()}
    bvh, notes = bvh_on_rig(clip, character, rig.bvh, units="m", mapping=mapping)
    bad = [j.name for j in bvh.joints if not j.name or any(c.isspace() for c in j.name)]
    for j in bvh.joints:                    # BVH names are one word
        j.name = "_".join(j.name.split()) or "joint"
    if bad:
        notes.append(f"{len(bad)} joint names with spaces written with underscores")
    k = next((i for i, j in enumerate(bvh.joints) if j.name == HEAD_TOP), None)
    if k is not None and not bvh.children(k) and len(bvh.children(bvh.joints[k].parent)) == 1:
        # the head-top marker alone below the head: the head's End Site
        col = bvh.columns()[k]
        keep = np.r_[0:col, col + len(bvh.joints[k].channels):bvh.frames.shape[1]]
        bvh.joints[bvh.joints[k].parent].end_site = bvh.joints[k].offset.copy()
        for j in bvh.joints[k + 1:]:
            if j.parent > k:
                j.parent -= 1
        del bvh.joints[k]
        bvh.frames = bvh.frames[:, keep]
    B.write_bvh(path, bvh)
    return notes
