"""Test-side generator of skinned avatars of the bundled characters (pygltflib).

One box per bone (rigid weights, the far end's ring blended with the child bone when
``blend``), a box head spanning the character's face points, the skeleton nodes in the
character's rest pose with random (seeded) local frames, so the reader's handling of rest
rotations is exercised.  Variants: ``"vrm1"`` (VRMC_vrm, faces +Z), ``"vrm0"`` (VRM 0.x,
faces -Z) and ``"gltf"`` (Mixamo-style names, under an ``Armature`` node scaled 0.01 with
the joints in centimetres, no VRM extension).  ``texture=True`` adds a base colour
texture (:data:`TEXTURE_TOP` above the neck, :data:`TEXTURE_BOTTOM` below, on a white
base colour factor) with its ``TEXCOORD_0``."""

from __future__ import annotations

import struct
import zlib

import numpy as np
import pygltflib as G

from core.model.character import POINT_INDEX
from core.model.characters import get_character
from core.model.kinematics import rest_points
from core.model.skeleton import DIGITS, JOINT_NAMES, PARENT
from core.skeletons.align import tip_point

_VRM_DIGIT = {"thumb": "Thumb", "index": "Index", "middle": "Middle", "ring": "Ring",
              "pinky": "Little"}
_MIX_DIGIT = {"thumb": "Thumb", "index": "Index", "middle": "Middle", "ring": "Ring",
              "pinky": "Pinky"}


def vrm_name(j: str, version: str) -> str:
    body = {"HumanoidRoot": "hips", "vl1": "spine", "vc7": "neck", "skullbase": "head"}
    if j in body:
        return body[j]
    side = "left" if j[0] == "l" else "right"
    rest = j[2:]
    seg = {"shoulder": "UpperArm", "elbow": "LowerArm", "wrist": "Hand"}
    if rest in seg:
        return side + seg[rest]
    d, k = rest[:-1], int(rest[-1])
    if d == "thumb":
        parts = (("Metacarpal", "Proximal", "Distal") if version == "1.0"
                 else ("Proximal", "Intermediate", "Distal"))
    else:
        parts = ("Proximal", "Intermediate", "Distal")
    return side + _VRM_DIGIT[d] + parts[k - 1]


def mixamo_name(j: str) -> str:
    body = {"HumanoidRoot": "Hips", "vl1": "Spine1", "vc7": "Neck", "skullbase": "Head"}
    if j in body:
        return body[j]
    side = "Left" if j[0] == "l" else "Right"
    rest = j[2:]
    seg = {"shoulder": "Arm", "elbow": "ForeArm", "wrist": "Hand"}
    if rest in seg:
        return side + seg[rest]
    return side + "Hand" + _MIX_DIGIT[rest[:-1]] + rest[-1]


def _rot(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _quat(R):
    from core.formats.gltf.reader import matrix_to_quat
    return [float(x) for x in matrix_to_quat(R)]


def _box(a, b, width, depth=None):
    """8 vertices and 12 triangles of a box from a to b (cross-section width x depth),
    wound counter-clockwise seen from outside (glTF's front faces)."""
    u = b - a
    L = np.linalg.norm(u)
    u = u / L
    t = np.array([1.0, 0, 0]) if abs(u[0]) < 0.9 else np.array([0, 0, 1.0])
    v = np.cross(u, t)
    v /= np.linalg.norm(v)
    w = np.cross(u, v)
    hw, hd = width / 2, (depth or width) / 2
    ring = [v * hw + w * hd, -v * hw + w * hd, -v * hw - w * hd, v * hw - w * hd]
    verts = [a + r for r in ring] + [b + r for r in ring]
    tri = [(0, 1, 2), (0, 2, 3), (4, 6, 5), (4, 7, 6)]
    for k in range(4):
        k2 = (k + 1) % 4
        tri += [(k, 4 + k, 4 + k2), (k, 4 + k2, k2)]
    return np.array(verts), np.array(tri)[:, ::-1]


def _head_box(pts, top, base):
    """A closed box around the head: from the skull base's height to the head top, as wide
    as the cheeks/ears, from the back of the skull to the nose tip."""
    names = [n for n in POINT_INDEX if POINT_INDEX[n] < 11]
    hp = np.array([pts[POINT_INDEX[n]] for n in names])
    lo = np.array([hp[:, 0].min() - 0.01, base[1], hp[:, 2].min() - 0.09])
    hi = np.array([hp[:, 0].max() + 0.01, top[1], pts[POINT_INDEX["pronasale_pt"], 2]])
    c = [[lo[0], lo[1], lo[2]], [hi[0], lo[1], lo[2]], [hi[0], hi[1], lo[2]], [lo[0], hi[1], lo[2]],
         [lo[0], lo[1], hi[2]], [hi[0], lo[1], hi[2]], [hi[0], hi[1], hi[2]], [lo[0], hi[1], hi[2]]]
    tri = [(0, 2, 1), (0, 3, 2), (4, 5, 6), (4, 6, 7), (0, 1, 5), (0, 5, 4), (3, 6, 2),
           (3, 7, 6), (0, 4, 7), (0, 7, 3), (1, 2, 6), (1, 6, 5)]
    return np.array(c, float), np.array(tri)


def subdivide(v, t, n):
    """Every triangle of (v, t) split into n * n (midpoint grid), vertices shared per triangle."""
    if n <= 1:
        return v, t
    verts, tris = [], []
    for a, b, c in t:
        base = len(verts)
        idx = {}
        for i in range(n + 1):
            for j in range(n + 1 - i):
                idx[i, j] = len(verts) - base
                verts.append(v[a] + (v[b] - v[a]) * i / n + (v[c] - v[a]) * j / n)
        for i in range(n):
            for j in range(n - i):
                tris.append((base + idx[i, j], base + idx[i + 1, j], base + idx[i, j + 1]))
                if i + j < n - 1:
                    tris.append((base + idx[i + 1, j], base + idx[i + 1, j + 1], base + idx[i, j + 1]))
    return np.array(verts), np.array(tris)


#: the textured avatar's colours (``make_avatar(..., texture=True)``): the image's top half,
#: mapped onto the vertices above the neck, and its bottom half, mapped onto the others
TEXTURE_TOP = (230, 30, 30)
TEXTURE_BOTTOM = (30, 60, 230)


def png_bytes(rgb: np.ndarray) -> bytes:
    """An (H, W, 3) uint8 image as PNG bytes (8-bit RGB, no filter)."""
    h, w, _ = rgb.shape
    rows = b"".join(b"\x00" + np.ascontiguousarray(rgb[y], np.uint8).tobytes() for y in range(h))

    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))


def two_tone_texture(size: int = 16) -> np.ndarray:
    """(size, size, 3): :data:`TEXTURE_TOP` in the top rows (glTF v < 0.5), :data:`TEXTURE_BOTTOM` below."""
    img = np.empty((size, size, 3), np.uint8)
    img[: size // 2] = TEXTURE_TOP
    img[size // 2:] = TEXTURE_BOTTOM
    return img


def make_avatar(path, character="Joe", variant="vrm1", seed=0, blend=True, skip_bone=None,
                detail=1, texture=False, bind_turn=None):
    """Write a skinned avatar of a bundled ``character`` to ``path``; returns the path.

    ``skip_bone``: a VRM humanoid bone left out of the humanoid (a bad-avatar case);
    ``detail``: every triangle split into detail**2 (a dense mesh for benchmarks; the
    far-end blending applies to the original corners only); ``bind_turn``: {our joint
    name: degrees}: the mesh is bound in another pose than the nodes' rest, that joint's
    subtree turned by that angle about the file's z axis through the joint (in the dict's
    order): the inverse bind matrices are that pose's, each box's vertices authored in it
    (moved with its bone), so at the rest pose a box blended across a turned joint is bent
    (the glTF skinning of the rest pose, as RobotExpressive's hands)."""
    rng = np.random.default_rng(seed)
    ch = get_character(character)
    pos = ch.rest_joint_positions()
    pts = rest_points(ch)
    flip = np.diag([-1.0, 1.0, -1.0]) if variant == "vrm0" else np.eye(3)
    unit = 100.0 if variant == "gltf" else 1.0        # centimetres under a 0.01 node
    P = pos @ flip.T * unit
    PT = pts @ flip.T * unit
    version = "0.x" if variant == "vrm0" else "1.0"
    names = [vrm_name(j, version) if variant != "gltf" else mixamo_name(j) for j in JOINT_NAMES]
    Rw = [_rot(rng) for _ in JOINT_NAMES]
    nodes = []
    off = 1 if variant == "gltf" else 0
    for i, j in enumerate(JOINT_NAMES):
        p = PARENT[i]
        if p < 0:
            R, t = Rw[i], P[i]
        else:
            R, t = Rw[p].T @ Rw[i], Rw[p].T @ (P[i] - P[p])
        kids = [k + off for k in range(len(JOINT_NAMES)) if PARENT[k] == i]
        nodes.append(G.Node(name=names[i], translation=[float(x) for x in t],
                            rotation=_quat(R), children=kids))
    # meshes: one box per bone, in world space (file units)
    verts, tris, jw, ww = [], [], [], []
    n0 = 0
    kids_of = {i: [k for k in range(len(JOINT_NAMES)) if PARENT[k] == i] for i in range(len(JOINT_NAMES))}
    for i, j in enumerate(JOINT_NAMES):
        if j == "skullbase":
            tp = PT[POINT_INDEX["skull_vertex_pt"]]
            v, t = _head_box(pts * unit, tp @ flip * 0 + (pts[POINT_INDEX["skull_vertex_pt"]] * unit),
                             pos[i] * unit)
            v = v @ flip.T          # a half turn (VRM 0.x faces -Z): the winding stays outward
            child = None
        else:
            tipn = tip_point(j)
            if kids_of[i]:
                child = kids_of[i][0] if j != "l_wrist" and j != "r_wrist" else \
                    JOINT_NAMES.index(f"{j[0]}_middle1")
                b = P[child]
            elif tipn:
                child, b = None, PT[POINT_INDEX[tipn]]
            else:
                continue
            if j == "HumanoidRoot":
                b = P[JOINT_NAMES.index("vl1")]
            L = np.linalg.norm(b - P[i])
            width = max(0.25 * L, 0.012 * unit) if "_" in j and any(d in j for d in DIGITS) else 0.3 * L
            if j in ("HumanoidRoot", "vl1"):
                width = 0.3 * unit
            if j in ("HumanoidRoot", "vl1"):     # the box's first axis is z here: 0.3 m wide in x
                v, t = _box(P[i], b, 0.6 * width, width)
            else:
                v, t = _box(P[i], b, width)
        n_corner = len(v)
        v, t = subdivide(v, t, detail)
        w = np.zeros((len(v), 4))
        jj = np.zeros((len(v), 4), dtype=np.uint16)
        jj[:, 0] = i
        w[:, 0] = 1.0
        if blend and child is not None and j != "skullbase" and detail <= 1:
            jj[4:n_corner, 1] = child
            w[4:n_corner, 0], w[4:n_corner, 1] = 0.7, 0.3
        verts.append(v)
        tris.append(t + n0)
        jw.append(jj)
        ww.append(w)
        n0 += len(v)
    V = np.concatenate(verts).astype(np.float32)
    T = np.concatenate(tris).astype(np.uint32)
    J = np.concatenate(jw).astype(np.uint16)
    W = np.concatenate(ww).astype(np.float32)
    # world matrices of the joints (file units, then the armature's scale)
    S = 0.01 if variant == "gltf" else 1.0
    turn = np.tile(np.eye(4), (len(JOINT_NAMES), 1, 1))     # bind pose = turn @ rest (m)
    for jn, deg in (bind_turn or {}).items():
        j = JOINT_NAMES.index(jn)
        c, s_ = np.cos(np.radians(deg)), np.sin(np.radians(deg))
        Tz = np.eye(4)
        Tz[:3, :3] = [[c, -s_, 0], [s_, c, 0], [0, 0, 1]]
        Tz[:3, 3] = P[j] * S - Tz[:3, :3] @ (P[j] * S)
        for i in range(len(JOINT_NAMES)):
            a = i
            while a >= 0 and a != j:
                a = PARENT[a]
            if a == j:
                turn[i] = Tz @ turn[i]
    ibm = []
    for i in range(len(JOINT_NAMES)):
        M = np.eye(4)
        M[:3, :3] = Rw[i] * S
        M[:3, 3] = P[i] * S
        ibm.append(np.linalg.inv(turn[i] @ M).T.astype(np.float32))    # column-major
    # the mesh's bind-space vertices: world / S (bind space of the scaled armature = world)
    Vb = (V * S).astype(np.float32)
    if bind_turn:                        # authored in the bind pose: moved with its bone
        Tb = turn[J[:, 0].astype(np.int64)]
        Vb = (np.einsum("vab,vb->va", Tb[:, :3, :3], Vb) + Tb[:, :3, 3]).astype(np.float32)
    IB = np.stack(ibm)
    blobs = [Vb.tobytes(), J.tobytes(), W.tobytes(), T.tobytes(), IB.tobytes()]
    if texture:     # v = 0.25 (the image's top half) above the neck, 0.75 below
        neck = P[JOINT_NAMES.index("vc7"), 1]
        UV = np.column_stack([np.full(len(V), 0.5), np.where(V[:, 1] > neck, 0.25, 0.75)])
        png = png_bytes(two_tone_texture())
        blobs += [UV.astype(np.float32).tobytes(), png + b"\x00" * (-len(png) % 4)]
    offs = np.cumsum([0] + [len(b) for b in blobs])
    blob = b"".join(blobs)
    views = [G.BufferView(buffer=0, byteOffset=int(o), byteLength=len(b))
             for o, b in zip(offs, blobs)]
    accs = [G.Accessor(bufferView=0, componentType=G.FLOAT, count=len(Vb), type=G.VEC3,
                       min=[float(x) for x in Vb.min(0)], max=[float(x) for x in Vb.max(0)]),
            G.Accessor(bufferView=1, componentType=G.UNSIGNED_SHORT, count=len(J), type=G.VEC4),
            G.Accessor(bufferView=2, componentType=G.FLOAT, count=len(W), type=G.VEC4),
            G.Accessor(bufferView=3, componentType=G.UNSIGNED_INT, count=T.size, type=G.SCALAR),
            G.Accessor(bufferView=4, componentType=G.FLOAT, count=len(IB), type=G.MAT4)]
    attributes = G.Attributes(POSITION=0, JOINTS_0=1, WEIGHTS_0=2)
    pbr = G.PbrMetallicRoughness(baseColorFactor=[0.9, 0.7, 0.6, 1.0])
    extra = {}
    if texture:
        accs.append(G.Accessor(bufferView=5, componentType=G.FLOAT, count=len(V), type=G.VEC2))
        views[6].byteLength = len(png)
        attributes.TEXCOORD_0 = 5
        pbr = G.PbrMetallicRoughness(baseColorFactor=[1.0, 1.0, 1.0, 1.0],
                                     baseColorTexture=G.TextureInfo(index=0))
        extra = {"images": [G.Image(bufferView=6, mimeType="image/png")],
                 "samplers": [G.Sampler(magFilter=9728, minFilter=9728)],
                 "textures": [G.Texture(source=0, sampler=0)]}
    prim = G.Primitive(attributes=attributes, indices=3, material=0)
    joint_nodes = [k + off for k in range(len(JOINT_NAMES))]
    mesh_node = len(nodes) + off
    if variant == "gltf":
        nodes = [G.Node(name="Armature", scale=[S, S, S], children=[1])] + nodes
    nodes.append(G.Node(name="Body", mesh=0, skin=0))
    g = G.GLTF2(asset=G.Asset(version="2.0", generator="signretarget tests"),
                scene=0, scenes=[G.Scene(nodes=[0, mesh_node])], nodes=nodes,
                meshes=[G.Mesh(name="body", primitives=[prim])],
                skins=[G.Skin(joints=joint_nodes, inverseBindMatrices=4, skeleton=joint_nodes[0])],
                materials=[G.Material(name="skin", pbrMetallicRoughness=pbr)],
                accessors=accs, bufferViews=views, buffers=[G.Buffer(byteLength=len(blob))],
                **extra)
    if variant in ("vrm1", "vrm0"):
        bones = {names[i]: joint_nodes[i] for i in range(len(JOINT_NAMES))}
        bones.pop(skip_bone, None)
        if variant == "vrm1":
            g.extensionsUsed = ["VRMC_vrm"]
            g.extensions = {"VRMC_vrm": {"specVersion": "1.0", "meta": {"name": character},
                                         "humanoid": {"humanBones": {b: {"node": n}
                                                                     for b, n in bones.items()}}}}
        else:
            g.extensionsUsed = ["VRM"]
            g.extensions = {"VRM": {"specVersion": "0.0", "meta": {"title": character},
                                    "humanoid": {"humanBones": [{"bone": b, "node": n}
                                                                for b, n in bones.items()]}}}
    g.set_binary_blob(blob)
    g.save_binary(str(path))
    return path
