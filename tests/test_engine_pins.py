"""Engine: user contact pins as constraints; held_from / d1_own in the diagnostics."""

import numpy as np
import pytest

from core.model.character import POINT_INDEX
from core.model.characters import bundled_names, get_character
from core.model.clip import ContactPin
from core.model.kinematics import forward
from core.retarget import retarget, retarget_batch
from core.retarget.pins import check_pins, classify

TARGETS = [n for n in bundled_names() if n != "Joe"]
THUMB, CHIN = "r_carpal_distal_phalanx_1_tip", "menton_pt"
R_PALM, L_PALM = "r_palm_centre_pt", "l_palm_centre_pt"


def _dist(ch, dof, a, b):
    P = forward(ch, dof).points
    return np.linalg.norm(P[:, POINT_INDEX[a]] - P[:, POINT_INDEX[b]], axis=1)


def _pinned(lib, gloss, a, b, start, end, name="pin"):
    c = lib.load(gloss)
    c.pins = [ContactPin(a=a, b=b, start=start, end=end, name=name)]
    return c


@pytest.mark.parametrize("gloss,a,b,start,end", [
    ("CHIN", THUMB, CHIN, 16, 26),          # not the key pair: the index tip is on the chin
    ("HEART", THUMB, "l_carpal_distal_phalanx_1_tip", 16, 22),   # not the key pair (index tips)
])
def test_pin_keeps_its_distance_on_every_target(lib, joe, gloss, a, b, start, end):
    clip = _pinned(lib, gloss, a, b, start, end)
    src = _dist(joe, clip.dof, a, b)[start:end + 1]
    worst_without = 0.0
    for name in TARGETS:
        tgt = get_character(name)
        res = retarget(clip, joe, tgt)
        got = _dist(tgt, res.clip.dof, a, b)[start:end + 1]
        assert np.abs(got - src).max() < 1e-3, name
        plain = retarget(lib.load(gloss), joe, tgt)
        worst_without = max(worst_without, np.abs(_dist(tgt, plain.clip.dof, a, b)[start:end + 1] - src).max())
        for i in range(start, end + 1):
            rels = [r for r in res.frame_info(i)["relations"] if r["kind"] == "pin"]
            assert len(rels) == 1 and rels[0]["key"] == [a, b]
            assert rels[0]["pin"] == "pin" and rels[0]["held_from"] is None and rels[0]["weight"] == 1.0
    assert worst_without > 2e-3     # without the pin the pair is not held: the pin did it


def test_pin_fades_in_and_out_with_the_ramp(lib, joe):
    clip = _pinned(lib, "GOOD", THUMB, CHIN, 15, 20)     # a sign away from the head
    res = retarget(clip, joe, "Lisa")
    t = res.diagnostics["tracks"]["r-head"]
    r = 2 * int(round(0.1 * clip.fps))      # the ramp reaches 2 x ramp x fps frames out
    assert t.pinned[15:21].all() and (t.held_from[15:21] == -1).all() and (t.weight[15:21] == 1).all()
    # frames just before and after take its pair, held from its first / last frame, fading
    assert (t.held_from[15 - r:15] == 15).all() and (t.held_from[21:21 + r] == 20).all()
    assert np.all(np.diff(t.weight[15 - r:16]) > 0) and np.all(np.diff(t.weight[20:21 + r]) < 0)
    assert not t.pinned[:15 - r].any() and not t.pinned[21 + r:].any()
    after = 21
    rel = [x for x in res.frame_info(after)["relations"] if x["kind"] == "pin"][0]
    assert rel["held_from"] == 20
    d_own = _dist(joe, clip.dof, THUMB, CHIN)[after]
    assert rel["d1_own"] == pytest.approx(d_own)
    assert (res.diagnostics["r"]["key_error"][15:21] < 1e-4).all()


def test_held_from_marks_borrowed_pairs(lib, joe):
    """Frames that only the ramp made active name the frame whose pair they borrowed."""
    res = retarget(lib.load("CHIN"), joe, "YuXin")
    t = res.diagnostics["tracks"]["r-head"]
    borrowed = np.nonzero(t.held_from >= 0)[0]
    assert borrowed.size
    for i in borrowed:
        j = t.held_from[i]
        assert t.held_from[j] == -1 and t.key_a[i] == t.key_a[j] and t.key_b[i] == t.key_b[j]
        info = [x for x in res.frame_info(int(i))["relations"] if x["relation"] == "r-head"][0]
        assert info["held_from"] == j and info["kind"] == "key"
    own = [x for f in res.diagnostics["relations"] for x in f if x["held_from"] is None]
    assert own and all(x["d1_own"] == pytest.approx(x["d1"]) for x in own)


def test_pins_in_a_batch_equal_pins_clip_by_clip(lib, joe):
    clips = [lib.load("HEAD"), _pinned(lib, "CLAP", R_PALM, L_PALM, 16, 22, name=""),
             _pinned(lib, "CHIN", THUMB, CHIN, 16, 60)]          # end beyond the clip: clamped
    batch = retarget_batch(clips, joe, "Susan")
    for c, b in zip(clips, batch):
        one = retarget(c, joe, "Susan")
        np.testing.assert_allclose(b.clip.dof, one.clip.dof, atol=1e-9)
        assert b.diagnostics["relations"] == one.diagnostics["relations"]
        for rel in ("hands", "r-head", "l-head"):
            np.testing.assert_array_equal(b.diagnostics["tracks"][rel].held_from,
                                          one.diagnostics["tracks"][rel].held_from)
            np.testing.assert_array_equal(b.diagnostics["tracks"][rel].pin, one.diagnostics["tracks"][rel].pin)
    assert any(x.get("pin") == "0" for f in batch[1].diagnostics["relations"] for x in f)


def test_pins_that_cannot_be_held_are_skipped_with_a_warning(lib, joe):
    clip = lib.load("CHIN")
    clip.pins = [ContactPin(a="r_carpal_distal_phalanx_1_tip", b="r_carpal_distal_phalanx_2_tip", start=0, end=5),
                 ContactPin(a="menton_pt", b="glabella_pt", start=0, end=5),
                 ContactPin(a="nope", b="menton_pt", start=0, end=5),
                 ContactPin(a=THUMB, b=CHIN, start=30, end=10),
                 ContactPin(a=THUMB, b=CHIN, start=3, end=8, weight=float("nan"))]
    res = retarget(clip, joe, "Lili")
    plain = retarget(lib.load("CHIN"), joe, "Lili")
    assert len(res.diagnostics["pin_warnings"]) == 5
    assert all(isinstance(w, str) and "\n" not in w for w in res.diagnostics["pin_warnings"])
    np.testing.assert_array_equal(res.clip.dof, plain.clip.dof)


def test_classify_orders_points():
    assert classify(ContactPin(a=CHIN, b=THUMB, start=0, end=1))[0] == "r-head"
    rel, a, b = classify(ContactPin(a=L_PALM, b=R_PALM, start=0, end=1))
    assert rel == "hands" and a == POINT_INDEX[R_PALM] and b == POINT_INDEX[L_PALM]
    ok, index, warn = check_pins([ContactPin(a=L_PALM, b=R_PALM, start=-4, end=99, weight=3)], 10)
    assert (ok[0].start, ok[0].end, ok[0].weight, ok[0].name, index, warn) == (0, 9, 1.0, "0", [0], [])
