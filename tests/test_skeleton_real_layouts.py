"""Real BVH layouts (issue 22): mapping, rest from the motion, fingertips, mapping templates.

Part 1 runs in the default suite: generators (``tests/real_layouts.py``) reproduce the
layouts that may not be redistributed exactly from ``tests/data/real_bvh/layout_facts``
(LaFAN1, MocapNET's MakeHuman "CMU + face + hands", the MakeHuman default rig, CMU on
lower-case Daz-friendly names), and each is judged against its own forward kinematics
read by bvhio.  Part 2 runs on the real files when they are there (``real_data_dir()``:
``$SIGNRETARGET_REAL_DATA`` or ``../shared/data``) and skips otherwise.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import real_data_dir
from core.errors import FormatError
from core.formats.bvh import reader as B
from core.formats.bvh.convert import character_from_bvh, clip_from_bvh
from core.model.character import POINT_INDEX
from core.skeletons.model import detect_mapping, import_skeleton
from real_layouts import LAYOUTS, facts, judge, write_layout

#: the expected name table, up axis and walk of each generated layout
EXPECT = {"lafan1": ("lafan1", 1, 50.0), "mocapnet": ("makehuman", 1, 50.0),
          "makehuman": ("makehuman", 2, 0.5), "daz_cmu": ("daz", 1, 50.0)}
#: layouts whose arms are still off, with the numbers measured (strict: a fix shows as an
#: XPASS).  The MakeHuman default rig repeats every offset in six position channels a
#: joint; since the channels replace the offsets (issue 22 item 2) it reads exactly as with
#: them stripped, and its upper arms are still off in the torso frame (limits opened):
#: left 10.4 mean / 18.1 worst deg, right 8.5 / 13.4 (forearms 2.0 / 4.9, 1.8 / 3.1).
#: Cause (measured): our shoulder, fixed on our one chest joint, lies 1.2 / 1.05 cm (mean,
#: left / right) from the file's, which rides on a five-joint spine and a two-joint girdle
#: (clavicle.L, shoulder01.L: 1.9 units, 77 % of the upper arm; the generator swings
#: shoulder01 like an arm joint, 15 deg); the upper arm is aimed at the file's elbow
#: *position*, so on a 6.2 cm upper arm (the take reads as inches: a 0.42 m figure) that
#: displacement is the 10 deg (correlation 0.98 over the frames).  Aimed along the file's
#: shoulder-to-elbow direction instead, the same take is 1.5 / 3 and 1.2 / 3 deg -- a choice
#: of the arm solve (core/skeletons/solve.py: positions keep the hands where the file's
#: are), not of the mapping, rest or channels; freezing the spine or the girdle alone
#: leaves 5-9 deg
ARMS_STILL_OFF = {"makehuman": "upper arms 10.4 / 18.1 deg (left), 8.5 / 13.4 (right), "
                               "with the channels read as Blender does"}


@pytest.fixture(scope="module")
def layouts(tmp_path_factory):
    d = tmp_path_factory.mktemp("real_layouts")
    out = {}
    for name, (kind, up, walk) in EXPECT.items():
        p = write_layout(name, d / f"{name}.bvh", n=40, walk=walk, up=up)
        out[name] = (p, judge(p))
    return out


def test_generated_layouts_are_the_facts_exactly(tmp_path):
    for name in LAYOUTS:
        f = facts(name)
        b = B.read_bvh(write_layout(name, tmp_path / f"{name}.bvh", n=5))
        assert b.names == [j["name"] for j in f["joints"]]
        for j, fj in zip(b.joints, f["joints"]):
            assert (b.joints[j.parent].name if j.parent >= 0 else None) == fj["parent"]
            assert np.allclose(j.offset, fj["offset"]) and list(j.channels) == fj["channels"]
            assert (j.end_site is None) == (fj["end_site"] is None)
        assert np.allclose(b.frames[0], f["first_frames"][0], atol=1e-5)
        assert b.frame_time == pytest.approx(f["frame_time"])


@pytest.mark.parametrize("name", list(EXPECT))
def test_layout_reads_with_no_option_and_its_table(layouts, name):
    p, got = layouts[name]
    assert got["skeleton"] == EXPECT[name][0]


def test_lafan1_zero_pose_is_not_taken_as_the_rest(layouts):
    p, got = layouts["lafan1"]
    assert got["rest_from"].startswith("frame ")
    assert "zero pose is not a rest pose" in got["rest_from"]
    sk = import_skeleton(B.read_bvh(p))
    assert sk.axes.up == "+Y" and sk.axes.snapped
    # and legs: the stature is a person's, not "2.58 m, no legs"
    ch = character_from_bvh(p)
    assert 1.4 < ch.measures["defining"]["stature"] < 2.0


@pytest.mark.parametrize("name", list(EXPECT))
def test_layout_stands_upright_like_its_source(layouts, name):
    _, got = layouts[name]
    assert abs(got["upright"] - got["source_upright"]) < 10.0, got
    if name != "makehuman":         # its first frame leans 35 deg (a real frame)
        assert got["upright"] < 15.0


@pytest.mark.parametrize("name", [
    pytest.param(n, marks=pytest.mark.xfail(strict=True, reason=ARMS_STILL_OFF[n]))
    if n in ARMS_STILL_OFF else n for n in EXPECT])
def test_layout_arms_point_where_the_source_s_do(layouts, name):
    _, got = layouts[name]
    for seg, (mean, worst) in got["arms"].items():
        assert mean < 10.0, (seg, got["arms"])
        assert worst < 15.0, (seg, got["arms"])


def test_mocapnet_fingers_bend_with_the_source(layouts):
    """index to little finger (the generator bends the thumb about an axis that is not
    its flexion axis, so the thumb is not judged here)."""
    _, got = layouts["mocapnet"]
    corr = {k: v for k, v in got["finger_corr"].items() if not k.endswith("thumb")}
    assert len(corr) == 8
    assert min(corr.values()) >= 0.9, corr


@pytest.mark.parametrize("name", [n for n in EXPECT if n != "makehuman"])
def test_layout_keeps_root_motion_and_turning(layouts, name):
    _, got = layouts[name]
    assert got["turn"][0] == pytest.approx(got["turn"][1], abs=1.0)
    assert abs(got["turn"][1]) == pytest.approx(40.0, abs=1.0)
    assert got["walk"][0] == pytest.approx(got["walk"][1], rel=0.02)
    assert got["walk"][1] > 0.3


# ---- item 4: the structural fallback on real trees ------------------------------------
def test_feet_with_five_toe_chains_are_not_hands(tmp_path):
    """The MocapNET rig with every name replaced: found from the tree alone, hands are
    the hands (its feet have five toe chains each: before, 'found 4 joints with five
    finger chains, not two')."""
    b = B.read_bvh(write_layout("mocapnet", tmp_path / "m.bvh", n=2))
    real = list(b.names)
    for i, j in enumerate(b.joints):
        j.name = f"n{i}"
    m = detect_mapping(b)
    assert m.kind == "structure"
    got = {r: real[int(v[1:])] for r, v in m.joints.items()}
    assert (got["l_wrist"], got["r_wrist"], got["skullbase"]) == ("lhand", "rhand", "head")
    assert (got["l_elbow"], got["l_shoulder"]) == ("lelbow", "lshoulder")
    assert got["l_thumb3"] == "finger1-3.l" and got["l_index1"] == "finger2-1.l"
    assert got["r_pinky3"] == "finger5-3.r"


def test_hands_without_fingers_are_accepted_from_the_tree(tmp_path):
    b = B.read_bvh(write_layout("daz_cmu", tmp_path / "d.bvh", n=2))
    real = list(b.names)
    for i, j in enumerate(b.joints):
        j.name = f"n{i}"
    m = detect_mapping(b)
    got = {r: real[int(v[1:])] for r, v in m.joints.items()}
    assert (got["l_shoulder"], got["l_elbow"], got["l_wrist"]) == ("lshoulder", "lelbow", "lhand")
    assert got["skullbase"] == "head" and got["HumanoidRoot"] == "hip"


# ---- item 7: fingertips from the file's stubs ------------------------------------------
def test_stub_fingers_give_the_hand_s_direction_not_its_length(tmp_path):
    """CMU on Daz names: the ``lefthandindex1`` stub ends at the knuckles (0.53 of the
    template's wrist-to-index-tip distance), so it is a stub, not a fingertip: the hand
    points along it (our index tip within 5 deg of the stub's direction from the wrist, on
    every frame) and keeps the template's length from the stature (0.108 H), not the 5.5 cm
    wrist-to-stub-end of this file.  (Issue 22 item 7 first put the tips at the stubs'
    ends: a hand of 0.057 statures, its fingertips at the knuckles, and a source touching
    with a fingertip showed no contact -- 7 of 60 contacts kept on generated CMU-stub takes
    of the library, 45 of 60 now: ``tests/test_skeleton_stub_contacts.py``.)"""
    p = write_layout("daz_cmu", tmp_path / "d.bvh", n=20, swing=0.0, turn=30.0)
    clip, ch, rep = clip_from_bvh(p)
    sk = import_skeleton(B.read_bvh(p))
    from core.model.kinematics import forward
    from core.model.skeleton import JOINT_INDEX
    W = sk.world()
    pose = forward(ch, clip.dof)
    Rr = W.rotations[:, sk.idx["HumanoidRoot"]]
    ends = list(W.end_joint)
    for s, side in (("l", "left"), ("r", "right")):
        e = ends.index(sk.bvh.names.index(f"{side}handindex1"))
        src = np.einsum("nba,nb->na", Rr, W.end_positions[:, e] - W.positions[:, sk.idx[f"{s}_wrist"]])
        ours = (pose.points[:, POINT_INDEX[f"{s}_carpal_distal_phalanx_2_tip"]]
                - pose.positions[:, JOINT_INDEX[f"{s}_wrist"]])
        cos = np.sum(src * ours, 1) / np.linalg.norm(src, axis=1) / np.linalg.norm(ours, axis=1)
        assert np.degrees(np.arccos(np.clip(cos, -1, 1))).max() < 5.0
        assert (np.linalg.norm(ours, axis=1) > 1.5 * np.linalg.norm(src, axis=1)).all()
    d = ch.measures["defining"]
    assert d["hand"] == pytest.approx(0.108 * d["stature"], rel=0.01)


# ---- item 5: --write-mapping always writes -----------------------------------------------
def _headless_tree(path):
    """Arms on the chest, the neck and head on a lower spine joint: the tree alone finds
    no head."""
    def joint(name, off, body=(), end=None):
        out = [f"JOINT {name}", "{", "OFFSET {} {} {}".format(*off), "CHANNELS 3 Zrotation Xrotation Yrotation"]
        out += list(body)
        if end is not None:
            out += ["End Site", "{", "OFFSET {} {} {}".format(*end), "}"]
        return out + ["}"]

    def arm(s, sx):
        return joint(f"a{s}1", (sx * 15, 5, 0), joint(f"a{s}2", (sx * 28, 0, 0),
                                                      joint(f"a{s}3", (sx * 25, 0, 0), (), (sx * 18, 0, 0))))
    chest = joint("c2", (0, 25, 0), arm("l", 1) + arm("r", -1))
    neck = joint("k1", (0, 30, -5), joint("k2", (0, 20, 0), (), (0, 20, 0)))
    lines = ["HIERARCHY", "ROOT h0", "{", "OFFSET 0 100 0",
             "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"]
    lines += joint("c1", (0, 10, 0), chest + neck)
    lines += ["}", "MOTION", "Frames: 2", "Frame Time: 0.04"]
    n = 3 + 3 * sum(1 for ln in lines if ln.startswith("CHANNELS"))
    lines += [" ".join(["0"] * n)] * 2
    path.write_text("\n".join(lines) + "\n")
    return path


def test_write_mapping_on_a_refused_file_writes_a_template_that_reads_once_filled(tmp_path):
    from core.cli.cmd_info import describe
    from core.cli import main
    p = _headless_tree(tmp_path / "headless.bvh")
    with pytest.raises(FormatError) as e:
        clip_from_bvh(p)
    assert "skullbase" in str(e.value) and "--write-mapping" in str(e.value)
    out = tmp_path / "m.json"
    assert main(["info", str(p), "--write-mapping", str(out)]) == 2     # refused, but written
    doc = json.loads(out.read_text())
    assert doc["missing"] == ["skullbase"]
    assert doc["joints"]["skullbase"] is None
    assert (doc["joints"]["l_wrist"], doc["joints"]["r_shoulder"]) == ("al3", "ar1")
    doc["joints"]["skullbase"] = "k2"
    doc["joints"]["vc7"] = "k1"
    out.write_text(json.dumps(doc))
    d = describe(p, mapping=str(out))
    assert d["skeleton"] == "mapping file"
    assert {v["found_by"] for v in d["mapped"].values()} == {"mapping file"}
    assert not any("tree" in n for n in d["notes"])
    clip, ch, rep = clip_from_bvh(p, mapping=str(out))
    assert clip.n_frames == 2


def test_write_mapping_template_of_a_readable_file_reads_back_the_same(tmp_path):
    from core.cli.cmd_info import describe
    p = write_layout("lafan1", tmp_path / "l.bvh", n=5)
    out = tmp_path / "m.json"
    d0 = describe(p, write_mapping=str(out))
    d1 = describe(p, mapping=str(out))
    assert {r: v["joint"] for r, v in d1["mapped"].items()} == {r: v["joint"] for r, v in d0["mapped"].items()}
    assert d1["skeleton"] == "mapping file"


# ---- part 2: the real files --------------------------------------------------------------
REAL = real_data_dir()
MANIFEST = json.loads((__import__("pathlib").Path(__file__).parent / "data" / "real_bvh"
                       / "manifest.json").read_text(encoding="utf-8"))["files"]
#: files whose result is not judged on arms, and why (measured, see docs/bvh.md)
ARMS_NOT_JUDGED = {
    "rgbdacquisition/makehuman.bvh": "needs position channels replacing offsets (item 2)",
}


def _real(entry):
    if REAL is None:
        return None
    p = REAL / "real_bvh" / entry["file"]
    if p.exists():
        return p
    q = entry.get("private_copy")
    return __import__("pathlib").Path(q) if q and __import__("pathlib").Path(q).exists() else None


@pytest.mark.parametrize("entry", MANIFEST, ids=[e["file"] for e in MANIFEST])
def test_real_file_reads_or_is_refused_naming_what_is_missing(entry, tmp_path):
    p = _real(entry)
    if p is None:
        pytest.skip("real BVH files not here (set SIGNRETARGET_REAL_DATA)")
    try:
        b = B.read_bvh(p)
    except FormatError as e:
        pytest.skip(f"the reader refuses it (not the mapping's part): {e}")
    try:
        clip_from_bvh(b)
    except FormatError as e:
        assert "no joint for" in str(e)
        from core.cli import main
        out = tmp_path / "m.json"
        assert main(["info", str(p), "--write-mapping", str(out)]) == 2
        doc = json.loads(out.read_text())
        assert doc["missing"] and all(doc["joints"][r] is None for r in doc["missing"])
        return
    if b.notes:     # bvhio refuses a root written as JOINT: judged on the file written
        # back with ROOT and End Sites, which is what the reader made of it (notes)
        p = tmp_path / "as_read.bvh"
        B.write_bvh(p, b)
    got = judge(p, wide=True)
    assert abs(got["upright"] - got["source_upright"]) < 10.0 or entry["file"] in ARMS_NOT_JUDGED, got
    if entry["file"] not in ARMS_NOT_JUDGED:
        means = [m for m, _ in got["arms"].values()]
        assert max(means) < 15.0, got["arms"]


def test_written_on_a_lafan1_rig_the_motion_reads_back_and_the_legs_stand(tmp_path):
    """A rig whose rest comes from its motion: the clip written on it reads back to the
    same DOF, and its unmapped joints (the legs) keep the rig's own pose, not the zero
    pose along +X."""
    from core.model.kinematics import forward
    from core.skeletons.rig import bvh_on_rig
    p = write_layout("lafan1", tmp_path / "rig.bvh", n=12)
    clip, ch, _ = clip_from_bvh(p)
    out, _ = bvh_on_rig(clip, ch, p)
    B.write_bvh(tmp_path / "out.bvh", out)
    back, _, _ = clip_from_bvh(tmp_path / "out.bvh", character=ch)
    assert np.abs(forward(ch, back.dof).positions - forward(ch, clip.dof).positions).max() < 1e-6
    src, res = B.read_bvh(p).world(), B.read_bvh(tmp_path / "out.bvh").world()
    names = B.read_bvh(p).names
    h = names.index("Hips")
    for leg in ("LeftFoot", "RightToe"):
        i = names.index(leg)
        d = (res.positions[:, i] - res.positions[:, h]) - (src.positions[:, i] - src.positions[:, h])
        assert np.abs(d).max() < 1e-6, leg


#: the Daz-friendly CMU layout renamed into other conventions' names (left side given;
#: the right side mirrors it): hips, lower back, abdomen, chest, neck, neck1, head,
#: collar, upper arm, forearm, hand -> the table that must apply
RENAMES = {
    "max_biped": ("Bip01 Pelvis", "Bip01 Spine", "Bip01 Spine1", "Bip01 Spine2", "Bip01 Neck",
                  None, "Bip01 Head", "Bip01 {S} Clavicle", "Bip01 {S} UpperArm",
                  "Bip01 {S} Forearm", "Bip01 {S} Hand", {"l": "L", "r": "R"}),
    "max_left_style": ("Pelvis", "Spine", "Spine1", "Spine2", "Neck", None, "Head",
                       "{S}_Clavicle", "{S}_UpperArm", "{S}_Forearm", "{S}_Hand",
                       {"l": "Left", "r": "Right"}),
    "blender": ("Hips", "Spine", "Spine.001", "Chest", "Neck", None, "Head", "Shoulder.{S}",
                "Upperarm.{S}", "Forearm.{S}", "Hand.{S} 1", {"l": "L", "r": "R"}),
    "bandai_namco": ("Hips", "Spine", None, "Chest", "Neck", None, "Head", "Shoulder_{S}",
                     "UpperArm_{S}", "LowerArm_{S}", "Hand_{S}", {"l": "L", "r": "R"}),
    "daz_genesis": ("hip", "abdomenLower", "abdomenUpper", "chestUpper", "neckLower", "neckUpper",
                    "head", "{S}Collar", "{S}ShldrBend", "{S}ForearmBend", "{S}Hand", {"l": "l", "r": "r"}),
    "biovision": ("Hips", "Spine", "Chest", "Chest1", "Neck", "Neck1", "Head", "{S}Collar",
                  "{S}UpArm", "{S}LowArm", "{S}Hand", {"l": "Left", "r": "Right"}),
    "hanim2": ("humanoid_root", "vl5", "vl1", "vt1", "vc7", "vc4", "skullbase",
               "{S}_sternoclavicular", "{S}_shoulder", "{S}_elbow", "{S}_radiocarpal",
               {"l": "l", "r": "r"}),
}
TABLE_OF = {"max_left_style": "max_biped", "daz_genesis": "daz", "hanim2": "hanim"}


@pytest.mark.parametrize("conv", list(RENAMES))
def test_name_tables_of_real_conventions(tmp_path, conv):
    src = ("hip", "lowerback", "abdomen", "chest", "neck", "neck1", "head", "{s}collar",
           "{s}shoulder", "{s}elbow", "{s}hand")
    *names, sides = RENAMES[conv]
    ren = {}
    for a, b in zip(src, names):
        if b is None:
            continue
        if "{s}" in a:
            for s in "lr":
                ren[a.format(s=s)] = b.format(S=sides[s])
        else:
            ren[a] = b
    b = B.read_bvh(write_layout("daz_cmu", tmp_path / "d.bvh", n=3))
    for i, j in enumerate(b.joints):
        j.name = ren.get(j.name, f"x{i}")
    m = detect_mapping(b)
    assert m.kind == TABLE_OF.get(conv, conv), (m.kind, m.notes)
    for role, key in (("HumanoidRoot", "hip"), ("skullbase", "head"), ("l_shoulder", "lshoulder"),
                      ("l_elbow", "lelbow"), ("l_wrist", "lhand"), ("r_wrist", "rhand")):
        assert m.joints[role] == ren[key], (role, m.joints.get(role))
    assert m.joints["vl1"] in {ren.get("abdomen"), ren.get("chest")}
    clip, ch, rep = clip_from_bvh(b)
    assert clip.n_frames == 3


# ---- the hips' rotation when every child of the hips sits on them (CMU, from video) ------
def _cmu_free_hips(path, turn: float, n: int = 12):
    """A CMU-style tree whose ``Hips`` have only zero-length children (``LHipJoint``,
    ``RHipJoint``, ``LowerBack``), the hips turned ``turn`` deg about X on every frame and
    those three children turned back (as deep_motion_editing's ``demo_video_1_raw``
    does, about 90 deg): the body stands upright and waves its left arm."""
    def joint(name, off, body=(), end=None):
        out = [f"JOINT {name}", "{", "OFFSET {} {} {}".format(*off),
               "CHANNELS 3 Zrotation Yrotation Xrotation"]
        out += list(body)
        if end is not None:
            out += ["End Site", "{", "OFFSET {} {} {}".format(*end), "}"]
        return out + ["}"]

    def leg(s, sx):
        return joint(f"{s[0]}HipJoint", (0, 0, 0), joint(f"{s}UpLeg", (sx * 1.4, -1.8, 0.8), joint(
            f"{s}Leg", (sx * 0.3, -7.0, 0), joint(f"{s}Foot", (0, -7.2, 0), (), (0, -0.5, 2.3)))))

    def arm(s, sx):
        return joint(f"{s}Shoulder", (sx * 0.5, 1.8, 0.2), joint(f"{s}Arm", (sx * 3.0, 0, 0), joint(
            f"{s}ForeArm", (sx * 5.0, 0, 0), joint(f"{s}Hand", (sx * 3.4, 0, 0), (), (sx * 1.5, 0, 0)))))
    spine = joint("LowerBack", (0, 0, 0), joint("Spine", (0, 2.0, -0.2), joint(
        "Spine1", (0, 2.0, 0), joint("Neck", (0, 1.7, 0.1), joint("Head", (0, 1.6, 0.1), (), (0, 3.3, 0.3)))
        + arm("Left", 1) + arm("Right", -1))))
    lines = ["HIERARCHY", "ROOT Hips", "{", "OFFSET 0 0 0",
             "CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation"]
    lines += leg("Left", 1) + leg("Right", -1) + spine + ["}", "MOTION", f"Frames: {n}",
                                                          "Frame Time: 0.033333"]
    names = [ln.split()[1] for ln in lines if ln.startswith(("JOINT", "ROOT"))]
    for f in range(n):
        vals = {nm: [0.0, 0.0, 0.0] for nm in names}
        vals["Hips"][2] = turn
        for nm in ("LHipJoint", "RHipJoint", "LowerBack"):
            vals[nm][2] = -turn
        vals["LeftArm"][0] = -70.0 + 40.0 * np.sin(f / 3.0)      # arm down, then waving
        vals["RightArm"][0] = 70.0
        row = [f * 0.2, 16.5, 0.0] + vals["Hips"]
        row += [v for nm in names[1:] for v in vals[nm]]
        lines.append(" ".join(f"{v:.6f}" for v in row))
    path.write_text("\n".join(lines) + "\n")
    return path


def test_hips_turned_against_their_zero_length_children_still_stand(tmp_path):
    """demo_video_1_raw (issue 22): the pelvis rotation comes from the hip joints and the
    spine when the hips' own lies far from them; before, the root took the hips' 90 deg,
    the chest could not turn back within its limits and the figure leaned about 60 deg."""
    p = _cmu_free_hips(tmp_path / "free.bvh", 90.0)
    sk = import_skeleton(B.read_bvh(p))
    assert any("hips' own rotation lies 90 deg" in n for n in sk.mapping.notes), sk.mapping.notes
    got = judge(p, wide=False)
    assert got["source_upright"] < 1.0
    assert got["upright"] < 5.0, got
    for seg, (mean, worst) in got["arms"].items():
        assert worst < 10.0, (seg, got["arms"])
    # the hips' world rotation now carries the pelvis: the legs and the spine start
    # where that rotation puts the rest's, on every frame
    W = sk.world()
    h = sk.idx["HumanoidRoot"]
    for nm in ("LeftUpLeg", "RightUpLeg", "Spine"):
        i = sk.bvh.names.index(nm)
        want = np.einsum("nab,b->na", W.rotations[:, h], sk.rest[i] - sk.rest[h])
        assert np.abs(W.positions[:, i] - W.positions[:, h] - want).max() < 1e-9


def test_hips_turned_a_little_against_zero_length_children_keep_their_rotation(tmp_path):
    """Ordinary CMU files turn LHipJoint and LowerBack a few degrees: the hips' own
    rotation stays the pelvis's, exactly."""
    p = _cmu_free_hips(tmp_path / "small.bvh", 8.0)
    b = B.read_bvh(p)
    sk = import_skeleton(b)
    assert not any("hips' own rotation" in n for n in sk.mapping.notes)
    h = sk.idx["HumanoidRoot"]
    C = sk.axes.C
    assert np.array_equal(sk.world().rotations[:, h], C @ b.world(sk.scale).rotations[:, h] @ C.T)
