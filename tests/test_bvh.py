"""BVH reader/writer: golden FK, line-numbered errors, project-skeleton round trip, CLI."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from conftest import sweep_clip
from core.formats.bvh import reader as B
from core.formats.bvh.convert import (bvh_from_clip, character_from_bvh, clip_from_bvh,
                                joint_channels, write_clip_bvh)
from core.model.characters import get_character
from core.cli import main
from core.model.clip import Clip, load_clip
from core.errors import FormatError
from core.model.kinematics import forward
from core.io.resources import library_dir
from core.model.skeleton import DOFS, JOINT_NAMES, N_DOF

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).parent / "data"
TINY = DATA / "tiny.bvh"


# ---- reader and FK ------------------------------------------------------------
def test_tiny_file_structure():
    b = B.read_bvh(TINY)
    assert b.names == ["root", "ns:child", "side"]
    assert [j.parent for j in b.joints] == [-1, 0, 0]
    assert b.joints[1].channels == ("Yrotation", "Xrotation", "Zrotation")
    assert [j.line for j in b.joints] == [2, 6, 15]
    assert b.n_frames == 2 and b.frame_time == pytest.approx(0.04) and b.fps == pytest.approx(25.0)
    assert b.motion_line == 28
    assert_allclose(b.channel(1, "Xrotation"), [0.0, 90.0])


def test_tiny_file_golden_world_positions():
    """Hand-computed: frame 2 turns the root 90 deg about Z, the child 90 about X, 'side' 90 about Y."""
    w = B.read_bvh(TINY).world()
    assert_allclose(w.positions[0], [[1, 2, 3], [1, 12, 3], [5, 2, 3]], atol=1e-12)
    assert_allclose(w.positions[1], [[0, 0, 0], [-10, 0, 0], [0, 4, 0]], atol=1e-12)
    assert list(w.end_joint) == [1, 2]
    assert_allclose(w.end_positions[0], [[1, 17, 3], [5, 2, 5]], atol=1e-12)
    assert_allclose(w.end_positions[1], [[-10, 0, 5], [0, 6, 0]], atol=1e-12)
    # scale applies to lengths only
    assert_allclose(B.read_bvh(TINY).world(0.01).end_positions[1], [[-0.1, 0, 0.05], [0, 0.06, 0]],
                    atol=1e-12)


def test_writer_round_trips_the_raw_container(tmp_path):
    b = B.read_bvh(TINY)
    p = tmp_path / "copy.bvh"
    B.write_bvh(p, b)
    c = B.read_bvh(p)
    assert c.names == b.names and [j.channels for j in c.joints] == [j.channels for j in b.joints]
    assert_allclose(c.frames, b.frames)
    assert_allclose(c.world().end_positions, b.world().end_positions)


def test_crlf_tabs_comments_and_colons_are_accepted(tmp_path):
    text = TINY.read_text().replace("HIERARCHY", "HIERARCHY  # made by hand").replace("\n", "\r\n")
    p = tmp_path / "crlf.bvh"
    p.write_bytes(text.encode())
    b = B.read_bvh(p)
    assert b.names[1] == "ns:child" and b.header is None


def _tiny_as_a_tool_wrote_it():
    """tiny.bvh with its root written as ``JOINT`` and its End Sites as leaf joints
    ``JOINT Site`` with ``CHANNELS 0`` (as alinen/bvh-python's t-pose.bvh is written)."""
    text = TINY.read_text().replace("ROOT root", "JOINT root")
    return text.replace("End Site\n\t\t{\n\t\t\tOFFSET 0 5 0\n",
                        "JOINT Site\n\t\t{\n\t\t\tOFFSET 0 5 0\n\t\t\tCHANNELS 0\n")\
               .replace("End Site\n\t\t{\n\t\t\tOFFSET 0 0 2\n",
                        "JOINT Site\n\t\t{\n\t\t\tOFFSET 0 0 2\n\t\t\tCHANNELS 0\n")


def test_a_root_written_as_joint_and_site_joints_read_as_blender_reads_them(tmp_path, capsys):
    p = tmp_path / "tool.bvh"
    text = _tiny_as_a_tool_wrote_it()
    assert "ROOT" not in text and text.count("JOINT Site") == 2 and "End Site" not in text
    p.write_text(text)
    b, t = B.read_bvh(p), B.read_bvh(TINY)
    assert b.names == t.names and [j.parent for j in b.joints] == [j.parent for j in t.joints]
    assert_allclose(b.world().positions, t.world().positions, atol=1e-12)
    assert list(b.world().end_joint) == [1, 2]
    assert_allclose(b.world().end_positions, t.world().end_positions, atol=1e-12)
    assert any("root is written as 'JOINT root'" in n for n in b.notes), b.notes
    assert any("2 leaf joints 'JOINT Site'" in n and "End Sites" in n for n in b.notes), b.notes
    assert t.notes == []
    # two Site leaves under one joint are not its End Site: they stay joints, and one name
    # twice is refused as before
    two = "JOINT Site\n\t\t{\n\t\t\tOFFSET 0 0 2\n\t\t\tCHANNELS 0\n\t\t}\n\t\t"
    twice = text.replace("\t\tJOINT Site\n\t\t{\n\t\t\tOFFSET 0 0 2\n", "\t\t" + two + "JOINT Site\n\t\t{\n\t\t\tOFFSET 0 0 2\n")
    assert twice.count("JOINT Site") == 3
    (tmp_path / "twice.bvh").write_text(twice)
    with pytest.raises(FormatError, match="used twice"):
        B.read_bvh(tmp_path / "twice.bvh")
    # a joint other than JOINT or ROOT at the root is still refused
    (tmp_path / "bad.bvh").write_text(TINY.read_text().replace("ROOT root", "BONE root"))
    with pytest.raises(FormatError, match="expected ROOT"):
        B.read_bvh(tmp_path / "bad.bvh")


def _real_tpose():
    from conftest import real_data_dir
    d = real_data_dir()
    p = None if d is None else d / "real_bvh" / "alinen_bvh_python" / "t-pose.bvh"
    return p if p is not None and p.exists() else None


@pytest.mark.skipif(_real_tpose() is None, reason="real BVH files absent (set SIGNRETARGET_REAL_DATA)")
def test_the_real_alinen_t_pose_with_a_joint_as_root_reads(capsys):
    """alinen/bvh-python's t-pose.bvh: the Mixamo Beta rig written with ``JOINT Beta:Hips``
    as its root and 13 ``JOINT Site`` leaves; Blender reads it (bvhio refuses it)."""
    p = _real_tpose()
    b = B.read_bvh(p)
    assert b.names[0] == "Beta:Hips" and "Site" not in b.names
    assert len(b.joints) == 53 and sum(j.end_site is not None for j in b.joints) == 13
    assert main(["info", str(p)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["skeleton"] == "mixamo" and d["units"] == "cm" and d["axes"]["up"] == "+Y"
    assert d["rest_pose"]["summary"].startswith("T-pose") and d["warnings"] == []
    assert any("read as ROOT" in n for n in d["notes"])
    assert any("read as End Sites" in n for n in d["notes"])
    assert 1.7 < d["height_m"] < 1.9
    # the same rig as the Mixamo take beside it (samba_dancing.bvh, ROOT and End Sites)
    q = p.parent / "samba_dancing.bvh"
    if q.exists():
        s = B.read_bvh(q)
        assert s.names == b.names
        assert_allclose(b.rest_positions() - b.rest_positions()[0],
                        s.rest_positions() - s.rest_positions()[0], atol=0.05)


# ---- bad input: FormatError with file and line --------------------------------
def _mutate(lines, i, new):
    out = list(lines)
    if new is None:
        del out[i - 1]
    else:
        out[i - 1] = new
    return out


BAD = {
    # name: (edit of the numbered lines of tiny.bvh, expected line, words in the message)
    "truncated motion": (lambda L: L[:28], 29, "ends after 1 motion lines"),
    "truncated hierarchy": (lambda L: L[:12], 13, "file ends early"),
    "wrong channel count": (lambda L: _mutate(L, 9, "CHANNELS 3 Yrotation Xrotation"), 9,
                            "wrong channel count"),
    "unknown channel": (lambda L: _mutate(L, 18, "CHANNELS 3 Xrotation Wrotation Zrotation"), 18,
                        "unknown channel 'Wrotation'"),
    "values on a motion line": (lambda L: _mutate(L, 29, "0 0 0 90 0 0 0 90 0 0 90"), 29,
                                "got 11, expected 12"),
    "NaN value": (lambda L: _mutate(L, 29, "0 0 0 90 0 nan 0 90 0 0 90 0"), 29, "non-finite value 'nan'"),
    "inf value": (lambda L: _mutate(L, 28, "1 2 3 0 0 0 0 inf 0 0 0 0"), 28, "joint 'ns:child'"),
    "NaN offset": (lambda L: _mutate(L, 17, "OFFSET 4 nan 0"), 17, "non-finite"),
    "not a number": (lambda L: _mutate(L, 28, "1 2 3 0 0 x 0 0 0 0 0 0"), 28, "'x', not a number"),
    "missing brace": (lambda L: _mutate(L, 23, None), 24, "missing '}'"),
    "extra brace": (lambda L: L[:24] + ["}"] + L[24:], 25, "extra brace"),
    "frames too many": (lambda L: _mutate(L, 26, "Frames: 1"), 29, "more motion lines"),
    "frames too few": (lambda L: _mutate(L, 26, "Frames: 3"), 30, "Frames mismatch"),
    "bad frame time": (lambda L: _mutate(L, 27, "Frame Time: 0"), 27, "Frame Time"),
    "duplicate joint": (lambda L: _mutate(L, 15, "\tJOINT root"), 15, "used twice"),
    "no hierarchy": (lambda L: ["HIERARCHI"] + L[1:], 1, "not a BVH file"),
    "empty file": (lambda L: [], 1, "empty file"),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_input_names_file_and_line(tmp_path, name):
    edit, line, words = BAD[name]
    p = tmp_path / "bad.bvh"
    p.write_text("\n".join(edit(TINY.read_text().splitlines())) + "\n")
    with pytest.raises(FormatError) as e:
        B.read_bvh(p)
    assert e.value.line == line, str(e.value)
    assert words in str(e.value)
    assert str(e.value).startswith(f"{p}:{line}: ")
    assert "\n" not in str(e.value)


def test_binary_garbage_is_a_format_error(tmp_path):
    p = tmp_path / "garbage.bvh"
    p.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(FormatError, match="binary"):
        B.read_bvh(p)


def test_missing_file_is_a_format_error(tmp_path):
    with pytest.raises(FormatError, match="cannot read"):
        B.read_bvh(tmp_path / "nope.bvh")


# ---- units --------------------------------------------------------------------
@pytest.mark.parametrize("unit", sorted(set(B.UNITS) - {"cmu"}))   # cmu: CMU layouts only
@pytest.mark.parametrize("name", ["Joe", "YuXin", "Jali"])
def test_unit_is_inferred_from_the_skeleton_size(name, unit):
    ch = get_character(name)
    b = bvh_from_clip(Clip(dof=np.zeros((1, N_DOF))), ch, units=unit, header=False)
    got, why = B.infer_units(b)
    assert got == unit, why
    assert B.resolve_units(b)[2] == "inferred"
    d = b.describe()
    assert d["units"] == unit and d["units_source"] == "inferred"
    assert d["height_m"] == pytest.approx(ch.key_measures()["stature"], rel=0.12)


def test_units_given_and_from_header():
    b = bvh_from_clip(Clip(dof=np.zeros((1, N_DOF))), get_character("Joe"), units="cm")
    assert B.resolve_units(b)[:3] == ("cm", 0.01, "header")
    assert B.resolve_units(b, "inch")[:3] == ("inch", 0.0254, "given")
    with pytest.raises(FormatError, match="unknown unit"):
        B.resolve_units(b, "furlong")


# ---- project skeleton ---------------------------------------------------------
def test_channel_layout_puts_our_axes_first():
    assert joint_channels("l_shoulder") == ("Xrotation", "Zrotation", "Yrotation")
    assert joint_channels("l_elbow") == ("Xrotation", "Yrotation", "Zrotation")
    assert joint_channels("l_wrist") == ("Zrotation", "Xrotation", "Yrotation")
    assert joint_channels("r_thumb1") == ("Xrotation", "Zrotation", "Yrotation")
    assert joint_channels("vc7") == ("Xrotation", "Yrotation", "Zrotation")


def test_written_values_are_sign_times_degrees(tmp_path):
    ch = get_character("Joe")
    q = np.zeros((1, N_DOF))
    names = ["l_shoulder_flexion", "r_elbow_pronation", "r_wrist_flexion", "l_thumb1_abduction"]
    for k, n in enumerate(names):
        q[0, [d.name for d in DOFS].index(n)] = np.radians(10.0 + k)
    b = bvh_from_clip(Clip(dof=q), ch)
    for k, n in enumerate(names):
        d = DOFS[[d.name for d in DOFS].index(n)]
        ax = int(np.argmax(np.abs(d.axis)))
        val = b.channel(b.index(d.joint), "XYZ"[ax] + "rotation")[0]
        assert val == pytest.approx(np.sign(d.axis[ax]) * (10.0 + k))


def _random_clip(ch, n, seed):
    rng = np.random.default_rng(seed)
    dof = rng.uniform(ch.limits[:, 0], ch.limits[:, 1], size=(n, N_DOF))
    return Clip(dof=dof, fps=24.0, gloss="RANDOM", meaning="random poses",
                contact_class="hand-hand", character=ch.name)


@pytest.mark.parametrize("name", ["Joe", "YuXin", "Lili"])
def test_round_trip_random_poses_within_limits(tmp_path, name):
    ch = get_character(name)
    clip = _random_clip(ch, 60, seed=len(name))
    p = tmp_path / "r.bvh"
    write_clip_bvh(p, clip, ch)
    back, ch2, rep = clip_from_bvh(p)
    assert np.degrees(np.abs(back.dof - clip.dof)).max() < 1e-6
    assert (back.gloss, back.meaning, back.contact_class, back.character, back.fps) == \
        ("RANDOM", "random poses", "hand-hand", name, 24.0)
    assert ch2.name == name and rep["skeleton"] == "project" and rep["units_source"] == "header"
    # the BVH's own FK equals ours
    w = B.read_bvh(p).world()
    assert_allclose(w.positions, forward(ch, clip.dof).positions, atol=1e-7)


def test_round_trip_clips_without_header_and_in_centimetres(tmp_path):
    ch = get_character("Susan")
    clips = [sweep_clip(), *(load_clip(p) for p in sorted(library_dir().glob("*.sgclip"))[:5])]
    for clip in clips:
        p = tmp_path / "c.bvh"
        write_clip_bvh(p, clip, ch, units="cm", header=False)
        back, ch2, rep = clip_from_bvh(p)
        assert rep["units"] == "cm" and rep["units_source"] == "inferred"
        assert np.degrees(np.abs(back.dof - clip.dof)).max() < 1e-6
        assert back.fps == clip.fps and back.gloss == "c"
        assert_allclose(ch2.offsets, ch.offsets, atol=1e-7)


def test_channel_order_rewritten_by_another_tool_still_imports(tmp_path):
    """A project file whose joints list the rotations Z X Y is decomposed exactly."""
    ch = get_character("Joe")
    clip = _random_clip(ch, 20, seed=3)
    b = bvh_from_clip(clip, ch)
    local = b.local_rotations()
    from core.model.transforms import euler_from_matrix
    for i, j in enumerate(b.joints[1:], start=1):
        j.channels = ("Zrotation", "Xrotation", "Yrotation")
    cols = [b.frames[:, :6]] + [np.degrees(euler_from_matrix(local[:, i], "ZXY"))
                                for i in range(1, len(b.joints))]
    b.frames = np.concatenate(cols, axis=1)
    p = tmp_path / "zxy.bvh"
    B.write_bvh(p, b, digits=12)
    back, _, rep = clip_from_bvh(p)
    assert np.degrees(np.abs(back.dof - clip.dof)).max() < 1e-5
    assert rep["max_dropped_deg"] < 1e-5


def test_bvhio_reads_our_files(tmp_path):
    """Our header rides on the HIERARCHY line; an independent reader must still read the file."""
    import bvhio
    ch = get_character("Joe")
    clip = _random_clip(ch, 5, seed=9)
    p = tmp_path / "ours.bvh"
    write_clip_bvh(p, clip, ch)
    h = bvhio.readAsHierarchy(str(p))
    pose = forward(ch, clip.dof)
    names = {jt.Name for jt, _, _ in h.layout()}
    assert names == set(JOINT_NAMES)
    for f in range(5):
        h.loadPose(f)
        for jt, _, _ in h.layout():
            assert_allclose(np.array(jt.PositionWorld), pose.positions[f, JOINT_NAMES.index(jt.Name)],
                            atol=1e-5)


def test_unknown_joint_in_a_project_file(tmp_path):
    p = tmp_path / "u.bvh"
    write_clip_bvh(p, sweep_clip(), get_character("Joe"))
    lines = p.read_text().splitlines()
    k = next(i for i, s in enumerate(lines) if s.strip() == "JOINT l_index2")
    lines[k] = lines[k].replace("l_index2", "l_foo2")
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(FormatError) as e:
        clip_from_bvh(p)
    assert e.value.line == k + 1 and "unknown joint 'l_foo2'" in str(e.value)
    with pytest.raises(FormatError):
        character_from_bvh(p)


def test_unknown_skeleton_cannot_be_mapped():
    with pytest.raises(FormatError, match="cannot map") as e:
        clip_from_bvh(TINY)
    assert e.value.line == 2


# ---- command line ---------------------------------------------------------------
def test_cli_convert_clip_to_bvh_and_back(tmp_path, capsys):
    clip = sweep_clip()
    clip.character = "Lisa"
    a = tmp_path / "a.sgclip"
    clip.save(a)
    assert main(["convert", str(a), str(tmp_path / "a.bvh")]) == 0
    assert "lengths in m" in capsys.readouterr().out
    assert main(["convert", str(tmp_path / "a.bvh"), str(tmp_path / "b.sgclip")]) == 0
    out = capsys.readouterr().out
    assert "units m (header" in out
    back = load_clip(tmp_path / "b.sgclip")
    assert np.degrees(np.abs(back.dof - clip.dof)).max() < 1e-6
    assert (back.gloss, back.character, back.fps) == (clip.gloss, "Lisa", clip.fps)
    assert back.provenance["kind"] == "imported"
    assert main(["info", str(tmp_path / "a.bvh")]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["skeleton"] == "project" and info["frames"] == clip.n_frames


def _bad_project_file(tmp_path):
    p = tmp_path / "bad.bvh"
    write_clip_bvh(p, sweep_clip(), get_character("Joe"))
    lines = p.read_text().splitlines()
    lines[-3] = lines[-3].rsplit(" ", 1)[0] + " nan"
    p.write_text("\n".join(lines) + "\n")
    return p, len(lines) - 2


@pytest.mark.parametrize("what", ["nan", "truncated", "channels", "unknown joint", "no file",
                                  "wrong type", "unknown character"])
def test_cli_errors_are_one_line_exit_2_and_write_nothing(tmp_path, capsys, what):
    out = tmp_path / "out.sgclip"
    args = []
    if what == "nan":
        p, line = _bad_project_file(tmp_path)
        want = f"{p}:{line}:"
    elif what == "truncated":
        p = tmp_path / "t.bvh"
        p.write_text("\n".join(TINY.read_text().splitlines()[:28]) + "\n")
        want = f"{p}:29:"
    elif what == "channels":
        p = tmp_path / "c.bvh"
        p.write_text(TINY.read_text().replace("CHANNELS 3 Yrotation Xrotation Zrotation",
                                              "CHANNELS 4 Yrotation Xrotation Zrotation"))
        want = f"{p}:9:"
    elif what == "unknown joint":
        p = tmp_path / "u.bvh"
        write_clip_bvh(p, sweep_clip(), get_character("Joe"))
        p.write_text(p.read_text().replace("JOINT r_ring3", "JOINT r_ring4"))
        line = p.read_text().splitlines().index(next(
            s for s in p.read_text().splitlines() if "r_ring4" in s)) + 1
        want = f"{p}:{line}:"
    elif what == "no file":
        p = tmp_path / "missing.bvh"
        want = str(p)
    elif what == "wrong type":
        p = TINY
        out = tmp_path / "out.txt"
        want = str(out)
    else:
        p = tmp_path / "s.sgclip"
        sweep_clip().save(p)
        args = ["--character", "Nobody"]
        out = tmp_path / "x.bvh"
        want = "Nobody"
    rc = main(["convert", str(p), str(out), *args])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and err.startswith("signretarget: error: ")
    assert want in err
    assert "Traceback" not in err
    assert not out.exists()
    assert sorted(x.name for x in tmp_path.iterdir() if x.name.startswith(".")) == []


def test_cli_subprocess(tmp_path):
    exe = ROOT / ".venv" / "bin" / "signretarget"
    if not exe.exists():
        exe = Path(sys.executable).parent / "signretarget"
    p, line = _bad_project_file(tmp_path)
    out = tmp_path / "o.sgclip"
    r = subprocess.run([str(exe), "convert", str(p), str(out)], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [r.stderr.strip()]
    assert f"{p}:{line}:" in r.stderr and "non-finite" in r.stderr
    assert not out.exists()
    a = tmp_path / "a.sgclip"
    sweep_clip().save(a)
    r = subprocess.run([str(exe), "convert", str(a), str(tmp_path / "a.bvh"), "--units", "cm"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "lengths in cm" in r.stdout
    assert B.read_bvh(tmp_path / "a.bvh").header["units"] == "cm"


def test_cli_unwritable_output_leaves_nothing(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    a = tmp_path / "a.bvh"
    write_clip_bvh(a, sweep_clip(), get_character("Joe"))
    cf = tmp_path / "c.character.json"
    rc = main(["convert", str(a), str(blocker / "x.sgclip"), "--save-character", str(cf)])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "cannot write" in err and str(blocker) in err
    assert not cf.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.bvh", "file"]


def test_header_keeps_unusual_glosses(tmp_path):
    clip = sweep_clip(5)
    clip.gloss, clip.meaning = 'ÇA VA #1 "x"', "line one\nline two"
    p = tmp_path / "g.bvh"
    write_clip_bvh(p, clip, get_character("Joe"))
    assert p.read_text().splitlines()[0].startswith("HIERARCHY # signretarget {")
    back, _, _ = clip_from_bvh(p)
    assert (back.gloss, back.meaning) == (clip.gloss, clip.meaning)
    p.write_text(p.read_text().replace('{"format"', '{format', 1))
    with pytest.raises(FormatError, match="header") as e:
        B.read_bvh(p)
    assert e.value.line == 1
