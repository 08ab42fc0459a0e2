"""Engine: contact pins that name a user point of the source character (extra_points):
held on every target, the point carried onto targets that lack it; also in batches."""

import numpy as np
import pytest

from core.model.character import POINT_INDEX, ExtraPoint
from core.model.characters import bundled_names, get_character
from core.model.clip import ContactPin
from core.model.kinematics import forward
from core.retarget import retarget, retarget_batch
from core.retarget.pins import carry_point, check_pins, point_names, with_pin_points

TARGETS = [n for n in bundled_names() if n != "Joe"]
TIP = "r_carpal_distal_phalanx_2_tip"


@pytest.fixture(scope="module")
def joe_mole():
    """Joe with a user point on the right cheek, 3 cm out from the chin point."""
    joe = get_character("Joe").copy()
    off = joe.point_offset[POINT_INDEX["menton_pt"]] + np.array([-0.03, 0.02, 0.0])
    joe.extra_points = [ExtraPoint("mole", "skullbase", tuple(off)),
                        ExtraPoint("elbow_patch", "r_elbow", (0.0, -0.1, 0.02))]
    return joe


def _dist(ch, dof, a, b):
    P = forward(ch, dof).points
    names = point_names(ch)
    return np.linalg.norm(P[:, names.index(a)] - P[:, names.index(b)], axis=1)


def test_pin_on_a_user_point_is_held_on_every_target(lib, joe_mole):
    clip = lib.load("CHIN")
    clip.pins = [ContactPin(TIP, "mole", 12, 30, 1.0, "tip on the mole")]
    src_ext, _ = with_pin_points(clip.pins, joe_mole, get_character("Lisa"))
    src = _dist(src_ext, clip.dof, TIP, "mole")[12:31]
    worst_without = 0.0
    for name in TARGETS:
        tgt = get_character(name)
        res = retarget(clip, joe_mole, tgt)
        assert res.diagnostics["pin_warnings"] == []
        _, tgt_ext = with_pin_points(clip.pins, joe_mole, tgt)
        got = _dist(tgt_ext, res.clip.dof, TIP, "mole")[12:31]
        assert np.abs(got - src).max() < 1e-3, name
        plain = retarget(lib.load("CHIN"), joe_mole, tgt)
        worst_without = max(worst_without,
                            np.abs(_dist(tgt_ext, plain.clip.dof, TIP, "mole")[12:31] - src).max())
        rel = [r for r in res.frame_info(20)["relations"] if r["kind"] == "pin"]
        assert rel[0]["key"] == [TIP, "mole"] and rel[0]["pin"] == "tip on the mole"
    assert worst_without > 2e-3          # without the pin the user point is not held


def test_the_target_s_own_user_point_wins_and_others_are_carried(joe_mole):
    lisa = get_character("Lisa").copy()
    lisa.extra_points = [ExtraPoint("mole", "skullbase", (0.01, 0.0, 0.09))]
    pins = [ContactPin(TIP, "mole", 0, 5)]
    s, t = with_pin_points(pins, joe_mole, lisa)
    assert point_names(s)[55:] == point_names(t)[55:] == ("mole",)
    assert len(s.point_joint) == len(t.point_joint) == 56
    assert np.allclose(t.point_offset[55], (0.01, 0.0, 0.09))
    jali = get_character("Jali")
    _, t2 = with_pin_points(pins, joe_mole, jali)
    assert np.allclose(t2.point_offset[55], carry_point(joe_mole.extra_points[0], joe_mole, jali))
    s3, t3 = with_pin_points(pins, s, t)                                # already there: unchanged
    assert s3 is s and t3 is t
    assert with_pin_points([ContactPin(TIP, "menton_pt", 0, 5)], joe_mole, jali)[0] is joe_mole


def test_user_point_not_on_a_hand_or_the_head_is_a_warning(joe_mole):
    pins = [ContactPin("elbow_patch", "menton_pt", 0, 5, name="elbow"),
            ContactPin(TIP, "no_such_point", 0, 5, name="ghost")]
    s, _ = with_pin_points(pins, joe_mole, get_character("Lisa"))
    held, _, warnings = check_pins(pins, 10, s)
    assert len(held) == 1 and held[0].name == "elbow"              # the forearm counts as the hand
    assert warnings == ["pin ghost: unknown point 'no_such_point'"]
    torso = joe_mole.copy(extra_points=[ExtraPoint("belly", "vl1", (0.0, 0.0, 0.1))])
    s2, _ = with_pin_points([ContactPin(TIP, "belly", 0, 5, name="b")], torso, get_character("Lisa"))
    _, _, w2 = check_pins([ContactPin(TIP, "belly", 0, 5, name="b")], 10, s2)
    assert w2 == ["pin b: user point 'belly' is on neither a hand nor the head"]


def test_batch_holds_user_point_pins_like_one_clip(lib, joe_mole):
    a, b = lib.load("CHIN"), lib.load("EYE")
    a.pins = [ContactPin(TIP, "mole", 12, 30, 1.0, "m")]
    lisa = get_character("Lisa")
    one = retarget(a, joe_mole, lisa)
    both = retarget_batch([a, b], joe_mole, lisa)
    assert np.allclose(both[0].clip.dof, one.clip.dof, atol=1e-9)
    assert [r["key"] for r in both[0].frame_info(20)["relations"] if r["kind"] == "pin"] == [[TIP, "mole"]]
