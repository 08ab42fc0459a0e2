"""An avatar (glTF / VRM) drawn skinned: its own mesh in one actor, posed per frame by
linear blend skinning (:mod:`core.model.skinning`), vertices updated in place.

:func:`avatar_body` gives, for a character built from an avatar file
(``character.source`` a ``.glb``/``.gltf``/``.vrm``), the object :class:`app.character_actor.CharacterActor`
draws as its body (the interface of :class:`app.character_actor.SkinnedBody`: ``actors``,
``mesh``, ``actor``, ``ranges``, :meth:`pose`, :meth:`set_detailed`), else None.  The mesh
is put in our axes on the character's rest pose; a frame's joint rotations and positions
(ours) give each avatar joint's world matrix the way the exported animation does
(:mod:`core.formats.gltf.export`: mapped joints ``G_j A_j^T``, the others their parent's
rotation), then LBS.  Vertices are ordered by the project joint they mostly follow, so
``ranges`` serves pose picking as for the capsule figures.

Drawing follows the glTF material: the base colour factor per vertex, times the base colour
texture (``TEXCOORD_0`` and its image) where the material has one; back faces culled unless
the material is ``doubleSided`` (glTF's rule; in llvmpipe it takes about a quarter of the
mesh's render time off).  Triangles of one texture are drawn by one actor; an avatar with
several textures (or textured and untextured parts) gets one actor per texture, all on
the one set of points (one skinning, every actor's input moved by the same ``Modified``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyvista as pv
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkRenderingCore import vtkActor, vtkPolyDataMapper

from core.model.skeleton import JOINT_INDEX
from core.model.skinning import Skinner

AVATAR_SUFFIXES = (".glb", ".gltf", ".vrm")


class AvatarBody:
    """One avatar's mesh in one pane (see module docstring)."""

    def __init__(self, character, avatar_path):
        from core.formats.gltf.convert import build_rig, import_rig
        from core.formats.gltf.reader import read_avatar
        from core.skeletons.align import alignments
        av = read_avatar(avatar_path)
        rig = build_rig(av)
        sk = import_rig(rig)
        self.A = alignments(character, sk)
        C = sk.axes.C
        raw = rig.bvh.rest_positions()
        hips_raw = raw[sk.idx["HumanoidRoot"]]
        off0 = character.offsets[0]
        self.rest = (raw - hips_raw) @ C.T * sk.scale + off0          # (B, 3) ours
        self.parent = [j.parent for j in rig.bvh.joints]
        self.hips = sk.idx["HumanoidRoot"]
        self.role = {b: r for r, b in sk.idx.items() if r in JOINT_INDEX}
        node_to_b = {n: b for b, n in enumerate(rig.nodes) if n >= 0}
        self.skin_b = np.array([node_to_b[n] for n in av.joints])      # skin joint -> rig joint
        # our joint each rig joint follows (its nearest mapped ancestor or itself)
        follows = np.zeros(len(self.parent), dtype=np.int64)
        for b in range(len(self.parent)):
            a = b
            while a >= 0 and a not in self.role:
                a = self.parent[a]
            follows[b] = JOINT_INDEX[self.role[a]] if a >= 0 else 0
        V, J, W, T, rgb, UV, group, bound, base = [], [], [], [], [], [], [], [], 0
        textures = {}                # image index -> encoded bytes, of the textured meshes
        self.double_sided = False
        for m in av.meshes:
            V.append((m.vertices - hips_raw) @ C.T * sk.scale + off0)
            # each influence's own rest position (the glTF skinning when bind != rest)
            ub = m.bound if m.bound is not None else np.repeat(m.vertices[:, None], 4, axis=1)
            bound.append((ub - hips_raw) @ C.T * sk.scale + off0)
            J.append(m.joints)
            W.append(m.weights)
            T.append(m.triangles + base)
            rgb.append(np.tile((np.clip(m.color[:3], 0, 1) * 255).astype(np.uint8), (len(m.vertices), 1)))
            textured = m.uv is not None and m.texture >= 0 and bool(m.image)
            UV.append(m.uv if textured else np.zeros((len(m.vertices), 2)))
            if textured:
                textures[m.texture] = m.image
            group.append(np.full(len(m.triangles), m.texture if textured else -1))
            self.double_sided |= bool(m.double_sided)
            base += len(m.vertices)
        V, J, W, T, rgb, UV, group, bound = (np.concatenate(x)
                                             for x in (V, J, W, T, rgb, UV, group, bound))
        if np.linalg.det(C) * sk.scale < 0:         # a mirroring change of axes: keep CCW fronts
            T = T[:, ::-1]
        dom = follows[self.skin_b[J[np.arange(len(J)), np.argmax(W, axis=1)]]]
        order = np.argsort(dom, kind="stable")
        inv = np.empty_like(order)
        inv[order] = np.arange(len(order))
        self.order = order                        # drawn vertex k is the avatar's order[k]
        self.V, self.J, self.W = V[order], J[order], W[order]
        # triangles grouped by texture (cells of one actor contiguous in the mesh)
        tri_order = np.argsort(group, kind="stable")
        T, group = inv[T[tri_order]], group[tri_order]
        faces = np.hstack([np.full((len(T), 1), 3), T]).ravel()
        self.mesh = pv.PolyData(self.V.copy(), faces)
        self.mesh.point_data["rgb"] = rgb[order]
        if textures:
            # glTF puts v = 0 at the image's top row, VTK t = 0 at its bottom row
            self.mesh.point_data["uv"] = np.column_stack([UV[order, 0], 1.0 - UV[order, 1]])
            self.mesh.point_data.active_texture_coordinates_name = "uv"
        dom = dom[order]
        self.ranges = [(int(j), int(np.searchsorted(dom, j)), int(np.searchsorted(dom, j, "right")))
                       for j in np.unique(dom)]
        self._xyz = vtk_to_numpy(self.mesh.GetPoints().GetData())
        self.skinner = Skinner(self.V, self.J, self.W, len(self.skin_b), bound=bound[order])
        self._prepare_deltas()
        keys = list(dict.fromkeys(group.tolist()))
        if len(keys) == 1:
            self.parts = [(keys[0], self.mesh)]
        else:                                     # one polydata per texture, points shared
            self.parts = []
            for k in keys:
                a, b = np.searchsorted(group, k), np.searchsorted(group, k, "right")
                part = pv.PolyData()
                part.SetPoints(self.mesh.GetPoints())
                part.GetPointData().ShallowCopy(self.mesh.GetPointData())
                part.faces = faces[4 * a:4 * b]
                self.parts.append((k, part))
        self.culled = not self.double_sided and wound_outward(self.V, T, dom)
        self.part_actors = [_actor(mesh, _texture(textures.get(k)), self.culled)
                            for k, mesh in self.parts]
        self.actor = self.part_actors[0]
        self.textured = bool(textures) and any(a.GetTexture() is not None for a in self.part_actors)
        self.shown = self

    @property
    def actors(self) -> list:
        return list(self.part_actors)

    def _prepare_deltas(self) -> None:
        """What :meth:`joint_deltas` needs per frame, worked out once: per rig joint the
        rotation it takes (a mapped joint's own, else its nearest mapped ancestor's, else
        none) and the joints level by level from the root (each level placed at once)."""
        nB = len(self.parent)
        mapped = [b for b in range(nB) if b in self.role]
        self._mapped = np.array(mapped, dtype=np.int64)
        self._mapped_j = np.array([JOINT_INDEX[self.role[b]] for b in mapped], dtype=np.int64)
        self._mapped_At = np.array([self.A.get(self.role[b], np.eye(3)).T for b in mapped]).reshape(-1, 3, 3)
        src = np.full(nB, -1, dtype=np.int64)      # index into the mapped joints, -1: identity
        slot = {b: k for k, b in enumerate(mapped)}
        depth = np.zeros(nB, dtype=np.int64)
        for b, p in enumerate(self.parent):        # parents come first in a rig
            src[b] = slot[b] if b in slot else (src[p] if p >= 0 else -1)
            depth[b] = depth[p] + 1 if p >= 0 else 0
        self._rot_src = src
        par = np.array(self.parent, dtype=np.int64)
        self._levels = [np.flatnonzero((depth == d) & (par >= 0) & (np.arange(nB) != self.hips))
                        for d in range(1, int(depth.max()) + 1 if nB else 1)]
        self._roots = np.flatnonzero((par < 0) & (np.arange(nB) != self.hips))
        self._bone = self.rest - self.rest[np.maximum(par, 0)]       # rest offset from the parent
        self._par = par

    def joint_deltas(self, rotations, positions) -> np.ndarray:
        """(K, 4, 4) per skin joint: its world matrix relative to the rest (ours)."""
        nB = len(self.parent)
        R = np.concatenate([np.eye(3)[None],
                            np.asarray(rotations)[self._mapped_j] @ self._mapped_At])
        Wr = R[self._rot_src + 1]                                    # (nB, 3, 3)
        P = np.empty((nB, 3))
        shift = positions[0] - self.rest[self.hips] if self.hips >= 0 else np.zeros(3)
        P[self._roots] = self.rest[self._roots] + shift
        if self.hips >= 0:
            P[self.hips] = positions[0]
        for lv in self._levels:                      # a joint from its parent, level by level
            p = self._par[lv]
            P[lv] = P[p] + np.einsum("bij,bj->bi", Wr[p], self._bone[lv])
        D = np.zeros((nB, 4, 4))
        D[:, :3, :3] = Wr
        D[:, :3, 3] = P - np.einsum("bij,bj->bi", Wr, self.rest)
        D[:, 3, 3] = 1.0
        return D[self.skin_b]

    def pose(self, rotations: np.ndarray, positions: np.ndarray) -> None:
        """Skin the mesh for one frame: ``rotations`` (40, 3, 3), ``positions`` (40, 3)."""
        D = self.joint_deltas(rotations, positions)
        self._xyz[:] = self.skinner.pose(D)
        self.mesh.GetPoints().Modified()

    def set_detailed(self, detailed: bool) -> None:
        """One mesh, whether playing or not."""


def _actor(mesh, texture=None, cull: bool = True) -> vtkActor:
    """Flat-shaded, coloured by the ``rgb`` point array (the base colour factor), times
    ``texture`` when given; back faces culled when ``cull``."""
    mapper = vtkPolyDataMapper()
    mapper.SetInputData(mesh)
    mapper.SetScalarModeToUsePointFieldData()
    mapper.SelectColorArray("rgb")
    mapper.SetColorModeToDirectScalars()
    mapper.ScalarVisibilityOn()
    actor = vtkActor()
    actor.SetMapper(mapper)
    prop = actor.GetProperty()
    prop.SetInterpolationToFlat()
    prop.SetBackfaceCulling(bool(cull))
    if texture is not None:
        actor.SetTexture(texture)
    return actor


def wound_outward(V, T, part, share: float = 0.02) -> bool:
    """Whether the triangle mesh (V, T) is wound outward (counter-clockwise seen from
    outside, glTF's front faces): the signed volume of each part's triangles about that
    part's own centre (``part``: a label per vertex, here the joint it follows; a triangle
    goes with its first vertex) is positive for an outward surface and negative for one
    inside out, whether or not the part is closed or its vertices welded.  True when the
    parts that come out negative hold under ``share`` of the absolute volume."""
    T = np.asarray(T, dtype=np.int64)
    if not len(T):
        return True
    part = np.asarray(part)
    _, label = np.unique(part, return_inverse=True)
    counts = np.bincount(label)
    centre = np.stack([np.bincount(label, V[:, k]) for k in range(3)], 1) / counts[:, None]
    tl = label[T[:, 0]]
    c = centre[tl]
    a, b, d = V[T[:, 0]] - c, V[T[:, 1]] - c, V[T[:, 2]] - c
    vol = np.bincount(tl, np.einsum("ij,ij->i", a, np.cross(b, d)) / 6.0, minlength=len(counts))
    total = np.abs(vol).sum()
    return bool(total > 0 and -vol[vol < 0].sum() < share * total)


def _texture(data: bytes | None):
    """A VTK texture of encoded image bytes (PNG/JPEG, decoded with Pillow), None when
    there are none or they cannot be decoded (the base colour is drawn)."""
    if not data:
        return None
    try:
        import io
        from PIL import Image
        with Image.open(io.BytesIO(data)) as im:
            img = np.asarray(im.convert("RGBA" if "A" in im.getbands() else "RGB"))
    except Exception:  # noqa: BLE001 - a broken image: the base colour alone
        return None
    tex = pv.Texture(np.ascontiguousarray(img))   # pyvista puts the array's first row at t = 1
    tex.SetInterpolate(True)
    tex.SetRepeat(True)                 # glTF's default wrap
    return tex


def avatar_body(character, shirt=None):
    """An :class:`AvatarBody` when ``character`` was built from an avatar file that can be
    read, else None (the capsule figure is drawn)."""
    src = str(getattr(character, "source", "") or "")
    if not src.lower().endswith(AVATAR_SUFFIXES) or not Path(src).is_file():
        return None
    try:
        return AvatarBody(character, src)
    except Exception:  # noqa: BLE001 - a broken avatar is drawn as the capsule figure
        return None
