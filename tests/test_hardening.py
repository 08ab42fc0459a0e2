"""Hardening: BVH limits, the command line's one-line errors, paths from data files contained."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from core.formats.bvh import reader as B
from core.cli import classify, main
from core.model.clip import load_clip
from core.errors import FormatError
from core.model.library import load_library
from core.io.resources import library_dir

TINY = Path(__file__).parent / "data" / "tiny.bvh"


def _bvh(tmp_path, edit):
    p = tmp_path / "x.bvh"
    p.write_text("\n".join(edit(TINY.read_text().splitlines())) + "\n")
    return p


def _line(lines, i, new):
    out = list(lines)
    out[i - 1] = new
    return out


@pytest.mark.parametrize("i, new, line, words", [
    (26, "Frames: 1000000000000", 30, "ends after 2 motion lines"),
    (26, "Frames: \u00b2", 26, "expected 'Frames: N'"),
    (26, "Frames: 99999999999999999999", 26, "expected 'Frames: N'"),
    (27, "Frame Time: 1e-320", 27, "Frame Time must be"),
    (27, "Frame Time: 1_0", 27, "Frame Time must be"),
    (17, "OFFSET 4 -1e308 0", 17, "beyond"),
    (17, "OFFSET 4 1_0 0", 17, "'1_0', not a number"),
    (9, "CHANNELS \u0663 Zrotation Xrotation Yrotation", 9, "channel count"),
    (28, "1 2 3 0 0 0 0 1e300 0 0 0 0", 28, "out-of-range value"),
])
def test_bvh_header_fields_are_validated(tmp_path, i, new, line, words):
    p = _bvh(tmp_path, lambda L: _line(L, i, new))
    with pytest.raises(FormatError) as e:
        B.read_bvh(p)
    assert e.value.line == line and words in str(e.value), str(e.value)


def _deep(n):
    out = ["HIERARCHY", "ROOT j0", "{", "OFFSET 0 0 0", "CHANNELS 3 Zrotation Xrotation Yrotation"]
    for k in range(1, n):
        out += [f"JOINT j{k}", "{", "OFFSET 0 1 0", "CHANNELS 3 Zrotation Xrotation Yrotation"]
    out += ["End Site", "{", "OFFSET 0 1 0", "}"] + ["}"] * n
    return out + ["MOTION", "Frames: 1", "Frame Time: 0.04", " ".join(["0"] * (3 * n))]


def test_deeply_nested_joints_parse_and_write(tmp_path):
    p = tmp_path / "deep.bvh"
    p.write_text("\n".join(_deep(1200)) + "\n")
    b = B.read_bvh(p)
    assert len(b.joints) == 1200 and b.joints[-1].parent == 1198
    assert B.parse_bvh(B.format_bvh(b)).names == b.names
    assert b.describe()["joints"] == 1200


def test_deeply_nested_unclosed_is_a_line_error(tmp_path):
    p = tmp_path / "deep.bvh"
    p.write_text("\n".join(_deep(1200)[:-5]) + "\n")
    with pytest.raises(FormatError, match="file ends early") as e:
        B.read_bvh(p)
    assert e.value.line


def test_header_character_must_be_a_regular_file_beside(tmp_path):
    text = TINY.read_text().splitlines()
    for ref, words in [("/dev/zero", "not a regular file"), ("../../x.character.json", "outside"),
                       ("a" * 300, "at most 255")]:
        hdr = json.dumps({"format": "signretarget-bvh", "version": 1, "character": ref})
        p = tmp_path / "h.bvh"
        p.write_text("\n".join([f"HIERARCHY # signretarget {hdr}"] + text[1:]) + "\n")
        with pytest.raises(FormatError, match=words) as e:
            B.read_bvh(p)
        assert e.value.line == 1


def test_bvh_from_a_fifo_or_device_is_refused(tmp_path):
    os.mkfifo(tmp_path / "f.bvh")
    for p in (tmp_path / "f.bvh", Path("/dev/zero")):
        with pytest.raises(FormatError, match="not a regular file"):
            B.read_bvh(p)


# ---- the command line -------------------------------------------------------------
def _run(*argv):
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parent.parent))
    return subprocess.run([sys.executable, "-m", "core", *argv], capture_output=True, text=True,
                          env=env, timeout=120)


@pytest.mark.parametrize("name", ["a\udcff.sgclip", "a\x01b.sgclip", "x" * 300 + ".sgclip", "/dev/zero"])
def test_odd_file_names_give_one_line(name, capsys):
    assert main(["info", name]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("signretarget: error: ") and "Traceback" not in err


def test_unexpected_errors_are_classified():
    assert classify(ValueError("bad value"), ["a.sgclip"]) == (2, "a.sgclip: bad value")
    assert classify(FileNotFoundError(2, "No such file", "b.bvh"), [])[0] == 2
    st, line = classify(KeyError("x"), ["a.sgclip"])
    assert st == 1 and "internal error" in line and "--debug" in line


def test_cli_one_line_and_exit_codes_end_to_end(tmp_path):
    bad = tmp_path / "bad.sgclip"
    d = json.loads((library_dir() / "eye.sgclip").read_text())
    d["extra"] = "abc"
    bad.write_text(json.dumps(d))
    r = _run("info", str(bad))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "extra: must be an object" in r.stderr
    deep = tmp_path / "deep.sgclip"
    deep.write_text("[" * 100000 + "]" * 100000)
    for cmd in (["info", str(deep)], ["retarget", str(deep), "--target", "Lisa", "-o", str(tmp_path / "o.sgclip")]):
        r = _run(*cmd)
        assert r.returncode == 2 and "Traceback" not in r.stderr and r.stderr.count("\n") == 1, r.stderr
    r = _run("--debug", "info", str(bad))
    assert r.returncode == 2


# ---- paths named by data files ------------------------------------------------------
def _clip_with_character(tmp_path, ref):
    d = json.loads((library_dir() / "eye.sgclip").read_text())
    d["character"] = ref
    p = tmp_path / "c.sgclip"
    p.write_text(json.dumps(d))
    return p


def test_clip_character_paths_are_contained(tmp_path):
    os.mkfifo(tmp_path / "fifo.character.json")
    (tmp_path / "sub").mkdir()
    os.symlink("/dev/zero", tmp_path / "zero.character.json")
    os.symlink(library_dir().parent / "characters" / "Lisa.character.json", tmp_path / "out.character.json")
    for ref, words in [("fifo.character.json", "not a regular file"), ("/dev/zero", "not a regular file"),
                       ("zero.character.json", "outside"), ("out.character.json", "outside"),
                       ("../x.character.json", "outside"), ("sub/", "not a regular file")]:
        with pytest.raises(FormatError, match=words):
            load_clip(_clip_with_character(tmp_path, ref))
    (tmp_path / "sub" / "me.character.json").write_text("{}")
    c = load_clip(_clip_with_character(tmp_path, "sub/me.character.json"))
    assert c.character == str((tmp_path / "sub" / "me.character.json").resolve())
    assert load_clip(_clip_with_character(tmp_path, "Lisa")).character == "Lisa"


def test_library_entries_and_index_resolve_inside(tmp_path):
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "eye.sgclip").write_bytes((library_dir() / "eye.sgclip").read_bytes())
    lib = tmp_path / "lib"
    lib.mkdir()
    index = {"format": "signretarget-library", "version": 1, "entries": [{"gloss": "EYE", "file": "eye.sgclip"}]}
    (outside / "library.json").write_text(json.dumps(index))
    os.symlink(outside / "library.json", lib / "library.json")
    with pytest.raises(FormatError, match="outside"):
        load_library(lib)
    os.unlink(lib / "library.json")
    (lib / "library.json").write_text(json.dumps(index))
    os.symlink(outside / "eye.sgclip", lib / "eye.sgclip")
    with pytest.raises(FormatError, match="outside"):
        load_library(lib)
    os.unlink(lib / "eye.sgclip")
    os.symlink(outside, lib / "sub")
    index["entries"][0]["file"] = "sub/eye.sgclip"
    (lib / "library.json").write_text(json.dumps(index))
    with pytest.raises(FormatError, match="outside"):
        load_library(lib)
