"""A character from an imported skeleton: measures, then the file's own geometry.

:func:`third_party_character` measures the rest pose (metres, our axes), builds
a character with :func:`core.model.character_builder.build_character` (sensitive
points from the template scaled to its hand and head), then gives it the
file's torso, shoulders, arm lengths, fingers and fingertips, and eye joints
(``docs/bvh.md``).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..formats.bvh import reader as B
from ..errors import FormatError
from ..model.character import POINT_INDEX, Character
from ..model.character_builder import FINGER_Z, Measures, build_character
from ..model.skeleton import DIGITS, JOINT_INDEX
from .align import STUB, alignments, hand_alignment, hand_tips


#: build_character places the skull base 1.62/1.86 of the head height below the vertex
SKULL_TO_VERTEX = 1.62 / 1.86


def measures(pos, idx, tip, top_y, hips_y, floor_y, legs) -> Measures:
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
    stature = top_y - floor_y if legs else (top_y - hips_y) / B.VERTEX_ABOVE_HIP
    _check_measures({"stature": stature, "head height (head joint to head top)": head_height,
                     "upper arm": min(ups), "forearm": min(fores),
                     "shoulder width": dist("l_shoulder", "r_shoulder")})
    return Measures(stature=stature,
                    shoulder_width=dist("l_shoulder", "r_shoulder"),
                    upper_arm=float(np.mean(ups)), forearm=float(np.mean(fores)),
                    hand=float(np.mean(hands)) if hands else None,
                    head_height=head_height,
                    palm_width=float(np.mean(palms)) if palms else None)


def _check_measures(named: dict) -> None:
    """A skeleton too degenerate to build a character from is a one-line error."""
    for what, v in named.items():
        if not (np.isfinite(v) and v > 1e-6):
            raise FormatError(f"cannot build a character from this skeleton: its {what} "
                              f"measures {v:.4g} m at rest")


def at_bvh_line(e: FormatError, bvh, idx=None) -> FormatError:
    """``e`` (a check of the character built from ``bvh``) as an error naming the BVH file
    and a line: the line of the joint the message names (``joints.<ours>...``, through
    ``idx``, our joint -> the file's joint index), else of the root (issue 25.5)."""
    import re
    m = re.search(r"joints\.([A-Za-z0-9_]+)", e.message)
    j = None
    if m:
        j = (idx or {}).get(m.group(1))
        if j is None and m.group(1) in bvh.names:
            j = bvh.names.index(m.group(1))
    line = (bvh.joints[j].line if j is not None else 0) or (
        bvh.joints[0].line if bvh.joints else 0) or None
    return FormatError(e.message, bvh.path or e.path, line)


def head_top_height(sk):
    """Rest height (m) of the head top: the mapping's head-top joint, else the head's
    End Site (or only child), else 0.15 m above the head joint."""
    if "head_top" in sk.idx:
        return float(sk.rest[sk.idx["head_top"], 1])
    h = sk.idx["skullbase"]
    t = sk.tip(h)
    return float(sk.rest[h, 1] + (t[1] if t is not None and t[1] > 0 else 0.15))


def third_party_character(sk, nm) -> Character:
    """A character named ``nm`` from an :class:`~core.skeletons.model.ImportSkeleton`'s rest pose."""
    bvh, m, idx, pos = sk.bvh, sk.mapping, sk.idx, sk.rest
    _, ends = bvh.rest_end_sites()
    ys = np.concatenate([pos[:, 1], sk.to_ours(ends)[:, 1] if ends.size else np.empty(0)])
    hips = idx["HumanoidRoot"]
    top = head_top_height(sk)
    floor = float(ys.min())
    legs = (pos[hips, 1] - floor) > 0.5 * (top - pos[hips, 1])

    def tip(joint):
        return sk.tip(idx[joint])

    try:
        meas = measures(pos, idx, tip, top, pos[hips, 1], floor, legs)
    except FormatError as e:
        raise at_bvh_line(e, bvh, idx) from None
    tips = {s: hand_tips(sk, s) for s in "lr" if not m.has_fingers(s)}
    if meas.hand is None:
        lens = [float(np.linalg.norm(t["finger"][0])) for t in tips.values() if "finger" in t]
        lens = [x for x in lens if STUB * HAND * meas.stature <= x <= HAND_RANGE[1] * meas.stature]
        if lens:
            meas = replace(meas, hand=float(np.mean(lens)))
    ch = build_character(nm, meas, description=f"built from the {m.kind}-style BVH {bvh.path}",
                         limit_overrides=FILE_LIMITS)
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
            overlay_fingers(ch, sk, s)
    for s, t in tips.items():
        place_tips(ch, sk, s, t)
    place_eyes(ch, sk)
    place_chin(ch, sk)
    refresh_measures(ch)
    ch.source = str(bvh.path)
    try:
        ch.validate(bvh.path)
    except FormatError as e:
        raise at_bvh_line(e, bvh, idx) from None
    return ch


#: an eye joint sits at the eyeball's centre; our eye point is on the cornea, this far in front
EYEBALL_RADIUS = 0.012


FACE_POINTS = ("glabella_pt", "pronasale_pt", "stomion_pt", "menton_pt", "l_cheek_pt",
               "r_cheek_pt", "l_eye_pt", "r_eye_pt")


def place_eyes(ch: Character, sk) -> None:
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


#: a jaw bone shorter than this (m) marks no chin
MIN_JAW = 0.03


def place_chin(ch: Character, sk) -> None:
    """A jaw joint with a bone (End Site or child) places the chin point at the bone's end."""
    if "jaw" not in sk.idx:
        return
    j = sk.idx["jaw"]
    tip = sk.tip(j)
    if tip is None or np.linalg.norm(tip) < MIN_JAW:
        return
    ch.point_offset[POINT_INDEX["menton_pt"]] = sk.rest[j] + tip - sk.rest[sk.idx["skullbase"]]


#: limits of a character read from a motion file, over the template's: the shoulder
#: abducts to the anatomy's 180 deg (AAOS; shared/reference/kinematics-and-anatomy.md),
#: not 90.  Our shoulder's Euler decomposition gives abduction within +-90 deg, so an arm
#: raised sideways above the horizontal comes out as flexion and rotation near +-180;
#: clamped, that was a flipped arm (samba_dancing: 170 deg off).  With this limit
#: :func:`core.skeletons.solve.decompose` can take the other solution, abduction above 90
#: (samba: 32.1 / 170 -> 6.9 / 19 deg).  The bundled characters keep their files' 90.
FILE_LIMITS = {f"{s}_shoulder_abduction": (-40.0, 180.0) for s in "lr"}

#: a fingerless hand's fingertip End Site sets the hand length when it lies within this
#: fraction of the stature from the wrist (the template's hand is 0.108)
HAND_RANGE = (0.04, 0.16)
#: the template's hand, statures (Winter)
HAND = 0.108
# A file's tip nearer to the wrist than ``STUB`` (0.75) of the template's (scaled) tip of
# that digit is a stub, not a fingertip: CMU's ``LFingers``/``LeftHandIndex1`` ends at
# the knuckles (1.29 CMU units, 7.3 cm, 0.04 statures) and its ``LThumb`` at 4.7 cm.
# Taken as fingertips they made a 7 cm hand whose tips sat at the knuckles, so a source
# touching its chin with a fingertip showed no contact (generated CMU-stub takes of the
# library: 7 of 60 contacts kept); such a stub gives the hand's direction (its
# alignment) and the hand stays the template's, scaled from the stature.


def place_tips(ch: Character, sk, s, tips: dict) -> None:
    """A hand without finger joints: the file's fingertip points (stub fingers' End
    Sites, a wrist's End Site at the fingertip) become the character's -- the index tip
    for a chain named index (CMU's ``LeftHandIndex1``), else the middle tip; the thumb
    tip for a thumb chain -- each with its pad, turned into our rest pose by the hand's
    alignment.  A stub that ends short of the finger it stands for (under ``STUB`` of
    the template's tip: CMU's, at the knuckles) is not a fingertip and moves nothing.
    The other points stay the template's, scaled to the hand."""
    if not tips:
        return
    A = alignments(ch, sk)[f"{s}_wrist"]
    cr = ch.rest_joint_positions()
    wrist = cr[JOINT_INDEX[f"{s}_wrist"]]
    stature = ch.measures.get("defining", {}).get("stature") or 1.7
    for key, (v, name) in tips.items():
        if not HAND_RANGE[0] * 0.5 * stature <= np.linalg.norm(v) <= HAND_RANGE[1] * stature:
            continue
        k = 1 if key == "thumb" else (2 if "index" in name.lower() else 3)
        d = DIGITS[k - 1]
        tip = POINT_INDEX[f"{s}_carpal_distal_phalanx_{k}_tip"]
        pad = POINT_INDEX[f"{s}_distal_phalanx_{k}_pad_pt"]
        template = cr[JOINT_INDEX[f"{s}_{d}3"]] + ch.point_offset[tip] - wrist
        if np.linalg.norm(v) < STUB * np.linalg.norm(template):
            continue            # a stub (CMU's ends at the knuckles): not a fingertip
        want = wrist + A.T @ v - cr[JOINT_INDEX[f"{s}_{d}3"]]
        delta = want - ch.point_offset[tip]
        ch.point_offset[tip] = want
        ch.point_offset[pad] = ch.point_offset[pad] + delta


def overlay_fingers(ch: Character, sk, s) -> None:
    """Give ``ch`` the BVH's finger geometry, turned into our rest pose by the hand alignment."""
    A = hand_alignment(ch, sk, s)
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


def refresh_measures(ch: Character) -> None:
    """Recompute the key measures after the offsets changed (the defining ones stay)."""
    d = dict(ch.measures.get("defining", {}))
    ch.measures = {"defining": d, "key": ch.key_measures()}


#: how far beyond the file's own extreme a widened limit lies, degrees
MOTION_MARGIN = 2.0
#: motion within this of a limit counts as inside it (rounding), degrees
BEYOND = 0.01
#: how many of the widened DOF the note names (the largest widenings)
NOTE_DOF = 4


def motion_limits(sk, ch: Character, margin: float = MOTION_MARGIN, world=None) -> tuple:
    """Joint limits (70, 2) radians covering the file's own motion, and the widened DOF.

    The file's frames solved onto ``ch`` without clamping (each 3-DOF joint's Euler branch
    still chosen by ``ch``'s anatomical limits, :func:`core.skeletons.solve.decompose`);
    per DOF the union of ``ch``'s limits and the range the motion takes, ``margin``
    degrees beyond it, capped at one full turn (a DOF's mathematical range) about the
    anatomical range's centre.  The performer made those poses: clamping the source to
    the limits of the character it is read onto only loses the file's motion
    (``docs/bvh.md``, *Joint limits from the file's motion*).  Returns (limits,
    [(dof name, old (lo, hi), new (lo, hi)) in degrees, largest widening first]).
    ``world``: the file's ``sk.world()`` when the caller has it already.
    """
    from ..model.skeleton import DOFS
    from .solve import solve_third_party
    lim = ch.limits.copy()
    if sk.bvh.n_frames == 0:
        return lim, []
    raw = solve_third_party(sk, ch, sk.world() if world is None else world, {},
                            clamp=False).raw
    if not np.all(np.isfinite(raw)):
        return lim, []      # the import itself refuses such a file, with its message
    m, tol = np.radians(margin), np.radians(BEYOND)
    below = raw.min(axis=0) < lim[:, 0] - tol
    above = raw.max(axis=0) > lim[:, 1] + tol
    inside = ~below & ~above
    lo = np.where(below, raw.min(axis=0) - m, lim[:, 0])
    hi = np.where(above, raw.max(axis=0) + m, lim[:, 1])
    turn = hi - lo > 2.0 * np.pi
    c = lim.mean(axis=1)
    lo, hi = np.where(turn, c - np.pi, lo), np.where(turn, c + np.pi, hi)
    new = np.stack([lo, hi], axis=1)
    widened = []
    for i in np.flatnonzero(~inside):
        old, got = np.degrees(lim[i]), np.degrees(new[i])
        widened.append((DOFS[i].name, tuple(old), tuple(got),
                        max(old[0] - got[0], got[1] - old[1])))
    widened.sort(key=lambda w: -w[3])
    return new, [w[:3] for w in widened]


def limits_note(widened: list) -> str | None:
    """``info``'s short note on the widened limits (the largest few), None if none."""
    if not widened:
        return None

    def bound(old, new):
        parts = []
        if new[0] < old[0] - 1e-9:
            parts.append(f"{new[0]:.0f}°")
        if new[1] > old[1] + 1e-9:
            parts.append(f"{new[1]:.0f}°")
        return " and ".join(parts)
    shown = ", ".join(f"{nm} to {bound(o, n)}" for nm, o, n in widened[:NOTE_DOF])
    more = f", {len(widened) - NOTE_DOF} more" if len(widened) > NOTE_DOF else ""
    return (f"joint limits widened to the file's motion on {len(widened)} DOF: "
            f"{shown}{more}")


def file_character(sk, nm, world=None) -> tuple:
    """The character of a motion file (a BVH skeleton with its frames): the one of
    :func:`third_party_character`, its joint limits widened to the file's own motion
    (:func:`motion_limits`).  Returns (character, note or None).  A character built from
    a skeleton with no motion of its own (an avatar) keeps the limits of
    :func:`third_party_character`; the bundled characters are never changed.  ``world``:
    the file's ``sk.world()`` when the caller has it already."""
    ch = third_party_character(sk, nm)
    lim, widened = motion_limits(sk, ch, world=world)
    note = limits_note(widened)
    if note:
        ch.limits = lim
        ch.description = f"{ch.description}; {note}"
    return ch, note
