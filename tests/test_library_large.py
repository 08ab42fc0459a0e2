"""The large library: coverage, contacts checked by forward kinematics, no penetration, independence from the
engine's IK, raw variants, and a rebuild that matches the committed files (on any CPU: within a
stated tolerance; byte for byte only between two builds in the same process)."""

import numpy as np
import pytest

from core.authoring import build_large
from core.authoring.signs import SIGNS
from core.model.character import HEAD_POINTS, point_region
from core.model.characters import get_character
from core.model.clip import CONTACT_CLASSES
from core.model.kinematics import limit_violations
from core.model.library import load_library
from core.io.resources import resources_dir
from file_compare import assert_library_close, assert_same_bytes, rounding_tolerance

FOLDER = resources_dir() / "library_large"
SAMPLE = {"EYE", "TAP-GLABELLA-PALM", "PINCH-INDEX-TIP-RIGHT", "STROKE-CHEEK", "BOTH-CHEEK-PALM"}
#: A rebuilt angle against the committed one.  The authoring solver (SLSQP, on numpy's and
#: scipy's OpenBLAS) converges elsewhere under another CPU or OpenBLAS kernel: most values
#: land within the file's rounding +/- one step (0.01 degrees), but a keyframe whose optimum is flat
#: or that another starting pose wins moves by degrees, with its contact still held (full
#: rebuild on an AMD EPYC, OPENBLAS_CORETYPE=Haswell / Prescott: 99.3 % of the values within
#: one step, 178 of 202 clips entirely, the worst clip 84 %; largest differences 58 and 49
#: degrees, in NEAR-R-TRAGION-35MM, a near miss whose arm no contact pins).  So: every
#: rebuilt clip passes the authoring's own checks, at least FILE_SHARE of each clip's values
#: and SAME_SHARE of all values are within one step.
FILE_SHARE = 0.75
SAME_SHARE = 0.97


@pytest.fixture(scope="module")
def large():
    return load_library(FOLDER)


@pytest.fixture(scope="module")
def clips(large):
    return [c for _, c in large.clips()]


def test_size_classes_and_the_bundled_subset(large, clips):
    assert len(large) >= 200
    glosses = {c.gloss for c in clips}
    assert {s.gloss for s in SIGNS} <= glosses
    assert {c.contact_class for c in clips} == set(CONTACT_CLASSES)
    size = sum(p.stat().st_size for p in FOLDER.glob("*") if p.is_file())
    assert size < 6_000_000, f"{size / 1e6:.1f} MB"


def test_coverage_of_regions_hands_body_and_moves(clips):
    regions, sides, body, kinds = set(), set(), set(), set()
    for c in clips:
        for ct in c.extra["contacts"]:
            a, b = ct["points"]
            sides.add(a[0])
            if b in HEAD_POINTS:
                regions.add(point_region(b))
            if b in ("chest", "l_shoulder", "r_shoulder", "l_forearm"):
                body.add(b)
    assert regions >= {point_region(p) for p in HEAD_POINTS}
    assert sides == {"l", "r"}
    assert body >= {"chest", "l_shoulder", "r_shoulder", "l_forearm"}
    glosses = {c.gloss for c in clips}
    assert any(g.startswith("BOTH-") for g in glosses)           # both hands to the head at once
    assert sum(g.startswith("STROKE-") for g in glosses) >= 4     # moving contacts
    assert sum(c.contact_class == "near-miss" for c in clips) >= 20
    pinch = [c for c in clips if c.contact_class == "finger-finger"]
    ends = {"tip" if ct["points"][1].endswith("_tip") else "pad" for c in pinch for ct in c.extra["contacts"]}
    assert ends == {"tip", "pad"} and {c.gloss.rsplit("-", 1)[1] for c in pinch} == {"RIGHT", "LEFT"}


def test_contacts_hold_by_forward_kinematics_and_no_penetration(clips):
    joe = get_character("Joe")
    from core.authoring.large import penetrates
    for c in clips:
        assert build_large.contact_error(joe, c) <= build_large.CONTACT_TOLERANCE, c.gloss
        assert not limit_violations(joe, c.dof).any(), c.gloss
        if c.extra["set"] == "generated":
            assert not penetrates(joe, c), c.gloss


def test_every_word_has_a_raw_variant_made_the_same_every_time(clips, tmp_path):
    """raw/ is not kept in git (size): it is rewritten from the clean words, deterministically."""
    for k in (1, 2):
        build_large.build_raw(tmp_path / f"l{k}", clips[::7])
    raw = {c.gloss: c for _, c in load_library(tmp_path / "l1" / "raw").clips()}
    assert set(raw) == {c.gloss for c in clips[::7]}
    for c in clips[::7]:
        r = raw[c.gloss]
        assert r.n_frames == c.n_frames and r.provenance["kind"] == "captured"
        assert 0.1 < np.degrees(np.abs(r.dof - c.dof)).mean() < 10.0
    _same_files(tmp_path / "l1" / "raw", tmp_path / "l2" / "raw")


def test_authoring_does_not_use_the_engine_ik(monkeypatch, tmp_path):
    import core.retarget.armik as armik

    def refuse(*a, **k):
        raise AssertionError("the large library must not be authored with the engine's IK")
    monkeypatch.setattr(armik, "reach", refuse)
    monkeypatch.setattr("core.authoring.keyframes.reach", refuse)
    clips, skipped = build_large.build_clips({"HUMAN"})
    assert [c.gloss for c in clips] == ["HUMAN"] and not skipped


def _same_files(a, b):
    """Two folders written by this process, byte for byte."""
    assert_same_bytes(a, b)


def _matches_the_committed_files(folder, words=None):
    """A library rebuilt here against the committed one (written on another machine): the
    same files, the index and every clip's fields but its angles exactly, every rebuilt
    clip accepted by the authoring's own checks, :data:`FILE_SHARE` of each clip's angles and
    :data:`SAME_SHARE` of all within one step of the committed ones (``tests/file_compare.py``;
    docs/testing.md).  Returns {file: differences, degrees}."""
    files = None
    if words is not None:
        files = {e.file for e in load_library(FOLDER).entries if e.gloss in words}
        assert len(files) == len(words)
    diffs = assert_library_close(folder, FOLDER, np.inf, files)
    step = rounding_tolerance(build_large.DECIMALS)
    share = {n: float((d <= step).mean()) for n, d in diffs.items()}
    assert min(share.values()) >= FILE_SHARE, {n: round(v, 3) for n, v in share.items() if v < FILE_SHARE}
    every = np.concatenate(list(diffs.values()))
    assert (every <= step).mean() >= SAME_SHARE, {n: round(v, 3) for n, v in share.items() if v < 1.0}
    joe = get_character("Joe")
    from core.authoring.large import penetrates
    for _, c in load_library(folder).clips():
        assert build_large.contact_error(joe, c) <= build_large.CONTACT_TOLERANCE, c.gloss
        assert not limit_violations(joe, c.dof).any(), c.gloss
        if c.extra["set"] == "generated":
            assert not penetrates(joe, c), c.gloss
    return diffs


@pytest.mark.cpu_sensitive
def test_rebuild_of_a_sample_matches_the_committed_files(tmp_path):
    build_large.build(tmp_path / "lib", SAMPLE)
    assert len(list((tmp_path / "lib").glob("*.sgclip"))) == len(SAMPLE)
    _matches_the_committed_files(tmp_path / "lib", SAMPLE)
    # deterministic on one machine: a second build in this process is byte-identical
    build_large.build(tmp_path / "again", {"EYE", "STROKE-CHEEK"})
    for name in ("eye.sgclip", "stroke-cheek.sgclip"):
        assert (tmp_path / "again" / name).read_bytes() == (tmp_path / "lib" / name).read_bytes(), name


@pytest.mark.scale
@pytest.mark.slow
def test_full_rebuild_matches_the_committed_files(tmp_path):
    build_large.build(tmp_path / "lib")
    diffs = _matches_the_committed_files(tmp_path / "lib")
    assert len(diffs) == len(load_library(FOLDER))
