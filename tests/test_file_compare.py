"""The comparison of rebuilt files with committed ones (tests/file_compare.py) fails where it must:
a value off by more than its tolerance, another field, another table shape, a missing file."""

import json
import shutil

import pytest

from core.io.resources import resources_dir
from file_compare import assert_clip_close, assert_library_close, assert_same_bytes, rounding_tolerance

FOLDER = resources_dir() / "library_large"


@pytest.fixture
def copy(tmp_path):
    out = tmp_path / "lib"
    out.mkdir()
    for n in ("library.json", "eye.sgclip", "almost.sgclip"):
        shutil.copy(FOLDER / n, out / n)
    return out


def _edit(path, change):
    d = json.loads(path.read_text())
    change(d)
    path.write_text(json.dumps(d))


def test_one_step_passes_two_steps_fail(copy):
    step = rounding_tolerance(2)
    _edit(copy / "eye.sgclip", lambda d: d["frames"][3].__setitem__(40, round(d["frames"][3][40] + 0.01, 2)))
    assert assert_clip_close(copy / "eye.sgclip", FOLDER / "eye.sgclip", step).max() > 0.009
    _edit(copy / "eye.sgclip", lambda d: d["frames"][3].__setitem__(40, round(d["frames"][3][40] + 0.01, 2)))
    with pytest.raises(AssertionError, match="eye.sgclip: a value"):
        assert_clip_close(copy / "eye.sgclip", FOLDER / "eye.sgclip", step)
    with pytest.raises(AssertionError):
        assert_same_bytes(copy, FOLDER)


def test_other_fields_and_shapes_fail(copy):
    _edit(copy / "eye.sgclip", lambda d: d["extra"]["contacts"][0]["frames"].__setitem__(0, 15))
    with pytest.raises(AssertionError, match="other than the angles"):
        assert_clip_close(copy / "eye.sgclip", FOLDER / "eye.sgclip", 1.0)
    _edit(copy / "almost.sgclip", lambda d: d["frames"].pop())
    with pytest.raises(AssertionError):
        assert_clip_close(copy / "almost.sgclip", FOLDER / "almost.sgclip", 1.0)


def test_a_library_sample_and_the_whole_library(copy):
    assert set(assert_library_close(copy, FOLDER, 0.0, {"eye.sgclip", "almost.sgclip"})) == \
        {"eye.sgclip", "almost.sgclip"}
    with pytest.raises(AssertionError):
        assert_library_close(copy, FOLDER, 0.0)                      # the other 201 clips are missing
    with pytest.raises(AssertionError):
        assert_library_close(copy, FOLDER, 0.0, {"eye.sgclip"})      # one file too many
    _edit(copy / "library.json", lambda d: d["entries"][[e["file"] for e in d["entries"]].index("eye.sgclip")]
          .__setitem__("frames", 44))
    with pytest.raises(AssertionError):
        assert_library_close(copy, FOLDER, 0.0, {"eye.sgclip", "almost.sgclip"})
