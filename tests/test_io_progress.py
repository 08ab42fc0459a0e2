"""Progress and cancel of the readers (core.io.progress): BVH files and library folders
report the fraction done as they read, and a callback that raises stops the read."""

import json

import numpy as np
import pytest

from core.errors import Cancelled, FormatError
from core.formats.bvh import reader as B
from core.formats.bvh.convert import clip_from_bvh, write_clip_bvh
from core.io.progress import EVERY
from core.model.characters import get_character
from core.model.library import load_library, write_library

from conftest import sweep_clip

N_FRAMES = 3 * EVERY + 17


@pytest.fixture(scope="module")
def long_bvh(tmp_path_factory):
    """A project-skeleton BVH file of N_FRAMES frames."""
    path = tmp_path_factory.mktemp("bvh") / "long.bvh"
    write_clip_bvh(path, sweep_clip(N_FRAMES, gloss="LONG"), get_character("Joe"))
    return path


def test_reading_a_bvh_reports_rising_fractions(long_bvh):
    seen = []
    bvh = B.read_bvh(long_bvh, progress=seen.append)
    assert bvh.n_frames == N_FRAMES
    assert seen == sorted(seen) and seen[0] == 0.0 and len(seen) == -(-N_FRAMES // EVERY)
    assert all(0.0 <= f < 1.0 for f in seen)


def test_importing_a_bvh_reports_every_stage_and_gives_the_same_clip(long_bvh):
    seen = []
    clip, _, _ = clip_from_bvh(long_bvh, progress=seen.append)
    plain, _, _ = clip_from_bvh(long_bvh)
    assert seen == sorted(seen) and 0.0 <= seen[0] < 0.1 and seen[-1] >= 0.95
    assert {0.3, 0.45, 0.65, 0.95} <= set(seen)          # after each stage
    assert max(f for f in seen if f < 0.3) < 0.3         # the parsing is the first 30 %
    np.testing.assert_array_equal(clip.dof, plain.dof)


def cancel_at(limit):
    def progress(f):
        if f >= limit:
            raise Cancelled()
    return progress


@pytest.mark.parametrize("limit", [0.1, 0.5])
def test_a_progress_callback_that_raises_cancels_the_import(long_bvh, limit):
    with pytest.raises(Cancelled):
        clip_from_bvh(long_bvh, progress=cancel_at(limit))


def test_a_malformed_bvh_still_fails_with_its_line(long_bvh, tmp_path):
    bad = tmp_path / "bad.bvh"
    lines = long_bvh.read_text().splitlines()
    lines[-5] = "1 2 nonsense"
    bad.write_text("\n".join(lines) + "\n")
    seen = []
    with pytest.raises(FormatError, match=r"bad\.bvh:\d+: .*frame"):
        clip_from_bvh(bad, progress=seen.append)
    assert seen and seen[-1] < 0.3                     # failed while parsing


def test_loading_a_library_reports_and_cancels(tmp_path):
    write_library(tmp_path / "lib", [sweep_clip(3, gloss="W")], name="many", character="Joe")
    index = tmp_path / "lib" / "library.json"
    d = json.loads(index.read_text())
    d["entries"] = [dict(d["entries"][0], gloss=f"W{k}") for k in range(EVERY + 10)]
    index.write_text(json.dumps(d))
    seen = []
    lib = load_library(tmp_path / "lib", progress=seen.append)
    assert len(lib) == EVERY + 10 and seen == [0.0, EVERY / (EVERY + 10)]
    with pytest.raises(Cancelled):
        load_library(tmp_path / "lib", progress=cancel_at(0.5))
