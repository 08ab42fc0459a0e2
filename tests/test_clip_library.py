"""Clip and library files: round trips, validation, atomic saves."""

import json

import numpy as np
import pytest

from core.model.clip import Clip, load_clip
from core.errors import FormatError
from core.model.library import load_library, write_library
from core.model.skeleton import N_DOF
from core.version import software


def make_clip(n=5, gloss="TEST"):
    rng = np.random.default_rng(0)
    return Clip(dof=rng.uniform(-1, 1, (n, N_DOF)), fps=25.0, gloss=gloss, meaning="a test",
                contact_class="none", provenance={"kind": "authored", "by": "test"})


def test_clip_roundtrip(tmp_path):
    c = make_clip()
    c.save(tmp_path / "a.sgclip")
    d = load_clip(tmp_path / "a.sgclip")
    assert np.max(np.abs(d.dof - c.dof)) < 1e-10
    assert (d.gloss, d.fps, d.meaning, d.provenance) == (c.gloss, c.fps, c.meaning, c.provenance)
    head = json.loads((tmp_path / "a.sgclip").read_text())
    assert head["format"] == "signretarget-clip" and head["version"] == 1


@pytest.mark.parametrize("mutate, match", [
    (lambda d: d.pop("frames"), "missing the field 'frames'"),
    (lambda d: d.update(frames=[[1.0, 2.0]]), "each frame must hold"),
    (lambda d: d.update(fps=-3), "fps: must be a positive"),
    (lambda d: d["dof_names"].__setitem__(0, "l_tail_wag"), "unknown DOF 'l_tail_wag'"),
    (lambda d: d.update(format="something"), "not a clip file"),
    (lambda d: d["frames"][2].__setitem__(4, None), r"frames\[2\]\[4\]: must be a number"),
])
def test_bad_clips(tmp_path, mutate, match):
    c = make_clip()
    c.save(tmp_path / "a.sgclip")
    d = json.loads((tmp_path / "a.sgclip").read_text())
    mutate(d)
    (tmp_path / "b.sgclip").write_text(json.dumps(d))
    with pytest.raises(FormatError, match=match) as e:
        load_clip(tmp_path / "b.sgclip")
    assert "\n" not in str(e.value) and "b.sgclip" in str(e.value)


def test_nan_frame_named(tmp_path):
    c = make_clip()
    d = c.to_dict()
    d["frames"][3][7] = float("nan")
    (tmp_path / "n.sgclip").write_text(json.dumps(d))
    with pytest.raises(FormatError, match=r"frames\[3\]\[7\]: non-finite number NaN is not allowed"):
        load_clip(tmp_path / "n.sgclip")


def test_failed_save_leaves_old_file(tmp_path):
    p = tmp_path / "keep.sgclip"
    good = make_clip()
    good.save(p)
    before = p.read_bytes()
    bad = make_clip()
    bad.dof[1, 1] = np.nan                 # cannot be written as JSON: the save fails
    with pytest.raises(ValueError):
        bad.save(p)
    assert p.read_bytes() == before
    assert [f.name for f in tmp_path.iterdir()] == ["keep.sgclip"]   # no temporary left


def test_library_write_and_load(tmp_path):
    clips = [make_clip(gloss=g) for g in ("EYE", "NOSE", "EYE")]
    lib = write_library(tmp_path / "lib", clips, name="t", provenance={"kind": "test"})
    back = load_library(tmp_path / "lib")
    assert back.glosses() == ["EYE", "NOSE", "EYE"]
    assert len({e.file for e in back.entries}) == 3
    assert np.allclose(back.load(back.entries[1]).dof, clips[1].dof)
    assert lib.provenance == back.provenance == {"kind": "test", "software": software()}


def test_cancelled_library_write_leaves_nothing(tmp_path):
    calls = {"n": 0}

    def stop():
        calls["n"] += 1
        return calls["n"] > 2

    out = write_library(tmp_path / "lib", (make_clip(gloss=str(i)) for i in range(5)), should_stop=stop)
    assert out is None
    assert list(tmp_path.iterdir()) == []
    # an existing library survives a cancelled rewrite untouched
    write_library(tmp_path / "lib", [make_clip(gloss="OLD")])
    calls["n"] = 0
    assert write_library(tmp_path / "lib", (make_clip(gloss=str(i)) for i in range(5)), should_stop=stop) is None
    assert load_library(tmp_path / "lib").glosses() == ["OLD"]
    assert sorted(f.name for f in tmp_path.iterdir()) == ["lib"]


def test_library_index_outside_folder_rejected(tmp_path):
    write_library(tmp_path / "lib", [make_clip()])
    idx = tmp_path / "lib" / "library.json"
    d = json.loads(idx.read_text())
    d["entries"][0]["file"] = "../../etc/passwd"
    idx.write_text(json.dumps(d))
    with pytest.raises(FormatError, match="outside the library"):
        load_library(tmp_path / "lib")


def test_saved_files_get_normal_permissions(tmp_path):
    import os
    p = tmp_path / "m.sgclip"
    make_clip().save(p)
    umask = os.umask(0)
    os.umask(umask)
    assert os.stat(p).st_mode & 0o777 == 0o666 & ~umask
