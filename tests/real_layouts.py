"""Stand-ins for the real BVH layouts that may not be redistributed (tests only).

``tests/data/real_bvh/layout_facts/<name>.json`` holds a real file's exact layout: every
joint in file order with its parent, OFFSET, channel names in order and End Site, the
frame time and the file's first frames of values.  :func:`write_layout` writes a BVH with
exactly that hierarchy (names, offsets, channel counts and meaning, hence the same zero
pose) and a motion that starts on the file's own first frame and then moves: every
finger phalanx bends smoothly by up to ``swing`` degrees around its first-frame value about
its flexion axis (the channel across its bone and the up axis), every rotation channel
of the arms swings by 3/4 of it, hands 1/2, spine, neck and clavicles 1/4 of it
(each channel with its own phase and rate), and the
root walks ``walk`` file units along its first-frame facing while turning ``turn`` degrees
about the file's up axis (the root's own first-frame rotation composed with the turn).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from core.model.transforms import matrix_from_axis_index

FACTS = Path(__file__).parent / "data" / "real_bvh" / "layout_facts"

#: the layouts a generator stands in for (facts file, what the real files are)
LAYOUTS = {
    "lafan1": ("lafan1_skeleton_bvhtools_test2", "LaFAN1 skeleton (bvhTools test2.bvh)"),
    "mocapnet": ("mocapnet_makehuman_cmu_face_hands", "MocapNET MakeHuman CMU + face + hands"),
    "makehuman": ("makehuman_default_rig", "MakeHuman default rig, six channels a joint"),
    "daz_cmu": ("cmu_daz_friendly_lowercase", "CMU on lower-case Daz-friendly names"),
}

AX = {"X": 0, "Y": 1, "Z": 2}
#: joints that move (by name), and how far their channels swing (fraction of ``swing``)
_MOVING = {"finger": 1.0, "thumb": 1.0, "index": 1.0, "metacarpal": 0.3, "arm": 0.75,
           "shoulder": 0.75, "shldr": 0.75, "elbow": 0.75, "hand": 0.5, "wrist": 0.5,
           "collar": 0.25, "clavicle": 0.25, "spine": 0.25, "chest": 0.25, "abdomen": 0.25,
           "neck": 0.25, "head": 0.25}


#: twist splits (MakeHuman upperarm02/lowerarm02) stay at their first-frame value: swung
#: freely they would bend a bone in its middle, which no real take does
_TWIST = re.compile(r"(upper|lower)arm0?2", re.I)
#: finger phalanges (MakeHuman finger2-1.l, lthumb; Daz lIndex1 ...): bent about one axis
_FINGER = re.compile(r"finger\d-\d|thumb|index\d|mid\d|ring\d|pinky\d", re.I)


def facts(name: str) -> dict:
    return json.loads((FACTS / f"{LAYOUTS[name][0]}.json").read_text(encoding="utf-8"))


def _fmt(v) -> str:
    return " ".join(f"{x:.6f}" for x in v)


def hierarchy_lines(f: dict) -> list:
    joints = f["joints"]
    kids = {j["name"]: [] for j in joints}
    roots = []
    for j in joints:
        (kids[j["parent"]] if j["parent"] else roots).append(j)
    out = ["HIERARCHY"]

    def emit(j, depth):
        t = "\t" * depth
        out.append(f"{t}{'ROOT' if depth == 0 else 'JOINT'} {j['name']}")
        out.append(f"{t}{{")
        out.append(f"{t}\tOFFSET {_fmt(j['offset'])}")
        out.append(f"{t}\tCHANNELS {len(j['channels'])} {' '.join(j['channels'])}")
        for k in kids[j["name"]]:
            emit(k, depth + 1)
        if j["end_site"] is not None:
            out.extend([f"{t}\tEnd Site", f"{t}\t{{", f"{t}\t\tOFFSET {_fmt(j['end_site'])}", f"{t}\t}}"])
        out.append(f"{t}}}")
    assert len(roots) == 1
    emit(roots[0], 0)
    return out


def _euler(R, order):
    """Intrinsic angles (degrees) of R = R_a(x) R_b(y) R_c(z) for the axis letters ``order``."""
    from scipy.spatial.transform import Rotation
    return Rotation.from_matrix(R).as_euler(order.upper(), degrees=True)


def motion(f: dict, n: int = 60, swing: float = 20.0, walk: float = 0.0, turn: float = 40.0,
           up: int = 1, seed: int = 7) -> np.ndarray:
    """(n, channels) frames, see the module docstring."""
    first = np.array(f["first_frames"][0], float)
    rng = np.random.default_rng(seed)
    frames = np.tile(first, (n, 1))
    t = np.linspace(0.0, 1.0, n)
    col = 0
    for j in f["joints"]:
        chs = j["channels"]
        rot = [k for k, c in enumerate(chs) if c.endswith("rotation")]
        pos = [k for k, c in enumerate(chs) if c.endswith("position")]
        if j["parent"] is None:
            order = "".join(chs[k][0] for k in rot)
            R0 = np.eye(3)
            for k in rot:
                R0 = R0 @ matrix_from_axis_index(AX[chs[k][0]], np.radians(first[col + k]))
            for i, ti in enumerate(t):
                Rt = matrix_from_axis_index(up, np.radians(turn * ti)) @ R0
                frames[i, [col + k for k in rot]] = _euler(Rt, order)
            if pos:
                fwd = R0 @ np.eye(3)[(up + 1) % 3 if up != 1 else 2]
                fwd[up] = 0.0
                fwd = fwd / (np.linalg.norm(fwd) or 1.0)
                for i, ti in enumerate(t):
                    frames[i, [col + k for k in pos]] = first[[col + k for k in pos]] + walk * ti * fwd
        elif _FINGER.search(j["name"]) and rot:
            # a finger bends about the axis across its bone and the up axis (flexion)
            kid = next((k for k in f["joints"] if k["parent"] == j["name"]), None)
            bone = np.array(kid["offset"] if kid else (j["end_site"] or [1.0, 0.0, 0.0]), float)
            across = np.cross(bone, np.eye(3)[up])
            k = max(rot, key=lambda k: abs(across[AX[chs[k][0]]]))
            ph, fr = rng.uniform(0, 2 * np.pi), rng.uniform(0.5, 1.5)
            frames[:, col + k] = first[col + k] + swing * (np.sin(2 * np.pi * fr * t + ph) - np.sin(ph))
        elif any(w in j["name"].lower() for w in _MOVING) and not _TWIST.search(j["name"]):
            amp = swing * next(v for w, v in _MOVING.items() if w in j["name"].lower())
            for k in rot:
                ph, fr = rng.uniform(0, 2 * np.pi), rng.uniform(0.5, 1.5)
                frames[:, col + k] = first[col + k] + amp * (np.sin(2 * np.pi * fr * t + ph) - np.sin(ph))
        col += len(chs)
    assert col == len(first)
    frames[0] = first           # the file's own first frame, exactly
    return frames


def write_layout(name: str, path, n: int = 60, **kw) -> Path:
    """Write the stand-in of layout ``name`` (see :data:`LAYOUTS`) to ``path``."""
    f = facts(name)
    fr = motion(f, n, **kw)
    lines = hierarchy_lines(f) + ["MOTION", f"Frames: {n}", f"Frame Time: {f['frame_time']}"]
    lines += [" ".join(f"{x:.6f}" for x in row) for row in fr]
    p = Path(path)
    p.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return p


# ---- judging an import against the file's own forward kinematics (bvhio) --------------
ROLES = ("HumanoidRoot", "skullbase", "l_shoulder", "l_elbow", "l_wrist", "r_shoulder",
         "r_elbow", "r_wrist")


def _ang(a, b):
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.sum(a * b, -1), -1.0, 1.0)))


def _torso(D):
    u = D["skullbase"] - D["HumanoidRoot"]
    u = u / np.linalg.norm(u, axis=1, keepdims=True)
    left = D["l_shoulder"] - D["r_shoulder"]
    left = left - np.sum(left * u, 1, keepdims=True) * u
    left = left / np.linalg.norm(left, axis=1, keepdims=True)
    return np.stack([left, u, np.cross(left, u)], 1)


def judge(path, wide: bool = True, n_frames: int = 25) -> dict:
    """Import ``path`` with no option and compare with the file's own FK read by bvhio.

    Returns ``upright`` (median angle of our hips->head from +Y), ``source_upright``
    (the same for the file, from the nearest file axis), ``arms`` (segment -> mean and
    max angle between our and the file's upper arm / forearm in the torso frame),
    ``finger_corr`` (digit -> correlation over frames of our and the file's middle-joint
    bend, where fingers are mapped), ``turn`` (our and the file's hips yaw change first
    to last frame, degrees), ``walk`` (our and the file's hips displacement, metres).
    ``wide``: the character's joint limits opened, so that what is judged is the mapping
    and rest, not the limits of the character the file was read onto.
    """
    import bvhio
    from core.formats.bvh.convert import character_from_bvh, clip_from_bvh
    from core.formats.bvh.reader import read_bvh
    from core.model.kinematics import forward
    from core.model.root import apply_root
    from core.model.skeleton import DIGITS, JOINT_INDEX
    from core.skeletons.model import import_skeleton
    ch = character_from_bvh(path)
    if wide:
        ch = ch.copy()
        ch.limits = np.tile(np.radians([-179.0, 179.0]), (len(ch.limits), 1))
    clip, ch, rep = clip_from_bvh(path, character=ch)
    sk = import_skeleton(read_bvh(path))
    names = sk.mapping.joints
    P = apply_root(clip.root, forward(ch, clip.dof, joints_only=True).positions, ch.offsets[0])
    root = bvhio.readAsHierarchy(str(path))
    lay = {j.Name: j for j, _, _ in root.layout()}
    n = clip.n_frames
    frames = sorted(set(np.linspace(0, n - 1, min(n, n_frames)).astype(int).tolist()))
    fingers = [(d, [names.get(f"{s}_{d}{k}") for k in (1, 2, 3)]) for s in "lr" for d in DIGITS]
    fingers = [(f"{c[0]}", c) for _, c in fingers if all(c)]
    want = {r: names[r] for r in ROLES}
    for _, c in fingers:
        for nm in c:
            want[nm] = nm
    # a wrist the import added at a forearm's End Site (no hand joint: core.skeletons.nohand)
    # is no joint of bvhio's: that End Site as the reader's FK has it (its forearm's
    # position is bvhio's, to 1e-6)
    raw = read_bvh(path)
    ends = {nm: raw.joints[sk.bvh.joints[raw_i].parent] for nm, raw_i in
            ((nm, sk.bvh.names.index(nm)) for nm in want.values() if nm not in lay)}
    Wraw = raw.world() if ends else None
    S = {r: [] for r in want}
    for f in frames:
        root.loadPose(f)
        for r, nm in want.items():
            if nm in ends:
                e = int(np.flatnonzero(Wraw.end_joint == raw.index(ends[nm].name))[0])
                S[r].append(list(Wraw.end_positions[f, e]))
                continue
            p = lay[nm].PositionWorld
            S[r].append([p.x, p.y, p.z])
    S = {r: np.array(v) for r, v in S.items()}
    R = {r: P[frames, JOINT_INDEX[r]] for r in ROLES}
    up_r = _ang(R["skullbase"] - R["HumanoidRoot"], np.array([0.0, 1.0, 0.0]))
    us = S["skullbase"] - S["HumanoidRoot"]
    m = np.median(us / np.linalg.norm(us, axis=1, keepdims=True), 0)
    ax = np.zeros(3)
    ax[int(np.argmax(np.abs(m)))] = np.sign(m[int(np.argmax(np.abs(m)))])
    FS, FR = _torso(S), _torso(R)
    arms = {}
    for s in "lr":
        for seg, (a, b) in (("upper_arm", ("shoulder", "elbow")), ("forearm", ("elbow", "wrist"))):
            vs = np.einsum("nab,nb->na", FS, S[f"{s}_{b}"] - S[f"{s}_{a}"])
            vr = np.einsum("nab,nb->na", FR, R[f"{s}_{b}"] - R[f"{s}_{a}"])
            e = _ang(vs, vr)
            arms[f"{s}_{seg}"] = (float(e.mean()), float(e.max()))
    corr = {}
    ours = forward(ch, clip.dof, joints_only=True).positions[frames]
    for s in "lr":
        for d in DIGITS:
            c = [names.get(f"{s}_{d}{k}") for k in (1, 2, 3)]
            if not all(c):
                continue
            bs = _ang(S[c[1]] - S[c[0]], S[c[2]] - S[c[1]])
            j = [JOINT_INDEX[f"{s}_{d}{k}"] for k in (1, 2, 3)]
            bo = _ang(ours[:, j[1]] - ours[:, j[0]], ours[:, j[2]] - ours[:, j[1]])
            if bs.std() > 1.0:
                corr[f"{s}_{d}"] = float(np.corrcoef(bs, bo)[0, 1])
    W = sk.world()
    h = sk.idx["HumanoidRoot"]
    Rh = W.rotations[:, h]

    def yaw(Rm):
        f = Rm @ np.array([0.0, 0.0, 1.0])
        return np.degrees(np.arctan2(f[..., 0], f[..., 2]))
    from core.model.root import root_transform
    Rc, tc = root_transform(clip.root, n)
    turn_src = (yaw(Rh[-1]) - yaw(Rh[0]) + 180) % 360 - 180
    turn_ours = (yaw(Rc[-1]) - yaw(Rc[0]) + 180) % 360 - 180
    walk_src = float(np.linalg.norm((W.positions[-1, h] - W.positions[0, h])[[0, 2]]))
    walk_ours = float(np.linalg.norm((tc[-1] - tc[0])[[0, 2]]))
    return {"skeleton": rep["skeleton"], "rest_from": sk.rest_source,
            "upright": float(np.median(up_r)), "source_upright": float(np.median(_ang(us, ax))),
            "arms": arms, "finger_corr": corr, "turn": (turn_ours, turn_src),
            "walk": (walk_ours, walk_src)}
