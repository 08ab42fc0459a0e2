"""BVH on the project skeleton: export/import of clips, characters from BVH skeletons.

* :func:`bvh_from_clip` / :func:`write_clip_bvh`: a clip on a character as BVH
  with our joint names and rest offsets; the root has 6 channels, every other
  joint 3 rotation channels ordered with our DOF axes first in their
  application order, value = sign * angle in degrees, unused axes 0.
* :func:`character_from_bvh`: a :class:`~core.character.Character` from a BVH
  skeleton's rest pose, built with :func:`core.character_builder.build_character`
  from its measures (so the sensitive points come from the template scaled to
  its hand and head), then given the BVH's own torso, arm and finger geometry.
* :func:`clip_from_bvh`: motion of a project-skeleton BVH (read back exactly)
  or of a Mixamo/MocapBank BVH (retargeted to our 70 DOF through the joint
  mapping of :mod:`core.bvh_mapping`, with a per-bone alignment of the rest
  poses, dropping what a joint cannot do and clamping to limits, and saying so
  in the report).

Lengths in metres, angles in radians inside, degrees in files.  The method is
described in ``docs/bvh.md``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import bvh as B
from .skeletons.model import claims_project, import_skeleton
from .skeletons.root import root_from_world, root_summary, root_transform
from .character import POINT_INDEX, Character
from .character_builder import FINGER_Z, Measures, build_character
from .clip import Clip
from .errors import FormatError
from .kinematics import forward
from .skeleton import DIGITS, DOFS, JOINT_INDEX, JOINT_NAMES, N_DOF, PARENT
from .transforms import (euler_from_matrix, matrix_from_axis_angle,
                         matrix_from_axis_index, normalize, quaternion_from_matrix)

AXIS_NAMES = "XYZ"
ROOT_CHANNELS = ("Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation")

#: (dof index, principal axis 0/1/2, sign) per joint, in application order
JOINT_AXES = {j: [(i, int(np.argmax(np.abs(d.axis))), float(np.sign(d.axis[int(np.argmax(np.abs(d.axis)))])))
                  for i, d in enumerate(DOFS) if d.joint == j] for j in JOINT_NAMES}

#: build_character places the skull base 1.62/1.86 of the head height below the vertex
SKULL_TO_VERTEX = 1.62 / 1.86
VERTEX_ABOVE_HIP = B.VERTEX_ABOVE_HIP


def joint_channels(joint: str) -> tuple:
    """Rotation channels we write for a non-root joint: our DOF axes first, then the rest."""
    axes = [k for _, k, _ in JOINT_AXES[joint]]
    axes += [k for k in range(3) if k not in axes]
    return tuple(AXIS_NAMES[k] + "rotation" for k in axes)


def _tip_point(joint: str):
    """Name of the sensitive point that becomes the End Site of a leaf joint."""
    if joint == "skullbase":
        return "skull_vertex_pt"
    if joint[-1] == "3" and joint[2:-1] in DIGITS:
        return f"{joint[0]}_carpal_distal_phalanx_{DIGITS.index(joint[2:-1]) + 1}_tip"
    return None


# =============================================================================
# export
# =============================================================================
def bvh_from_clip(clip: Clip, character: Character, units: str = "m",
                  header: bool = True) -> B.Bvh:
    """A clip on ``character`` as a :class:`~core.bvh.Bvh` on the project skeleton.

    The root OFFSET is zero and its position channels hold the character's
    root position, so readers that add and readers that replace the root
    offset agree.  With ``header`` the HIERARCHY line carries a one-line
    comment with the gloss, meaning, contact class, character, fps and unit.
    """
    if units not in B.UNITS:
        raise FormatError(f"unknown unit {units!r} (choose from {', '.join(B.UNITS)})")
    k = 1.0 / B.UNITS[units]
    leaves = {j for j in JOINT_NAMES} - {JOINT_NAMES[p] for p in PARENT if p >= 0}
    joints = []
    for i, name in enumerate(JOINT_NAMES):
        end = None
        if name in leaves:
            pt = _tip_point(name)
            if pt and character.point_joint[POINT_INDEX[pt]] == i:
                end = character.point_offset[POINT_INDEX[pt]] * k
        if i == 0:
            joints.append(B.BvhJoint(name, -1, np.zeros(3), ROOT_CHANNELS, end))
        else:
            joints.append(B.BvhJoint(name, int(PARENT[i]), character.offsets[i] * k,
                                     joint_channels(name), end))
    n = clip.n_frames
    cols = list(_root_columns(clip, character, k))
    deg = np.degrees(clip.dof)
    for name in JOINT_NAMES[1:]:
        block = np.zeros((n, 3))
        for c, (i, _, s) in enumerate(JOINT_AXES[name]):
            block[:, c] = s * deg[:, i]
        cols.append(block)
    frames = np.concatenate(cols, axis=1)
    hdr = None
    if header:
        hdr = {"format": "signretarget-bvh", "version": 1, "units": units,
               "gloss": clip.gloss, "meaning": clip.meaning,
               "contact_class": clip.contact_class, "character": clip.character,
               "fps": clip.fps}
    return B.Bvh(joints=joints, frames=frames, frame_time=1.0 / clip.fps, header=hdr)


def _root_columns(clip: Clip, character: Character, k: float) -> tuple:
    """Root position (file units) and X-Y-Z rotation (degrees) columns: the character's root
    offset plus the clip's root motion (:mod:`core.skeletons.root`), else the offset alone."""
    n = clip.n_frames
    R, t = root_transform(clip.root, n)
    pos = (character.offsets[0] + t) * k
    rot = np.degrees(euler_from_matrix(R, "XYZ")) if clip.root is not None else np.zeros((n, 3))
    return pos, rot


def write_clip_bvh(path, clip: Clip, character: Character, units: str = "m",
                   header: bool = True) -> None:
    """Write ``clip`` on ``character`` as a project-skeleton BVH file, atomically."""
    B.write_bvh(path, bvh_from_clip(clip, character, units, header))


# =============================================================================
# shared helpers
# =============================================================================
def _open(src, units, mapping=None):
    """(bvh, import skeleton or None for our own layout, unit, scale, source, reason)."""
    bvh = src if isinstance(src, B.Bvh) else B.read_bvh(src)
    if not bvh.joints:
        raise FormatError("BVH file has no joints", bvh.path, 1)
    if claims_project(bvh) and mapping is None:
        _check_project(bvh)
        unit, scale, source, why = B.resolve_units(bvh, units)
        return bvh, None, unit, scale, source, why
    sk = import_skeleton(bvh, units, mapping)
    return bvh, sk, sk.unit, sk.scale, sk.units_source, sk.units_reason


def _check_project(bvh: B.Bvh) -> None:
    """A project-skeleton file must hold exactly our joints, in our tree."""
    for j in bvh.joints:
        if j.name not in JOINT_INDEX:
            raise FormatError(f"unknown joint {j.name!r} in a project-skeleton BVH file "
                              f"(expected the H-Anim names of core.skeleton)",
                              bvh.path, j.line or None)
        want = PARENT[JOINT_INDEX[j.name]]
        got = bvh.joints[j.parent].name if j.parent >= 0 else None
        if (JOINT_NAMES[want] if want >= 0 else None) != got:
            raise FormatError(f"joint {j.name!r} must be a child of "
                              f"{JOINT_NAMES[want] if want >= 0 else 'nothing (root)'!r}, "
                              f"not {got!r}", bvh.path, j.line or None)
    missing = [n for n in JOINT_NAMES if n not in set(bvh.names)]
    if missing:
        raise FormatError(f"project-skeleton BVH file lacks joint {missing[0]!r}"
                          + (f" and {len(missing) - 1} more" if len(missing) > 1 else ""),
                          bvh.path, bvh.joints[0].line or None)


def _min_rotation(u, d):
    """Rotations (..., 3, 3) taking unit vectors ``u`` onto unit vectors ``d`` by the shortest arc."""
    u, d = normalize(u), normalize(d)
    ax = np.cross(u, d)
    s = np.linalg.norm(ax, axis=-1)
    c = np.sum(u * d, axis=-1)
    # opposite vectors: any axis perpendicular to u
    perp = np.cross(u, np.where(np.abs(u[..., :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]))
    ax = np.where((s < 1e-12)[..., None], perp, ax)
    return matrix_from_axis_angle(normalize(ax), np.arctan2(s, c))


def _bone_children():
    """Project joint -> the joint that ends its bone (None: the joint's tip point)."""
    out = {}
    for s in "lr":
        out[f"{s}_shoulder"] = f"{s}_elbow"
        out[f"{s}_elbow"] = f"{s}_wrist"
        out[f"{s}_wrist"] = f"{s}_middle1"
        for d in DIGITS:
            out[f"{s}_{d}1"] = f"{s}_{d}2"
            out[f"{s}_{d}2"] = f"{s}_{d}3"
            out[f"{s}_{d}3"] = None
    return out


BONE_CHILD = _bone_children()


# =============================================================================
# characters
# =============================================================================
def _measures(pos, idx, tip, top_y, hips_y, floor_y, legs) -> Measures:
    """Measures (metres) from rest positions ``pos`` (indexed through ``idx``).

    ``tip(joint)`` is the rest vector from a project joint's source to its End
    Site in metres, or None.
    """
    def dist(a, b):
        return float(np.linalg.norm(pos[idx[a]] - pos[idx[b]]))

    ups = [dist(f"{s}_shoulder", f"{s}_elbow") for s in "lr"]
    fores = [dist(f"{s}_elbow", f"{s}_wrist") for s in "lr"]
    hands, palms = [], []
    for s in "lr":
        chain = [f"{s}_wrist", f"{s}_middle1", f"{s}_middle2", f"{s}_middle3"]
        if all(c in idx for c in chain):
            end = tip(chain[-1])
            hands.append(sum(dist(a, b) for a, b in zip(chain, chain[1:]))
                         + (float(np.linalg.norm(end)) if end is not None else 0.0))
        if f"{s}_index1" in idx and f"{s}_pinky1" in idx:
            palms.append(dist(f"{s}_index1", f"{s}_pinky1")
                         / (FINGER_Z["index"] - FINGER_Z["pinky"]))
    head_height = (top_y - pos[idx["skullbase"], 1]) / SKULL_TO_VERTEX
    stature = top_y - floor_y if legs else (top_y - hips_y) / VERTEX_ABOVE_HIP
    return Measures(stature=stature,
                    shoulder_width=dist("l_shoulder", "r_shoulder"),
                    upper_arm=float(np.mean(ups)), forearm=float(np.mean(fores)),
                    hand=float(np.mean(hands)) if hands else None,
                    head_height=head_height,
                    palm_width=float(np.mean(palms)) if palms else None)


def _head_top(sk):
    """Rest height (m) of the head top: the mapping's head-top joint, else the head's
    End Site (or only child), else 0.15 m above the head joint."""
    if "head_top" in sk.idx:
        return float(sk.rest[sk.idx["head_top"], 1])
    h = sk.idx["skullbase"]
    t = sk.tip(h)
    return float(sk.rest[h, 1] + (t[1] if t is not None and t[1] > 0 else 0.15))


def character_from_bvh(src, units: str | None = None, name: str | None = None,
                       mapping=None) -> Character:
    """A character from a BVH skeleton's rest pose (see ``docs/bvh.md``).

    Parameters
    ----------
    src : path of a BVH file, or a :class:`~core.bvh.Bvh`
    units : ``m``, ``cm``, ``mm``, ``inch`` or None to infer (see :func:`core.bvh.resolve_units`)
    name : character name (default: the file's stem)

    Measures taken from the rest pose (metres): shoulder width (between the
    upper-arm joints), upper arm, forearm, hand (wrist to middle fingertip,
    when fingers exist), palm width (index to little-finger knuckle, when
    fingers exist), head height (from head joint to head top), stature (head
    top to the lowest point when the skeleton has legs, else from the hip).
    :func:`build_character` turns them into a character with template
    sensitive points; then the offsets of the torso, shoulders, arm segments
    and (when present) fingers and fingertips are replaced by the BVH's own,
    turned into our rest pose.  To change sensitive points, save the
    character (``signretarget convert ... --save-character F``), edit the JSON
    file and use it with ``--character F``.
    """
    bvh, sk, unit, scale, _, _ = _open(src, units, mapping)
    nm = name or (Path(bvh.path).stem if bvh.path else "bvh")
    if sk is None:
        return _project_character(bvh, scale, nm)
    return _third_party_character(sk, nm)


def _project_character(bvh, scale, nm):
    hdr = bvh.header or {}
    offsets = np.array([bvh.joints[bvh.index(n)].offset for n in JOINT_NAMES]) * scale
    root = bvh.joints[bvh.index("HumanoidRoot")]
    trans = bvh.local_translations()[0, bvh.index("HumanoidRoot")] if bvh.n_frames else root.offset
    offsets[0] = trans * scale
    cname = hdr.get("character")
    if isinstance(cname, str) and cname:
        from .characters import bundled_names, get_character
        if cname in bundled_names():
            ch = get_character(cname)
            if np.allclose(ch.offsets, offsets, atol=1e-6):
                return ch
    rest = offsets.copy()
    for j, p in enumerate(PARENT):
        if p >= 0:
            rest[j] += rest[p]
    idx = {n: i for i, n in enumerate(JOINT_NAMES)}

    def tip(joint):
        e = bvh.joints[bvh.index(joint)].end_site
        return None if e is None else e * scale

    head = tip("skullbase")
    top = rest[JOINT_INDEX["skullbase"], 1] + (head[1] if head is not None else 0.15)
    meas = _measures(rest, idx, tip, top, 0.0, 0.0, True)
    ch = build_character(nm, meas, description=f"built from the project-skeleton BVH {bvh.path}")
    ch.offsets = offsets
    for j, n in enumerate(JOINT_NAMES):
        pt = _tip_point(n)
        e = bvh.joints[bvh.index(n)].end_site
        if pt and e is not None:
            ch.point_offset[POINT_INDEX[pt]] = e * scale
            ch.point_joint[POINT_INDEX[pt]] = j
    _refresh_measures(ch)
    ch.source = str(bvh.path)
    ch.validate(bvh.path)
    return ch


def _third_party_character(sk, nm):
    bvh, m, idx, pos = sk.bvh, sk.mapping, sk.idx, sk.rest
    _, ends = bvh.rest_end_sites()
    ys = np.concatenate([pos[:, 1], sk.to_ours(ends)[:, 1] if ends.size else np.empty(0)])
    hips = idx["HumanoidRoot"]
    top = _head_top(sk)
    floor = float(ys.min())
    legs = (pos[hips, 1] - floor) > 0.5 * (top - pos[hips, 1])

    def tip(joint):
        return sk.tip(idx[joint])

    meas = _measures(pos, idx, tip, top, pos[hips, 1], floor, legs)
    ch = build_character(nm, meas, description=f"built from the {m.kind}-style BVH {bvh.path}")
    off = ch.offsets
    J = JOINT_INDEX
    piv = idx["vl1"]
    if legs:
        off[J["HumanoidRoot"]] = [0.0, pos[hips, 1] - floor, 0.0]
    off[J["vl1"]] = pos[piv] - pos[hips]
    neck = idx.get("vc7", idx["skullbase"])
    off[J["vc7"]] = pos[neck] - pos[piv]
    off[J["skullbase"]] = pos[idx["skullbase"]] - pos[neck]
    for s in "lr":
        off[J[f"{s}_shoulder"]] = pos[idx[f"{s}_shoulder"]] - pos[piv]
        off[J[f"{s}_elbow"]] = [0.0, -np.linalg.norm(pos[idx[f"{s}_elbow"]] - pos[idx[f"{s}_shoulder"]]), 0.0]
        off[J[f"{s}_wrist"]] = [0.0, -np.linalg.norm(pos[idx[f"{s}_wrist"]] - pos[idx[f"{s}_elbow"]]), 0.0]
    for s in "lr":
        if m.has_fingers(s):
            _overlay_fingers(ch, sk, s)
    _place_eyes(ch, sk)
    _refresh_measures(ch)
    ch.source = str(bvh.path)
    ch.validate(bvh.path)
    return ch


#: an eye joint sits at the eyeball's centre; our eye point is on the cornea, this far in front
EYEBALL_RADIUS = 0.012
FACE_POINTS = ("glabella_pt", "pronasale_pt", "stomion_pt", "menton_pt", "l_cheek_pt",
               "r_cheek_pt", "l_eye_pt", "r_eye_pt")


def _place_eyes(ch: Character, sk) -> None:
    """Eye joints, when the skeleton has both, place the eye points; the other face points
    (brow, nose, mouth, chin, cheeks) move with the eyes' midpoint."""
    if not ("l_eye" in sk.idx and "r_eye" in sk.idx):
        return
    head = sk.rest[sk.idx["skullbase"]]
    eyes = {s: sk.rest[sk.idx[f"{s}_eye"]] - head + [0.0, 0.0, EYEBALL_RADIUS] for s in "lr"}
    old = (ch.point_offset[POINT_INDEX["l_eye_pt"]] + ch.point_offset[POINT_INDEX["r_eye_pt"]]) / 2
    shift = (eyes["l"] + eyes["r"]) / 2 - old
    for p in FACE_POINTS:
        ch.point_offset[POINT_INDEX[p]] = ch.point_offset[POINT_INDEX[p]] + shift
    for s in "lr":
        ch.point_offset[POINT_INDEX[f"{s}_eye_pt"]] = eyes[s]


#: a rest hand twist within this of a quarter turn is taken as exactly that (palms down,
#: forward, in ... are conventions, not measurements)
TWIST_SNAP_DEG = 20.0


def _forearm_alignment(sk, s) -> np.ndarray:
    """Shortest-arc alignment of our straight-down arm onto the BVH's upper arm, then forearm."""
    pos, idx = sk.rest, sk.idx
    down = np.array([0.0, -1.0, 0.0])
    A = _min_rotation(down, pos[idx[f"{s}_elbow"]] - pos[idx[f"{s}_shoulder"]])
    return _min_rotation(A @ down, pos[idx[f"{s}_wrist"]] - pos[idx[f"{s}_elbow"]]) @ A


def hand_twist(sk, s) -> float:
    """Rest twist (radians) of the BVH's hand about its forearm, from the across-palm axis
    (index to little-finger knuckle; 0: palms as ours would be after the arm's shortest
    arc, e.g. palms down in a T-pose), snapped to a quarter turn within TWIST_SNAP_DEG."""
    pos, idx = sk.rest, sk.idx
    a = _forearm_alignment(sk, s).T @ (pos[idx[f"{s}_index1"]] - pos[idx[f"{s}_pinky1"]])
    th = float(np.arctan2(a[0], a[2]))
    q = np.radians(90.0) * round(th / np.radians(90.0))
    return q if abs(np.degrees(th - q)) <= TWIST_SNAP_DEG else th


def _hand_alignment(ch: Character, sk, s) -> np.ndarray:
    """Rotation taking our rest hand frame onto the BVH's: the forearm's alignment, turned
    about the forearm by the hand's rest twist (the BVH's hand is taken as straight in
    line with its forearm at rest; any bend becomes part of the imported hand)."""
    return _forearm_alignment(sk, s) @ matrix_from_axis_index(1, hand_twist(sk, s))


def _overlay_fingers(ch: Character, sk, s) -> None:
    """Give ``ch`` the BVH's finger geometry, turned into our rest pose by the hand alignment."""
    A = _hand_alignment(ch, sk, s)
    pos, idx = sk.rest, sk.idx
    J = JOINT_INDEX
    sx = 1.0 if s == "l" else -1.0
    palmar = np.array([-sx, 0.0, 0.0])
    thick = ch.body["palm"]["thickness"]
    for k, d in enumerate(DIGITS, start=1):
        chain = [f"{s}_wrist"] + [f"{s}_{d}{i}" for i in (1, 2, 3)]
        for a, b in zip(chain, chain[1:]):
            ch.offsets[J[b]] = A.T @ (pos[idx[b]] - pos[idx[a]])
        tipv = sk.tip(idx[chain[-1]])
        if tipv is None:
            continue
        tip = A.T @ tipv
        rad = ch.body["finger_radius"][d]
        ch.point_offset[POINT_INDEX[f"{s}_carpal_distal_phalanx_{k}_tip"]] = tip
        if d == "thumb":
            pad_dir = np.array([-0.6 * sx, 0.0, -0.8])
        else:
            pad_dir = palmar
            ch.point_offset[POINT_INDEX[f"{s}_metacarpal_phalanx_{k}_pt"]] = (
                ch.offsets[J[f"{s}_{d}1"]] - palmar * thick / 2.0)
        ch.point_offset[POINT_INDEX[f"{s}_distal_phalanx_{k}_pad_pt"]] = 0.55 * tip + pad_dir * rad
        ch.body.setdefault("distal_length", {})[d] = round(float(np.linalg.norm(tip)), 6)


def _refresh_measures(ch: Character) -> None:
    d = dict(ch.measures.get("defining", {}))
    ch.measures = {"defining": d, "key": ch.key_measures()}


# =============================================================================
# motion import
# =============================================================================
def _local_from_dof(joint: str, dof: np.ndarray) -> np.ndarray:
    R = np.broadcast_to(np.eye(3), (dof.shape[0], 3, 3))
    for i, k, s in JOINT_AXES[joint]:
        R = R @ matrix_from_axis_index(k, s * dof[:, i])
    return R


def _decompose(L: np.ndarray, joint: str) -> tuple:
    """Best DOF values (radians, per DOF of ``joint``) for local rotations L (N, 3, 3).

    Three DOF: exact intrinsic Euler decomposition in our axis order.  Two DOF:
    Euler with the missing axis last, which is dropped.  One DOF: the twist
    about the DOF axis (closest rotation about it).  Returns (values (N, n),
    dropped angle per frame (N,), radians).
    """
    axes = JOINT_AXES[joint]
    n = L.shape[0]
    if len(axes) == 1:
        _, k, s = axes[0]
        q = quaternion_from_matrix(L)
        th = 2.0 * np.arctan2(q[:, 1 + k], q[:, 0])
        th = (th + np.pi) % (2 * np.pi) - np.pi
        vals = (th / s)[:, None]
    else:
        order = [k for _, k, _ in axes]
        order += [k for k in range(3) if k not in order]
        e = euler_from_matrix(L, "".join(AXIS_NAMES[k] for k in order))
        vals = np.stack([e[:, c] / axes[c][2] for c in range(len(axes))], axis=1)
    if len(axes) == 3:
        return vals, np.zeros(n)
    dof = np.zeros((n, N_DOF))
    for c, (i, _, _) in enumerate(axes):
        dof[:, i] = vals[:, c]
    return vals, _angle(np.swapaxes(_local_from_dof(joint, dof), 1, 2) @ L)


def _angle(R) -> np.ndarray:
    """Rotation angle of matrices (..., 3, 3), radians."""
    c = (np.trace(R, axis1=-2, axis2=-1) - 1.0) / 2.0
    return np.arccos(np.clip(c, -1.0, 1.0))


class _Solver:
    """Sequential per-joint solve, parents first, with clamping and bookkeeping."""

    def __init__(self, character: Character, n: int):
        self.ch = character
        self.dof = np.zeros((n, N_DOF))
        self.G = np.empty((n, len(JOINT_NAMES), 3, 3))
        self.Y = np.empty((n, len(JOINT_NAMES), 3))
        self.dropped = {}
        self.raw = np.zeros((n, N_DOF))

    def set(self, joint: str, vals: np.ndarray, dropped=None) -> None:
        for c, (i, _, _) in enumerate(JOINT_AXES[joint]):
            self.raw[:, i] = vals[:, c]
            self.dof[:, i] = np.clip(vals[:, c], self.ch.limits[i, 0], self.ch.limits[i, 1])
        if dropped is not None:
            self.dropped[joint] = np.maximum(self.dropped.get(joint, 0.0), dropped)

    def place(self, joint: str) -> None:
        """World rotation and position of ``joint`` from its parent and its (clamped) DOF."""
        j = JOINT_INDEX[joint]
        p = PARENT[j]
        L = _local_from_dof(joint, self.dof)
        if p < 0:
            self.G[:, j] = L
            self.Y[:, j] = self.ch.offsets[j]
        else:
            self.G[:, j] = self.G[:, p] @ L
            self.Y[:, j] = self.Y[:, p] + self.G[:, p] @ self.ch.offsets[j]

    def solve_generic(self, joint: str, target) -> None:
        """DOF of ``joint`` from a target world rotation (None: keep zero)."""
        j = JOINT_INDEX[joint]
        if target is not None and JOINT_AXES[joint]:
            L = np.swapaxes(self.G[:, PARENT[j]], 1, 2) @ target
            vals, dropped = _decompose(L, joint)
            self.set(joint, vals, dropped)
        self.place(joint)


def _project_dof(bvh: B.Bvh) -> tuple:
    """DOF (N, 70) radians from a project-skeleton BVH, and the dropped angle per joint."""
    n = bvh.n_frames
    dof = np.zeros((n, N_DOF))
    dropped = {}
    local = None
    for name in JOINT_NAMES[1:]:
        b = bvh.index(name)
        axes = JOINT_AXES[name]
        if not axes:
            continue
        chans = bvh.joints[b].channels
        rot = [c for c in chans if c in B.ROTATION_CHANNELS]
        if tuple(rot[:len(axes)]) == joint_channels(name)[:len(axes)]:
            for c, (i, _, s) in enumerate(axes):
                dof[:, i] = np.radians(bvh.channel(b, rot[c])) / s
            extra = [bvh.channel(b, c) for c in rot[len(axes):]]
            if extra:
                dropped[name] = np.radians(np.max(np.abs(np.stack(extra)), axis=0))
        else:  # another tool rewrote the channel order: decompose the rotation
            if local is None:
                local = bvh.local_rotations()
            vals, dr = _decompose(local[:, b], name)
            for c, (i, _, _) in enumerate(axes):
                dof[:, i] = vals[:, c]
            dropped[name] = dr
    return dof, dropped


def _arm(sol: _Solver, s: str, T_sh, T_w, X_elb, X_wr) -> None:
    """Shoulder, elbow and wrist DOF of one arm.

    The upper arm is aimed at the BVH elbow and the forearm at the BVH wrist
    (our shoulder is fixed on the chest, the BVH's moves with its clavicle);
    the upper arm's twist is taken from the BVH and corrected so that the
    forearm lies in our elbow's flexion plane; pronation and the two wrist
    DOF reproduce the BVH hand orientation exactly (Euler decomposition),
    up to the joint limits.
    """
    ch = sol.ch
    J = JOINT_INDEX
    sh, el, wr = J[f"{s}_shoulder"], J[f"{s}_elbow"], J[f"{s}_wrist"]
    sol.place(f"{s}_shoulder")  # position of the shoulder joint (rotation recomputed below)
    Ysh = sol.Y[:, sh]
    e_up = normalize(ch.offsets[el])
    e_fore = normalize(ch.offsets[wr])
    (i_fl, k_fl, s_fl), (i_pr, k_pr, s_pr) = JOINT_AXES[f"{s}_elbow"]
    a_flex = np.eye(3)[k_fl] * s_fl
    G0 = _min_rotation(T_sh @ e_up, X_elb - Ysh) @ T_sh
    f = normalize(X_wr - (Ysh + G0 @ ch.offsets[el]))
    fl = np.einsum("nba,nb->na", G0, f)  # in the shoulder frame
    f_perp = fl - np.outer(fl @ e_up, e_up)
    n_bend = np.cross(a_flex, e_fore)
    n_perp = normalize(n_bend - (n_bend @ e_up) * e_up)
    psi = np.arctan2(np.cross(n_perp, f_perp) @ e_up, f_perp @ n_perp)
    w = np.clip((np.linalg.norm(f_perp, axis=1) - 0.05) / 0.15, 0.0, 1.0)
    Gsh = G0 @ matrix_from_axis_angle(e_up, w * psi)
    sol.solve_generic(f"{s}_shoulder", Gsh)
    Gsh = sol.G[:, sh]
    Yel = Ysh + Gsh @ ch.offsets[el]
    fl = np.einsum("nba,nb->na", Gsh, normalize(X_wr - Yel))
    fp = fl - np.outer(fl @ a_flex, a_flex)
    theta = np.arctan2(np.cross(e_fore, fp) @ a_flex, fp @ e_fore)
    out_of_plane = np.arcsin(np.clip(np.abs(fl @ a_flex), 0.0, 1.0))
    th_c = np.clip(theta, ch.limits[i_fl, 0], ch.limits[i_fl, 1])
    Gfl = Gsh @ matrix_from_axis_index(k_fl, s_fl * th_c)
    M = np.swapaxes(Gfl, 1, 2) @ T_w
    (_, k_wf, _), (_, k_dv, _) = JOINT_AXES[f"{s}_wrist"]
    e = euler_from_matrix(M, AXIS_NAMES[k_pr] + AXIS_NAMES[k_wf] + AXIS_NAMES[k_dv])
    sol.set(f"{s}_elbow", np.stack([theta, e[:, 0] / s_pr], axis=1), out_of_plane)
    sol.place(f"{s}_elbow")
    # the wrist from the clamped elbow: exact unless pronation was clamped
    sol.solve_generic(f"{s}_wrist", T_w)


def _chest_fit(ch: Character, X: np.ndarray, idx: dict) -> np.ndarray:
    """World chest rotation (N, 3, 3) that best fits the BVH's shoulders and head.

    Kabsch fit, about our chest joint, of our rest vectors chest -> shoulders
    and chest -> head joint onto the BVH's (positions ``X`` in our root frame).
    The BVH's spine bends over several joints and its shoulders ride on
    clavicles; a rigid fit places our shoulders closest to theirs.
    """
    J = JOINT_INDEX
    rest = ch.rest_joint_positions()
    c = rest[J["vl1"]]
    names = ["l_shoulder", "r_shoulder", "skullbase"]
    P = np.stack([rest[J[n]] - c for n in names])                    # (3, 3)
    Q = np.stack([X[:, idx[n]] - c for n in names], axis=1)          # (N, 3, 3)
    H = np.einsum("ka,nkb->nab", P, Q)
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(np.swapaxes(Vt, 1, 2) @ np.swapaxes(U, 1, 2)))
    D = np.broadcast_to(np.eye(3), H.shape).copy()
    D[:, 2, 2] = d
    return np.swapaxes(Vt, 1, 2) @ D @ np.swapaxes(U, 1, 2)


def _alignments(ch: Character, sk) -> dict:
    """Per mapped joint: rotation taking our rest bone direction onto the BVH's.

    Torso and head: identity (both skeletons stand upright facing +Z).  Arm
    and finger bones: the shortest arc from the parent's aligned direction,
    so twist follows the parent; the hand, when fingers exist, uses its full
    frame (middle-finger direction and the index-to-little-finger axis).
    """
    pos, idx = sk.rest, sk.idx
    cr = ch.rest_joint_positions()
    A = {j: np.eye(3) for j in ("HumanoidRoot", "vl1", "vc7", "skullbase")}
    for name in JOINT_NAMES:
        if name in A or name not in idx:
            continue
        p = JOINT_NAMES[PARENT[JOINT_INDEX[name]]]
        Ap = A.get(p, np.eye(3))
        child = BONE_CHILD[name]
        if name.endswith("_wrist") and all(f"{name[0]}_{d}1" in idx for d in ("middle", "index", "pinky")):
            A[name] = _hand_alignment(ch, sk, name[0])
            continue
        if child is not None and child in idx:
            ours = cr[JOINT_INDEX[child]] - cr[JOINT_INDEX[name]]
            theirs = pos[idx[child]] - pos[idx[name]]
        else:
            pt = _tip_point(name)
            ours = (ch.point_offset[POINT_INDEX[pt]] if pt
                    else cr[JOINT_INDEX[child]] - cr[JOINT_INDEX[name]])
            theirs = sk.tip(idx[name])
        if theirs is None or np.linalg.norm(theirs) < 1e-9:
            A[name] = Ap
            continue
        A[name] = _min_rotation(Ap @ ours, theirs) @ Ap
    return A


def clip_from_bvh(src, units: str | None = None, character: Character | None = None,
                  gloss: str | None = None, mapping=None) -> tuple:
    """Import BVH motion as a clip on the project skeleton.

    Parameters
    ----------
    src : path of a BVH file, or a :class:`~core.bvh.Bvh`
    units : ``m``, ``cm``, ``mm``, ``inch`` or None to infer
    character : the character the motion is solved on; default
        :func:`character_from_bvh` of the same file
    gloss : gloss of the clip (default: from our header, else the file stem)
    mapping : a mapping file, or a dict role -> BVH joint name (None: unmapped),
        overriding any part of the automatic mapping (third-party skeletons)

    Returns
    -------
    (clip, character, report) : the clip (DOF in radians; ``clip.root`` the
        pelvis motion, see :mod:`core.skeletons.root`), the character it was
        solved on, and a dict saying which unit was used and why, how joints were
        mapped, the axes found, how much rotation was dropped (a joint lacks the
        axis) and clamped (joint limits), in degrees, and the distance in metres
        between the clip played on the character and the BVH's own elbows,
        wrists and fingertips (root frame).
    """
    bvh, sk, unit, scale, usrc, why = _open(src, units, mapping)
    if bvh.n_frames == 0:
        raise FormatError("BVH file has no frames", bvh.path, bvh.motion_line or None)
    ch = character or (character_from_bvh(bvh, unit) if sk is None
                       else _third_party_character(sk, Path(bvh.path).stem if bvh.path else "bvh"))
    report = {"file": bvh.path, "skeleton": sk.kind if sk else "project", "units": unit,
              "units_source": usrc, "units_reason": why, "frames": bvh.n_frames}
    if sk is None:
        W = bvh.world(scale)
        idx = {n: bvh.index(n) for n in JOINT_NAMES}
        sol = _solve_project(bvh, ch, report)
        root = root_from_world(W.rotations[:, 0], W.positions[:, 0], ch.offsets[0])
    else:
        W = sk.world()
        idx = sk.idx
        sol = _solve_third_party(sk, ch, W, report)
        hips = idx["HumanoidRoot"]
        root = root_from_world(W.rotations[:, hips], W.positions[:, hips])
    dof = sol.dof
    if not np.all(np.isfinite(dof)):
        raise FormatError("motion import gave non-finite angles (degenerate skeleton or "
                          "absurdly large values)", bvh.path, bvh.motion_line or None)
    _report_losses(report, sol)
    h = idx["HumanoidRoot"]
    report["position_error_m"] = _position_error(ch, dof, idx, W, W.rotations[:, h], W.positions[:, h])
    report["root_motion"] = root_summary(root)
    clip = _make_clip(bvh, ch, dof, root, report, gloss)
    return clip, ch, report


def _solve_project(bvh, ch, report) -> "_Solver":
    """Our own file: read back as written, never clamped."""
    dof, dropped = _project_dof(bvh)
    sol = _Solver(ch, bvh.n_frames)
    sol.raw = sol.dof = dof
    sol.dropped = dropped
    out = (dof < ch.limits[:, 0] - 1e-9) | (dof > ch.limits[:, 1] + 1e-9)
    report["frames_outside_limits"] = int(out.any(axis=1).sum())
    return sol


def _solve_third_party(sk, ch, W, report) -> "_Solver":
    """Our DOF from the world rotations and positions of the mapped joints (hips frame)."""
    idx, bvh = sk.idx, sk.bvh
    sol = _Solver(ch, bvh.n_frames)
    hips = idx["HumanoidRoot"]
    Rr, Xr = W.rotations[:, hips], W.positions[:, hips]
    RrT = np.swapaxes(Rr, 1, 2)
    Wrel = RrT[:, None] @ W.rotations
    Xrel = np.einsum("nab,njb->nja", RrT, W.positions - Xr[:, None]) + ch.offsets[0]
    A = _alignments(ch, sk)

    def target(j):
        return Wrel[:, idx[j]] @ A[j] if j in idx and j in A else None

    for name in JOINT_NAMES:
        if name.split("_")[-1] in ("shoulder", "elbow", "wrist"):
            if name.endswith("_shoulder"):
                s = name[0]
                _arm(sol, s, target(f"{s}_shoulder"), target(f"{s}_wrist"),
                     Xrel[:, idx[f"{s}_elbow"]], Xrel[:, idx[f"{s}_wrist"]])
            continue
        if name == "vc7":
            sol.place(name)
        elif name == "vl1":
            sol.solve_generic(name, _chest_fit(ch, Xrel, idx))
        else:
            sol.solve_generic(name, target(name))
    report["mapped"] = {o: bvh.names[b] for o, b in idx.items()}
    used = set(idx.values())
    report["unused_bvh_joints"] = [nm for i, nm in enumerate(bvh.names) if i not in used]
    report["unsourced_joints"] = [j for j in JOINT_NAMES if j not in idx and JOINT_AXES[j]]
    report["convention"] = sk.mapping.title
    report["axes"] = {"up": sk.axes.up, "forward": sk.axes.forward}
    report["notes"] = list(sk.mapping.notes)
    return sol


def _report_losses(report: dict, sol) -> None:
    clamp = np.degrees(np.abs(sol.raw - sol.dof))
    report["clamped_deg"] = {DOFS[i].name: round(float(clamp[:, i].max()), 3)
                             for i in range(N_DOF) if clamp[:, i].max() > 1e-6}
    report["clamped_frames"] = {DOFS[i].name: int((clamp[:, i] > 1e-6).sum())
                                for i in range(N_DOF) if clamp[:, i].max() > 1e-6}
    report["dropped_deg"] = {j: round(float(np.degrees(np.max(v))), 3)
                             for j, v in sol.dropped.items() if np.max(v) > 1e-6}
    report["max_clamped_deg"] = round(float(clamp.max()), 3)
    report["max_dropped_deg"] = max(report["dropped_deg"].values(), default=0.0)


def _make_clip(bvh, ch, dof, root, report, gloss) -> Clip:
    hdr = bvh.header or {}
    fps = float(hdr["fps"]) if isinstance(hdr.get("fps"), (int, float)) else _snap_fps(bvh.fps)
    report["fps"] = fps
    prov = {"kind": "imported", "format": "bvh", "from": bvh.path, "skeleton": report["skeleton"],
            "units": report["units"], "units_source": report["units_source"],
            "max_dropped_deg": report["max_dropped_deg"],
            "max_clamped_deg": report["max_clamped_deg"]}
    return Clip(dof=dof, fps=fps,
                gloss=str(gloss if gloss is not None else hdr.get("gloss", Path(bvh.path).stem)),
                meaning=str(hdr.get("meaning", "")),
                contact_class=str(hdr.get("contact_class", "none")),
                character=_clip_character(hdr, ch, bvh),
                provenance=prov, root=root)


def _clip_character(hdr: dict, ch: Character, bvh: B.Bvh) -> str:
    """What the imported clip names as its character: the header's, a bundled name, or the BVH.

    A BVH path works as a character name: :func:`core.characters.get_character`
    rebuilds the character from it.
    """
    if isinstance(hdr.get("character"), str) and hdr["character"]:
        return hdr["character"]
    if ch.source == "bundled" or not bvh.path:
        return ch.name
    return str(Path(bvh.path).resolve())


def _snap_fps(fps: float) -> float:
    """Frame rate from Frame Time, snapped to an integer within 0.01 % (0.0333333 s -> 30)."""
    r = round(fps)
    return float(r) if r > 0 and abs(fps - r) < 1e-4 * fps else round(fps, 6)


def _position_error(ch, dof, idx, W, Rr, Xr) -> dict:
    """Max/mean distance (m, root frame) between our FK and the BVH's elbows, wrists, fingertips."""
    pose = forward(ch, dof)
    RrT = np.swapaxes(Rr, 1, 2)

    def rel(p):
        return np.einsum("nab,nb->na", RrT, p - Xr) + ch.offsets[0]

    ends = {int(j): e for e, j in enumerate(W.end_joint)}
    groups = {"elbow": [], "wrist": [], "fingertip": []}
    for s in "lr":
        for g in ("elbow", "wrist"):
            j = f"{s}_{g}"
            if j in idx:
                groups[g].append(np.linalg.norm(pose.positions[:, JOINT_INDEX[j]]
                                                - rel(W.positions[:, idx[j]]), axis=1))
        for k, d in enumerate(DIGITS, start=1):
            j = f"{s}_{d}3"
            if j in idx and idx[j] in ends:
                tip = pose.points[:, POINT_INDEX[f"{s}_carpal_distal_phalanx_{k}_tip"]]
                groups["fingertip"].append(np.linalg.norm(
                    tip - rel(W.end_positions[:, ends[idx[j]]]), axis=1))
    out = {}
    for g, v in groups.items():
        if v:
            a = np.stack(v)
            out[g] = {"max": round(float(a.max()), 5), "mean": round(float(a.mean()), 5)}
    return out


__all__ = ["bvh_from_clip", "write_clip_bvh", "character_from_bvh", "clip_from_bvh",
           "joint_channels"]
