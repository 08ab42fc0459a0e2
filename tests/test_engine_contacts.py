"""Engine: every source contact held, and never worse than the direct copy."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from core.model.character_builder import Measures, build_character
from core.model.characters import get_character
from core.model.kinematics import forward
from core.retarget import RetargetSettings, retarget
from core.retarget.contacts import HARM_TOL, contact_groups, group_excess, source_contacts
from core.model.skeleton import arm_dofs

OLD = RetargetSettings(all_contacts=False, do_no_harm=False)
CONTACT_SIGNS = ["HEAD", "EYE", "CHIN", "MOTHER", "EAR", "DEAF", "RECTANGLE", "HEART", "ARREST",
                 "WRITE", "CLAP", "HOUSE", "FRIEND", "SKIN", "LISTEN", "SMELL"]


def _contact_distances(source, target, clip, dof, contact=0.08):
    """Source contacts of the clip and their distances on the target for ``dof``."""
    c = source_contacts(forward(source, clip.dof).points, source.hand_length(), contact)
    P = forward(target, dof).points
    return c, np.linalg.norm(P[c.frame, c.a] - P[c.frame, c.b], axis=1)


def _harm(source, target, clip, dof, contact=0.08):
    """Per frame and contact group, the retargeted error minus the direct copy's (m)."""
    c, d = _contact_distances(source, target, clip, dof, contact)
    _, dd = _contact_distances(source, target, clip, clip.dof, contact)
    g, k = contact_groups(c), max(1.0, target.hand_length() / source.hand_length())
    return group_excess(c, g, d, clip.n_frames, k) - group_excess(c, g, dd, clip.n_frames, k)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(sign=st.sampled_from(CONTACT_SIGNS),
       stature=st.floats(1.15, 1.95), upper=st.floats(0.8, 1.2), fore=st.floats(0.8, 1.2),
       hand=st.floats(0.8, 1.3), head=st.floats(0.85, 1.35), shoulders=st.floats(0.85, 1.15),
       tilt=st.floats(-0.08, 0.08), seed=st.integers(0, 2 ** 16))
def test_retargeting_never_keeps_contacts_worse_than_the_direct_copy(
        lib, joe, sign, stature, upper, fore, hand, head, shoulders, tilt, seed):
    """Random signs (library signs with their arm angles tilted) on random proportions:
    per frame and relation, the largest amount by which a source contact pair is
    farther apart than on the source (times the ratio of hand lengths for a larger
    target hand) is never
    more than the direct copy's + 1 mm.
    (Per relation, not per pair: see core.retarget.contacts.do_no_harm.)"""
    H = stature
    tgt = build_character("Random", Measures(
        stature=H, upper_arm=0.186 * H * upper, forearm=0.146 * H * fore, hand=0.108 * H * hand,
        head_height=0.130 * H * head, shoulder_width=0.230 * H * shoulders))
    clip = lib.load(sign)
    rng = np.random.default_rng(seed)
    idx = np.concatenate([arm_dofs(s)[:7] for s in "lr"])       # shoulder, elbow, wrist
    clip.dof[:, idx] += tilt * rng.standard_normal(idx.size)       # a variant of the sign
    res = retarget(clip, joe, tgt)
    assert _harm(joe, tgt, clip, res.clip.dof).max() <= 1e-3, sign
    assert np.isfinite(res.clip.dof).all()


@pytest.mark.parametrize("gloss,gains", [("RECTANGLE", False), ("ARREST", True), ("HOUSE", False)])
def test_all_contacts_kept_together(lib, joe, gloss, gains):
    """Signs with several hand-hand contacts at once (fingertips and pads): holding
    every contact is never worse than the key pair only by more than the do-no-harm
    tolerance, and on ARREST (crossed wrists: pads and tips on the other wrist)
    keeps the worst contact better by more than 1 mm on some target."""
    clip = lib.load(gloss)
    gain = 0.0
    for name in ("Lisa", "YuXin", "Susan", "Lili"):
        tgt = get_character(name)
        c, d_old = _contact_distances(joe, tgt, clip, retarget(clip, joe, tgt, OLD).clip.dof)
        _, d_new = _contact_distances(joe, tgt, clip, retarget(clip, joe, tgt).clip.dof)
        worst_old, worst_new = (d_old - c.d).max(), (d_new - c.d).max()
        assert worst_new <= worst_old + HARM_TOL, name
        gain = max(gain, worst_old - worst_new)
    assert gain > 1e-3 or not gains


def test_do_no_harm_flags_what_it_takes_back(joe, lib):
    """A broken contact (the finger IK pulled off a pinch, here forced by an absurd
    contact distance) is taken back and flagged; without it the harm shows."""
    clip = lib.load("RECTANGLE")
    tgt = get_character("Lili")
    wide = RetargetSettings(contact=0.3)
    harmful = retarget(clip, joe, tgt, RetargetSettings(contact=0.3, do_no_harm=False))
    res = retarget(clip, joe, tgt, wide)
    assert _harm(joe, tgt, clip, harmful.clip.dof, 0.3).max() > 1e-3
    assert _harm(joe, tgt, clip, res.clip.dof, 0.3).max() <= 1e-3
    blend = np.concatenate([res.diagnostics[s]["direct_blend"] for s in "rl"])
    assert blend.min() >= 0 and blend.max() <= 1
    assert "direct_blend" in res.frame_info(0)["r"]


def test_pinches_pair_digits_not_their_own_tip_and_pad():
    """A pinch is a fingertip or pad touching one of another digit of the same hand:
    thumb and index tips touching count (each digit's tip and pad are found by the
    digit they belong to), a digit's own tip and pad do not."""
    from core.model.character import POINT_INDEX
    pts = np.arange(55 * 3, dtype=float).reshape(1, 55, 3)      # every point 1.7 m from the next
    ix = {n: POINT_INDEX[f"r_{n}"] for n in ("carpal_distal_phalanx_1_tip", "carpal_distal_phalanx_2_tip",
                                             "distal_phalanx_3_pad_pt", "carpal_distal_phalanx_3_tip")}
    for n in ix:
        pts[0, ix[n]] = [0.0, 0.0, 0.001 * len(n)]                # all four within a few millimetres
    c = source_contacts(pts, 0.18, 0.08)
    got = {tuple(sorted((int(a), int(b)))) for a, b in zip(c.a, c.b)}
    tip1, tip2, pad3, tip3 = ix.values()
    pairs = lambda *ps: {tuple(sorted(p)) for p in ps}                 # noqa: E731
    assert pairs((tip1, tip2), (tip1, tip3), (tip2, tip3), (tip1, pad3), (tip2, pad3)) == got
