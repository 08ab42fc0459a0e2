"""glTF 2.0 / VRM avatars as targets (issue 23): reading, the character from skeleton and
mesh, retargeting onto them, the exported animation read back, bad avatars, real avatars."""

import base64
import json
import shutil
import struct
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
warnings.filterwarnings("ignore", message=".*non-optional type uri.*")

from avatar_generator import make_avatar  # noqa: E402
from avatar_readback import animated_world  # noqa: E402
from blender.runner import needs_blender, run_blender  # noqa: E402
from conftest import real_data_dir  # noqa: E402

from core import formats  # noqa: E402
from core.cli import main  # noqa: E402
from core.errors import FormatError  # noqa: E402
from core.formats.gltf.convert import build_rig, import_rig  # noqa: E402
from core.formats.gltf.reader import read_avatar  # noqa: E402
from core.model.character import POINT_INDEX  # noqa: E402
from core.model.characters import get_character  # noqa: E402
from core.model.kinematics import forward, rest_points  # noqa: E402
from core.model.root import apply_root  # noqa: E402
from core.model.skeleton import JOINT_INDEX  # noqa: E402
from core.retarget import RetargetSettings, retarget  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
WORD = ROOT / "resources" / "library" / "cheek.sgclip"
SUFFIX = {"vrm1": ".vrm", "vrm0": ".vrm", "gltf": ".glb"}
#: the round trip's tolerance (m): 0.1 mm
TOL = 1e-4


def _avatar(tmp_path, variant, **kw):
    return make_avatar(tmp_path / f"av_{variant}{SUFFIX[variant]}", "Joe", variant, **kw)


def _word(with_root=True):
    clip = formats.load_motion(WORD).clip
    if with_root:
        n = clip.n_frames
        s = np.linspace(0, 1, n)
        clip.root = np.stack([0.05 * s, 0.02 * np.sin(3 * s), -0.03 * s,
                              0 * s, 0.3 * s, 0.05 * s], axis=1)
    return clip


def engine_file_positions(res, target, sk, rig):
    """Engine joint positions of the mapped joints in the avatar's file axes: {node: (N, 3)}."""
    pose = forward(target, res.clip.dof, joints_only=True)
    eng = pose.positions
    if res.clip.root is not None:
        eng = apply_root(res.clip.root, eng, target.offsets[0])
    raw = rig.bvh.rest_positions()
    hips = raw[sk.idx["HumanoidRoot"]]
    return {rig.nodes[b]: (eng[:, JOINT_INDEX[r]] - target.offsets[0]) @ sk.axes.C + hips
            for r, b in sk.idx.items() if r in JOINT_INDEX}


def _retarget_onto(avatar, with_root=True):
    target = formats.load_character(str(avatar))
    clip = _word(with_root)
    res = retarget(clip, get_character(clip.character), target, RetargetSettings())
    return target, res


@pytest.mark.parametrize("variant", ["vrm1", "vrm0", "gltf"])
def test_read_avatar_variants(tmp_path, variant):
    p = _avatar(tmp_path, variant)
    av = read_avatar(p)
    assert av.vrm == {"vrm1": "1.0", "vrm0": "0.x", "gltf": ""}[variant]
    assert len(av.joints) == 40 and len(av.meshes) == 1
    assert len(av.humanoid) == (0 if variant == "gltf" else 40)
    rig = build_rig(av)
    sk = import_rig(rig)
    assert sk.axes.forward == ("-Z" if variant == "vrm0" else "+Z") and sk.axes.up == "+Y"
    ch = formats.load_character(str(p))
    joe = get_character("Joe")
    # the skeleton's own geometry: arm and finger lengths are Joe's
    for j in ("l_elbow", "l_wrist", "r_index2", "l_thumb3"):
        assert np.linalg.norm(ch.offsets[JOINT_INDEX[j]]) == pytest.approx(
            np.linalg.norm(joe.offsets[JOINT_INDEX[j]]), abs=1e-5)
    # saved beside the avatar, and read from there next time
    side = p.with_name(p.name.split(".")[0] + ".character.json")
    assert side.is_file()
    again = formats.load_character(str(p))
    assert np.allclose(again.point_offset, ch.point_offset, atol=1e-6)


def test_points_on_the_mesh(tmp_path):
    """Nose tip on the head box's front face; fingertips at the finger boxes' ends."""
    p = _avatar(tmp_path, "vrm1")
    ch = formats.load_character(str(p))
    joe = get_character("Joe")
    world = rest_points(ch)
    want = rest_points(joe)
    nose = POINT_INDEX["pronasale_pt"]
    # the box front is at the template nose's depth (relative to the head joint)
    hz = ch.rest_joint_positions()[JOINT_INDEX["skullbase"], 2]
    jz = joe.rest_joint_positions()[JOINT_INDEX["skullbase"], 2]
    assert world[nose, 2] - hz == pytest.approx(want[nose, 2] - jz, abs=1e-4)
    assert "pronasale_pt" in ch.body["surface"] and "l_cheek_pt" in ch.body["surface"]
    for s in "lr":
        for k in range(1, 6):
            t = POINT_INDEX[f"{s}_carpal_distal_phalanx_{k}_tip"]
            off = ch.point_offset[t]
            assert np.linalg.norm(off) == pytest.approx(np.linalg.norm(joe.point_offset[t]),
                                                        abs=2e-4)


@pytest.mark.parametrize("variant", ["vrm1", "vrm0", "gltf"])
def test_round_trip_glb_within_a_tenth_of_a_millimetre(tmp_path, variant):
    p = _avatar(tmp_path, variant)
    target, res = _retarget_onto(p)
    out = tmp_path / "out.glb"
    formats.save_motion(out, res.clip, target, rig=str(p))
    names, W = animated_world(out)
    av = read_avatar(p)
    rig = build_rig(av)
    sk = import_rig(rig)
    want = engine_file_positions(res, target, sk, rig)
    assert len(want) >= 38
    err = max(float(np.abs(W[:, n, :3, 3] - x).max()) for n, x in want.items())
    print(f"{variant}: round-trip max joint error {err * 1000:.5f} mm")
    assert err < TOL
    # the exported file is itself an avatar: read again, one animation named for the word
    back = read_avatar(out)
    assert len(back.joints) == 40 and len(back.gltf.animations) == 1
    assert back.gltf.animations[0].name == res.clip.gloss
    # the mesh skinned by the animation moves with the joints (the hand's vertices)
    from core.model.skinning import skin
    V = skin(back, W[:, back.joints], frames=[0, W.shape[0] - 1])
    assert V.shape[0] == 2 and np.isfinite(V).all()


def test_vrma_export_plays_the_humanoid(tmp_path):
    p = _avatar(tmp_path, "vrm1")
    target, res = _retarget_onto(p)
    out = tmp_path / "word.vrma"
    formats.save_motion(out, res.clip, target, rig=str(p))
    raw = _json_of(out)
    ext = raw["extensions"]["VRMC_vrm_animation"]
    assert ext["specVersion"] == "1.0"
    bones = ext["humanoid"]["humanBones"]
    assert {"hips", "head", "leftHand", "rightIndexDistal"} <= set(bones)
    names, W = animated_world(out)
    av = read_avatar(p)
    rig = build_rig(av)
    sk = import_rig(rig)
    want = engine_file_positions(res, target, sk, rig)
    err = 0.0
    for node, x in want.items():
        k = names.index(av.names[node])
        err = max(err, float(np.abs(W[:, k, :3, 3] - x).max()))
    print(f"vrma: round-trip max joint error {err * 1000:.5f} mm")
    assert err < TOL


def _json_of(glb: Path) -> dict:
    data = glb.read_bytes()
    n = struct.unpack_from("<I", data, 12)[0]
    return json.loads(data[20:20 + n])


def test_vrma_needs_a_vrm_avatar(tmp_path):
    p = _avatar(tmp_path, "gltf")
    target, res = _retarget_onto(p, with_root=False)
    with pytest.raises(FormatError, match="needs a VRM avatar"):
        formats.save_motion(tmp_path / "w.vrma", res.clip, target, rig=str(p))
    assert not (tmp_path / "w.vrma").exists()


def run(capsys, *argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def test_cli_retarget_onto_avatar_glb_and_bvh(capsys, tmp_path):
    p = _avatar(tmp_path, "vrm1")
    rc, out, err = run(capsys, "retarget", WORD, "--target", p, "-o", tmp_path / "o.glb")
    assert rc == 0, err
    assert "written on the skeleton" in out
    assert len(read_avatar(tmp_path / "o.glb").gltf.animations) == 1
    rc, out, err = run(capsys, "retarget", WORD, "--target", p, "-o", tmp_path / "o.bvh")
    assert rc == 0, err
    assert (tmp_path / "o.bvh").read_text().startswith("HIERARCHY")


# ---- bad avatars -------------------------------------------------------------------------
def _glb(raw: dict, blob: bytes = b"") -> bytes:
    from core.formats.gltf.export import glb_bytes
    buffers = raw.get("buffers")
    out = glb_bytes(raw, bytearray(blob))
    if buffers is not None:                       # keep the (bad) claims as written
        raw["buffers"] = buffers
        from core.formats.gltf import export as E
        js = E._pad(json.dumps(raw).encode(), b" ")
        bn = E._pad(blob)
        out = (struct.pack("<4sII", b"glTF", 2, 28 + len(js) + len(bn))
               + struct.pack("<II", len(js), 0x4E4F534A) + js
               + struct.pack("<II", len(bn), 0x004E4942) + bn)
    return out


def _bad(tmp_path, kind) -> Path:
    d = tmp_path / "bad"
    d.mkdir()
    good = _avatar(tmp_path, "vrm1")
    if kind == "truncated":
        p = d / "cut.glb"
        p.write_bytes(good.read_bytes()[:5000])
    elif kind == "no skin":
        p = d / "noskin.gltf"
        p.write_text(json.dumps({"asset": {"version": "2.0"}, "nodes": [{"name": "a"}],
                                 "scenes": [{"nodes": [0]}]}))
    elif kind == "missing bone":
        p = make_avatar(d / "nohand.vrm", "Joe", "vrm1", skip_bone="leftHand")
    elif kind == "200 MB claim":
        p = d / "huge.glb"
        p.write_bytes(_glb({"asset": {"version": "2.0"}, "nodes": [{"name": "a"}],
                            "buffers": [{"byteLength": 200 * 1024 * 1024}]}, b"\x00" * 16))
    elif kind == "outside uri":
        (tmp_path / "secret.bin").write_bytes(b"\x00" * 64)
        p = d / "escape.gltf"
        p.write_text(json.dumps({"asset": {"version": "2.0"}, "nodes": [{"name": "a"}],
                                 "buffers": [{"byteLength": 64, "uri": "../secret.bin"}]}))
    elif kind == "data uri too long":
        p = d / "datauri.gltf"
        payload = base64.b64encode(b"\x00" * 3000).decode()
        p.write_text(json.dumps({"asset": {"version": "2.0"}, "nodes": [{"name": "a"}],
                                 "buffers": [{"byteLength": 8,
                                              "uri": "data:application/octet-stream;base64,"
                                                     + payload}]}))
    return p


@pytest.mark.parametrize("kind,words", [
    ("truncated", "truncated"), ("no skin", "no skin"), ("missing bone", "leftHand"),
    ("200 MB claim", "claims 200 MB"), ("outside uri", "outside the avatar's folder"),
    ("data uri too long", "longer than its byteLength")])
def test_bad_avatar_one_line_exit_2_nothing_written(capsys, tmp_path, kind, words):
    p = _bad(tmp_path, kind)
    before = sorted(x.name for x in p.parent.iterdir())
    out = tmp_path / "out"
    out.mkdir()
    rc, so, err = run(capsys, "retarget", WORD, "--target", p, "-o", out / "o.glb")
    assert rc == 2
    lines = [x for x in err.strip().splitlines() if x]
    assert len(lines) == 1 and lines[0].startswith("signretarget: error:"), err
    assert p.name in lines[0] and words in lines[0], lines[0]
    assert "Traceback" not in err
    assert list(out.iterdir()) == []
    assert sorted(x.name for x in p.parent.iterdir()) == before


# ---- real avatars --------------------------------------------------------------------------
REAL = real_data_dir()
needs_real = pytest.mark.skipif(REAL is None or not (REAL / "real_avatars").is_dir(),
                                reason="real avatar data absent (set SIGNRETARGET_REAL_DATA)")
HERE = Path(__file__).parent / "data" / "real_avatars"


@needs_real
@pytest.mark.parametrize("folder,name", [("vrm1_mtoon_uv_test",
                                          "VRMC_materials_mtoon_UV_Animation_Test.vrm"),
                                         ("vrm0_emission_test", "EmissionMigration_v0.106.0.vrm")])
def test_real_vrm_humanoid_read_but_no_skin(tmp_path, folder, name):
    src = REAL / "real_avatars" / folder / name
    av = read_avatar(src, need_skin=False)
    assert av.vrm in ("1.0", "0.x") and len(av.humanoid) >= 52
    for b in ("hips", "head", "leftHand", "rightHand", "leftIndexDistal"):
        assert b in av.humanoid
    rig = build_rig(av)
    sk = import_rig(rig)                       # the humanoid maps onto our joints
    assert sk.axes.up == "+Y" and "l_index3" in sk.idx
    shutil.copy(src, tmp_path / name)
    with pytest.raises(FormatError, match="no skin"):
        formats.load_character(str(tmp_path / name))
    assert sorted(x.name for x in tmp_path.iterdir()) == [name]


@needs_real
@pytest.mark.parametrize("folder,name,word", [("cesium_man", "CesiumMan", "chin"),
                                              ("robot_expressive", "RobotExpressive", "cheek")])
def test_real_skinned_avatar_retargeted_and_exported(tmp_path, folder, name, word):
    from core.cli.cmd_retarget import summary as retarget_summary
    shutil.copy(REAL / "real_avatars" / folder / f"{name}.glb", tmp_path)
    shutil.copy(HERE / folder / f"{name}.mapping.json", tmp_path)
    p = tmp_path / f"{name}.glb"
    target = formats.load_character(str(p))
    assert {"pronasale_pt", "l_cheek_pt", "skull_vertex_pt"} <= set(target.body["surface"])
    clip = formats.load_motion(ROOT / "resources" / "library" / f"{word}.sgclip").clip
    res = retarget(clip, get_character(clip.character), target, RetargetSettings())
    # the word's contact is kept on the avatar's own (mesh-placed) points
    s = retarget_summary(res)
    solved = [s[k] for k in "lr" if k in s and s[k]["solved_frames"]]
    assert solved and max(v["max_key_error_mm"] for v in solved) < 1.0, s
    out = tmp_path / "out.glb"
    notes = formats.save_motion(out, res.clip, target, rig=str(p))
    assert any("replaced" in n for n in notes)
    names, W = animated_world(out)
    av = read_avatar(p)
    rig = build_rig(av)
    sk = import_rig(rig)
    want = engine_file_positions(res, target, sk, rig)
    err = max(float(np.abs(W[:, n, :3, 3] - x).max()) for n, x in want.items())
    print(f"{name}: round-trip max joint error {err * 1000:.5f} mm")
    assert err < TOL


def test_batch_onto_a_vrm_avatar_writes_one_glb_and_vrma_per_word(capsys, tmp_path, small_library):
    p = _avatar(tmp_path, "vrm1")
    out = tmp_path / "batch"
    rc, so, err = run(capsys, "batch", small_library.folder, "--targets", p, "-o", out, "--workers", "1",
                      "--quiet")
    assert rc == 0, err
    folders = [d for d in out.iterdir() if d.is_dir()]
    assert len(folders) == 1
    clips = sorted(folders[0].glob("*.sgclip"))
    glbs = sorted(folders[0].glob("*.glb"))
    vrmas = sorted(folders[0].glob("*.vrma"))
    assert len(clips) == 4 and len(glbs) == 4 and len(vrmas) == 4
    assert "8 animation files on the avatar" in so
    assert len(read_avatar(glbs[0]).gltf.animations) == 1


# ---- contacts and penetration on the mesh --------------------------------------------------
def test_fingertip_one_centimetre_inside_the_cheek_is_found(tmp_path):
    from core.evaluation.mesh_penetration import AvatarBody, signed_depth, summary
    from core.model.clip import Clip
    p = _avatar(tmp_path, "vrm1")
    ch = formats.load_character(str(p))
    body = AvatarBody(str(p), ch)
    rest = Clip(dof=np.zeros((3, 70)), fps=30.0, gloss="REST")
    X = body.hand_points(rest)                       # (3, 44, 3), file axes
    # the cheek point on the mesh, in the same frame (the head's surface at rest)
    k = POINT_INDEX["r_cheek_pt"]
    pose = forward(ch, rest.dof)
    cheek = (pose.points[0, k] - ch.offsets[0]) @ body.sk.axes.C + \
        body.rig.bvh.rest_positions()[body.sk.idx["HumanoidRoot"]]
    V, J, W, T = body.parts["head"]
    tri = V[T]
    assert abs(signed_depth(cheek[None], tri)[0]) < 1e-6      # on the surface
    # inward: towards the head's centre, 1 cm from the nearest face
    centre = (V.min(0) + V.max(0)) / 2
    n = cheek - centre
    axis = int(np.argmax(np.abs(n) / (V.max(0) - V.min(0))))
    inward = np.zeros(3)
    inward[axis] = -np.sign(n[axis])
    tip = 33 - 11 + 1                                # the right index fingertip among the 44
    planted = cheek + 0.01 * inward
    for a in range(3):            # nearer no other face of the box head than 1 cm (the cheek's corner)
        if a != axis:
            planted[a] = np.clip(planted[a], V[:, a].min() + 0.011, V[:, a].max() - 0.011)
    X[1, tip] = planted
    d = body.depths(rest, points=X)
    assert d["head"][1, tip] == pytest.approx(0.01, abs=1e-6)
    assert d["head"][0].max() < 0 and d["head"][2].max() < 0   # the others are outside
    s = summary(d)
    assert s["head"]["frames_over"] == 1 and s["head"]["max_depth_mm"] == pytest.approx(10.0, abs=1e-3)


def test_evaluate_on_an_avatar_reports_mesh_penetration(capsys, tmp_path, small_library):
    p = _avatar(tmp_path, "vrm1")
    js = tmp_path / "r.json"
    rc, so, err = run(capsys, "evaluate", "--library", small_library.folder, "--targets", p,
                      "--json", js, "--workers", "1", "--quiet")
    assert rc == 0, err
    assert "contact F1 after, all" in so
    assert "head mesh penetration > 5 mm: frames before" in so
    r = json.loads(js.read_text())
    mp = r["mesh_penetration"][0]
    assert len(mp["words"]) == 4
    for when in ("before", "after"):
        assert set(mp["total"][when]) == {"head", "torso"}
    print(so)


def test_body_volumes_fitted_to_the_mesh(tmp_path):
    """The generated avatar's head box and torso boxes give the head ellipsoid and the torso."""
    p = _avatar(tmp_path, "vrm0")
    ch = formats.load_character(str(p))
    av = read_avatar(p)
    assert ch.body["volumes_from_mesh"] == ["head", "torso"]
    # the head box (the generator's): its half extents are the radii, in our axes
    rig = build_rig(av)
    sk = import_rig(rig)
    head = [m.vertices for m in av.meshes][0]
    k = av.joints.index(rig.nodes[sk.idx["skullbase"]])
    own = av.meshes[0].joints[:, 0] == k
    ext = np.ptp(head[own] @ sk.axes.C.T, axis=0) / 2
    assert np.allclose(ch.body["head"]["radii"], ext, atol=1e-6)
    assert ch.body["torso"]["width"] == pytest.approx(0.3, abs=1e-6)
    assert 0.18 - 1e-6 <= ch.body["torso"]["depth"] <= 0.22   # 0.18 m boxes, the spine's lean
    ch.validate()


# ---- a real client: Blender's glTF importer -------------------------------------------------
@pytest.mark.slow
@needs_blender
def test_blender_imports_the_glb_with_the_same_hand_positions(tmp_path):
    p = _avatar(tmp_path, "vrm1")
    target, res = _retarget_onto(p)
    out = tmp_path / "word.glb"
    formats.save_motion(out, res.clip, target, rig=str(p))
    av = read_avatar(p)
    rig = build_rig(av)
    sk = import_rig(rig)
    want = engine_file_positions(res, target, sk, rig)
    bones = {"rightIndexDistal": "r_index3", "leftHand": "l_wrist", "rightHand": "r_wrist"}
    js = tmp_path / "blender.json"
    script = Path(__file__).parent / "blender" / "gltf_hand_positions.py"
    got = run_blender(script, [out, js, res.clip.fps, ",".join(bones)], js, timeout=300)
    assert len(got["frames"]) == res.clip.n_frames
    err = 0.0
    for f, row in enumerate(got["frames"]):
        for b, role in bones.items():
            node = rig.nodes[sk.idx[role]]
            err = max(err, float(np.abs(np.array(row[b]) - want[node][f]).max()))
    print(f"Blender: max hand joint difference {err * 1000:.4f} mm")
    assert err < TOL


def test_bvh_on_the_avatars_own_skeleton(capsys, tmp_path):
    from core.formats.bvh.reader import read_bvh
    p = _avatar(tmp_path, "vrm0")
    rc, out, err = run(capsys, "retarget", WORD, "--target", p, "-o", tmp_path / "o.bvh")
    assert rc == 0, err and "written on the skeleton" in out
    b = read_bvh(tmp_path / "o.bvh")
    av = read_avatar(p)
    assert b.names == [av.names[n] for n in av.joints]           # the avatar's own joints
    target = formats.load_character(str(p))
    clip = _word(with_root=False)
    res = retarget(clip, get_character(clip.character), target, RetargetSettings())
    rig = build_rig(av)
    sk = import_rig(rig)
    want = engine_file_positions(res, target, sk, rig)
    w = b.world()
    err = max(float(np.abs(w.positions[:, b.names.index(av.names[n])] - x).max())
              for n, x in want.items())
    assert err < TOL
    rc, out, err = run(capsys, "retarget", WORD, "--target", p, "-o", tmp_path / "p.bvh",
                       "--layout", "project")
    assert rc == 0 and read_bvh(tmp_path / "p.bvh").names[0] == "HumanoidRoot"


def test_damaged_avatars_give_one_line_never_a_crash(tmp_path):
    """Fields of a good avatar's JSON replaced by wrong values, or the file cut anywhere:
    either it still reads or it is one FormatError line naming the file."""
    import random
    from core.formats.gltf.convert import character_from_avatar
    from core.formats.gltf.export import glb_bytes
    good = _avatar(tmp_path, "vrm1").read_bytes()
    n = struct.unpack_from("<I", good, 12)[0]
    doc, blob = json.loads(good[20:20 + n]), good[28 + n:]

    def leaves(o, pre=()):
        if isinstance(o, dict):
            for k, v in o.items():
                yield from leaves(v, pre + (k,))
        elif isinstance(o, list):
            for i, v in enumerate(o):
                yield from leaves(v, pre + (i,))
        else:
            yield pre

    where = [p for p in leaves(doc) if p[0] != "buffers"]
    values = [None, -1, 0, 10 ** 12, "x", [], {}, 1.5, True, [1, 2], 2 ** 31]
    rng = random.Random(23)
    q = tmp_path / "damaged.vrm"
    for _ in range(150):
        d = json.loads(json.dumps(doc))
        for _ in range(rng.randint(1, 3)):
            o, pth = d, rng.choice(where)
            for k in pth[:-1]:
                o = o[k]
            o[pth[-1]] = rng.choice(values)
        q.write_bytes(glb_bytes(d, bytearray(blob)) if rng.random() < 0.8
                      else good[: rng.randint(0, len(good))])
        try:
            character_from_avatar(q)
        except FormatError as e:
            assert "\n" not in str(e) and q.name in str(e)
