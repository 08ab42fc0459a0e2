"""The recognizer knows every standard clip on Joe and is not fooled by a contact moved from eye to nose."""

import dataclasses

import numpy as np
import pytest

from core.authoring.keyframes import At, build_clip
from core.authoring.signs import SIGNS
from core.model.characters import get_character
from core.evaluation.recognizer import REJECT, Recognizer, dtw
from core.retarget import direct


@pytest.fixture(scope="module")
def rec(lib, joe):
    return Recognizer.from_library(lib, joe)


def _moved(sign, old, new):
    """The sign with every head target ``old`` replaced by ``new`` (same hand shape, orientation, timing)."""
    keys = []
    for k in sign.keys:
        r = k.r
        if r.at is not None and r.at.kind == "head" and r.at.name == old:
            r = dataclasses.replace(r, at=At("head", new, r.at.out, r.at.offset))
        keys.append(dataclasses.replace(k, r=r))
    return dataclasses.replace(sign, keys=keys, gloss=sign.gloss + "-moved")


def test_every_standard_clip_on_joe_is_recognized(rec, lib, joe):
    clips = [c for _, c in lib.clips()]
    got = rec.recognize_many(clips, joe)
    assert [r.word for r in got] == [c.gloss for c in clips]
    assert all(r.cost < 1e-12 for r in got)


def test_contact_moved_from_eye_to_nose_is_not_eye(rec, lib, joe):
    eye = next(s for s in SIGNS if s.gloss == "EYE")
    moved = build_clip(joe, _moved(eye, "r_eye_pt", "pronasale_pt"))
    r = rec.recognize(moved, joe)
    assert r.word != "EYE" and r.word in ("NOSE", None)
    # without NOSE among the words it is rejected, not taken for EYE
    others = Recognizer([c for _, c in lib.clips() if c.gloss != "NOSE"], joe)
    r2 = others.recognize(moved, joe)
    assert r2.word is None and r2.cost > REJECT


def test_direct_copy_that_misses_the_eye_is_not_eye(rec, lib):
    yuxin = get_character("YuXin")
    r = rec.recognize(direct(lib.load("EYE"), yuxin), yuxin)
    assert r.word != "EYE"


def test_controls_survive_a_direct_copy(rec, lib):
    """No-contact signs carry their meaning in shape and orientation, which a direct copy keeps."""
    for name in ("Lisa", "Lili"):
        t = get_character(name)
        clips = [c for _, c in lib.clips() if c.contact_class == "none"]
        got = rec.recognize_many([direct(c, t) for c in clips], t)
        assert [r.word for r in got] == [c.gloss for c in clips]


def test_dtw_known_values():
    # identical sequences: zero; a constant offset of 1 on every frame: (n + m - 1) / (n + m) ... path sum
    C = np.zeros((3, 3, 2))
    C[:, :, 1] = 1.0
    C[0, 0, 0] = C[1, 1, 0] = C[2, 2, 0] = 0.0
    C[:, :, 0] += 1.0 - np.eye(3)
    out = dtw(C, np.array([3, 3]), np.array([3, 3]))
    assert out[0] == 0.0
    assert out[1] == pytest.approx(3.0 / 6.0)      # diagonal path of three unit costs
    # padded batch entry: only the true sizes count
    out = dtw(np.ones((4, 4, 1)), np.array([2]), np.array([2]))
    assert out[0] == pytest.approx(2.0 / 4.0)


def test_pruned_search_equals_brute_force_and_numpy_reference(rec, lib):
    """The lower bounds prune templates but never change the decision, the cost or the runner-up."""
    yuxin = get_character("YuXin")
    clips = [direct(c, yuxin) for _, c in list(lib.clips())[::3]]
    for clip in clips:
        brute = rec.costs(clip, yuxin)
        ref = rec.reference_costs(clip, yuxin)
        np.testing.assert_allclose(brute, ref, rtol=1e-9, atol=1e-12)
        got = rec.recognize(clip, yuxin)
        order = np.argsort(brute, kind="stable")
        assert got.nearest == rec.glosses[order[0]] and got.second == rec.glosses[order[1]]
        assert got.cost == pytest.approx(brute[order[0]], abs=1e-12)
        assert got.second_cost == pytest.approx(brute[order[1]], abs=1e-12)
    assert rec.stats["dtw"] < rec.stats["queries"] * rec.stats["templates"]


def test_a_near_miss_kept_in_metres_on_a_small_character_stays_itself(rec, lib, joe):
    """DREAM (3 cm from the forehead) retargeted to YuXin, whose hands are two thirds of Joe's but
    whose head is 94 % of his, is DREAM, not LOOK (4.5 cm from the eye): closeness to the head is
    measured in head radii."""
    from core.retarget import retarget
    yuxin = get_character("YuXin")
    for word in ("DREAM", "LOOK", "THINK", "EYE"):
        r = rec.recognize(retarget(lib.load(word), joe, yuxin).clip, yuxin)
        assert r.word == word, (word, r)
