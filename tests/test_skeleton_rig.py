"""Output on the user's rig, and root motion through import, retarget and export."""

import bvhio
import numpy as np
import pytest

from core.formats.bvh import reader as B
from core.formats.bvh.convert import character_from_bvh, clip_from_bvh, write_clip_bvh
from core.model.characters import get_character
from core.cli import main
from core.model.clip import load_clip
from core.model.kinematics import forward
from core.retarget import retarget
from core.model.skeleton import DOFS, JOINT_INDEX
from core.skeletons.model import import_skeleton
from core.skeletons.rig import bvh_on_rig, write_on_rig
from core.model.root import apply_root, carry_root, hip_height
from skeleton_generator import SPECS, build

SPEC = {s.name: s for s in SPECS}


def _walk(n):
    s = np.linspace(0.0, 1.0, n)
    root = np.zeros((n, 6))
    root[:, 0] = 0.2 * s
    root[:, 2] = 0.4 * s
    root[:, 4] = np.radians(60.0) * s
    return root


@pytest.fixture(scope="module")
def src(lib):
    c = lib.load("NOSE")
    return c.copy(dof=c.dof[12:30], root=_walk(18))


@pytest.fixture(scope="module")
def rigs(src, tmp_path_factory):
    folder = tmp_path_factory.mktemp("rigs")
    out = {}
    for name, who in (("unreal", "Lisa"), ("neuron", "Jali"), ("rigify", "Susan"), ("cmu", "Lili")):
        bvh, _, _ = build(SPEC[name], get_character(who), src.dof[:1] * 0)
        out[name] = folder / f"{name}_rig.bvh"
        B.write_bvh(out[name], bvh, digits=10)
    return out


def _bvhio_positions(path):
    h = bvhio.readAsHierarchy(str(path))
    layout = h.layout()
    names = [jt.Name for jt, _, _ in layout]
    frames = []
    for f in range(B.read_bvh(path).n_frames):
        h.loadPose(f)
        frames.append([tuple(jt.PositionWorld) for jt, _, _ in layout])
    return names, np.array(frames)


@pytest.mark.parametrize("name", ["unreal", "neuron", "rigify", "cmu"])
def test_round_trip_on_the_users_rig(src, rigs, name, tmp_path):
    """Import a rig, retarget onto it, write on it, read back with bvhio: joints where ours are."""
    rig = rigs[name]
    target = character_from_bvh(rig)
    res = retarget(src, get_character("Joe"), target)
    carry_root(res.clip, src, get_character("Joe"), target)
    out = tmp_path / "on_rig.bvh"
    notes = write_on_rig(out, res.clip, target, rig)
    assert notes == []
    back, orig = B.read_bvh(out), B.read_bvh(rig)
    assert back.names == orig.names and [j.channels for j in back.joints] == [j.channels for j in orig.joints]
    assert all(np.allclose(a.offset, b.offset, atol=1e-7) for a, b in zip(back.joints, orig.joints))
    sk = import_skeleton(orig)
    pose = forward(target, res.clip.dof, joints_only=True)
    ours = apply_root(res.clip.root, pose.positions, target.offsets[0])
    if SPEC[name].all6:   # position channels on every joint: bvhio replaces the offset by
        w = back.world()  # them, we add them (docs/bvh.md); the writer follows the rig (zeros)
        names, theirs = back.names, w.positions
    else:
        names, theirs = _bvhio_positions(out)
    theirs = theirs @ sk.axes.C.T * sk.scale   # file -> our axes, metres
    hips = names.index(orig.names[sk.idx["HumanoidRoot"]])
    shift = theirs[0, hips] - ours[0, 0]
    worst = 0.0
    for role, b in sk.idx.items():
        if role not in JOINT_INDEX:
            continue
        d = np.linalg.norm(theirs[:, names.index(orig.names[b])] - shift - ours[:, JOINT_INDEX[role]], axis=1)
        worst = max(worst, float(d.max()))
    assert worst < 2e-4, f"{worst * 1000:.3f} mm"          # bvhio computes in float32
    # and our own reader takes it back to the same motion
    again, _, rep = clip_from_bvh(out, character=target)
    assert rep["skeleton"] == name
    held = [i for i, d in enumerate(DOFS) if d.joint in sk.idx]   # a fingerless rig drops fingers
    assert np.degrees(np.abs(again.dof - res.clip.dof)[:, held]).max() < 1e-4
    assert np.abs(again.root - (res.clip.root - [*res.clip.root[0, :3], 0, 0, 0])).max() < 1e-6


def test_unmapped_rig_joints_keep_their_rest(src, rigs):
    rig = rigs["unreal"]
    target = character_from_bvh(rig)
    out, _ = bvh_on_rig(src.copy(root=None), target, rig)
    for n in ("clavicle_l", "upperarm_twist_01_l", "thigh_l", "index_metacarpal_r", "root"):
        i = out.names.index(n)
        rot = [c for c in out.joints[i].channels if c.endswith("rotation")]
        assert all(np.abs(out.channel(i, c)).max() < 1e-9 for c in rot), n


def test_a_rig_without_hip_position_channels_says_the_translation_is_dropped(src, rigs, tmp_path):
    b = B.read_bvh(rigs["cmu"])
    hips = b.joints[0]
    k = len(hips.channels)
    hips.channels = tuple(c for c in hips.channels if c.endswith("rotation"))
    b.frames = b.frames[:, 3:]
    assert k == 6
    target = character_from_bvh(b)
    _, notes = bvh_on_rig(src, target, b)
    assert any("position channels: the root translation" in n for n in notes)


def test_a_ground_bone_carries_the_translation_when_the_hips_cannot(src, rigs, tmp_path):
    """Unreal-style: 'root' (ground) has position channels, 'pelvis' only rotations."""
    b = B.read_bvh(rigs["unreal"])
    i = b.names.index("pelvis")
    cols = b.columns()
    b.frames = np.delete(b.frames, range(cols[i], cols[i] + 3), axis=1)
    b.joints[i].channels = b.joints[i].channels[3:]
    assert b.joints[0].channels[:3] == ("Xposition", "Yposition", "Zposition")
    target = character_from_bvh(b)
    out, notes = bvh_on_rig(src, target, b)
    assert notes == []
    p = tmp_path / "g.bvh"
    B.write_bvh(p, out)
    again, _, _ = clip_from_bvh(p, character=target)
    assert np.abs(again.root[:, :3] - (src.root[:, :3] - src.root[0, :3])).max() < 1e-6


def test_root_motion_through_import_retarget_and_export(src, tmp_path, capsys):
    """A clip whose pelvis walks and turns keeps it: BVH import, retarget (scaled), export."""
    joe = get_character("Joe")
    bvh, _, _ = build(SPEC["mixamo"], joe, src.dof, src.root)
    p = tmp_path / "walk.bvh"
    B.write_bvh(p, bvh, digits=10)
    clip, ch, rep = clip_from_bvh(p)
    assert rep["root_motion"]["max_rotation_deg"] == pytest.approx(60.0, abs=1e-6)
    assert np.abs(clip.root - src.root).max() < 1e-7      # src starts at its rest place
    out = tmp_path / "lisa.sgclip"
    assert main(["retarget", str(p), "--target", "Lisa", "-o", str(out)]) == 0
    assert "root motion kept" in capsys.readouterr().out
    lisa = load_clip(out)
    k = hip_height(get_character("Lisa")) / hip_height(ch)
    assert np.abs(lisa.root[:, :3] - clip.root[:, :3] * k).max() < 1e-7
    assert np.abs(lisa.root[:, 3:] - clip.root[:, 3:]).max() < 1e-9
    # our own BVH layout holds it, and reads it back
    q = tmp_path / "lisa.bvh"
    write_clip_bvh(q, lisa, get_character("Lisa"))
    back, _, rep = clip_from_bvh(q)
    assert np.abs(back.root - lisa.root).max() < 1e-7


def test_cli_retarget_onto_a_rig_writes_that_rig(src, rigs, tmp_path, capsys):
    a = tmp_path / "a.sgclip"
    src.save(a)
    out = tmp_path / "out.bvh"
    assert main(["retarget", str(a), "--target", str(rigs["rigify"]), "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "written on the skeleton of" in text
    assert B.read_bvh(out).names == B.read_bvh(rigs["rigify"]).names
    out2 = tmp_path / "proj.bvh"
    assert main(["retarget", str(a), "--target", str(rigs["rigify"]), "-o", str(out2),
                 "--layout", "project"]) == 0
    assert "HumanoidRoot" in B.read_bvh(out2).names


def test_cli_convert_writes_a_clip_on_its_rig(src, rigs, tmp_path, capsys):
    a = tmp_path / "a.sgclip"
    src.save(a)
    onrig = tmp_path / "r.sgclip"
    assert main(["retarget", str(a), "--target", str(rigs["unreal"]), "-o", str(onrig)]) == 0
    clip = load_clip(onrig)
    assert clip.character.endswith("unreal_rig.bvh") and clip.root is not None
    out = tmp_path / "r.bvh"
    assert main(["convert", str(onrig), str(out)]) == 0          # the clip's character is a rig
    assert "on the skeleton of" in capsys.readouterr().out
    assert B.read_bvh(out).names == B.read_bvh(rigs["unreal"]).names
    back, _, rep = clip_from_bvh(out, character=character_from_bvh(rigs["unreal"]))
    assert np.degrees(np.abs(back.dof - clip.dof)).max() < 1e-4
    proj = tmp_path / "p.bvh"
    assert main(["convert", str(onrig), str(proj), "--layout", "project"]) == 0
    assert "HumanoidRoot" in B.read_bvh(proj).names
    assert main(["convert", str(a), str(tmp_path / "x.bvh"), "--layout", "rig"]) == 2


def test_batch_retarget_keeps_root_motion_like_single(src):
    from core.retarget import retarget_batch
    joe, lisa = get_character("Joe"), get_character("Lisa")
    one = retarget(src, joe, lisa).clip.root
    many = retarget_batch([src, src.copy(root=None)], joe, lisa)
    assert np.abs(many[0].clip.root - one).max() < 1e-12 and many[1].clip.root is None
    k = hip_height(lisa) / hip_height(joe)
    assert np.abs(one[:, :3] - src.root[:, :3] * k).max() < 1e-12
