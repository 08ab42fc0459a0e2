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

An avatar of more than :data:`LIGHT_ABOVE` triangles also gets a lighter mesh
(:class:`_LightMesh`, about a third of the triangles, on a subset of the full vertices)
drawn while playing (:meth:`AvatarBody.set_detailed`); only the mesh drawn is skinned.
``mesh``, ``actor``, ``ranges`` and ``_xyz`` are always the full mesh's (picking, tinting).

What is numbers only -- reading the file, the skin in our axes, the vertex order, the
decoded textures, the :class:`Skinner` and the light mesh's topology -- is an
:class:`AvatarPrep` (:func:`prepared_avatar`, memoised, thread-safe), made in the worker
that loads the target (:func:`app.character_actor.load_prepared`); on the GUI thread an
:class:`AvatarBody` only makes the pane's VTK meshes, textures and actors of it.
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from pathlib import Path

import numpy as np
import pyvista as pv
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkRenderingCore import vtkActor

from core.model.skeleton import JOINT_INDEX
from core.model.skinning import Skinner

from .body_mesh import rgb_actor

AVATAR_SUFFIXES = (".glb", ".gltf", ".vrm")
#: avatars of more triangles than this get a lighter mesh drawn while playing
LIGHT_ABOVE = 12_000
#: the light mesh's share of the triangles asked of the decimation (per texture)
LIGHT_SHARE = 1.0 / 3.0
#: triangles whose corners' weights differ by more than this are kept as they are
LIGHT_WEIGHT_STEP = 0.02
#: largest distance of the decimated rest surface from the full one (metres)
LIGHT_ERROR = 0.001


class AvatarPrep:
    """Everything of one avatar's drawn mesh that is numbers only, worked out once per
    (avatar file, character) by :func:`prepared_avatar`: the rig in our axes, the vertices
    ordered by the joint they follow with their skin, colours and texture coordinates, the
    triangles grouped by texture, the decoded texture images, the :class:`Skinner`, the
    winding check and the light mesh's topology (:func:`_light_topology`).  No VTK object
    of it is ever rendered, so it is made off the GUI thread (the target's loading worker,
    :func:`app.character_actor.load_prepared`); the panes' :class:`AvatarBody` objects share
    it and only make their VTK meshes and actors of it."""

    def __init__(self, character, avatar_path):
        from core.formats.gltf.convert import build_rig, import_rig
        from core.formats.gltf.reader import read_avatar
        from core.skeletons.align import alignments
        t0 = time.perf_counter()
        self.thread = threading.get_ident()      # the thread that prepared it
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
        self.T, self.group = T, group
        self.faces = np.hstack([np.full((len(T), 1), 3), T]).ravel()
        self.rgb = rgb[order]
        # glTF puts v = 0 at the image's top row, VTK t = 0 at its bottom row
        self.uv = np.column_stack([UV[order, 0], 1.0 - UV[order, 1]]) if textures else None
        dom = dom[order]
        self.ranges = [(int(j), int(np.searchsorted(dom, j)), int(np.searchsorted(dom, j, "right")))
                       for j in np.unique(dom)]
        self.bound = bound[order]                 # each influence's rest position (Skinner)
        self.skinner = Skinner(self.V, self.J, self.W, len(self.skin_b), bound=self.bound)
        self.keys = list(dict.fromkeys(group.tolist()))      # the textures, in drawing order
        self.images = {k: _decoded(data) for k, data in textures.items()}
        self.culled = not self.double_sided and wound_outward(self.V, T, dom)
        self.light = None                         # (ids, triangles, group, pinned), Skinner
        self.light_skinner = None
        self.light_seconds = 0.0
        if len(T) > LIGHT_ABOVE:
            t1 = time.perf_counter()
            self.light = _light_topology(self.V, self.J, self.W, self.rgb, self.uv, T, group)
            ids = self.light[0]
            self.light_skinner = Skinner(self.V[ids], self.J[ids], self.W[ids], len(self.skin_b),
                                         bound=self.bound[ids])
            self.light_seconds = time.perf_counter() - t1
        self.seconds = time.perf_counter() - t0


def _avatar_key(character, avatar_path) -> str:
    """What an :class:`AvatarPrep` depends on: the file (path, size, modification time)
    and the character's content (the rest pose it is put on, the alignments)."""
    import hashlib
    import json
    st = Path(avatar_path).stat()
    h = hashlib.sha1(json.dumps([str(Path(avatar_path).resolve()), st.st_size, st.st_mtime_ns,
                                 character.name]).encode())
    for a in (character.offsets, character.point_offset, character.point_joint):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def prepared_avatar(character, avatar_path) -> AvatarPrep:
    """The :class:`AvatarPrep` of ``avatar_path`` on ``character``, memoised (the last
    :data:`_PREP_SIZE`); thread-safe, meant for the worker that loads the target: the GUI
    thread then only makes the panes' VTK objects (:class:`AvatarBody`).  Raises what
    reading the file raises."""
    key = _avatar_key(character, avatar_path)
    with _PREP_LOCK:
        if key in _PREP_CACHE:
            _PREP_CACHE.move_to_end(key)
            return _PREP_CACHE[key]
    prep = AvatarPrep(character, avatar_path)     # outside the lock: the slow part
    with _PREP_LOCK:
        _PREP_CACHE[key] = prep
        while len(_PREP_CACHE) > _PREP_SIZE:
            _PREP_CACHE.popitem(last=False)
    return prep


_PREP_CACHE: OrderedDict = OrderedDict()
_PREP_LOCK = threading.Lock()
_PREP_SIZE = 4


class AvatarBody:
    """One avatar's mesh in one pane (see module docstring): the VTK meshes and actors of
    its :class:`AvatarPrep` (made in the target's loading worker; here when not yet)."""

    def __init__(self, character, avatar_path):
        t0 = time.perf_counter()
        p = self.prep = prepared_avatar(character, avatar_path)
        self.A, self.rest, self.parent, self.hips, self.role = p.A, p.rest, p.parent, p.hips, p.role
        self.skin_b, self.order, self.ranges = p.skin_b, p.order, p.ranges
        self.V, self.J, self.W = p.V, p.J, p.W
        self.bound = p.bound                      # each influence's rest position (Skinner)
        self.skinner = p.skinner                  # no state of its own: shared by the panes
        self.double_sided, self.culled = p.double_sided, p.culled
        faces = p.faces
        self.mesh = pv.PolyData(self.V.copy(), faces)
        self.mesh.point_data["rgb"] = p.rgb.copy()     # the pane's own: pose picking tints it
        if p.uv is not None:
            self.mesh.point_data["uv"] = p.uv.copy()
            self.mesh.point_data.active_texture_coordinates_name = "uv"
        self._xyz = vtk_to_numpy(self.mesh.GetPoints().GetData())
        self._prepare_deltas()
        if len(p.keys) == 1:
            self.parts = [(p.keys[0], self.mesh)]
        else:                                     # one polydata per texture, points shared
            self.parts = []
            for k in p.keys:
                a, b = np.searchsorted(p.group, k), np.searchsorted(p.group, k, "right")
                part = pv.PolyData()
                part.SetPoints(self.mesh.GetPoints())
                part.GetPointData().ShallowCopy(self.mesh.GetPointData())
                part.faces = faces[4 * a:4 * b]
                self.parts.append((k, part))
        self.part_actors = [_actor(mesh, _texture_of(p.images.get(k)), self.culled)
                            for k, mesh in self.parts]
        self.actor = self.part_actors[0]
        self.textured = bool(p.images) and any(a.GetTexture() is not None for a in self.part_actors)
        self.shown = self
        self.light = _LightMesh(self) if p.light is not None else None
        self.light_seconds = p.light_seconds
        self._detailed = True
        self._D = None                            # the last frame's joint deltas
        self.build_seconds = time.perf_counter() - t0     # on this (the GUI) thread

    @property
    def actors(self) -> list:
        """Every actor to add to the pane: the full mesh's, then the light mesh's (hidden
        until :meth:`set_detailed` ``(False)``)."""
        return list(self.part_actors) + (list(self.light.part_actors) if self.light else [])

    @property
    def drawn_actors(self) -> list:
        """The actors drawn now: the light mesh's while playing, else the full mesh's."""
        return self.light.part_actors if self.light and not self._detailed else self.part_actors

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
        """Skin the mesh drawn now for one frame: ``rotations`` (40, 3, 3), ``positions``
        (40, 3); the other one is skinned when it is shown (:meth:`set_detailed`)."""
        self._D = self.joint_deltas(rotations, positions)
        self._skin_shown()

    def _skin_shown(self) -> None:
        if self.light is not None and not self._detailed:
            self.light.pose(self._D)
        else:
            self._xyz[:] = self.skinner.pose(self._D)
            self.mesh.GetPoints().Modified()

    def set_detailed(self, detailed: bool) -> None:
        """Draw the full mesh (``True``: paused, stepped, screenshots, picking) or, for an
        avatar of more than :data:`LIGHT_ABOVE` triangles, the light one (playing), posed
        at once as the last :meth:`pose`.  A small avatar keeps its one mesh."""
        detailed = bool(detailed)
        if self.light is None or detailed == self._detailed:
            return
        before = self.drawn_actors
        visible = any(a.GetVisibility() for a in before)
        self._detailed = detailed
        if self._D is not None:
            self._skin_shown()
        for a in self.drawn_actors:
            a.SetVisibility(visible)
        for a in before:
            a.SetVisibility(False)

    def set_visible(self, visible: bool) -> None:
        """Show or hide the body (the mesh drawn now; the other one stays hidden)."""
        for a in self.actors:
            a.SetVisibility(False)
        for a in self.drawn_actors:
            a.SetVisibility(bool(visible))


class _LightMesh:
    """The avatar's lighter mesh, drawn while playing: the full rest mesh with coincident
    vertices of equal attributes welded, each texture's triangles decimated
    (``vtkDecimatePro``, topology and boundaries kept, so seams and open edges stay where
    they are) to about :data:`LIGHT_SHARE` of them.  Decimation only removes vertices, so
    every light vertex is a full one: its skinning weights, colour and texture
    coordinates are that vertex's (carried through the filter as its index), and the
    light mesh is skinned by its own :class:`Skinner` with the same joint deltas.  One
    actor per texture on one set of points, culled as the full mesh's."""

    def __init__(self, body: "AvatarBody"):
        p = body.prep
        rgb, uv = p.rgb, p.uv
        ids, T, group, self.pinned = p.light
        self.ids = ids                            # light vertex k is the full mesh's ids[k]
        self.triangles = T
        faces = np.hstack([np.full((len(T), 1), 3), T]).ravel()
        self.mesh = pv.PolyData(body.V[ids].copy(), faces)
        self.mesh.point_data["rgb"] = rgb[ids]
        if uv is not None:
            self.mesh.point_data["uv"] = uv[ids]
            self.mesh.point_data.active_texture_coordinates_name = "uv"
        self._xyz = vtk_to_numpy(self.mesh.GetPoints().GetData())
        self.skinner = p.light_skinner
        texture_of = {k: a.GetTexture() for (k, _), a in zip(body.parts, body.part_actors)}
        keys = list(dict.fromkeys(group.tolist()))
        self.part_actors = []
        for k in keys:
            a, b = np.searchsorted(group, k), np.searchsorted(group, k, "right")
            if len(keys) == 1:
                part = self.mesh
            else:
                part = pv.PolyData()
                part.SetPoints(self.mesh.GetPoints())
                part.GetPointData().ShallowCopy(self.mesh.GetPointData())
                part.faces = faces[4 * a:4 * b]
            actor = _actor(part, None, body.culled)
            if texture_of.get(k) is not None:
                actor.SetTexture(texture_of[k])   # the full mesh's texture object, shared
            actor.SetVisibility(False)
            self.part_actors.append(actor)
        self.actor = self.part_actors[0]

    @property
    def n_triangles(self) -> int:
        return len(self.triangles)

    def pose(self, D) -> None:
        self._xyz[:] = self.skinner.pose(D)
        self.mesh.GetPoints().Modified()


def _light_topology(V, J, W, rgb, uv, T, group):
    """The light mesh of :class:`_LightMesh` (the full mesh's rest vertices ``V``, skin
    ``J``/``W``, colours, texture coordinates or None, triangles ``T`` and their texture
    ``group``): (the full vertices kept, in order; the triangles on them; their texture;
    how many triangles were pinned).  Worked out once per avatar, as a part of its
    :class:`AvatarPrep` (memoised by :func:`prepared_avatar`), in the target's loading
    worker."""
    # weld: one vertex per (position, joints, weights, colour, uv); triangles renumbered
    same = [np.round(V, 9), J.astype(float), np.round(W, 9), rgb.astype(float)]
    if uv is not None:
        same.append(np.round(uv, 9))
    _, first, weld = np.unique(np.hstack(same), axis=0, return_index=True, return_inverse=True)
    weld = weld.ravel()
    Tw = first[weld[T]]                       # triangles on the first of each welded set
    # a triangle across which the weights change by more than LIGHT_WEIGHT_STEP bends
    # when skinned: it gets vertices of its own (all on a boundary, so all kept)
    pinned = _weight_step(J, W, T) > LIGHT_WEIGHT_STEP
    # vtkDecimatePro's error bound is local: a full vertex left farther than LIGHT_ERROR
    # from the light rest surface gets its triangles pinned too, and the mesh is done again
    for attempt in range(5):
        ids, Tl, gl = _decimated(V, T, Tw, group, pinned)
        far = _distance(V, ids, Tl) > LIGHT_ERROR
        if not far.any() or attempt == 4:
            break
        pinned = pinned | far[T].any(axis=1)
    return ids, Tl, gl, int(pinned.sum())



def _decimated(V, T, Tw, group, pinned):
    """One decimation of :func:`_light_topology`: the full mesh's triangles ``T``, welded
    ``Tw``, their texture ``group``, the triangles ``pinned`` (kept whole, on vertices of
    their own)."""
    work = np.arange(len(V))                  # decimated vertex -> full vertex
    if pinned.any():
        n = 3 * int(pinned.sum())
        work = np.concatenate([work, T[pinned].ravel()])
        Tw = Tw.copy()
        Tw[pinned] = len(V) + np.arange(n).reshape(-1, 3)
    kept, tris, groups = [], [], []
    for k in dict.fromkeys(group.tolist()):
        a, b = np.searchsorted(group, k), np.searchsorted(group, k, "right")
        ids, t = _decimate(V[work], Tw[a:b], 1.0 - LIGHT_SHARE, LIGHT_ERROR)
        kept.append(work[ids])
        tris.append(work[ids[t]])
        groups.append(np.full(len(t), k))
    ids = np.unique(np.concatenate(kept))     # full vertex indices, in drawing order
    inv = np.full(len(V), -1, dtype=np.int64)
    inv[ids] = np.arange(len(ids))
    return ids, inv[np.concatenate(tris)], np.concatenate(groups)


def _distance(V, ids, T) -> np.ndarray:
    """Distance of every vertex of ``V`` from the surface of the triangles ``T`` on
    ``V[ids]``."""
    from vtkmodules.vtkCommonCore import vtkDoubleArray
    from vtkmodules.vtkFiltersCore import vtkImplicitPolyDataDistance
    surface = pv.PolyData(V[ids].copy(), np.hstack([np.full((len(T), 1), 3), T]).ravel())
    f = vtkImplicitPolyDataDistance()
    f.SetInput(surface)
    P = np.asarray(V, float)
    out = np.empty(len(P))
    # FunctionValue holds the GIL: a few thousand points a call, so that the GUI thread
    # runs between the calls while a worker does this (160 ms at once for 21,600 vertices)
    for a in range(0, len(P), _DISTANCE_CHUNK):
        d = vtkDoubleArray()
        f.FunctionValue(pv.convert_array(np.ascontiguousarray(P[a:a + _DISTANCE_CHUNK])), d)
        out[a:a + _DISTANCE_CHUNK] = pv.convert_array(d)
    return np.abs(out)


_DISTANCE_CHUNK = 1024


def _weight_step(J, W, T) -> np.ndarray:
    """Per triangle: the largest change of any joint's weight between two of its corners."""
    K = int(J.max()) + 1 if J.size else 1
    dense = np.zeros((len(J), K))
    np.add.at(dense, (np.repeat(np.arange(len(J)), J.shape[1]), J.ravel()), W.ravel())
    step = np.zeros(len(T))
    for a, b in ((0, 1), (1, 2), (2, 0)):
        step = np.maximum(step, np.abs(dense[T[:, a]] - dense[T[:, b]]).max(axis=1))
    return step


def _decimate(V, T, reduction: float, error: float):
    """``vtkDecimatePro`` of the triangles ``T`` (indices into ``V``), topology and
    boundary vertices kept, no splitting: (the kept vertices' indices into ``V``, the
    triangles as indices into those)."""
    from vtkmodules.util.numpy_support import numpy_to_vtk
    from vtkmodules.vtkFiltersCore import vtkDecimatePro
    used = np.unique(T)
    local = np.searchsorted(used, T)
    poly = pv.PolyData(V[used].copy(), np.hstack([np.full((len(T), 1), 3), local]).ravel())
    vid = numpy_to_vtk(used.astype(np.int64), deep=True)
    vid.SetName("vid")
    poly.GetPointData().AddArray(vid)
    dec = vtkDecimatePro()
    dec.SetInputData(poly)
    dec.SetTargetReduction(float(reduction))
    dec.PreserveTopologyOn()
    dec.SplittingOff()
    dec.BoundaryVertexDeletionOff()
    dec.SetErrorIsAbsolute(True)
    dec.SetAbsoluteError(float(error))          # metres off the rest surface, at most
    dec.AccumulateErrorOn()                     # summed over the removals around a vertex
    dec.Update()
    out = pv.wrap(dec.GetOutput())
    ids = np.asarray(out.point_data["vid"], dtype=np.int64)
    tri = np.asarray(out.faces).reshape(-1, 4)[:, 1:] if out.n_cells else np.zeros((0, 3), int)
    # only vertices are removed (their positions are the full mesh's): check it
    if len(ids) and np.abs(np.asarray(out.points) - V[ids]).max() > 1e-6:
        raise ValueError("decimation moved vertices")
    keep = np.unique(tri)
    return ids[keep], np.searchsorted(keep, tri)


def _actor(mesh, texture=None, cull: bool = True) -> vtkActor:
    """Flat-shaded, coloured by the ``rgb`` point array (the base colour factor), times
    ``texture`` when given; back faces culled when ``cull``."""
    actor = rgb_actor(mesh)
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


def _decoded(data: bytes | None):
    """Encoded image bytes (PNG/JPEG) decoded with Pillow: (H, W, 3 or 4) uint8, None when
    there are none or they cannot be decoded (the base colour is drawn).  Thread-safe."""
    if not data:
        return None
    try:
        import io
        from PIL import Image
        with Image.open(io.BytesIO(data)) as im:
            return np.ascontiguousarray(np.asarray(im.convert("RGBA" if "A" in im.getbands() else "RGB")))
    except Exception:  # noqa: BLE001 - a broken image: the base colour alone
        return None


def _texture_of(img):
    """A VTK texture of a decoded image (:func:`_decoded`), None for None."""
    if img is None:
        return None
    tex = pv.Texture(img)               # pyvista puts the array's first row at t = 1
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
