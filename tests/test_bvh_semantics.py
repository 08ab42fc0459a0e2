"""BVH read/write semantics as the other tools have them (issue 22, items 2 and 3).

* Position channels on any joint REPLACE its OFFSET (Blender, bvhio, MotionBuilder):
  our forward kinematics is compared with bvhio's on a generated six-channel file with
  stretching bones, on the generator's six-channel layout and on every real file.
* A clip written on a user's rig stands on the ground at the rig's own hips height,
  read back by bvhio: synthetic layouts (absolute channels with the OFFSET repeated, OFFSET
  0 with absolute channels, a displacement from the OFFSET, a ground bone, a frame 0 at
  the origin) and every real rig the mapping accepts.
"""

import dataclasses
from pathlib import Path

import bvhio
import numpy as np
import pytest

from conftest import real_data_dir
from core.formats.bvh import reader as B
from core.formats.bvh.convert import character_from_bvh
from core.errors import FormatError
from core.model.characters import get_character
from core.model.root import carry_root
from core.retarget import retarget
from core.skeletons.model import import_skeleton
from core.skeletons.rig import bvh_on_rig_ex, root_convention
from skeleton_generator import SPECS, build

SPEC = {s.name: s for s in SPECS}
SIX = ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")


def bvhio_positions(path, frames=None):
    """(joint names, world joint positions (F, J, 3)) as bvhio reads the file."""
    h = bvhio.readAsHierarchy(str(path))
    layout = h.layout()
    if frames is None:
        frames = range(B.read_bvh(path).n_frames)
    out = []
    for f in frames:
        h.loadPose(f)
        out.append([tuple(j.PositionWorld) for j, _, _ in layout])
    return [j.Name for j, _, _ in layout], np.array(out)


def _six_channel_file(path):
    """Every joint with six channels, bone lengths changing over the clip (stretchy)."""
    n = 12
    s = np.linspace(0.0, 1.0, n)
    joints = [B.BvhJoint("Hips", -1, np.array([0.0, 90.0, 0.0]), SIX),
              B.BvhJoint("Spine", 0, np.array([0.0, 10.0, 0.0]), SIX),
              B.BvhJoint("Head", 1, np.array([0.0, 40.0, 2.0]), SIX, np.array([0, 15.0, 0])),
              B.BvhJoint("Arm", 1, np.array([15.0, 35.0, 0.0]), SIX),
              B.BvhJoint("Hand", 3, np.array([30.0, 0.0, 0.0]), SIX, np.array([8.0, 0, 0]))]
    cols = []
    for i, j in enumerate(joints):
        pos = np.tile(j.offset, (n, 1)) * (1.0 + 0.3 * s[:, None] * (i % 2))  # Spine, Arm stretch
        if i == 0:
            pos = pos + np.stack([20 * s, 3 * np.sin(6 * s), 10 * s], axis=1)
        rot = np.stack([25 * np.sin(3 * s + i), 40 * s - 10 * i, 15 * np.cos(2 * s)], axis=1)
        cols += [pos, rot]
    bvh = B.Bvh(joints=joints, frames=np.concatenate(cols, axis=1), frame_time=1 / 30)
    B.write_bvh(path, bvh)
    return B.read_bvh(path)


def _compare_with_bvhio(path, frames=None, rel=2e-5):
    ours = B.read_bvh(path)
    names, theirs = bvhio_positions(path, frames)
    w = ours.world().positions
    if frames is not None:
        w = w[list(frames)]
    idx = [ours.names.index(nm) for nm in names]
    scale = max(1.0, float(np.abs(theirs).max()))
    err = float(np.abs(w[:, idx] - theirs).max())
    assert err <= rel * scale + 1e-6, f"{path}: {err:.6g} file units from bvhio"
    return err


def test_position_channels_replace_the_offset_as_bvhio_reads_them(tmp_path):
    bvh = _six_channel_file(tmp_path / "six.bvh")
    _compare_with_bvhio(tmp_path / "six.bvh")
    # the old reading (OFFSET + channels) is far from it: the comparison can fail
    names, theirs = bvhio_positions(tmp_path / "six.bvh")
    added = bvh.world(add=tuple(range(len(bvh.joints)))).positions
    assert np.abs(added[:, [bvh.names.index(n) for n in names]] - theirs).max() > 10.0
    # per-frame bone lengths, and the stretching bones reported
    L = bvh.bone_lengths()
    assert L[0, 1] == pytest.approx(10.0) and L[-1, 1] == pytest.approx(13.0)
    stretch = {name for name, _, _ in bvh.stretching_bones()}
    assert stretch == {"Spine", "Arm"}


def test_the_generators_six_channel_layout_reads_as_bvhio_reads_it(tmp_path, lib):
    spec = next(s for s in SPECS if s.all6)
    c = lib.load("NOSE")
    bvh, _, _ = build(spec, get_character("Joe"), c.dof[:20])
    B.write_bvh(tmp_path / "all6.bvh", bvh, digits=10)
    _compare_with_bvhio(tmp_path / "all6.bvh")
    assert B.read_bvh(tmp_path / "all6.bvh").stretching_bones() == []


def _real_files():
    d = real_data_dir()
    if d is None:
        return []
    return sorted((d / "real_bvh").glob("*/*.bvh"))


REAL = _real_files()
REAL_IDS = [f"{p.parent.name}/{p.name}" for p in REAL]


@pytest.mark.skipif(not REAL, reason="real BVH files absent (set SIGNRETARGET_REAL_DATA)")
@pytest.mark.parametrize("path", REAL, ids=REAL_IDS)
def test_real_files_read_as_bvhio_reads_them(path):
    try:
        bvhio.readAsHierarchy(str(path))
    except Exception as e:      # bvhio refuses a few layouts (a JOINT as root)
        pytest.skip(f"bvhio cannot read it: {e}")
    n = B.read_bvh(path).n_frames
    _compare_with_bvhio(path, sorted({0, n // 3, n // 2, n - 1}))


# ---- the root on the user's rig --------------------------------------------------------
@pytest.fixture(scope="module")
def src(lib):
    c = lib.load("NOSE")
    n = 18
    s = np.linspace(0.0, 1.0, n)
    root = np.zeros((n, 6))
    root[:, 0], root[:, 2], root[:, 4] = 0.2 * s, 0.4 * s, np.radians(60.0) * s
    return c.copy(dof=c.dof[12:12 + n], root=root)


def _strip_positions(bvh, name):
    """The rig with the position channels of joint ``name`` removed (their frame-0 values
    kept in its OFFSET)."""
    i = bvh.index(name)
    cols, keep = bvh.columns(), []
    joints = []
    for k, j in enumerate(bvh.joints):
        ch = j.channels
        off = j.offset.copy()
        if k == i:
            for c, ax in B.POSITION_CHANNELS.items():
                if c in ch:
                    off[ax] = bvh.channel(k, c)[0]
            ch = tuple(c for c in ch if c not in B.POSITION_CHANNELS)
        keep += [cols[k] + m for m, c in enumerate(j.channels) if c in ch]
        joints.append(B.BvhJoint(j.name, j.parent, off, ch, j.end_site))
    return B.Bvh(joints=joints, frames=bvh.frames[:, keep], frame_time=bvh.frame_time)


def _synthetic_rigs(tmp_path):
    """name -> (rig path, expected convention)."""
    out = {}
    zero = np.zeros((1, 70))
    for name, who in (("neuron", "Jali"), ("mixamo", "Lisa"), ("unreal", "Susan"),
                      ("xsens", "Lili"), ("vrm", "Joe")):
        spec = SPEC[name]
        bvh, _, _ = build(spec, get_character(who), zero)
        p = tmp_path / f"{name}.bvh"            # OFFSET and channels both hold the hips
        B.write_bvh(p, bvh, digits=10)
        out[name] = (p, "absolute")
        if name == "neuron":                     # Unity: OFFSET 0, the height in the channel
            b0 = B.read_bvh(p)
            b0.joints[0].offset = np.zeros(3)
            B.write_bvh(tmp_path / "unity.bvh", b0, digits=10)
            out["unity-style"] = (tmp_path / "unity.bvh", "absolute")
            b1 = B.read_bvh(p)                   # a frame 0 at the origin, OFFSET 0
            b1.joints[0].offset = np.zeros(3)
            b1.frames[:, :3] = 0.0
            B.write_bvh(tmp_path / "origin.bvh", b1, digits=10)
            out["origin"] = (tmp_path / "origin.bvh", "absolute")
        if name == "mixamo":                     # OFFSET holds the height, channels move
            bd, _, _ = build(dataclasses.replace(spec, root_displacement=True),
                             get_character(who), zero)
            B.write_bvh(tmp_path / "disp.bvh", bd, digits=10)
            out["displacement"] = (tmp_path / "disp.bvh", "displacement")
        if name == "unreal":                     # the pelvis rides on the ground bone
            g = _strip_positions(B.read_bvh(p), "pelvis")
            B.write_bvh(tmp_path / "ground.bvh", g, digits=10)
            out["ground-bone"] = (tmp_path / "ground.bvh", "ground bone")
    return out


def stand_report(out_path, rig_path, conv):
    """(hips height at frame 0 as bvhio reads the output, lowest point per frame), metres.

    Heights on the rig's up axis; the lowest point is over the hips and the joints below
    them (a ground bone is no foot) and counts End Sites (our FK, which agrees with bvhio
    on the joints, see above).  A displacement rig is read as its convention
    says (OFFSET + channels)."""
    rig = B.read_bvh(rig_path)
    sk = import_skeleton(rig)
    up = sk.axes.C[1] * sk.scale
    out = B.read_bvh(out_path)
    hips = sk.idx["HumanoidRoot"]
    add = (conv["mover"],) if conv["convention"] == "displacement" else ()
    w = out.world(add=add)
    if not add:
        names, theirs = bvhio_positions(out_path, [0])
        hips_y = float(theirs[0, names.index(rig.names[hips])] @ up)
    else:
        hips_y = float(w.positions[0, hips] @ up)
    body = [hips] + [i for i in range(len(rig.joints)) if _below(rig, i, hips)]
    ends = [e for e, j in enumerate(w.end_joint) if j in body]
    pts = np.concatenate([w.positions[:, body], w.end_positions[:, ends]], axis=1)
    return hips_y, (pts @ up).min(axis=1)


def _below(bvh, i, top):
    while i >= 0:
        i = bvh.joints[i].parent
        if i == top:
            return True
    return False


def _write_on(rig_path, src, tmp_path, root_convention="auto"):
    target = character_from_bvh(rig_path)
    res = retarget(src, get_character("Joe"), target)
    carry_root(res.clip, src, get_character("Joe"), target)
    out_bvh, notes, conv = bvh_on_rig_ex(res.clip, target, rig_path,
                                         root_convention=root_convention)
    suffix = "" if root_convention == "auto" else f"_{root_convention}"
    out = tmp_path / f"{Path(rig_path).stem}_out{suffix}.bvh"
    B.write_bvh(out, out_bvh)
    return out, conv


def test_the_root_on_synthetic_rigs_stands_at_the_rigs_height(src, tmp_path):
    for name, (rig, want) in _synthetic_rigs(tmp_path).items():
        b = B.read_bvh(rig)
        conv = root_convention(b, import_skeleton(b))
        assert conv["convention"] == want, (name, conv)
        out, conv = _write_on(rig, src, tmp_path)
        hips_y, low = stand_report(out, rig, conv)
        assert abs(hips_y - conv["rest_hips_m"]) < 0.02, (name, hips_y, conv)
        assert np.abs(low).max() < 0.03, (name, low.min(), low.max())


@pytest.mark.skipif(not REAL, reason="real BVH files absent (set SIGNRETARGET_REAL_DATA)")
@pytest.mark.parametrize("path", REAL, ids=REAL_IDS)
def test_the_root_on_real_rigs_stands_at_the_rigs_height(path, src, tmp_path):
    try:
        b = B.read_bvh(path)
        sk = import_skeleton(b)
    except FormatError as e:
        pytest.skip(f"not a rig we read yet: {e.message}")
    conv = root_convention(b, sk)
    out, conv = _write_on(path, src, tmp_path)
    hips_y, low = stand_report(out, path, conv)
    assert abs(hips_y - conv["hips_height_m"]) < 0.02
    assert np.abs(low).max() < 0.03, (low.min(), low.max())
    # and near the take's own frame 0, where frame 0 stands on straight legs as the rest
    # does (the result's legs are the rest's: bvhio/example's frame 0 crouches, knees
    # bent 52 deg, hips 11 cm below its rest's)
    if conv["frame0_hips_m"] is not None and _frame0_legs_straight(b, sk):
        assert abs(hips_y - conv["frame0_hips_m"]) < 0.1


def _frame0_leg_spans(bvh, sk) -> list:
    """Per leg (hips child -> its lowest child -> that one's lowest child: hip to ankle),
    its span at frame 0 over its span at rest (1: straight as at rest; 0.9: a knee bent
    about 50 deg, a crouch)."""
    hips = sk.idx["HumanoidRoot"]
    rest = bvh.rest_positions()
    X = bvh.world().positions[0]
    up = sk.axes.C[1]
    out = []
    for c in bvh.children(hips):
        chain = [c]
        while len(chain) < 3 and bvh.children(chain[-1]):
            chain.append(min(bvh.children(chain[-1]), key=lambda k: rest[k] @ up))
        if len(chain) < 3 or (rest[chain[-1]] - rest[hips]) @ up >= 0:
            continue                                   # not a leg: spine, tail
        out.append(np.linalg.norm(X[chain[2]] - X[chain[0]])
                   / np.linalg.norm(rest[chain[2]] - rest[chain[0]]))
    return out


def _frame0_legs_straight(bvh, sk, ratio=0.93):
    """Whether frame 0 stands on a leg about as straight as the rest's (a knee bent less
    than about 43 deg): its hips height is then the rest's, give or take."""
    spans = _frame0_leg_spans(bvh, sk)
    return not spans or max(spans) >= ratio


def test_info_says_how_a_rig_keeps_its_root(tmp_path, capsys):
    import json
    from core.cli import main
    rigs = _synthetic_rigs(tmp_path)
    for name, want in (("unity-style", "absolute"), ("displacement", "displacement"),
                       ("ground-bone", "ground bone")):
        capsys.readouterr()
        assert main(["info", str(rigs[name][0])]) == 0
        info = json.loads(capsys.readouterr().out)
        assert info["root_convention"]["convention"] == want, name
        assert info["root_convention"]["hips_height_m"] > 0.5


# ---- --root-convention: a displacement rig written so that Blender and bvhio see it stand ----
def _assert_absolute_stands(rig, src, tmp_path):
    """``rig`` (a displacement rig) written with ``absolute``: the hips where bvhio reads
    them are at the rig's own height within 2 cm and the lowest point on the floor (3 cm);
    written ``auto`` (the rig's way) bvhio shows the hips the OFFSET's height lower."""
    b = B.read_bvh(rig)
    sk = import_skeleton(b)
    assert root_convention(b, sk)["convention"] == "displacement"
    out, conv = _write_on(rig, src, tmp_path, "absolute")
    assert conv["convention"] == "absolute" and conv["mover"] == sk.idx["HumanoidRoot"]
    hips_y, low = stand_report(out, rig, conv)       # no OFFSET added: bvhio's reading
    assert abs(hips_y - conv["hips_height_m"]) < 0.02, (hips_y, conv)
    assert np.abs(low).max() < 0.03, (low.min(), low.max())
    names, theirs = bvhio_positions(out, [0])
    up = sk.axes.C[1] * sk.scale
    assert abs(float(theirs[0, names.index(b.names[conv["mover"]])] @ up) - hips_y) < 1e-3
    # the rig's own way, read as bvhio reads it: the offset's height too low
    plain, _ = _write_on(rig, src, tmp_path)
    names, theirs = bvhio_positions(plain, [0])
    sunk = float(theirs[0, names.index(b.names[conv["mover"]])] @ up)
    off = float(up @ b.joints[conv["mover"]].offset)
    assert off > 0.3 and abs((hips_y - sunk) - off) < 0.02, (hips_y, sunk, off)
    # the motion is the same: only the root's position columns differ, by the OFFSET
    A, Bf = B.read_bvh(plain), B.read_bvh(out)
    col = A.columns()[conv["mover"]]
    pos = [col + m for m, c in enumerate(A.joints[conv["mover"]].channels)
           if c in B.POSITION_CHANNELS]
    rest = [k for k in range(A.frames.shape[1]) if k not in pos]
    assert np.allclose(A.frames[:, rest], Bf.frames[:, rest], atol=1e-6)
    axes = [B.POSITION_CHANNELS[c] for c in A.joints[conv["mover"]].channels
            if c in B.POSITION_CHANNELS]
    assert np.allclose(Bf.frames[:, pos] - A.frames[:, pos],
                       b.joints[conv["mover"]].offset[axes], atol=1e-5)


def test_root_convention_absolute_makes_a_displacement_rig_stand_in_bvhio(src, tmp_path):
    rig, want = _synthetic_rigs(tmp_path)["displacement"]
    _assert_absolute_stands(rig, src, tmp_path)


TEST3 = next((p for p in REAL if p.parent.name == "bvhtools" and p.name == "test3.bvh"), None)


@pytest.mark.skipif(TEST3 is None, reason="real bvhtools/test3.bvh absent (set SIGNRETARGET_REAL_DATA)")
def test_root_convention_absolute_makes_the_real_test3_stand_in_bvhio(src, tmp_path):
    _assert_absolute_stands(TEST3, src, tmp_path)


def test_root_convention_choices_the_rig_cannot_hold_are_refused(src, tmp_path):
    from core.skeletons.rig import bvh_on_rig
    rigs = _synthetic_rigs(tmp_path)
    rig = rigs["unity-style"][0]
    target = character_from_bvh(rig)
    clip = src
    with pytest.raises(FormatError, match="no ground bone") as e:
        bvh_on_rig(clip, target, rig, root_convention="ground")
    assert str(rig) in str(e.value)
    with pytest.raises(FormatError, match="root convention must be one of"):
        bvh_on_rig(clip, target, rig, root_convention="floating")
    # the ground bone rig: 'ground' and 'absolute' are its own way; 'displacement' adds
    # the ground bone's OFFSET back
    g = rigs["ground-bone"][0]
    tg = character_from_bvh(g)
    a, _, ca = bvh_on_rig_ex(clip, tg, g, root_convention="ground")
    b, _, cb = bvh_on_rig_ex(clip, tg, g)
    assert ca["convention"] == cb["convention"] == "ground bone"
    assert np.allclose(a.frames, b.frames)


def test_info_and_retarget_warn_about_a_displacement_rig(src, tmp_path, capsys):
    import json
    from core.cli import main
    from core.io.resources import library_dir
    rigs = _synthetic_rigs(tmp_path)
    rig = rigs["displacement"][0]
    b = B.read_bvh(rig)
    sk = import_skeleton(b)
    off = float(sk.axes.C[1] @ b.joints[sk.idx["HumanoidRoot"]].offset * sk.scale)
    want = (f"warning: {rig}: this rig keeps its height in OFFSET, Blender and bvhio show its "
            f"own take {off:.2f} m low; --root-convention absolute writes it so it stands there")
    capsys.readouterr()
    assert main(["info", str(rig)]) == 0
    got = capsys.readouterr()
    assert [ln for ln in got.err.splitlines() if "OFFSET" in ln] == [want]
    assert json.loads(got.out)["root_convention"]["warning"] in want
    word = str(library_dir() / "chin.sgclip")
    assert main(["retarget", word, "--target", str(rig), "-o", str(tmp_path / "w.bvh")]) == 0
    got = capsys.readouterr()
    assert [ln for ln in got.err.splitlines() if "OFFSET" in ln] == [want]
    assert "root: displacement in the position channels" in got.out
    assert main(["retarget", word, "--target", str(rig), "-o", str(tmp_path / "a.bvh"),
                 "--root-convention", "absolute"]) == 0
    got = capsys.readouterr()
    assert "OFFSET" not in got.err and "root: absolute in the position channels" in got.out
    # a rig that is not displacement: no warning
    assert main(["info", str(rigs["unity-style"][0])]) == 0
    assert "OFFSET" not in capsys.readouterr().err
    # nothing to write the choice on: exit 2 before the solve, naming the output
    assert main(["retarget", word, "--target", "Lisa", "-o", str(tmp_path / "l.bvh"),
                 "--root-convention", "absolute"]) == 2
    assert "needs a BVH rig" in capsys.readouterr().err
    assert not (tmp_path / "l.bvh").exists()
    # convert: on the rig the choice is taken, elsewhere refused
    assert main(["convert", str(rig), str(tmp_path / "c.bvh"), "--layout", "rig",
                 "--root-convention", "absolute"]) == 0
    assert "OFFSET" not in capsys.readouterr().err
    c = B.read_bvh(tmp_path / "c.bvh")
    assert abs(float(up_of(sk) @ c.frames[0, :3]) - off) < 0.02
    assert main(["convert", str(rig), str(tmp_path / "p.bvh"), "--layout", "project",
                 "--root-convention", "absolute"]) == 2
    assert "needs a BVH output on a rig" in capsys.readouterr().err
    assert not (tmp_path / "p.bvh").exists()


def up_of(sk):
    """The rig's up axis in file units scaled to metres."""
    return sk.axes.C[1] * sk.scale
