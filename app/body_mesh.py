"""Shaded body meshes of a character, one mesh per joint, in joint-local frames.

Every joint frame is world-aligned in the rest pose (:mod:`core.model.skeleton`), so a
part built at its rest world position and shifted by minus the joint's rest
position is expressed in that joint's frame.  A frame then only moves each joint's
vertices rigidly by ``[R_j | p_j]`` from forward kinematics
(:class:`app.character_actor.SkinnedBody`); the geometry is built once per character
and detail (full, and lighter for playing).

Units: metres; Y up, the character faces +Z, its left is +X.  Colours are RGB
bytes in the point array ``"rgb"``.
"""

from __future__ import annotations

import numpy as np
import pyvista as pv
from vtkmodules.vtkRenderingCore import vtkActor, vtkPolyDataMapper

from core.model.character import POINT_INDEX
from core.model.kinematics import rest_points
from core.model.skeleton import DIGITS, JOINT_INDEX, JOINT_NAMES, SIDES

SKIN = (0.87, 0.72, 0.60)
TROUSERS = (0.22, 0.24, 0.30)
EYE = (0.10, 0.08, 0.08)
LIPS = (0.70, 0.30, 0.30)
HAIR = (0.25, 0.17, 0.10)
NAIL = (0.98, 0.86, 0.86)
FINGER_SCALE = 1.6   # finger radii drawn this much thicker than the character file's (they read at a distance)
PLAYING_DETAIL = 0.5  # tessellation of the meshes drawn while playing (paused or stepped: full)


def _polydata(points, tris, normals) -> pv.PolyData:
    """Triangle mesh with point normals; triangles are wound to agree with the normals
    (VTK's two-sided lighting darkens faces whose winding disagrees)."""
    points, tris = np.asarray(points, float), np.asarray(tris)
    a, b, c = points[tris[:, 0]], points[tris[:, 1]], points[tris[:, 2]]
    flip = np.einsum("ij,ij->i", np.cross(b - a, c - a), normals[tris].sum(axis=1)) < 0
    tris = np.where(flip[:, None], tris[:, ::-1], tris)
    mesh = pv.PolyData(points, faces=np.column_stack([np.full(len(tris), 3), tris]).ravel())
    mesh.point_data["Normals"] = normals
    mesh.point_data.active_normals_name = "Normals"
    return mesh


def _grid_tris(n_rows, n_cols):
    """Triangles of a (n_rows, n_cols) point grid that wraps around in the columns."""
    r, c = np.meshgrid(np.arange(n_rows - 1), np.arange(n_cols), indexing="ij")
    a = r * n_cols + c
    b = r * n_cols + (c + 1) % n_cols
    return np.concatenate([np.stack([a, b, b + n_cols], -1).reshape(-1, 3),
                           np.stack([a, b + n_cols, a + n_cols], -1).reshape(-1, 3)])


def capsule(p0, p1, r0, r1, n_theta=16, n_cap=5) -> pv.PolyData:
    """A tapered capsule from ``p0`` (radius ``r0``) to ``p1`` (radius ``r1``), metres."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    axis = p1 - p0
    length = float(np.linalg.norm(axis))
    a = axis / length if length > 1e-9 else np.array([0.0, 1.0, 0.0])
    # profile: angle of the surface normal from the equator, -90 deg (p0 pole) to +90 (p1 pole)
    t0 = np.linspace(-np.pi / 2, 0.0, n_cap)
    t1 = np.linspace(0.0, np.pi / 2, n_cap)
    along = np.concatenate([r0 * np.sin(t0), length + r1 * np.sin(t1)])
    rad = np.concatenate([r0 * np.cos(t0), r1 * np.cos(t1)])
    ang = np.concatenate([t0, t1])
    ref = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    u = np.cross(a, ref)
    u /= np.linalg.norm(u)
    v = np.cross(a, u)
    th = np.linspace(0.0, 2 * np.pi, n_theta, endpoint=False)
    ring = np.cos(th)[None, :, None] * u + np.sin(th)[None, :, None] * v
    pts = p0 + along[:, None, None] * a + rad[:, None, None] * ring
    nrm = np.cos(ang)[:, None, None] * ring + np.sin(ang)[:, None, None] * a
    return _polydata(pts.reshape(-1, 3), _grid_tris(len(along), n_theta), nrm.reshape(-1, 3))


def ellipsoid(centre, radii, res=20) -> pv.PolyData:
    """An ellipsoid at ``centre`` with semi-axes ``radii`` (x, y, z), metres."""
    radii = np.asarray(radii, float)
    n_lat, n_lon = max(6, res * 2 // 3), res
    lat = np.linspace(-np.pi / 2, np.pi / 2, n_lat)
    lon = np.linspace(0.0, 2 * np.pi, n_lon, endpoint=False)
    unit = np.stack([np.cos(lat)[:, None] * np.cos(lon), np.sin(lat)[:, None] * np.ones_like(lon),
                     np.cos(lat)[:, None] * np.sin(lon)], -1).reshape(-1, 3)
    nrm = unit / radii
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    return _polydata(unit * radii + np.asarray(centre, float), _grid_tris(n_lat, n_lon), nrm)


def rounded_box(centre, half, roundness=0.35, res=20) -> pv.PolyData:
    """A box with rounded edges (superellipsoid), half sizes ``half`` (x, y, z), metres.

    Built as an ellipsoid whose unit-sphere directions are pushed towards the
    box corners (signed power ``roundness``); normals follow the implicit surface.
    """
    half = np.asarray(half, float)
    e = ellipsoid((0.0, 0.0, 0.0), (1.0, 1.0, 1.0), res)
    d = np.asarray(e.points)
    p = np.sign(d) * np.abs(d) ** roundness
    # implicit |x|^(2/r) + ... = 1: gradient ~ sign(x)|x|^(2/r - 1) / half
    g = np.sign(p) * np.abs(p) ** (2.0 / roundness - 1.0) / half
    g /= np.maximum(np.linalg.norm(g, axis=1, keepdims=True), 1e-12)
    e.points = p * half + np.asarray(centre, float)
    e.point_data["Normals"] = g
    return e


def paint(mesh: pv.PolyData, colour) -> pv.PolyData:
    """Set the ``"rgb"`` point array of ``mesh`` to one colour (floats 0..1)."""
    rgb = (np.clip(np.asarray(colour, float), 0, 1) * 255).astype(np.uint8)
    mesh.point_data["rgb"] = np.tile(rgb, (mesh.n_points, 1))
    return mesh


def _num(d, key, default):
    v = d.get(key, default) if isinstance(d, dict) else default
    return float(v) if isinstance(v, (int, float)) and np.isfinite(v) and v > 0 else float(default)


def resolution(detail: float):
    """``n(k, lo)``: the tessellation ``k`` (segments around a capsule, an ellipsoid's
    resolution, ...) scaled by ``detail`` and kept at least ``lo``."""
    return lambda k, lo=3: max(int(lo), int(round(k * detail)))


def body_parts(character, shirt=(0.35, 0.45, 0.65), detail: float = 1.0) -> dict[int, pv.PolyData]:
    """Meshes of ``character`` keyed by joint index, each in that joint's local frame.

    Parameters
    ----------
    character : core.model.character.Character
        Shape from ``character.body`` (missing fields fall back to proportions of
        the rest skeleton, e.g. for characters imported from BVH).
    shirt : RGB floats
        Colour of the torso and upper arms (the viewport gives each pane its own).
    detail : float
        Tessellation relative to the full one (1): :data:`PLAYING_DETAIL` gives the
        lighter meshes drawn while playing (same shapes, fewer triangles).
    """
    n = resolution(detail)
    body = character.body if isinstance(character.body, dict) else {}
    P = character.rest_joint_positions()
    pts = rest_points(character)
    J = JOINT_INDEX
    stature = float(pts[POINT_INDEX["skull_vertex_pt"]][1])
    scale = stature / 1.75 if stature > 0.3 else 1.0
    skin = body.get("skin_colour", SKIN)
    torso = body.get("torso", {})
    parts: dict[int, list] = {j: [] for j in range(len(JOINT_NAMES))}

    def add(joint, mesh, colour):
        mesh.points = np.asarray(mesh.points) - P[J[joint]]
        parts[J[joint]].append(paint(mesh, colour))

    def pt(name):
        return pts[POINT_INDEX[name]]

    sh_l, sh_r = P[J["l_shoulder"]], P[J["r_shoulder"]]
    sh_y = 0.5 * (sh_l[1] + sh_r[1])
    sw = float(np.linalg.norm(sh_l - sh_r))
    width = _num(torso, "width", 1.05 * sw)
    waist = _num(torso, "waist_width", 0.8 * sw)
    depth = _num(torso, "depth", 0.125 * stature)
    root, chest = P[J["HumanoidRoot"]], P[J["vl1"]]

    # pelvis, abdomen and thighs ride on the (fixed) root
    add("HumanoidRoot", rounded_box(root + [0, -0.03 * scale, 0], (0.56 * waist, 0.07 * scale, 0.45 * depth), 0.5,
                                    n(20, 14)),
        TROUSERS)
    belly_h = max(chest[1] - root[1], 0.05)
    add("HumanoidRoot", rounded_box(0.5 * (root + chest), (0.5 * waist, 0.5 * belly_h + 0.02 * scale, 0.44 * depth),
                                     0.6, n(20, 14)), shirt)
    for sx in (1, -1):
        hip = root + [sx * 0.22 * waist, -0.05 * scale, 0]
        add("HumanoidRoot", capsule(hip, hip + [0.02 * sx * scale, -0.40 * scale, 0.02 * scale],
                                    0.075 * scale, 0.055 * scale, n(16, 10), n(5, 3)), TROUSERS)
    # chest up to the shoulders
    top = sh_y + 0.025 * scale
    bottom = chest[1] - 0.45 * belly_h
    add("vl1", rounded_box([0.0, 0.5 * (bottom + top), 0.5 * (sh_l[2] + sh_r[2])],
                           (0.5 * width, 0.5 * (top - bottom), 0.5 * depth), 0.55, n(20, 14)), shirt)
    # neck and head
    head = body.get("head", {})
    skull = P[J["skullbase"]]
    hc = skull + np.asarray(head.get("centre", [0.0, 0.07 * scale, 0.02 * scale]), float)
    radii = np.asarray(head.get("radii", [0.083 * scale, 0.118 * scale, 0.099 * scale]), float)
    neck_r = _num(body, "neck_radius", 0.05 * scale)
    add("vc7", capsule(P[J["vc7"]] + [0, -0.02 * scale, 0], skull + [0, 0.3 * radii[1], 0],
                       neck_r, 0.85 * neck_r, n(16, 10), n(5, 3)), skin)
    add("skullbase", ellipsoid(hc, radii, n(28, 20)), skin)
    hair = ellipsoid(hc + [0, 0.14 * radii[1], -0.07 * radii[2]], radii * [1.05, 0.93, 0.99], n(24, 18))
    add("skullbase", hair, HAIR)
    for s in SIDES:
        eye = pt(f"{s}_eye_pt")
        add("skullbase", ellipsoid(eye, radii * [0.14, 0.07, 0.06], n(12, 6)), EYE)
        ear = pt(f"{s}_tragion_pt")
        add("skullbase", ellipsoid(ear, radii * [0.10, 0.26, 0.16], n(12, 6)), skin)
    nose = pt("pronasale_pt")
    base = nose - np.array([0.0, -0.05, 0.2]) * radii[2]
    add("skullbase", capsule(base, nose, 0.14 * radii[0], 0.2 * 0.14 * radii[0], n(12, 6), n(3, 2)), skin)
    add("skullbase", ellipsoid(pt("stomion_pt"), radii * [0.28, 0.05, 0.05], n(14, 6)), LIPS)

    for s in SIDES:
        _arm(add, P, pts, body, s, skin, shirt, scale, n)
    return {j: merge(lst) for j, lst in parts.items() if lst}


def merge(meshes) -> pv.PolyData:
    """Concatenate triangle meshes keeping their ``rgb`` and ``Normals`` point arrays."""
    if len(meshes) == 1:
        return meshes[0]
    pts, tris, off = [], [], 0
    for m in meshes:
        pts.append(np.asarray(m.points))
        tris.append(np.asarray(m.faces).reshape(-1, 4)[:, 1:] + off)
        off += m.n_points
    out = _polydata(np.concatenate(pts), np.concatenate(tris),
                    np.concatenate([np.asarray(m.point_data["Normals"]) for m in meshes]))
    out.point_data["rgb"] = np.concatenate([np.asarray(m.point_data["rgb"]) for m in meshes])
    return out


def _arm(add, P, pts, body, s, skin, shirt, scale, n):
    J = JOINT_INDEX
    ua_r = _num(body, "upper_arm_radius", 0.045 * scale)
    fa_r = _num(body, "forearm_radius", 0.038 * scale)
    wr_r = _num(body, "wrist_radius", 0.028 * scale)
    sh, el, wr = P[J[f"{s}_shoulder"]], P[J[f"{s}_elbow"]], P[J[f"{s}_wrist"]]
    add(f"{s}_shoulder", ellipsoid(sh, (1.15 * ua_r,) * 3, n(12, 6)), shirt)
    add(f"{s}_shoulder", capsule(sh, el, ua_r, 0.8 * ua_r, n(14, 10), n(4, 3)), shirt)
    add(f"{s}_elbow", capsule(el, wr, max(fa_r, 0.86 * ua_r), wr_r, n(14, 10), n(4, 3)), skin)
    _hand(add, P, pts, body, s, skin, scale, n)


def oriented_ellipsoid(centre, axes, radii, res=12) -> pv.PolyData:
    """An ellipsoid at ``centre`` with semi-axes ``radii`` along the rows of ``axes`` (3, 3)."""
    axes = np.asarray(axes, float)
    e = ellipsoid((0.0, 0.0, 0.0), radii, res)
    e.points = np.asarray(e.points) @ axes + np.asarray(centre, float)
    e.point_data["Normals"] = np.asarray(e.point_data["Normals"]) @ axes
    return e


def _frame(along, towards):
    """Rows: a unit vector across, one ``towards`` (made normal to ``along``), ``along``."""
    a = along / max(np.linalg.norm(along), 1e-9)
    n = towards - a * (towards @ a)
    n = n / max(np.linalg.norm(n), 1e-9)
    return np.stack([np.cross(n, a), n, a])


def _hand(add, P, pts, body, s, skin, scale, n):
    """Rounded palm with thenar and hypothenar pads, tapered fingers with nails, a thumb."""
    J = JOINT_INDEX
    wr = P[J[f"{s}_wrist"]]
    palm = body.get("palm", {})
    mid1 = P[J[f"{s}_middle1"]]
    plen = _num(palm, "length", float(np.linalg.norm(mid1 - wr)))
    pw = _num(palm, "width", 0.045 * scale)
    th = _num(palm, "thickness", 0.028 * scale)
    centre = wr + 0.5 * (mid1 - wr) * (plen / max(float(np.linalg.norm(mid1 - wr)), 1e-6))
    add(f"{s}_wrist", rounded_box(centre, (0.5 * th, 0.5 * plen + 0.006 * scale, 0.5 * pw), 0.6, n(14, 8)), skin)
    palm_dir = pts[POINT_INDEX[f"{s}_palm_centre_pt"]] - pts[POINT_INDEX[f"{s}_back_of_hand_pt"]]
    normal = palm_dir / max(np.linalg.norm(palm_dir), 1e-9)
    axes = _frame(mid1 - wr, palm_dir)
    for pad, size in (("thenar", (0.30, 0.5, 0.34)), ("hypothenar", (0.20, 0.45, 0.30))):
        c = pts[POINT_INDEX[f"{s}_{pad}_pt"]] - 0.33 * th * normal     # sunk into the palm, not through it
        add(f"{s}_wrist", oriented_ellipsoid(c, axes, (size[0] * pw, size[1] * th, size[2] * plen),
                                                     n(10, 6)), skin)
    radius = body.get("finger_radius", {})
    for k, d in enumerate(DIGITS, start=1):
        r = FINGER_SCALE * _num(radius, d, 0.0045 * scale)
        tip = pts[POINT_INDEX[f"{s}_carpal_distal_phalanx_{k}_tip"]]
        pad = pts[POINT_INDEX[f"{s}_distal_phalanx_{k}_pad_pt"]]
        _digit(add, [P[J[f"{s}_{d}{i}"]] for i in (1, 2, 3)] + [tip], pad, r, d == "thumb", f"{s}_{d}", skin, n)


def _digit(add, chain, pad, r, thumb, name, skin, n):
    """Three tapered segments (the thumb's first one thick, the base of the thumb), a nail."""
    radii = [(2.1 * r, 1.5 * r), (1.4 * r, 1.25 * r), (1.22 * r, 1.0 * r)] if thumb else \
        [(1.08 * r, 1.0 * r), (0.98 * r, 0.9 * r), (0.88 * r, 0.8 * r)]
    for i, (r0, r1) in enumerate(radii):
        seg = chain[i + 1] - chain[i]
        end = chain[i + 1] - seg * (r1 / max(np.linalg.norm(seg), 1e-6)) if i == 2 else chain[i + 1]
        add(f"{name}{i + 1}", capsule(chain[i], end, r0, r1, n(9, 6), n(3, 2)), skin)
    seg = chain[3] - chain[2]
    axes = _frame(seg, chain[2] + 0.6 * seg - pad)          # from the pad towards the nail side
    r_end = radii[2][1]
    centre = chain[2] + 0.6 * seg + axes[1] * 0.9 * r_end
    add(f"{name}3", oriented_ellipsoid(centre, axes, (0.8 * r_end, 0.3 * r_end, 0.34 * np.linalg.norm(seg)),
                                         n(7, 6)),
        NAIL)


def rgb_actor(mesh) -> vtkActor:
    """An actor of ``mesh`` coloured directly by its ``rgb`` point array (uint8 colours);
    the caller sets its shading."""
    mapper = vtkPolyDataMapper()
    mapper.SetInputData(mesh)
    mapper.SetScalarModeToUsePointFieldData()
    mapper.SelectColorArray("rgb")
    mapper.SetColorModeToDirectScalars()
    mapper.ScalarVisibilityOn()
    actor = vtkActor()
    actor.SetMapper(mapper)
    return actor
