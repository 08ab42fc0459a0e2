"""The bundled standard library: coverage, real contacts, limits, timing, raw versions, reproducibility."""

import numpy as np
import pytest

from core.authoring.build_library import RAW_WORDS, build
from core.model.character import HEAD_POINTS, POINT_INDEX, point_region
from core.model.clip import CONTACT_CLASSES
from core.model.kinematics import forward, limit_violations
from core.model.library import bundled_library, load_library
from core.io.resources import library_dir
from core.retarget.analysis import analyse
from file_compare import assert_library_close


@pytest.fixture(scope="module")
def clips():
    return [c for _, c in bundled_library().clips()]


def test_size_and_metadata(clips):
    assert len(clips) >= 40
    assert len({c.gloss for c in clips}) == len(clips)
    assert all(c.meaning and c.contact_class in CONTACT_CLASSES and c.character == "Joe" for c in clips)
    assert {c.contact_class for c in clips} == {"hand-head", "hand-hand", "near-miss", "none"}
    for g in ("HUMAN", "EYE", "RECTANGLE", "HEART", "NOSE", "HEAD", "TONGUE", "FIGHT", "HESITATE", "BLESS"):
        assert g in {c.gloss for c in clips}


def test_timing(clips):
    for c in clips:
        assert c.fps == 30.0
        assert 0.8 <= c.duration <= 2.0, (c.gloss, c.duration)


def test_no_pose_violates_the_limits(clips, joe):
    for c in clips:
        assert not limit_violations(joe, c.dof).any(), c.gloss


def test_contacts_are_real(clips, joe):
    """Every intended contact frame holds its point pair within 5 mm."""
    n = 0
    for c in clips:
        pts = forward(joe, c.dof).points
        for ct in c.extra["contacts"]:
            a, b = ct["frames"]
            pa, pb = (POINT_INDEX[p] for p in ct["points"])
            d = np.linalg.norm(pts[a:b + 1, pa] - pts[a:b + 1, pb], axis=-1)
            assert d.max() < 0.005, (c.gloss, ct, d.max())
            n += 1
        if c.contact_class in ("hand-head", "hand-hand"):
            assert c.extra["contacts"], c.gloss
    assert n >= 40


def test_every_kind_of_contact_is_covered(clips):
    head_regions, hand_pairs = set(), set()
    for c in clips:
        for ct in c.extra["contacts"]:
            a, b = ct["points"]
            if b in HEAD_POINTS:
                head_regions.add(point_region(b))
            else:
                hand_pairs.add((point_region(a), point_region(b)))
    assert {"top", "forehead", "eye", "nose", "mouth", "chin", "ear", "cheek"} <= head_regions
    # fingertip-fingertip, knuckle (fist) on palm, fist knuckles, wrists, finger on palm and on the back
    assert {("fingertip", "fingertip"), ("knuckle", "palm"), ("knuckle", "knuckle"), ("wrist", "wrist"),
            ("fingertip", "palm"), ("fingertip", "back")} <= hand_pairs


def test_near_misses_and_controls_keep_their_distance(clips, joe):
    h = joe.hand_length()
    for c in clips:
        if c.contact_class not in ("near-miss", "none"):
            continue
        tr = analyse(forward(joe, c.dof).points, h)
        d = min(float(t.d1.min()) for t in tr.values())
        if c.contact_class == "near-miss":
            assert 0.01 <= d <= 0.06, (c.gloss, d)
        else:
            assert d > 0.3 * h, (c.gloss, d)


def test_raw_versions(clips):
    raw = load_library(library_dir() / "raw")
    assert sorted(raw.glosses()) == sorted(RAW_WORDS)
    clean = {c.gloss: c for c in clips}
    for e, r in raw.clips():
        c = clean[e.gloss]
        assert r.n_frames == c.n_frames and r.provenance["kind"] == "captured"
        dropped = r.extra["raw"]["dropped_frames"]
        assert dropped and all(np.array_equal(r.dof[f], r.dof[f - 1]) for f in dropped)
        diff = np.degrees(np.abs(r.dof - c.dof))
        assert 0.5 < diff.mean() < 10.0 and np.isfinite(diff).all()


@pytest.mark.slow
@pytest.mark.cpu_sensitive
def test_build_reproduces_the_committed_library(tmp_path):
    """The same files, index and clip fields exactly; the angles (written to 1e-9 degrees)
    within 1e-6 rad of the committed ones, which another machine wrote (another CPU or
    OpenBLAS kernel may round the engine's IK otherwise: docs/testing.md)."""
    out = tmp_path / "library"
    build(out)
    ref = library_dir()
    ours = sorted(p.relative_to(out) for p in out.rglob("*") if p.is_file())
    theirs = sorted(p.relative_to(ref) for p in ref.rglob("*") if p.is_file())
    assert ours == theirs
    for sub in ("", "raw"):
        diffs = assert_library_close(out / sub, ref / sub, np.degrees(1e-6))
        assert len(diffs) == len(load_library(ref / sub))
