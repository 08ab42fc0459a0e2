"""core.editing.save: clip files, library entries (index updated), new words, retargeted, BVH."""

import json
import os

import numpy as np
import pytest

from conftest import sweep_clip
from core.model.clip import load_clip
from core.editing import SetKeys, open_document
from core.editing.save import (export_bvh, retargeted_name, save_clip, save_retargeted,
                               save_to_library, with_extension)
from core.model.library import load_library
from core.model.skeleton import dof

EL = dof("r_elbow_flexion")


def test_with_extension():
    assert with_extension("a/eye", ".sgclip").name == "eye.sgclip"
    assert with_extension("a/eye.SGCLIP", ".sgclip").name == "eye.SGCLIP"
    assert with_extension("a/eye.v2", ".sgclip").name == "eye.v2.sgclip"


def test_save_adds_extension_marks_clean_and_stamps_provenance(tmp_path):
    doc = open_document(sweep_clip(20))
    doc.stack.push(SetKeys(doc, [3], [EL], [1.0]))
    assert doc.modified
    with pytest.raises(ValueError):
        save_clip(doc)
    p = save_clip(doc, tmp_path / "mine")
    assert p == tmp_path / "mine.sgclip" and not doc.modified and doc.path == str(p)
    back = load_clip(p)
    assert back.dof[3, EL] == pytest.approx(1.0)
    assert back.provenance["kind"] == "edited" and back.provenance["from"]["kind"] == "authored"
    doc.stack.push(SetKeys(doc, [4], [EL], [0.5]))
    save_clip(doc)                                     # Save: same file again
    assert load_clip(p).dof[4, EL] == pytest.approx(0.5)


def test_save_back_into_library_updates_the_index(small_library):
    lib = small_library
    clip = lib.load("EYE")
    doc = open_document(clip)
    doc.stack.push(SetKeys(doc, [0, 1], [EL], [0.2]))
    from core.editing import Trim
    doc.stack.push(Trim(doc, 0, 7))
    save_clip(doc)                                     # the clip's own path is in the library
    again = load_library(lib.folder)
    assert again.entry("EYE").frames == 8
    assert again.load("EYE").n_frames == 8
    assert len(again) == 4 and doc.library == str(lib.folder)
    assert not list(lib.folder.glob(".*tmp"))


def test_save_as_new_word_never_overwrites(small_library):
    lib = small_library
    doc = open_document(lib.load("EYE"))
    (lib.folder / "eye-2.sgclip").write_text("someone else's file")
    p = save_to_library(doc, lib.folder, gloss="EYE 2")
    assert p.name == "eye-2-2.sgclip"
    again = load_library(lib.folder)
    assert again.glosses()[-1] == "EYE 2" and len(again) == 5
    assert again.load("EYE 2").gloss == "EYE 2"
    assert (lib.folder / "eye-2.sgclip").read_text() == "someone else's file"
    assert json.loads((lib.folder / "library.json").read_text())["entries"][0]["gloss"] == "EYE"


def test_retargeted_and_bvh(tmp_path, joe):
    from core.formats.bvh.convert import clip_from_bvh
    from core.model.characters import get_character
    from core.retarget import direct
    doc = open_document(sweep_clip(12))
    doc.path = str(tmp_path / "sweep.sgclip")
    lisa = get_character("Lisa")
    assert retargeted_name(doc, "Lisa") == "sweep.Lisa.sgclip"
    p = save_retargeted(direct(doc.clip, lisa), tmp_path / "sweep.Lisa")
    assert load_clip(p).n_frames == 12
    b = export_bvh(doc.clip, lisa, tmp_path / "sweep")
    assert b.name == "sweep.bvh"
    back, _ch, _rep = clip_from_bvh(b)
    assert np.abs(back.dof - doc.clip.dof).max() < 1e-6


def test_a_bundled_word_is_never_overwritten(lib):
    """Issue 24 item 3: Save of an edited bundled word refuses the installed library (the
    file and the index stay byte for byte); the document says it needs the user's own copy,
    which is a new name in the user's data folder and saves there."""
    from core.editing.save import ProtectedTarget, needs_own_copy, own_copy_path
    from core.io.userdata import edits_dir
    clip = lib.load("EYE")
    orig = {p: p.read_bytes() for p in (lib.clip_path(lib.entry("EYE")), lib.folder / "library.json")}
    doc = open_document(clip, library=str(lib.folder))
    doc.stack.push(SetKeys(doc, [2], [EL], [1.0]))
    try:
        assert needs_own_copy(doc)
        with pytest.raises(ProtectedTarget, match="installed"):
            save_clip(doc)
        with pytest.raises(ProtectedTarget):
            save_clip(doc, lib.folder / "eye-new")
        with pytest.raises(ProtectedTarget):
            save_to_library(doc, lib.folder, gloss="EYE 2")
        with pytest.raises(ProtectedTarget):
            save_retargeted(doc.clip, lib.folder / "eye.Lisa")
        own = own_copy_path(doc)
        assert own.parent == edits_dir() and own.name == "eye-edited.sgclip"
        assert save_clip(doc, own) == own and not doc.modified
        assert load_clip(own).dof[2, EL] == pytest.approx(1.0)
        assert not needs_own_copy(doc)                      # the next Save goes to the copy
        assert own_copy_path(doc).name != own.name          # and a new copy never overwrites it
    finally:
        for p, b in orig.items():
            changed = p.read_bytes() != b
            p.write_bytes(b)
            assert not changed, f"{p} was written"


def test_a_read_only_library_is_never_written(small_library, tmp_path):
    from core.editing.save import ProtectedTarget, needs_own_copy
    lib = small_library
    doc = open_document(lib.load("EYE"), library=str(lib.folder))
    doc.stack.push(SetKeys(doc, [2], [EL], [1.0]))
    before = {p.name: p.read_bytes() for p in lib.folder.iterdir()}
    os.chmod(lib.folder / "eye.sgclip", 0o444)
    os.chmod(lib.folder, 0o555)
    try:
        assert needs_own_copy(doc)
        with pytest.raises(ProtectedTarget, match="read-only"):
            save_clip(doc)
        with pytest.raises(ProtectedTarget, match="read-only"):
            save_to_library(doc, lib.folder, gloss="EYE 2")
    finally:
        os.chmod(lib.folder, 0o755)
        os.chmod(lib.folder / "eye.sgclip", 0o644)
    assert {p.name: p.read_bytes() for p in lib.folder.iterdir()} == before
