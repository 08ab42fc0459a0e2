"""Write one motion on the skeletons of other conventions (tests only).

A generated skeleton follows a convention's real joint names, hierarchy
(spine chains, clavicles, neck chains, twist bones, metacarpals, tip joints,
legs, ground bones), rest pose (T, A, arms down, palms down or forward), axes
(Y or Z up, facing +-Z or +-Y), unit and channel orders.  Every generated joint
is carried by one of our joints: its world rotation is our joint's world
rotation times the inverse of that joint's rest-pose rotation, and its position
is a point fixed in one of our joint frames, so the file's forward kinematics
reproduces our character's motion exactly (checked on writing).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from core.formats.bvh import reader as B
from core.model.character import POINT_INDEX
from core.model.kinematics import forward
from core.model.skeleton import DIGITS, DOF_INDEX, JOINT_INDEX, N_DOF
from core.model.root import apply_root, root_transform
from core.model.transforms import euler_from_matrix

AXES = {"+X": (0, 1), "-X": (0, -1), "+Y": (1, 1), "-Y": (1, -1), "+Z": (2, 1), "-Z": (2, -1)}


@dataclass
class Spec:
    """One convention's skeleton (names use ``{S}`` for the side word)."""

    name: str
    sides: dict
    hips: str
    pivot: str
    head: str
    arm: tuple                      # upper arm, forearm, hand
    below: list = field(default_factory=list)     # spine between hips and pivot
    above: list = field(default_factory=list)     # spine above the pivot
    neck: list = field(default_factory=list)
    head_top: str | None = None
    clavicle: str | None = None
    twist: tuple | None = None      # ("chain" | "leaf", upper twist, fore twist)
    finger: object = None           # f(S, digit, k) -> name
    metacarpal: object = None       # f(S, digit) -> name (index..pinky)
    tip: object = None              # f(S, digit) -> tip joint name (else End Sites)
    legs: tuple | None = None       # hip, knee, ankle, toe
    ground: str | None = None
    eyes: str | None = None         # eye joints at the eyeball centres
    jaw: str | None = None          # a jaw joint whose bone ends at the chin
    rest: dict = field(default_factory=dict)   # rest-pose DOF (both sides), degrees
    up: str = "+Y"
    forward: str = "+Z"
    unit: str = "cm"
    order: str = "ZYX"
    root_order: str = "ZYX"
    all6: bool = False
    root_displacement: bool = False   # root channels: displacement from its OFFSET (add)
    prefix: str = ""
    hand_end: str = "knuckle"       # fingerless hand's End Site: at the middle knuckle or "tip"
    stubs: tuple | None = None      # CMU stub fingers: (finger base, index, thumb) names
    hand: bool = True               # False: the arm ends at the forearm, its End Site at the wrist


def _axes(spec) -> np.ndarray:
    """C (3, 3): file vectors -> ours (rows: the file's left, up, forward)."""
    def vec(a):
        k, s = AXES[a]
        v = np.zeros(3)
        v[k] = s
        return v
    up, fwd = vec(spec.up), vec(spec.forward)
    return np.stack([np.cross(up, fwd), up, fwd])


def rest_dof(spec) -> np.ndarray:
    q = np.zeros(N_DOF)
    for s in "lr":
        for k, v in spec.rest.items():
            q[DOF_INDEX[f"{s}_{k}"]] = np.radians(v)
    return q


class _Builder:
    def __init__(self, spec, ch):
        self.spec, self.ch = spec, ch
        self.j = []     # [name, parent, carrier, anchor, p0, end (anchor, p0) | None, channels]
        p0 = forward(ch, np.zeros((1, N_DOF)))
        self.Y0, self.P0 = p0.positions[0], p0.points[0]

    def y(self, joint):
        return self.Y0[JOINT_INDEX[joint]]

    def add(self, name, parent, carrier, anchor, p0, end=None):
        self.j.append([self.spec.prefix + name, parent, carrier, anchor, np.asarray(p0, float), end])
        return len(self.j) - 1


def _lerp(a, b, t):
    return a + (b - a) * t


def _torso(bd, spec):
    y = bd.y
    par = -1
    if spec.ground:
        par = bd.add(spec.ground, -1, "world", "world", np.zeros(3))
    hips = bd.add(spec.hips, par, "HumanoidRoot", "HumanoidRoot", y("HumanoidRoot"))
    par = hips
    for k, n in enumerate(spec.below):
        par = bd.add(n, par, "HumanoidRoot", "HumanoidRoot",
                     _lerp(y("HumanoidRoot"), y("vl1"), k / max(len(spec.below), 1) * 0.9))
    par = bd.add(spec.pivot, par, "vl1", "HumanoidRoot", y("vl1"))
    for k, n in enumerate(spec.above):
        par = bd.add(n, par, "vl1", "vl1", _lerp(y("vl1"), y("vc7"), (k + 1) / (len(spec.above) + 1)))
    chest = par
    neck = chest
    for k, n in enumerate(spec.neck):
        carrier_anchor = ("vc7", "vl1") if k == 0 else ("vc7", "vc7")
        pos = y("vc7") if k == 0 else _lerp(y("vc7"), y("skullbase"), k / len(spec.neck))
        neck = bd.add(n, neck, *carrier_anchor, pos)
    top = bd.P0[POINT_INDEX["skull_vertex_pt"]]
    head = bd.add(spec.head, neck, "skullbase", "vc7", y("skullbase"),
                  None if spec.head_top else ("skullbase", top))
    if spec.head_top:
        bd.add(spec.head_top, head, "skullbase", "skullbase", top, ("skullbase", top + [0, 0.01, 0]))
    _face(bd, spec, head)
    if spec.legs:
        _legs(bd, spec, hips)
    return chest


def _face(bd, spec, head):
    """Eye joints 12 mm behind the eye points, a jaw from in front of the ear to the chin."""
    P = bd.P0
    if spec.eyes:
        for s in "lr":
            c = P[POINT_INDEX[f"{s}_eye_pt"]] - [0.0, 0.0, 0.012]
            bd.add(spec.eyes.format(S=spec.sides[s]), head, "skullbase", "skullbase", c,
                   ("skullbase", c + [0.0, 0.0, 0.02]))
    if spec.jaw:
        tmj = (P[POINT_INDEX["l_tragion_pt"]] + P[POINT_INDEX["r_tragion_pt"]]) / 2 + [0, -0.02, 0.02]
        bd.add(spec.jaw, head, "skullbase", "skullbase", tmj, ("skullbase", P[POINT_INDEX["menton_pt"]]))


def _legs(bd, spec, hips):
    pel = bd.y("HumanoidRoot")
    for s, sx in (("l", 1.0), ("r", -1.0)):
        S = spec.sides[s]
        hip = pel + [sx * 0.09, -0.06, 0.0]
        ankle = np.array([hip[0], 0.08, hip[2] - 0.02])
        names = [n.format(S=S) for n in spec.legs]
        a = bd.add(names[0], hips, "HumanoidRoot", "HumanoidRoot", hip)
        a = bd.add(names[1], a, "HumanoidRoot", "HumanoidRoot", _lerp(hip, ankle, 0.5))
        toe = ankle + [0.0, -0.06, 0.12]
        if len(names) > 3:
            a = bd.add(names[2], a, "HumanoidRoot", "HumanoidRoot", ankle)
            bd.add(names[3], a, "HumanoidRoot", "HumanoidRoot", toe,
                   ("HumanoidRoot", toe + [0.0, -0.02, 0.05]))
        else:
            bd.add(names[2], a, "HumanoidRoot", "HumanoidRoot", ankle,
                   ("HumanoidRoot", toe + [0.0, -0.02, 0.05]))


def _arm(bd, spec, chest, s):
    S = spec.sides[s]
    y = bd.y
    sh, el, wr = f"{s}_shoulder", f"{s}_elbow", f"{s}_wrist"
    par = chest
    if spec.clavicle:
        par = bd.add(spec.clavicle.format(S=S), chest, "vl1", "vl1",
                     _lerp(y("vc7"), y(sh), 0.15) + [0, -0.03, 0.02])
    up_n, fo_n, ha_n = (n.format(S=S) for n in spec.arm)
    upper = bd.add(up_n, par, sh, "vl1", y(sh))
    par = upper
    if spec.twist:
        kind, tu, tf = spec.twist
        t = bd.add(tu.format(S=S), upper, sh, sh, _lerp(y(sh), y(el), 0.5),
                   (sh, _lerp(y(sh), y(el), 0.6)) if kind == "leaf" else None)
        if kind == "chain":
            par = t
    if not spec.hand:       # no hand joint (bvhTools' test3.bvh): the End Site is the wrist
        bd.add(fo_n, par, el, sh, y(el), (el, y(wr)))
        return
    fore = bd.add(fo_n, par, el, sh, y(el))
    par = fore
    if spec.twist:
        kind, tu, tf = spec.twist
        t = bd.add(tf.format(S=S), fore, el, el, _lerp(y(el), y(wr), 0.5),
                   (el, _lerp(y(el), y(wr), 0.6)) if kind == "leaf" else None)
        if kind == "chain":
            par = t
    end = None
    if not spec.finger and not spec.stubs:
        end = (wr, bd.P0[POINT_INDEX[f"{s}_carpal_distal_phalanx_3_tip"]] if spec.hand_end == "tip"
               else y(f"{s}_middle1"))
    hand = bd.add(ha_n, par, wr, el, y(wr), end)
    if spec.finger:
        _fingers(bd, spec, hand, s, S)
    elif spec.stubs:
        _stubs(bd, spec, hand, s, S)


#: CMU's stub fingers (cgspeed ``LeftFingerBase`` at the wrist, ``LeftHandIndex1``/``LFingers``
#: 0.72 and its End Site 0.58 CMU units further, ``LThumb`` at the wrist with an End Site 0.83
#: units long at 45 deg): as fractions of the forearm (3.48 units on 01_01)
CMU_STUB = (0.715 / 3.48, 0.577 / 3.48, 0.828 / 3.48)


def _stubs(bd, spec, hand, s, S):
    """Stub fingers rigid with the hand, in CMU's proportions: towards the middle knuckle
    (index stub) and the thumb tip (thumb stub)."""
    y = bd.y
    wr = y(f"{s}_wrist")
    fore = np.linalg.norm(wr - y(f"{s}_elbow"))
    base_n, index_n, thumb_n = (n.format(S=S, s=S[:1].upper()) for n in spec.stubs)
    d = y(f"{s}_middle1") - wr
    d = d / np.linalg.norm(d)
    t = bd.P0[POINT_INDEX[f"{s}_carpal_distal_phalanx_1_tip"]] - wr
    t = t / np.linalg.norm(t)
    a, b, c = (f * fore for f in CMU_STUB)
    base = bd.add(base_n, hand, f"{s}_wrist", f"{s}_wrist", wr)
    bd.add(index_n, base, f"{s}_wrist", f"{s}_wrist", wr + a * d, (f"{s}_wrist", wr + (a + b) * d))
    bd.add(thumb_n, hand, f"{s}_wrist", f"{s}_wrist", wr, (f"{s}_wrist", wr + c * t))


def _fingers(bd, spec, hand, s, S):
    y = bd.y
    for k, d in enumerate(DIGITS, start=1):
        par, anchor = hand, f"{s}_wrist"
        if spec.metacarpal and d != "thumb":
            par = bd.add(spec.metacarpal(S, d), hand, f"{s}_wrist", f"{s}_wrist",
                         _lerp(y(f"{s}_wrist"), y(f"{s}_{d}1"), 0.2))
        tip = bd.P0[POINT_INDEX[f"{s}_carpal_distal_phalanx_{k}_tip"]]
        for n in (1, 2, 3):
            j = f"{s}_{d}{n}"
            end = (j, tip) if n == 3 and not spec.tip else None
            par = bd.add(spec.finger(S, d, n), par, j, anchor, y(j), end)
            anchor = j
        if spec.tip:
            bd.add(spec.tip(S, d), par, f"{s}_{d}3", f"{s}_{d}3", tip,
                   (f"{s}_{d}3", tip + 0.002 * (tip - y(f"{s}_{d}3"))))


def build(spec: Spec, ch, dof, root=None) -> tuple:
    """(Bvh in the spec's convention, world positions (N, 40, 3) and points (N, 55, 3) of
    the original in our axes and metres, root motion applied)."""
    bd = _Builder(spec, ch)
    chest = _torso(bd, spec)
    for s in "lr":
        _arm(bd, spec, chest, s)
    _depth_first(bd)
    pose = forward(ch, dof)
    rest = forward(ch, rest_dof(spec)[None])
    Rroot, _ = root_transform(root, dof.shape[0])
    G = Rroot[:, None] @ pose.rotations
    Y = apply_root(root, pose.positions, ch.offsets[0])
    Pts = apply_root(root, pose.points, ch.offsets[0])
    frames = _frames(bd, spec, G, Y, rest)
    return frames, Y, Pts


def _depth_first(bd):
    """Reorder the joints depth-first (parents before children), as BVH lists them."""
    kids = {}
    for i, j in enumerate(bd.j):
        kids.setdefault(j[1], []).append(i)
    order = []

    def visit(i):
        order.append(i)
        for k in kids.get(i, []):
            visit(k)
    for r in kids[-1]:
        visit(r)
    new = {o: n for n, o in enumerate(order)}
    bd.j = [[*bd.j[o][:1], new.get(bd.j[o][1], -1), *bd.j[o][2:]] for o in order]


def _place(bd, Ggen, Ypos, anchor, p0):
    """Positions (N, 3) of a point fixed in ``anchor``'s frame (our rest p0)."""
    if anchor == "world":
        return np.broadcast_to(p0, (Ypos.shape[0], 3))
    a = JOINT_INDEX[anchor]
    return Ypos[:, a] + np.einsum("nab,b->na", Ggen[:, a], p0 - bd.Y0[a])


def _frames(bd, spec, G, Y, rest):
    n = G.shape[0]
    Gr, Yr = rest.rotations[0], rest.positions[0]
    C = _axes(spec)
    k = 1.0 / B.UNITS[spec.unit]
    Wall, Pall, Prest, ends = [], [], [], []
    for name, par, carrier, anchor, p0, end in bd.j:
        if carrier == "world":
            W = np.broadcast_to(np.eye(3), (n, 3, 3))
        else:
            c = JOINT_INDEX[carrier]
            W = G[:, c] @ Gr[c].T
        Wall.append(W)
        Pall.append(_place(bd, G, Y, anchor, p0))
        Prest.append(_place(bd, Gr[None], Yr[None], anchor, p0)[0])
        if end is not None:
            ends.append(_place(bd, Gr[None], Yr[None], end[0], end[1])[0] - Prest[-1])
        else:
            ends.append(None)
    joints, cols = [], []
    for i, (name, par, *_rest) in enumerate(bd.j):
        off = Prest[i] - (Prest[par] if par >= 0 else 0.0)
        W, P = C.T @ Wall[i] @ C, Pall[i] @ C
        Wp = C.T @ Wall[par] @ C if par >= 0 else np.broadcast_to(np.eye(3), (n, 3, 3))
        Pp = Pall[par] @ C if par >= 0 else np.zeros((n, 3))
        L = np.swapaxes(Wp, 1, 2) @ W
        local_t = np.einsum("nba,nb->na", Wp, P - Pp) * k
        off_f = (C.T @ off) * k
        pos_ch = par < 0 or spec.all6 or bd.j[par][2] == "world"
        if not pos_ch:
            assert np.abs(local_t - off_f).max() < 1e-6, f"{name}: not rigid in its parent"
        order = spec.root_order if pos_ch and par < 0 else spec.order
        rot = np.degrees(euler_from_matrix(L, order))
        chans = tuple(f"{a}rotation" for a in order)
        block = [rot]
        if pos_ch:   # position channels replace the OFFSET (as Blender and bvhio read them)
            chans = ("Xposition", "Yposition", "Zposition") + chans
            disp = par < 0 and spec.root_displacement
            block = [local_t - off_f if disp else local_t, rot]
        end = None if ends[i] is None else (C.T @ ends[i]) * k
        joints.append(B.BvhJoint(name, par, off_f, chans, end))
        cols.append(np.concatenate(block, axis=1))
    return B.Bvh(joints=joints, frames=np.concatenate(cols, axis=1), frame_time=1 / 30.0)


def _s(fmt):
    return lambda S, d, k: fmt.format(S=S, D=d.capitalize(), k=k)


LR = {"l": "Left", "r": "Right"}
XS = {"thumb": "First", "index": "Second", "middle": "Third", "ring": "Fourth", "pinky": "Fifth"}
VRM = {"thumb": "Thumb", "index": "Index", "middle": "Middle", "ring": "Ring", "pinky": "Little"}
RIG = {"thumb": "thumb", "index": "f_index", "middle": "f_middle", "ring": "f_ring", "pinky": "f_pinky"}
T = {"shoulder_abduction": 90.0}

SPECS = [
    Spec("mixamo", LR, "Hips", "Spine1", "Head", ("{S}Arm", "{S}ForeArm", "{S}Hand"),
         below=["Spine"], above=["Spine2"], neck=["Neck"], head_top="HeadTop_End",
         clavicle="{S}Shoulder", finger=_s("{S}Hand{D}{k}"),
         legs=("{S}UpLeg", "{S}Leg", "{S}Foot", "{S}ToeBase"), rest=T, prefix="mixamorig:",
         eyes="{S}Eye"),
    Spec("mocapbank", LR, "Hips", "Chest2", "Head", ("{S}Shoulder", "{S}Elbow", "{S}Wrist"),
         below=["Chest"], neck=["Neck"], clavicle="{S}Collar",
         legs=("{S}Hip", "{S}Knee", "{S}Ankle"), rest=T, order="ZXY", root_order="ZXY"),
    Spec("xsens_chest", LR, "Hips", "Chest2", "Head", ("{S}Shoulder", "{S}Elbow", "{S}Wrist"),
         below=["Chest"], above=["Chest3", "Chest4"], neck=["Neck"], clavicle="{S}Collar",
         legs=("{S}Hip", "{S}Knee", "{S}Ankle", "{S}Toe"), rest={"elbow_flexion": 8.0},
         unit="mm", order="YXZ", root_order="YXZ"),
    Spec("xsens", LR, "Pelvis", "T12", "Head", ("{S}UpperArm", "{S}ForeArm", "{S}Hand"),
         below=["L5", "L3"], above=["T8"], neck=["Neck"], clavicle="{S}Shoulder",
         finger=lambda S, d, k: f"{S}{XS[d]}" + (("MC", "PP", "DP") if d == "thumb" else ("PP", "MP", "DP"))[k - 1],
         metacarpal=lambda S, d: f"{S}{XS[d]}MC",
         legs=("{S}UpperLeg", "{S}LowerLeg", "{S}Foot", "{S}Toe"), rest=T, order="YXZ"),
    Spec("rokoko", LR, "Hips", "Spine2", "Head", ("{S}Arm", "{S}ForeArm", "{S}Hand"),
         below=["Spine1"], above=["Spine3", "Spine4"], neck=["Neck"], head_top="HeadTip",
         clavicle="{S}Shoulder",
         finger=lambda S, d, k: f"{S}Finger{DIGITS.index(d) + 1}" + (
             ("Metacarpal", "Proximal", "Distal") if d == "thumb" else ("Proximal", "Medial", "Distal"))[k - 1],
         metacarpal=lambda S, d: f"{S}Finger{DIGITS.index(d) + 1}Metacarpal",
         tip=lambda S, d: f"{S}Finger{DIGITS.index(d) + 1}Tip",
         legs=("{S}Thigh", "{S}Shin", "{S}Foot", "{S}Toe"), rest=T, unit="m", order="XYZ"),
    Spec("neuron", LR, "Hips", "Spine1", "Head", ("{S}Arm", "{S}ForeArm", "{S}Hand"),
         below=["Spine"], above=["Spine2"], neck=["Neck", "Neck1"], clavicle="{S}Shoulder",
         finger=_s("{S}Hand{D}{k}"), metacarpal=lambda S, d: f"{S}InHand{d.capitalize()}",
         legs=("{S}UpLeg", "{S}Leg", "{S}Foot"), rest=T, all6=True, order="YXZ", root_order="YXZ"),
    Spec("cmu", LR, "Hips", "Spine", "Head", ("{S}Arm", "{S}ForeArm", "{S}Hand"),
         below=["LowerBack"], above=["Spine1"], neck=["Neck", "Neck1"], clavicle="{S}Shoulder",
         legs=("{S}UpLeg", "{S}Leg", "{S}Foot", "{S}ToeBase"), rest=T, unit="inch"),
    Spec("unreal", {"l": "l", "r": "r"}, "pelvis", "spine_02", "head",
         ("upperarm_{S}", "lowerarm_{S}", "hand_{S}"), ground="root",
         below=["spine_01"], above=["spine_03"], neck=["neck_01"], clavicle="clavicle_{S}",
         twist=("leaf", "upperarm_twist_01_{S}", "lowerarm_twist_01_{S}"),
         finger=lambda S, d, k: f"{d}_0{k}_{S}", metacarpal=lambda S, d: f"{d}_metacarpal_{S}",
         legs=("thigh_{S}", "calf_{S}", "foot_{S}", "ball_{S}"),
         rest={"shoulder_abduction": 45.0, "shoulder_flexion": 15.0, "elbow_flexion": 10.0},
         up="+Z", forward="+Y", order="XYZ", root_order="XYZ"),
    Spec("vrm", {"l": "left", "r": "right"}, "hips", "chest", "head",
         ("{S}UpperArm", "{S}LowerArm", "{S}Hand"), below=["spine"], above=["upperChest"],
         neck=["neck"], clavicle="{S}Shoulder",
         finger=lambda S, d, k: f"{S}{VRM[d]}" + (("Metacarpal", "Proximal", "Distal") if d == "thumb"
                                                 else ("Proximal", "Intermediate", "Distal"))[k - 1],
         legs=("{S}UpperLeg", "{S}LowerLeg", "{S}Foot", "{S}Toes"), rest=T,
         up="+Y", forward="-Z", unit="m", order="ZXY", root_order="ZXY", eyes="{S}Eye", jaw="jaw"),
    Spec("rigify", {"l": "L", "r": "R"}, "spine", "spine.002", "spine.006",
         ("upper_arm.{S}", "forearm.{S}", "hand.{S}"), ground="root", below=["spine.001"],
         above=["spine.003"], neck=["spine.004", "spine.005"], clavicle="shoulder.{S}",
         twist=("chain", "upper_arm.{S}.001", "forearm.{S}.001"),
         finger=lambda S, d, k: f"{RIG[d]}.0{k}.{S}",
         metacarpal=lambda S, d: f"palm.0{DIGITS.index(d)}.{S}",
         legs=("thigh.{S}", "shin.{S}", "foot.{S}", "toe.{S}"),
         rest={"shoulder_abduction": 60.0}, up="+Z", forward="-Y", unit="m", order="XYZ",
         root_order="XYZ", prefix="DEF-"),
    Spec("hanim", {"l": "l", "r": "r"}, "HumanoidRoot", "vl1", "skullbase",
         ("{S}_shoulder", "{S}_elbow", "{S}_wrist"), below=["vl5", "vl3"], above=["vt10", "vt1"],
         neck=["vc4", "vc2"], clavicle="{S}_sternoclavicular",
         finger=lambda S, d, k: f"{S}_{d}{k}", metacarpal=lambda S, d: f"{S}_{d}0",
         legs=("{S}_hip", "{S}_knee", "{S}_ankle"),
         rest={"shoulder_abduction": 90.0, "shoulder_rotation": -90.0}, unit="m", order="XYZ",
         root_order="XYZ"),
]
