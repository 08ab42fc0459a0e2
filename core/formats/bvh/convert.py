"""BVH on the project skeleton: export/import of clips, characters from BVH skeletons.

* :func:`bvh_from_clip` / :func:`write_clip_bvh`: a clip on a character as BVH
  with our joint names and rest offsets; the root has 6 channels, every other
  joint 3 rotation channels ordered with our DOF axes first in their
  application order, value = sign * angle in degrees, unused axes 0.
* :func:`character_from_bvh`: a :class:`~core.model.character.Character` from a BVH
  skeleton's rest pose, built with :func:`core.model.character_builder.build_character`
  from its measures (so the sensitive points come from the template scaled to
  its hand and head), then given the BVH's own torso, arm and finger geometry.
* :func:`clip_from_bvh`: motion of a project-skeleton BVH (read back exactly)
  or of any third-party BVH (mapped, aligned and solved to our 70 DOF by
  :mod:`core.skeletons`, dropping what a joint cannot do and clamping to
  limits, and saying so in the report), with the pelvis motion in ``Clip.root``.

Lengths in metres, angles in radians inside, degrees in files.  The method is
described in ``docs/bvh.md``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import reader as B
from ...model.character import POINT_INDEX, Character
from ...model.character_builder import build_character
from ...model.characters import bundled_names, get_character
from ...model.clip import Clip
from ...errors import FormatError
from ...io.progress import part, report as report_progress
from ...model.kinematics import forward
from ...model.skeleton import DIGITS, DOFS, JOINT_INDEX, JOINT_NAMES, N_DOF, PARENT
from ...skeletons.align import tip_point
from ...skeletons.character import at_bvh_line, file_character, measures, refresh_measures
from ...skeletons.model import claims_project, import_skeleton
from ...model.root import root_from_world, root_summary, root_transform
from ...skeletons.solve import AXIS_NAMES, JOINT_AXES, Solver, decompose, solve_third_party
from ...model.transforms import euler_from_matrix

ROOT_CHANNELS = ("Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation")


def joint_channels(joint: str) -> tuple:
    """Rotation channels we write for a non-root joint: our DOF axes first, then the rest."""
    axes = [k for _, k, _ in JOINT_AXES[joint]]
    axes += [k for k in range(3) if k not in axes]
    return tuple(AXIS_NAMES[k] + "rotation" for k in axes)


# =============================================================================
# export
# =============================================================================
def bvh_from_clip(clip: Clip, character: Character, units: str = "m",
                  header: bool = True) -> B.Bvh:
    """A clip on ``character`` as a :class:`~core.formats.bvh.reader.Bvh` on the project skeleton.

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
            pt = tip_point(name)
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
    offset plus the clip's root motion (:mod:`core.model.root`), else the offset alone."""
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
def _open(src, units, mapping=None, progress=None):
    """(bvh, import skeleton or None for our own layout, unit, scale, source, reason);
    ``progress``: of reading the file (see :func:`core.formats.bvh.reader.read_bvh`)."""
    bvh = src if isinstance(src, B.Bvh) else B.read_bvh(src, progress)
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
                              f"(expected the H-Anim names of core.model.skeleton)",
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


def character_from_bvh(src, units: str | None = None, name: str | None = None,
                       mapping=None) -> Character:
    """A character from a BVH skeleton's rest pose (see ``docs/bvh.md``).

    Parameters
    ----------
    src : path of a BVH file, or a :class:`~core.formats.bvh.reader.Bvh`
    units : ``m``, ``cm``, ``mm``, ``inch`` or None to infer (see :func:`core.formats.bvh.reader.resolve_units`)
    name : character name (default: the file's stem)

    Measures taken from the rest pose (metres): shoulder width (between the
    upper-arm joints), upper arm, forearm, hand (wrist to middle fingertip,
    when fingers exist), palm width (index to little-finger knuckle, when
    fingers exist), head height (from head joint to head top), stature (head
    top to the lowest point when the skeleton has legs, else from the hip).
    :func:`build_character` turns them into a character with template
    sensitive points; then the offsets of the torso, shoulders, arm segments
    and (when present) fingers and fingertips are replaced by the BVH's own,
    turned into our rest pose.  Its joint limits are the anatomical ones widened to
    the file's own motion where that goes beyond them
    (:func:`core.skeletons.character.file_character`): the file, source or target
    rig, reads as its performer moved.  To change sensitive points, save the
    character (``signretarget convert ... --save-character F``), edit the JSON
    file and use it with ``--character F``.
    """
    bvh, sk, unit, scale, _, _ = _open(src, units, mapping)
    nm = name or (Path(bvh.path).stem if bvh.path else "bvh")
    if sk is None:
        return _project_character(bvh, scale, nm)
    return file_character(sk, nm)[0]


def _project_character(bvh, scale, nm):
    hdr = bvh.header or {}
    offsets = np.array([bvh.joints[bvh.index(n)].offset for n in JOINT_NAMES]) * scale
    root = bvh.joints[bvh.index("HumanoidRoot")]
    trans = bvh.local_translations()[0, bvh.index("HumanoidRoot")] if bvh.n_frames else root.offset
    offsets[0] = trans * scale
    cname = hdr.get("character")
    if isinstance(cname, str) and cname:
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
    try:
        meas = measures(rest, idx, tip, top, 0.0, 0.0, True)
    except FormatError as e:
        raise at_bvh_line(e, bvh) from None
    ch = build_character(nm, meas, description=f"built from the project-skeleton BVH {bvh.path}")
    ch.offsets = offsets
    for j, n in enumerate(JOINT_NAMES):
        pt = tip_point(n)
        e = bvh.joints[bvh.index(n)].end_site
        if pt and e is not None:
            ch.point_offset[POINT_INDEX[pt]] = e * scale
            ch.point_joint[POINT_INDEX[pt]] = j
    refresh_measures(ch)
    ch.source = str(bvh.path)
    try:
        ch.validate(bvh.path)
    except FormatError as e:
        raise at_bvh_line(e, bvh) from None
    return ch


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
            vals, dr = decompose(local[:, b], name)
            for c, (i, _, _) in enumerate(axes):
                dof[:, i] = vals[:, c]
            dropped[name] = dr
    return dof, dropped


def clip_from_bvh(src, units: str | None = None, character: Character | None = None,
                  gloss: str | None = None, mapping=None, progress=None) -> tuple:
    """Import BVH motion as a clip on the project skeleton.

    Parameters
    ----------
    src : path of a BVH file, or a :class:`~core.formats.bvh.reader.Bvh`
    units : ``m``, ``cm``, ``mm``, ``inch`` or None to infer
    character : the character the motion is solved on; default
        :func:`character_from_bvh` of the same file
    gloss : gloss of the clip (default: from our header, else the file stem)
    mapping : a mapping file, or a dict role -> BVH joint name (None: unmapped),
        overriding any part of the automatic mapping (third-party skeletons)
    progress : called now and then with the fraction done (0..1), see
        :mod:`core.io.progress`; what it raises (:class:`core.errors.Cancelled`)
        propagates and nothing is returned

    Returns
    -------
    (clip, character, report) : the clip (DOF in radians; ``clip.root`` the
        pelvis motion, see :mod:`core.model.root`), the character it was
        solved on, and a dict saying which unit was used and why, how joints were
        mapped, the axes found, how much rotation was dropped (a joint lacks the
        axis) and clamped (joint limits), in degrees, and the distance in metres
        between the clip played on the character and the BVH's own elbows,
        wrists and fingertips (root frame).
    """
    bvh, sk, unit, scale, usrc, why = _open(src, units, mapping, part(progress, 0.0, 0.3))
    if bvh.n_frames == 0:
        raise FormatError("BVH file has no frames", bvh.path, bvh.motion_line or None)
    report = {"file": bvh.path, "skeleton": sk.kind if sk else "project", "units": unit,
              "units_source": usrc, "units_reason": why, "frames": bvh.n_frames}
    report_progress(progress, 0.3)
    W = bvh.world(scale) if sk is None else sk.world()
    report_progress(progress, 0.45)
    note = None
    if character is not None:
        ch = character
    elif sk is None:
        ch = character_from_bvh(bvh, unit)
    else:      # the file's own forward kinematics, computed once for both solves
        ch, note = file_character(sk, Path(bvh.path).stem if bvh.path else "bvh", world=W)
    if sk is None:
        idx = {n: bvh.index(n) for n in JOINT_NAMES}
        sol = _solve_project(bvh, ch, report)
        root = root_from_world(W.rotations[:, 0], W.positions[:, 0], ch.offsets[0])
    else:
        idx = sk.idx
        sol = solve_third_party(sk, ch, W, report)
        if note:
            report["notes"].append(note)
        hips = idx["HumanoidRoot"]
        root = root_from_world(W.rotations[:, hips], W.positions[:, hips])
    report_progress(progress, 0.65)
    dof = sol.dof
    if not np.all(np.isfinite(dof)):
        raise FormatError("motion import gave non-finite angles (degenerate skeleton or "
                          "absurdly large values)", bvh.path, bvh.motion_line or None)
    _report_losses(report, sol)
    h = idx["HumanoidRoot"]
    report["position_error_m"] = _position_error(ch, dof, idx, W, W.rotations[:, h], W.positions[:, h])
    report_progress(progress, 0.95)
    report["root_motion"] = root_summary(root)
    from .plausibility import check_bvh     # issue 22: never silent (core.formats.bvh.plausibility)
    report["warnings"] = [f.to_dict() for f in check_bvh(bvh, sk, units, world=W)]
    clip = _make_clip(bvh, ch, dof, root, report, gloss)
    return clip, ch, report


def _solve_project(bvh, ch, report) -> "Solver":
    """Our own file: read back as written, never clamped."""
    dof, dropped = _project_dof(bvh)
    sol = Solver(ch, bvh.n_frames)
    sol.raw = sol.dof = dof
    sol.dropped = dropped
    out = (dof < ch.limits[:, 0] - 1e-9) | (dof > ch.limits[:, 1] + 1e-9)
    report["frames_outside_limits"] = int(out.any(axis=1).sum())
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
    if report.get("warnings"):
        prov["warnings"] = [w["message"] for w in report["warnings"]]
    return Clip(dof=dof, fps=fps,
                gloss=str(gloss if gloss is not None else hdr.get("gloss", Path(bvh.path).stem)),
                meaning=str(hdr.get("meaning", "")),
                contact_class=str(hdr.get("contact_class", "none")),
                character=_clip_character(hdr, ch, bvh),
                provenance=prov, root=root)


def _clip_character(hdr: dict, ch: Character, bvh: B.Bvh) -> str:
    """What the imported clip names as its character: the header's, a bundled name, or the BVH.

    A BVH path works as a character name: :func:`core.model.characters.get_character`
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
