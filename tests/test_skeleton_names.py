"""Name normalisation, the convention tables and the structural fallback."""

import numpy as np
import pytest

from core.formats.bvh import reader as B
from core.errors import FormatError
from core.skeletons.conventions import REQUIRED, by_names, load_tables
from core.skeletons.model import detect_mapping, read_mapping_file
from core.skeletons.names import keys, side_of, strip_namespace

from conftest import THIRD_PARTY_BVH


@pytest.mark.parametrize("name, key", [
    ("mixamorig1:LeftHandIndex1", ("l", "handindex1")),
    ("mixamorig_Hips", (None, "hips")),
    ("Armature|upperarm_l", ("l", "upperarm")),
    ("DEF-upper_arm.L.001", ("l", "upperarm001")),
    ("hand.R", ("r", "hand")),
    ("RightInHandIndex", ("r", "inhandindex")),
    ("leftUpperArm", ("l", "upperarm")),
    ("l_shoulder", ("l", "shoulder")),
    ("L_Arm", ("l", "arm")),
    ("LHipJoint", ("l", "hipjoint")),
    ("lCollar", ("l", "collar")),
    ("thumb_01_r", ("r", "thumb01")),
    ("LowerBack", (None, "lowerback")),
    ("Bip01 R UpperArm", ("r", "upperarm")),
])
def test_side_markers_and_prefixes_are_normalised_once(name, key):
    assert keys(name)[0] == key


def test_namespace_and_weak_candidates():
    assert strip_namespace("a:b:mixamorig:Spine") == "Spine"
    assert side_of("Hips") is None
    # a lower-case l glued to a word is tried, but the whole name stays a candidate
    assert keys("lhumerus") == (("l", "humerus"), (None, "lhumerus"))


def test_every_bundled_table_loads_and_names_the_required_joints():
    tables = {t.name: t for t in load_tables()}
    assert {"mixamo", "mocapbank", "cmu", "xsens", "xsens_chest", "rokoko", "neuron", "unreal",
            "vrm", "rigify", "hanim", "project"} <= set(tables)
    for t in tables.values():
        assert all(r in t.roles for r in REQUIRED), t.name


def test_the_clavicle_word_depends_on_the_convention():
    mix = ["Hips", "Spine", "Spine1", "Spine2", "Neck", "Head", "LeftShoulder", "LeftArm",
           "LeftForeArm", "LeftHand", "RightShoulder", "RightArm", "RightForeArm", "RightHand"]
    m, _ = by_names(mix)
    assert m.kind == "mixamo" and m.joints["l_shoulder"] == "LeftArm"
    assert m.known["LeftShoulder"] == "clavicle"
    mb = ["Hips", "Chest", "Chest2", "Neck", "Head", "LeftCollar", "LeftShoulder", "LeftElbow",
          "LeftWrist", "RightCollar", "RightShoulder", "RightElbow", "RightWrist"]
    m, _ = by_names(mb)
    assert m.kind == "mocapbank" and m.joints["l_shoulder"] == "LeftShoulder"


def test_vrm_0x_and_10_thumbs_do_not_share_a_joint():
    base = ["hips", "spine", "chest", "neck", "head"]
    arm = ["{}UpperArm", "{}LowerArm", "{}Hand"]
    names = base + [a.format(s) for s in ("left", "right") for a in arm]
    old = names + [f"{s}Thumb{p}" for s in ("left", "right") for p in ("Proximal", "Intermediate", "Distal")]
    m, _ = by_names(old)
    assert [m.joints[f"l_thumb{k}"] for k in (1, 2, 3)] == [
        "leftThumbProximal", "leftThumbIntermediate", "leftThumbDistal"]
    new = names + [f"{s}Thumb{p}" for s in ("left", "right") for p in ("Metacarpal", "Proximal", "Distal")]
    m, _ = by_names(new)
    assert [m.joints[f"l_thumb{k}"] for k in (1, 2, 3)] == [
        "leftThumbMetacarpal", "leftThumbProximal", "leftThumbDistal"]


def _tiny_tree(tmp_path, names):
    """A hips-spine-head-two-arms skeleton with five three-joint fingers per hand, Y up."""
    lines = ["HIERARCHY", f"ROOT {names['hips']}", "{", "OFFSET 0 100 0",
             "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"]

    def joint(name, off, body, end=None):
        out = [f"JOINT {name}", "{", "OFFSET {} {} {}".format(*off),
               "CHANNELS 3 Zrotation Xrotation Yrotation"] + body
        if end is not None:
            out += ["End Site", "{", "OFFSET {} {} {}".format(*end), "}"]
        return out + ["}"]

    def finger(s, d, k):
        sx = 1 if s == "l" else -1
        base = (sx * 6, 0, 4 - 2 * k) if k else (sx * 1, 0, 3)
        chain = None
        for n in (3, 2, 1):
            chain = joint(f"{names['finger']}{s}{d}{n}", base if n == 1 else (sx * 3, 0, 0),
                          chain or [], None if chain else (sx * 2, 0, 0))
        return chain

    def arm(s):
        sx = 1 if s == "l" else -1
        fingers = sum((finger(s, d, k) for k, d in enumerate("abcde")), [])
        hand = joint(f"{names['arm']}{s}3", (sx * 25, 0, 0), fingers)
        fore = joint(f"{names['arm']}{s}2", (sx * 28, 0, 0), hand)
        return joint(f"{names['arm']}{s}1", (sx * 18, 5, 0), fore)

    head = joint(names["head"], (0, 20, 0), [], (0, 20, 0))
    chest = joint(names["chest"], (0, 25, 0), arm("l") + arm("r") + head)
    legs = sum((joint(f"leg{s}1", (sx * 9, -5, 0),
                      joint(f"leg{s}2", (0, -45, 0), joint(f"leg{s}3", (0, -42, 0), [], (0, -8, 15))))
                for s, sx in (("l", 1), ("r", -1))), [])
    lines += joint(names["spine"], (0, 10, 0), chest) + legs + ["}", "MOTION", "Frames: 1",
                                                                 "Frame Time: 0.033333"]
    n_ch = sum(1 for ln in lines if ln.startswith("CHANNELS")) * 3 + 3
    lines.append(" ".join(["0"] * n_ch))
    p = tmp_path / "anon.bvh"
    p.write_text("\n".join(lines) + "\n")
    return B.read_bvh(p)


def test_structural_fallback_finds_arms_head_and_fingers_thumb_first(tmp_path):
    b = _tiny_tree(tmp_path, {"hips": "j0", "spine": "j1", "chest": "j2", "head": "j3",
                              "arm": "seg", "finger": "f"})
    m = detect_mapping(b)
    assert m.kind == "structure"
    assert (m.joints["skullbase"], m.joints["l_wrist"], m.joints["r_shoulder"]) == ("j3", "segl3", "segr1")
    # the thumb is the chain whose proximal joint lies nearest the wrist (z = 3, not spread)
    assert m.joints["l_thumb1"] == "fla1" and m.joints["l_pinky3"] == "fle3"
    assert m.joints["vl1"] in ("j1", "j2")


def test_mapping_file_overrides_and_rejects_unknown_names(tmp_path):
    b = _tiny_tree(tmp_path, {"hips": "j0", "spine": "j1", "chest": "j2", "head": "j3",
                              "arm": "seg", "finger": "f"})
    p = tmp_path / "m.json"
    p.write_text('{"joints": {"vl1": "j1", "l_index1": null}}')
    over = read_mapping_file(p, b.names)
    m = detect_mapping(b, over)
    assert m.joints["vl1"] == "j1" and "l_index1" not in m.joints and m.how["vl1"] == "mapping file"
    p.write_text('{"joints": {"l_elbw": "segl2"}}')
    with pytest.raises(FormatError, match="unknown joint 'l_elbw'"):
        read_mapping_file(p, b.names)
    p.write_text('{"joints": {"l_elbow": "nope"}}')
    with pytest.raises(FormatError, match="not a joint of the BVH file"):
        read_mapping_file(p, b.names)


def test_no_head_is_named(tmp_path):
    b = _tiny_tree(tmp_path, {"hips": "j0", "spine": "j1", "chest": "j2", "head": "j3",
                              "arm": "seg", "finger": "f"})
    b.joints = [j for j in b.joints]
    from core.skeletons.model import import_skeleton
    # drop the head: the chest keeps only the arms
    keep = [i for i, j in enumerate(b.joints) if j.name != "j3"]
    remap = {o: n for n, o in enumerate(keep)}
    joints = []
    for o in keep:
        j = b.joints[o]
        joints.append(B.BvhJoint(j.name, remap.get(j.parent, -1), j.offset, j.channels, j.end_site))
    cols = np.concatenate([np.arange(c, c + len(b.joints[o].channels))
                           for o, c in zip(range(len(b.joints)), b.columns()) if o in remap])
    nb = B.Bvh(joints=joints, frames=b.frames[:, cols], frame_time=b.frame_time, path="x.bvh")
    with pytest.raises(FormatError, match="no head joint found"):
        import_skeleton(nb)


def test_a_degenerate_skeleton_is_a_one_line_error():
    from core.formats.bvh.convert import clip_from_bvh
    from core.model.characters import get_character
    from skeleton_generator import SPECS, build
    b, _, _ = build(SPECS[0], get_character("Joe"), np.zeros((2, 70)))
    b.path = "zero.bvh"
    b.joints[b.names.index("mixamorig:LeftForeArm")].offset = np.zeros(3)   # elbow on the shoulder
    with pytest.raises(FormatError, match="its upper arm measures 0 m at rest") as e:
        clip_from_bvh(b)
    assert e.value.path == "zero.bvh"


def test_optitrack_labels_map_with_single_letter_sides():
    names = ["Hips", "Ab", "Chest", "Neck", "Head"] + [
        f"{s}{n}" for s in "LR" for n in ("Shoulder", "UArm", "FArm", "Hand", "Thigh", "Shin", "Foot",
                                          "Toe", "Thumb1", "Index1", "Index2", "Index3")]
    m, _ = by_names(names)
    assert m.kind == "optitrack"
    assert (m.joints["vl1"], m.joints["r_shoulder"], m.joints["l_index3"]) == ("Chest", "RUArm", "LIndex3")
    assert m.known["LShoulder"] == "clavicle" and m.known["Ab"] == "spine"


def test_structure_alone_maps_the_real_mixamo_file_like_its_names():
    """The Mixamo file with every name replaced: the tree gives the same mapping (no eyes)."""
    path = THIRD_PARTY_BVH / "test_freebvh.bvh"
    if not path.exists():
        pytest.skip("third-party BVH not available")
    named, _ = by_names(B.read_bvh(path).names)
    b = B.read_bvh(path)
    real = list(b.names)
    for i, j in enumerate(b.joints):
        j.name = f"n{i}"
    m = detect_mapping(b)
    assert m.kind == "structure"
    got = {r: real[int(v[1:])] for r, v in m.joints.items()}
    want = {r: v for r, v in named.joints.items() if r not in ("l_eye", "r_eye")}
    assert got == want
