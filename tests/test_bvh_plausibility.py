"""Plausibility checks after a BVH import (issue 22, items 6 and 8): each check fires on a
planted case and on none of the generated layouts, the bundled third-party files and the
real files that are good; ``info``, ``retarget`` and ``batch`` warn, ``--strict`` makes it
exit 2; ``clean --despike`` repairs jumps; units by plausibility (CMU found, factors)."""

import json

import numpy as np
import pytest

from conftest import THIRD_PARTY_BVH, real_data_dir
from core.cli import main
from core.formats.bvh import reader as B
from core.formats.bvh.convert import clip_from_bvh
from core.formats.bvh.plausibility import check_file
from core.model.characters import get_character
from core.model.clip import load_clip
from core.model.library import write_library
from core.model.plausibility import MAX_SPEED, check_jumps, jump_frames
from core.model.root import root_transform
from skeleton_generator import SPECS, build

SPEC = {s.name: s for s in SPECS}


@pytest.fixture(scope="module")
def motion(lib):
    c = lib.load("NOSE")
    n = 24
    s = np.linspace(0, 1, n)
    root = np.zeros((n, 6))
    root[:, 0], root[:, 2], root[:, 4] = 0.2 * s, 0.3 * s, np.radians(40) * s
    return c.dof[:n], root


def _rig(motion, name="vrm", who="Joe"):
    dof, root = motion
    bvh, _, _ = build(SPEC[name], get_character(who), dof, root)
    return bvh


def _checks(bvh, tmp_path, name="f.bvh", units=None):
    p = tmp_path / name
    B.write_bvh(p, bvh, digits=10)
    return p, {f.check for f in check_file(p, units)}


def test_no_check_fires_on_the_generated_layouts(motion, tmp_path):
    for spec in SPECS:
        p, found = _checks(_rig(motion, spec.name), tmp_path, f"{spec.name}.bvh")
        assert found == set(), (spec.name, [f.message for f in check_file(p)])


@pytest.mark.skipif(not THIRD_PARTY_BVH.is_dir(), reason="shared third-party BVH files absent")
def test_no_check_fires_on_the_bundled_third_party_files():
    for p in sorted(THIRD_PARTY_BVH.glob("*.bvh")):
        assert check_file(p) == [], p.name


def test_jumps_fire_and_clean_despike_repairs_them(motion, tmp_path):
    """A Unity-humanoid file whose frames 3-7 jump by +-1,460 m (issue 22)."""
    bvh = _rig(motion, "vrm")
    hips = bvh.index("hips") if "hips" in bvh.names else 0
    col = bvh.columns()[hips] + bvh.joints[hips].channels.index("Xposition")
    k = 1.0 / B.UNITS[SPEC["vrm"].unit]
    bvh.frames[3:8, col] += np.array([1, -1, 1, -1, 1]) * 1460.0 * k
    p, found = _checks(bvh, tmp_path, "jumps.bvh")
    assert "jumps" in found
    f = next(f for f in check_file(p) if f.check == "jumps")
    assert f.frames == (3, 4, 5, 6, 7) and "1,46" in f.message
    # retarget warns, --strict refuses (exit 2)
    out = tmp_path / "out.sgclip"
    assert main(["retarget", str(p), "--target", "Lisa", "-o", str(out)]) == 0
    assert main(["retarget", str(p), "--target", "Lisa", "-o", str(out), "--strict"]) == 2
    # clean --despike repairs the clip's root
    clip, _, rep = clip_from_bvh(p)
    assert [w["check"] for w in rep["warnings"]] == ["jumps"]
    assert check_jumps(root_transform(clip.root, clip.n_frames)[1], clip.fps) != []
    src = tmp_path / "jumpy.sgclip"
    clip.save(src)
    fixed = tmp_path / "fixed.sgclip"
    assert main(["clean", str(src), "-o", str(fixed), "--despike"]) == 0
    t = root_transform(load_clip(fixed).root, clip.n_frames)[1]
    assert check_jumps(t, clip.fps) == []
    good = root_transform(clip.root, clip.n_frames)[1]
    ramp = good[2] + (good[8] - good[2]) * (np.arange(3, 8) - 2)[:, None] / 6
    assert np.abs(t[3:8] - ramp).max() < 0.05


def test_convert_warns_and_strict_refuses_writing_nothing(motion, tmp_path, capsys):
    """convert prints the plausibility warnings info, retarget and batch print, of a BVH
    input and of a BVH character (a rig); --strict makes them an error: exit 2, nothing
    written."""
    bvh = _rig(motion, "vrm")
    col = bvh.columns()[0] + bvh.joints[0].channels.index("Xposition")
    bvh.frames[3:8, col] += np.array([1, -1, 1, -1, 1]) * 1460.0 / B.UNITS[SPEC["vrm"].unit]
    p, found = _checks(bvh, tmp_path, "jumps.bvh")
    assert found == {"jumps"}
    out = tmp_path / "out.sgclip"
    capsys.readouterr()
    assert main(["convert", str(p), str(out)]) == 0
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.startswith("warning: ")]
    assert len(lines) == 1 and lines[0].startswith(f"warning: {p}: ") and "jump" in lines[0], err
    assert out.exists()
    for dst in (tmp_path / "strict.sgclip", tmp_path / "strict.bvh"):
        assert main(["convert", str(p), str(dst), "--strict"]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("signretarget: error: ") and str(p) in err and "[--strict]" in err
        assert "\n" not in err and not dst.exists()
    # clip -> BVH on that file as the rig: the rig's warnings, and --strict refuses
    rig_out = tmp_path / "on_rig.bvh"
    assert main(["convert", str(out), str(rig_out), "--character", str(p)]) == 0
    assert f"warning: {p}: " in capsys.readouterr().err and rig_out.exists()
    rig_out2 = tmp_path / "on_rig2.bvh"
    assert main(["convert", str(out), str(rig_out2), "--character", str(p), "--strict"]) == 2
    assert not rig_out2.exists()
    # a plausible file: no warning, --strict passes
    good, found = _checks(_rig(motion, "vrm"), tmp_path, "good.bvh")
    assert found == set()
    capsys.readouterr()
    assert main(["convert", str(good), str(tmp_path / "good.sgclip"), "--strict"]) == 0
    assert "warning:" not in capsys.readouterr().err


def test_jump_frames_follow_a_fast_but_possible_body():
    fps = 60.0
    x = np.zeros((120, 3))
    x[:, 0] = np.linspace(0, 0.9 * MAX_SPEED * 2, 120)       # 2 s at 90 % of the limit
    assert jump_frames(x, fps).size == 0
    x[50, 1] += 3.0
    assert jump_frames(x, fps).tolist() == [50]


def test_stature_and_units_fire(motion, tmp_path):
    bvh = _rig(motion, "mixamo")                       # centimetres
    _, found = _checks(bvh, tmp_path, "mm.bvh", units="mm")
    assert "stature" in found
    small = _rig(motion, "mixamo")                     # a 0.6 m "adult" in inches
    f = 24.0 / (small.stature()[0])
    for j in small.joints:
        j.offset = j.offset * f
        if j.end_site is not None:
            j.end_site = j.end_site * f
    for i, j in enumerate(small.joints):
        for c in j.channels:
            if c in B.POSITION_CHANNELS:
                small.frames[:, small.columns()[i] + j.channels.index(c)] *= f
    p, found = _checks(small, tmp_path, "small.bvh")
    assert found == {"units"}
    info = json.loads(_stdout(["info", str(p)]))
    assert info["units"] == "inch" and "implausible for an adult" in info["units_reason"]
    assert any("implausible for an adult" in w for w in info["warnings"])
    assert main(["info", str(p), "--strict"]) == 2
    # a factor: metres per unit
    assert main(["info", str(p), "--units", str(1.7 / 24.0)]) == 0
    info = json.loads(_stdout(["info", str(p), "--units", str(1.7 / 24.0)]))
    assert info["warnings"] == [] and abs(info["height_m"] - 1.7) < 0.01
    for bad in ("-3", "furlong", "nan"):
        with pytest.raises(SystemExit) as e:      # argparse: usage and exit 2
            main(["info", str(p), "--units", bad])
        assert e.value.code == 2


def _stdout(argv):
    import contextlib
    import io
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(argv) == 0
    return buf.getvalue()


def test_the_cmu_unit_is_known_and_found_for_cmu_layouts(motion, tmp_path):
    assert B.UNITS["cmu"] == pytest.approx(0.05644, abs=1e-5)
    bvh = _rig(motion, "cmu")                          # CMU names, written in inches
    names = [j.name for j in bvh.joints]
    assert not B.is_cmu_layout(names)                  # LowerBack alone is not enough
    # a CMU-named figure of CMU size: 1.7 m / 5.644 cm = 30 units
    f = 30.1 / bvh.stature()[0]
    for j in bvh.joints:
        j.offset = j.offset * f
        if j.end_site is not None:
            j.end_site = j.end_site * f
    extra = [B.BvhJoint("LHipJoint", 0, np.zeros(3), ()), B.BvhJoint("RHipJoint", 0, np.zeros(3), ())]
    bvh.joints += [j for j in extra if j.name not in names]
    for j in extra:
        j.end_site = np.array([0.0, -1.0, 0.0])
    assert B.is_cmu_layout([j.name for j in bvh.joints])
    for i, j in enumerate(bvh.joints):
        for c in j.channels:
            if c in B.POSITION_CHANNELS:
                bvh.frames[:, bvh.columns()[i] + j.channels.index(c)] *= f
    p = tmp_path / "cmu.bvh"
    B.write_bvh(p, bvh, digits=10)
    info = json.loads(_stdout(["info", str(p)]))
    assert info["units"] == "cmu", info["units_reason"]
    assert 1.6 < info["height_m"] < 1.8 and info["warnings"] == []
    info = json.loads(_stdout(["info", str(p), "--units", "cmu"]))
    assert info["units_source"] == "given" and 1.6 < info["height_m"] < 1.8


def test_upright_fires_on_a_figure_lying_on_its_side(motion, tmp_path):
    """A take that lies on the floor in every frame and turns there (a full turn about the
    vertical while lying, 88 deg from up): no frame of it and no one up axis stands it up,
    so the rest taken from the motion cannot either (a take lying the same way in every
    frame is read as a file whose zero pose is not its rest: it stands then, see
    :mod:`core.skeletons.rest_motion`)."""
    from scipy.spatial.transform import Rotation
    from core.skeletons.model import import_skeleton
    dof, root = motion
    n = root.shape[0]
    lying = root.copy()
    yaw = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    lying[:, 3:] = (Rotation.from_euler("y", yaw[:, None])
                    * Rotation.from_euler("x", np.radians(88.0))).as_rotvec()
    bvh, _, _ = build(SPEC["neuron"], get_character("Jali"), dof, lying)
    p, found = _checks(bvh, tmp_path, "lying.bvh")
    assert found == {"upright"}
    sk = import_skeleton(B.read_bvh(p))              # the figure really lies: as read,
    W = sk.world()                                   # hips->head is far from up throughout
    v = W.positions[:, sk.idx["skullbase"]] - W.positions[:, sk.idx["HumanoidRoot"]]
    tilt = np.degrees(np.arccos(v[:, 1] / np.linalg.norm(v, axis=1)))
    assert tilt.min() > 60.0, tilt.min()


def test_shoulders_fire_when_the_arms_are_off_the_shoulders(motion, tmp_path):
    bvh = _rig(motion, "mixamo")
    for s, sign in (("Left", 1), ("Right", -1)):
        j = bvh.joints[bvh.index(f"mixamorig:{s}Arm")]
        j.offset = j.offset + np.array([sign * 60.0, -70.0, 0.0])   # arms hung at the hips
    _, found = _checks(bvh, tmp_path, "arms.bvh")
    assert "shoulders" in found


def test_stretching_bones_are_reported(motion, tmp_path):
    spec = next(s for s in SPECS if s.all6)
    bvh, _, _ = build(spec, get_character("Joe"), motion[0])
    i = next(k for k, j in enumerate(bvh.joints) if "ForeArm" in j.name)
    cols = bvh.columns()[i]
    bvh.frames[:, cols:cols + 3] *= np.linspace(1.0, 1.4, bvh.n_frames)[:, None]
    p, found = _checks(bvh, tmp_path, "stretch.bvh")
    assert found == {"stretching"}
    assert bvh.names[i] in next(f.message for f in check_file(p) if f.check == "stretching")


def test_batch_warns_and_strict_refuses(motion, tmp_path):
    bvh = _rig(motion, "vrm")
    bvh.frames[3:8, 0] += 146000.0
    p = tmp_path / "jumps.bvh"
    B.write_bvh(p, bvh, digits=10)
    clip, _, _ = clip_from_bvh(p)
    clip = clip.copy(dof=clip.dof[:10], root=clip.root[:10])
    lib = tmp_path / "lib"
    write_library(lib, [clip], name="j", character=clip.character)
    assert main(["batch", str(lib), "--targets", "Lisa", "-o", str(tmp_path / "o"),
                 "--workers", "1", "--quiet", "--strict"]) == 2
    assert main(["batch", str(lib), "--targets", "Lisa", "-o", str(tmp_path / "o"),
                 "--workers", "1", "--quiet"]) == 0


# ---- real files ------------------------------------------------------------------------
#: real files whose import is implausible today, with what is wrong (non-humanoids): the
#: checks must fire there.  Bandai-Namco's three takes (zero pose along +X) and
#: pybvh/bvh_test3 (the take lies along +Z of its zero pose) were here while their rest was
#: the zero pose; read with the rest taken from the motion they stand (hips->head from up:
#: median 7.7 (a bow), 6.6, 3.4 and 3.4 deg), and no check may fire on them
KNOWN_BAD = {
    "bvh_anim/test_simple.bvh": "stature",      # toy 2-joint file
    "fairmotion/sinusoidal.bvh": "stature",     # toy 4-joint chain
}


def _real():
    d = real_data_dir()
    return [] if d is None else sorted((d / "real_bvh").glob("*/*.bvh"))


REAL = _real()


@pytest.mark.skipif(not REAL, reason="real BVH files absent (set SIGNRETARGET_REAL_DATA)")
@pytest.mark.parametrize("path", REAL, ids=[f"{p.parent.name}/{p.name}" for p in REAL])
def test_real_files_warn_exactly_when_implausible(path):
    key = f"{path.parent.name}/{path.name}"
    try:
        found = {f.check for f in check_file(path)}
    except Exception as e:     # noqa: BLE001 -- a file the reader refuses is another test's
        pytest.skip(f"not read: {e}")
    want = KNOWN_BAD.get(key)
    if want is None:
        assert found == set(), [f.message for f in check_file(path)]
    else:
        assert want in found


@pytest.mark.skipif(not REAL, reason="real BVH files absent (set SIGNRETARGET_REAL_DATA)")
def test_jumps_planted_in_the_real_unity_humanoid_file_fire(tmp_path):
    src = next((p for p in REAL if p.parent.name == "univrm"), None)
    if src is None:
        pytest.skip("univrm/test.bvh absent")
    bvh = B.read_bvh(src)
    bvh.frames[3:8, 0] += np.array([1, -1, 1, -1, 1]) * 146000.0
    p = tmp_path / "jumps.bvh"
    B.write_bvh(p, bvh)
    f = [f for f in check_file(p) if f.check == "jumps"]
    assert f and f[0].frames == (3, 4, 5, 6, 7)
    # the CMU conversions are read in CMU units, at an adult's size
    for c in (q for q in REAL if q.parent.name in ("deep_motion_editing", "pybvh")
              and "cmu" in q.name.lower() or q.name == "angry_13_000.bvh"):
        info = json.loads(_stdout(["info", str(c)]))
        assert info["units"] == "cmu" and info["warnings"] == [], c
