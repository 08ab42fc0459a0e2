"""The format registry (core.formats): the recipe "add a file format", dispatch by suffix
and by content for every registered format, and the one-line error for what no format reads.

The recipe (docs/architecture.md): a module with ``FORMAT = Format(...)`` and its name in
``core.formats.registry.PRODUCT``.  Here the format is defined in the test and known only
inside ``with registered(...)``, so the product's table is left as it was.
"""

import shutil

import numpy as np
import pytest
from numpy.testing import assert_allclose

from core import formats
from core.cli import main
from core.errors import FormatError
from core.formats import Format, Loaded, registered
from core.formats.bvh.convert import write_clip_bvh
from core.io.resources import characters_dir, library_dir
from core.model.characters import get_character
from core.model.clip import Clip, load_clip
from core.model.skeleton import N_DOF

TAG = b"SGCSV"


# -- the recipe: a tiny motion format, one frame of joint angles a line --------------------

def _load_csv(path, units=None, mapping=None, progress=None) -> Loaded:
    lines = path.read_text().splitlines()
    if not lines or not lines[0].startswith(TAG.decode()):
        raise FormatError("not an SGCSV file", path, 1)
    fps = float(lines[0].split("fps=")[1])
    dof = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    return Loaded(Clip(dof=dof, fps=fps, character="Joe", path=str(path)))


def _save_csv(path, clip, character=None, rig=None, units=None, header=True) -> list:
    rows = [",".join(repr(float(v)) for v in f) for f in clip.dof]
    path.write_text("\n".join([f"{TAG.decode()} fps={clip.fps:g}"] + rows) + "\n")
    return ["SGCSV keeps no root motion"] if clip.root is not None else []


CSV = Format(name="sgcsv", label="Joint-angle tables", suffixes=(".sgcsv",),
             sniff=lambda head: head.startswith(TAG), load_motion=_load_csv, save_motion=_save_csv)


def _clip(n=5):
    rng = np.random.default_rng(3)
    return Clip(dof=rng.uniform(-0.2, 0.2, (n, N_DOF)), fps=25.0, gloss="T")


def test_add_a_format_in_one_entry(tmp_path):
    clip = _clip()
    p = tmp_path / "take.sgcsv"
    with registered(CSV):
        assert "sgcsv" in [f.name for f in formats.formats()]
        assert ".sgcsv" in formats.suffixes("load_motion") and ".sgcsv" in formats.suffixes("save_motion")
        assert "*.sgcsv" in formats.file_filter("load_motion") and ".sgcsv" in formats.help_text()
        assert formats.save_motion(p, clip) == []
        back, character, report = formats.load_motion(p)          # by its suffix
        assert character is None and report is None
        assert back.fps == 25.0
        assert_allclose(back.dof, clip.dof, atol=1e-12)
        bare = tmp_path / "take"                                  # no suffix: by its content
        shutil.copy(p, bare)
        assert formats.format_for(bare).name == "sgcsv"
        assert_allclose(formats.load_motion(bare).clip.dof, clip.dof)
        # the CLI reads it too: sgcsv -> sgclip through the same registry
        assert main(["convert", str(p), str(tmp_path / "t.sgclip")]) == 0
        assert_allclose(load_clip(tmp_path / "t.sgclip").dof, clip.dof)
    # outside the block the product's table is as it was
    assert "sgcsv" not in [f.name for f in formats.formats()]
    with pytest.raises(FormatError, match="unknown file type '.sgcsv'"):
        formats.load_motion(p)


# -- dispatch for every registered format -------------------------------------------------

def _samples(tmp_path) -> dict:
    """One file (or folder) of every product format: {name: (path, how to check it)}."""
    clip = _clip()
    out = {}
    p = tmp_path / "a.sgclip"
    clip.save(p)
    out["clip"] = (p, lambda got: assert_allclose(formats.load_motion(got).clip.dof, clip.dof))
    b = tmp_path / "a.bvh"
    write_clip_bvh(b, clip, get_character("Joe"))
    out["bvh"] = (b, lambda got: (assert_allclose(formats.load_motion(got).clip.dof, clip.dof, atol=1e-5),
                                  assert_allclose(formats.load_character(got).offsets,
                                                  get_character("Joe").offsets, atol=1e-5)))
    c = tmp_path / "Joe.character.json"
    shutil.copy(characters_dir() / "Joe.character.json", c)
    out["character"] = (c, lambda got: assert_allclose(formats.load_character(got).offsets,
                                                       get_character("Joe").offsets))
    out["library"] = (library_dir(), lambda got: formats.load_library(got).entries[0].gloss)
    from avatar_generator import make_avatar    # a skinned avatar of Joe (tests/avatar_generator.py)
    g = make_avatar(tmp_path / "joe.glb", "Joe", "gltf")
    out["gltf"] = (g, lambda got: assert_allclose(formats.load_character(got).upper_arm(),
                                                  get_character("Joe").upper_arm(), atol=1e-5))
    return out


@pytest.mark.parametrize("name", [f.name for f in formats.formats()])
def test_every_format_found_by_suffix_and_by_content(tmp_path, name):
    samples = _samples(tmp_path)
    assert name in samples, f"format {name!r} has no sample here: add one"
    path, check = samples[name]
    fmt = formats.format_for(path)
    assert fmt.name == name
    check(path)
    if fmt.folder:
        index = next(path / n for n in fmt.filenames)
        assert formats.format_for(index).name == name and formats.format_for(path).name == name
        return
    assert fmt.sniff is not None, f"{name}: a file format sniffs its content"
    for other in ("mystery", "mystery.dat"):     # no suffix, or one no format claims
        q = tmp_path / other
        shutil.copy(path, q)
        assert formats.format_for(q).name == name
        check(q)


def test_json_is_told_apart_by_content(tmp_path):
    s = _samples(tmp_path)
    for name in ("clip", "character"):
        q = tmp_path / f"{name}.json"
        shutil.copy(s[name][0], q)
        op = "load_motion" if name == "clip" else "load_character"
        assert formats.format_for(q, op).name == name
        s[name][1](q)


# -- what no format reads -----------------------------------------------------------------

def test_unknown_suffix_is_one_clear_line(tmp_path, capsys):
    p = tmp_path / "notes.txt"
    p.write_text("hello\n")
    for fn in (formats.load_motion, formats.load_character):
        with pytest.raises(FormatError) as e:
            fn(p)
        msg = str(e.value)
        assert "\n" not in msg and str(p) in msg and "'.txt'" in msg and ".bvh" in msg
    with pytest.raises(FormatError, match=r"output must end in \.sgclip or \.bvh"):
        formats.save_motion(tmp_path / "out.txt", _clip())
    assert main(["convert", str(p), str(tmp_path / "y.bvh")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "notes.txt" in err


def test_dialogs_and_help_list_the_table():
    assert formats.suffixes("load_motion")[:2] == [".sgclip", ".bvh"]
    f = formats.file_filter("load_motion")
    assert f.startswith("All supported (*.sgclip *.bvh)") and f.endswith("All files (*)")
    assert ".character.json" in formats.help_text("load_character")
