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
        V, J, W, T, rgb, base = [], [], [], [], [], 0
        for m in av.meshes:
            V.append((m.vertices - hips_raw) @ C.T * sk.scale + off0)
            J.append(m.joints)
            W.append(m.weights)
            T.append(m.triangles + base)
            rgb.append(np.tile((np.clip(m.color[:3], 0, 1) * 255).astype(np.uint8), (len(m.vertices), 1)))
            base += len(m.vertices)
        V, J, W, T, rgb = (np.concatenate(x) for x in (V, J, W, T, rgb))
        dom = follows[self.skin_b[J[np.arange(len(J)), np.argmax(W, axis=1)]]]
        order = np.argsort(dom, kind="stable")
        inv = np.empty_like(order)
        inv[order] = np.arange(len(order))
        self.order = order                        # drawn vertex k is the avatar's order[k]
        self.V, self.J, self.W = V[order], J[order], W[order]
        faces = np.hstack([np.full((len(T), 1), 3), inv[T]]).ravel()
        self.mesh = pv.PolyData(self.V.copy(), faces)
        self.mesh.point_data["rgb"] = rgb[order]
        dom = dom[order]
        self.ranges = [(int(j), int(np.searchsorted(dom, j)), int(np.searchsorted(dom, j, "right")))
                       for j in np.unique(dom)]
        self._xyz = vtk_to_numpy(self.mesh.GetPoints().GetData())
        self.skinner = Skinner(self.V, self.J, self.W, len(self.skin_b))
        self.actor = _actor(self.mesh)
        self.shown = self

    @property
    def actors(self) -> list:
        return [self.actor]

    def joint_deltas(self, rotations, positions) -> np.ndarray:
        """(K, 4, 4) per skin joint: its world matrix relative to the rest (ours)."""
        nB = len(self.parent)
        Wr = np.empty((nB, 3, 3))
        P = np.empty((nB, 3))
        shift = positions[0] - self.rest[self.hips] if self.hips >= 0 else np.zeros(3)
        for b, p in enumerate(self.parent):
            r = self.role.get(b)
            if r is not None:
                Wr[b] = rotations[JOINT_INDEX[r]] @ self.A.get(r, np.eye(3)).T
            else:
                Wr[b] = Wr[p] if p >= 0 else np.eye(3)
            if b == self.hips:
                P[b] = positions[0]
            elif p >= 0:
                P[b] = P[p] + Wr[p] @ (self.rest[b] - self.rest[p])
            else:
                P[b] = self.rest[b] + shift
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


def _actor(mesh) -> vtkActor:
    mapper = vtkPolyDataMapper()
    mapper.SetInputData(mesh)
    mapper.SetScalarModeToUsePointFieldData()
    mapper.SelectColorArray("rgb")
    mapper.SetColorModeToDirectScalars()
    mapper.ScalarVisibilityOn()
    actor = vtkActor()
    actor.SetMapper(mapper)
    actor.GetProperty().SetInterpolationToFlat()
    return actor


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
