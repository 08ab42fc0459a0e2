"""One character drawn in one subplot: body actors, sensitive-point markers, pair lines.

The adapter owns its VTK actors (napari's layer-adapter pattern).  Geometry is
built once per character (:func:`app.body_mesh.body_parts`, memoised and
thread-safe, so it can be prepared off the GUI thread); a frame only moves the
body's vertices rigidly by the joint transforms (one actor per character), the
marker points and the pair lines.  Every character is
drawn with its rest shoulder midpoint at the origin, so linked cameras frame
characters of different size alike.
"""

from __future__ import annotations

import hashlib
import json
import threading
from collections import OrderedDict
from pathlib import Path

import numpy as np
import pyvista as pv
from vtkmodules.vtkCommonCore import vtkStringArray
from vtkmodules.vtkRenderingCore import vtkActor, vtkActor2D, vtkPolyDataMapper
from vtkmodules.vtkRenderingLabel import vtkLabeledDataMapper

from core.model.character import POINT_INDEX
from core.model.skeleton import JOINT_INDEX

from vtkmodules.util.numpy_support import vtk_to_numpy

from .body_mesh import PLAYING_DETAIL, body_parts, merge, rgb_actor

MARKER_COLOUR_RGB = (0.863, 0.078, 0.235)   # crimson
PAIR_COLOURS = {"key": (1.0, 0.85, 0.0), "secondary": (0.1, 0.8, 0.95)}
LABEL_SHIFT = {"key": np.array([0.0, 0.03, 0.0]), "secondary": np.array([0.0, -0.03, 0.0])}  # labels beside the lines, m
SHIRT_SENTINEL = (1.0, 0.0, 1.0)   # the shirt is painted this colour, then each pane's own
_CACHE: OrderedDict = OrderedDict()
_LOCK = threading.Lock()
_CACHE_SIZE = 12


def _key(character) -> str:
    h = hashlib.sha1()
    for a in (character.offsets, character.point_offset, character.point_joint):
        h.update(np.ascontiguousarray(a).tobytes())
    h.update(json.dumps([character.name, character.body], sort_keys=True, default=str).encode())
    return h.hexdigest()


class BodyMesh:
    """One character's body meshes (:func:`body_parts` at one detail) concatenated once,
    joint by joint.

    ``mesh``: one triangle mesh in joint-local coordinates with ``rgb`` and ``Normals``
    point arrays, the shirt painted :data:`SHIRT_SENTINEL`; ``ranges``: (joint, first
    vertex, end vertex) of each joint's contiguous vertices.
    """

    def __init__(self, character, detail: float = 1.0):
        parts = body_parts(character, SHIRT_SENTINEL, detail)
        joints = list(parts)
        self.mesh = merge([parts[j] for j in joints])
        ends = np.cumsum([parts[j].n_points for j in joints])
        self.ranges = [(j, int(e - parts[j].n_points), int(e)) for j, e in zip(joints, ends)]
        rgb = np.asarray(self.mesh.point_data["rgb"])
        self.shirt_rows = np.all(rgb == _sentinel_rgb(), axis=1)


class PreparedBody:
    """A character's body at full detail (``full``: drawn paused, stepped, edited,
    picked) and lighter (``light``, :data:`PLAYING_DETAIL`: drawn while playing)."""

    def __init__(self, character):
        self.full = BodyMesh(character)
        self.light = BodyMesh(character, PLAYING_DETAIL)


def _sentinel_rgb():
    return (np.asarray(SHIRT_SENTINEL) * 255).astype(np.uint8)


def prepared_body(character) -> PreparedBody:
    """:class:`PreparedBody` of ``character``, memoised on its content; thread-safe, so
    bodies can be prepared off the GUI thread (:func:`prepare`)."""
    key = _key(character)
    with _LOCK:
        if key in _CACHE:
            _CACHE.move_to_end(key)
            return _CACHE[key]
    body = PreparedBody(character)       # built outside the lock: the slow part
    with _LOCK:
        _CACHE[key] = body
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    return body


def load_prepared(spec):
    """The character ``spec`` (name or file) with its body prepared (an avatar's too:
    :func:`app.skinned_actor.prepared_avatar`); raises FormatError."""
    from core.model.characters import get_character
    character = get_character(spec)
    prepared_body(character)
    src = str(getattr(character, "source", "") or "")
    from .skinned_actor import AVATAR_SUFFIXES, prepared_avatar
    if src.lower().endswith(AVATAR_SUFFIXES) and Path(src).is_file():
        try:                     # the avatar's mesh and light mesh, off the GUI thread
            prepared_avatar(character, src)
        except Exception:  # noqa: BLE001 - drawn as the capsule figure (avatar_body)
            pass
    return character


def prepare(specs) -> None:
    """Load the characters ``specs`` (names or files) and prepare their bodies (meant for a
    background thread: the GUI then switches targets without building meshes)."""
    for spec in specs:
        try:
            load_prepared(spec)
        except Exception:  # noqa: BLE001 - a broken file is reported when it is chosen
            continue


class Skin:
    """One :class:`BodyMesh` in one actor, posed rigidly per joint each frame.

    The mesh is copied per pane (with the pane's shirt colour).  A frame moves every
    joint's vertices and normals by that joint's rotation and position (rigid
    skinning, one joint per vertex) in place in the VTK arrays: no geometry is
    rebuilt, and the character is one draw call instead of one per joint (in software
    OpenGL the ~40 draw calls per character cost more than the vertex update).
    """

    def __init__(self, body: BodyMesh, shirt):
        self.mesh = body.mesh.copy(deep=True)
        self.mesh.point_data["rgb"][body.shirt_rows] = (np.clip(np.asarray(shirt, float), 0, 1)
                                                        * 255).astype(np.uint8)
        self.mesh.point_data.active_normals_name = "Normals"
        self.ranges = body.ranges
        self._xyz = vtk_to_numpy(self.mesh.GetPoints().GetData())
        self._nrm = vtk_to_numpy(self.mesh.GetPointData().GetNormals())
        self.local = self._xyz.astype(np.float64)
        self.local_normals = self._nrm.astype(np.float64)
        self.actor = _body_actor(self.mesh)

    def pose(self, rotations: np.ndarray, positions: np.ndarray) -> None:
        """Place every joint's vertices: ``rotations`` (J, 3, 3), ``positions`` (J, 3), metres."""
        for j, a, b in self.ranges:
            R = rotations[j].T
            self._xyz[a:b] = self.local[a:b] @ R + positions[j]
            self._nrm[a:b] = self.local_normals[a:b] @ R
        self.mesh.GetPoints().Modified()
        self.mesh.GetPointData().GetNormals().Modified()


class SkinnedBody:
    """A character's body in one pane: the full :class:`Skin` and the light one drawn
    while playing (:meth:`set_detailed`: fewer triangles, no specular highlight); only
    the one shown is posed.

    ``mesh``, ``actor`` and ``ranges`` are the full skin's (what pose editing tints and
    picks); ``shown`` is the skin drawn now.
    """

    def __init__(self, prepared: PreparedBody, shirt):
        self.full = Skin(prepared.full, shirt)
        self.light = Skin(prepared.light, shirt)
        self.light.actor.SetVisibility(False)
        self.light.actor.GetProperty().SetSpecular(0.0)   # about 10 % of a frame in llvmpipe
        self.mesh, self.actor, self.ranges = self.full.mesh, self.full.actor, self.full.ranges
        self.shown = self.full
        self._pose = None

    @property
    def actors(self) -> list:
        return [self.full.actor, self.light.actor]

    def pose(self, rotations: np.ndarray, positions: np.ndarray) -> None:
        """Place the shown skin: ``rotations`` (J, 3, 3), ``positions`` (J, 3), metres."""
        self._pose = (rotations, positions)
        self.shown.pose(rotations, positions)

    def set_detailed(self, detailed: bool) -> None:
        """Show the full skin (``True``) or the light one, posed as the last :meth:`pose`."""
        skin = self.full if detailed else self.light
        if skin is self.shown:
            return
        if self._pose is not None:
            skin.pose(*self._pose)
        skin.actor.SetVisibility(self.shown.actor.GetVisibility())
        self.shown.actor.SetVisibility(False)
        self.shown = skin

    def set_visible(self, visible: bool) -> None:
        """Show or hide the body: only the skin shown now is ever drawn (the other stays
        hidden, unposed: showing it too draws a second, collapsed body)."""
        self.shown.actor.SetVisibility(bool(visible))
        other = self.light if self.shown is self.full else self.full
        other.actor.SetVisibility(False)


def _body_actor(mesh) -> vtkActor:
    """A smooth-shaded actor coloured by the mesh's ``rgb`` point array."""
    actor = rgb_actor(mesh)
    prop = actor.GetProperty()
    prop.SetInterpolationToPhong()
    prop.SetSpecular(0.15)
    prop.SetSpecularPower(20.0)
    prop.BackfaceCullingOn()   # closed meshes: the back faces are never seen
    return actor


def _point_actor(points, rgb, size: float) -> vtkActor:
    """Points drawn as shaded spheres of ``size`` pixels (plain VTK: pyvista's
    ``add_mesh`` costs about 10 ms per actor, paid at every change of target)."""
    mapper = vtkPolyDataMapper()
    mapper.SetInputData(points)
    mapper.ScalarVisibilityOff()
    actor = vtkActor()
    actor.SetMapper(mapper)
    prop = actor.GetProperty()
    prop.SetRepresentationToPoints()
    prop.SetRenderPointsAsSpheres(True)
    prop.SetPointSize(size)
    prop.SetColor(*rgb)
    return actor


def _line_actor(lines, width: float) -> vtkActor:
    """Lines drawn as tubes of ``width`` pixels, coloured by their ``rgb`` cell array."""
    mapper = vtkPolyDataMapper()
    mapper.SetInputData(lines)
    mapper.SetScalarModeToUseCellFieldData()
    mapper.SelectColorArray("rgb")
    mapper.SetColorModeToDirectScalars()
    mapper.ScalarVisibilityOn()
    actor = vtkActor()
    actor.SetMapper(mapper)
    prop = actor.GetProperty()
    prop.SetRenderLinesAsTubes(True)
    prop.SetLineWidth(width)
    return actor


def _set_points(poly, points: np.ndarray) -> bool:
    """Write ``points`` (n, 3) into ``poly``'s points in place when the count is the same
    (no new VTK array), else replace them; True when replaced (the count changed)."""
    xyz = vtk_to_numpy(poly.GetPoints().GetData())
    if xyz.shape == points.shape:
        xyz[:] = points
        poly.GetPoints().Modified()
        return False
    poly.points = points
    return True


def anchor(character) -> np.ndarray:
    """Rest shoulder midpoint of ``character`` (world, metres): drawn at the origin."""
    P = character.rest_joint_positions()
    return 0.5 * (P[JOINT_INDEX["l_shoulder"]] + P[JOINT_INDEX["r_shoulder"]])


class CharacterActor:
    """Actors of ``character`` in subplot ``(0, column)`` of ``plotter``.

    Parameters
    ----------
    plotter : pyvista.Plotter or pyvistaqt.QtInteractor
    character : core.model.character.Character
    column : int
        Subplot column.
    shirt : RGB floats
        Torso colour, to tell the panes apart.
    """

    def __init__(self, plotter, character, column: int, shirt=(0.35, 0.45, 0.65)):
        self.plotter = plotter
        self.character = character
        self.column = column
        self.offset = anchor(character)
        plotter.subplot(0, column)
        self.renderer = plotter.renderer
        from .skinned_actor import avatar_body      # an avatar (glTF/VRM) is drawn skinned
        self.body = avatar_body(character, shirt) or SkinnedBody(prepared_body(character), shirt)
        self.actors = self.body.actors
        for a in self.actors:
            self.renderer.AddActor(a)
        self._pts = pv.PolyData(np.zeros((55, 3)))
        self.markers = _point_actor(self._pts, MARKER_COLOUR_RGB, 5.0)
        self._lines = pv.PolyData(np.zeros((2, 3)), lines=np.array([2, 0, 1]))
        self._lines.cell_data["rgb"] = np.zeros((1, 3), np.uint8)
        self.pair_actor = _line_actor(self._lines, 4.0)
        for a in (self.markers, self.pair_actor):
            self.renderer.AddActor(a)
        self.pair_actor.SetVisibility(False)
        self._labels = pv.PolyData(np.zeros((1, 3)))
        self._label_mapper = vtkLabeledDataMapper()
        self._label_mapper.SetInputData(self._labels)
        self._label_mapper.SetLabelModeToLabelFieldData()
        self._label_mapper.SetFieldDataName("labels")
        tp = self._label_mapper.GetLabelTextProperty()
        tp.SetFontSize(14)
        tp.SetColor(0.05, 0.05, 0.05)
        tp.SetBold(True)
        tp.SetShadow(False)
        tp.SetBackgroundColor(1.0, 1.0, 0.85)
        tp.SetBackgroundOpacity(0.8)
        self.label_actor = vtkActor2D()
        self.label_actor.SetMapper(self._label_mapper)
        self.label_actor.SetVisibility(False)
        self.renderer.AddViewProp(self.label_actor)
        self.points = np.zeros((55, 3))
        self.pairs: list = []
        self._pair_kinds: list = []          # (kind, a, b) of the lines built
        self._label_shift = np.zeros((0, 3))
        self._texts: list = []               # the label texts shown
        self.reference: CharacterActor | None = None   # labels give the offset from its distances

    # ---- per frame ----------------------------------------------------------
    def set_pose(self, rotations: np.ndarray, positions: np.ndarray, points: np.ndarray,
                 pairs=None) -> None:
        """Place the body for one frame (and its highlighted ``pairs``, when given: see
        :meth:`set_pairs`; the pair lines and labels are updated once).

        ``rotations`` (J, 3, 3), ``positions`` (J, 3) and ``points`` (55, 3) are one
        frame of :func:`core.model.kinematics.forward`, world metres.
        """
        self.body.pose(rotations, positions - self.offset)
        self.points = points - self.offset
        if self.markers.GetVisibility():
            _set_points(self._pts, self.points)
        if pairs is not None:
            self.pairs = self._valid(pairs)
        if self.pairs or pairs is not None:
            self._update_pairs()

    def set_detailed(self, detailed: bool) -> None:
        """Draw the full body (paused, stepped) or the light one (playing)."""
        self.body.set_detailed(detailed)

    def set_body_visible(self, visible: bool) -> None:
        """Show or hide the body (the skin drawn now; the other one stays hidden)."""
        self.body.set_visible(visible)

    def set_markers_visible(self, visible: bool) -> None:
        self.markers.SetVisibility(bool(visible))
        if visible:
            _set_points(self._pts, self.points)

    def set_pairs(self, pairs) -> None:
        """Highlight point pairs: list of ``(kind, point_a, point_b, label)``.

        ``kind`` is ``"key"`` or ``"secondary"``; names from
        :data:`core.model.character.POINT_NAMES`; ``label`` is drawn at the midpoint
        (``None``: the current distance on this character in cm).
        """
        self.pairs = self._valid(pairs)
        self._update_pairs()

    @staticmethod
    def _valid(pairs) -> list:
        return [p for p in pairs if p[1] in POINT_INDEX and p[2] in POINT_INDEX]

    def pair_distance(self, a: str, b: str) -> float:
        """Current distance between two sensitive points of this character, metres."""
        return float(np.linalg.norm(self.points[POINT_INDEX[a]] - self.points[POINT_INDEX[b]]))

    def _distance_text(self, a: str, b: str) -> str:
        """"3.4 cm" on this character; with a :attr:`reference` character also how far that
        is off the reference's distance of the same pair: "3.4 cm, +2.6"."""
        d = 100 * self.pair_distance(a, b)
        if self.reference is None:
            return f"{d:.1f} cm"
        return f"{d:.1f} cm, {d - 100 * self.reference.pair_distance(a, b):+.1f}"

    def _update_pairs(self) -> None:
        """Lines and labels of :attr:`pairs` at the current points.  The lines' cells and
        colours are rebuilt only when the pairs change, the label texts only when a text
        changes (VTK then renders no new text); otherwise the points move in place."""
        if not self.pairs:
            self.pair_actor.SetVisibility(False)
            self.label_actor.SetVisibility(False)
            return
        kinds = [(k, a, b) for k, a, b, _ in self.pairs]
        ends = self.points[[POINT_INDEX[n] for _, a, b in kinds for n in (a, b)]]
        if kinds != self._pair_kinds:
            self._rebuild_pairs(kinds, ends)
        else:
            _set_points(self._lines, ends)
        mids = 0.5 * (ends[0::2] + ends[1::2]) + self._label_shift
        texts = [("" if k == "key" else "2nd ") + (label if label is not None else self._distance_text(a, b))
                 for k, a, b, label in self.pairs]
        if _set_points(self._labels, mids) or texts != self._texts:
            self._set_texts(texts)
        self.pair_actor.SetVisibility(True)
        self.label_actor.SetVisibility(True)

    def _rebuild_pairs(self, kinds, ends) -> None:
        n = len(kinds)
        self._lines.points = ends
        self._lines.lines = np.column_stack([np.full(n, 2), 2 * np.arange(n), 2 * np.arange(n) + 1]).ravel()
        self._lines.cell_data["rgb"] = (np.array([PAIR_COLOURS.get(k, (1, 1, 1)) for k, *_ in kinds])
                                        * 255).astype(np.uint8)
        self._label_shift = np.array([LABEL_SHIFT.get(k, np.zeros(3)) for k, *_ in kinds])
        self._pair_kinds = kinds

    def _set_texts(self, texts) -> None:
        arr = vtkStringArray()
        arr.SetName("labels")
        for t in texts:
            arr.InsertNextValue(t)
        self._labels.GetPointData().AddArray(arr)
        self._labels.Modified()
        self._texts = texts

    def bounds(self) -> np.ndarray:
        """Current (min, max) corners of the drawn sensitive points, metres (2, 3)."""
        return np.array([self.points.min(axis=0), self.points.max(axis=0)])

    def remove(self) -> None:
        """Remove every actor of this character from its renderer."""
        for a in self.actors + [self.markers, self.pair_actor]:
            self.renderer.RemoveActor(a)
        self.renderer.RemoveViewProp(self.label_actor)
        self.actors = []
