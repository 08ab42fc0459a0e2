"""Incremental retargeting (core.retarget.incremental): the spliced result of an
edit equals a full retarget of the edited clip, bit for bit."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from core.model.characters import bundled_names, get_character
from core.model.clip import Clip, ContactPin
from core.model.library import bundled_library
from core.retarget import retarget
from core.retarget.api import RetargetSettings
from core.retarget.incremental import edited_frames, reach, retarget_update
from core.retarget.weights import ARRAY_FIELDS

JOE = get_character("Joe")


def differences(x, y) -> list:
    """Everything in which two RetargetResults differ (empty: bit for bit equal)."""
    out = []
    if not np.array_equal(x.clip.dof, y.clip.dof):
        out.append(("dof", np.nonzero(np.any(x.clip.dof != y.clip.dof, axis=1))[0].tolist()))
    dx, dy = x.diagnostics, y.diagnostics
    for s in "rl":
        out += [(s, k) for k, v in dx[s].items() if not np.array_equal(v, dy[s][k], equal_nan=True)]
    out += [k for k in dx if k.endswith("key_vector_error")
            and not np.array_equal(dx[k], dy[k], equal_nan=True)]
    for rel, t in dx["tracks"].items():
        out += [("track", rel, f) for f in ARRAY_FIELDS
                if not np.array_equal(getattr(t, f), getattr(dy["tracks"][rel], f), equal_nan=True)]
    out += [k for k in ("relations", "pin_warnings") if dx[k] != dy[k]]
    if not np.array_equal(dx["invalid_input"], dy["invalid_input"]):
        out.append("invalid_input")
    for s in "rl":
        out += [("trace", s, k) for k in ("chain_elbow", "hard", "x")
                if not np.array_equal(x.trace[s][k], y.trace[s][k], equal_nan=True)]
    if not np.array_equal(x.trace["q_arms"], y.trace["q_arms"]):
        out.append("q_arms")
    if x.clip.provenance != y.clip.provenance or x.clip.character != y.clip.character:
        out.append("provenance")
    return out


def edit(clip, rng, nan=False):
    """The clip with 1-5 DOF changed over 1-6 frames at a random place."""
    a = int(rng.integers(0, clip.n_frames))
    b = min(clip.n_frames - 1, a + int(rng.integers(0, 6)))
    d = clip.dof.copy()
    cols = rng.choice(70, size=int(rng.integers(1, 6)), replace=False)
    d[a:b + 1, cols] += rng.normal(0.0, 0.4, size=(b - a + 1, cols.size))
    if nan:
        d[b] = np.nan
    return clip.copy(dof=d)


def check(clip, target, rng, settings=None, nan=False):
    new = edit(clip, rng, nan)
    prev = retarget(clip, JOE, target, settings)
    up = retarget_update(prev, new, JOE, target, edited_frames(clip, new), settings)
    assert up.full == ""
    assert differences(up.result, retarget(new, JOE, target, settings)) == []
    return up


@pytest.mark.cpu_sensitive
def test_random_edits_on_bundled_words_equal_a_full_retarget():
    lib, rng = bundled_library(), np.random.default_rng(7)
    words, targets = lib.glosses(), bundled_names()
    for k in range(12):
        clip = lib.load(words[int(rng.integers(len(words)))])
        up = check(clip, get_character(targets[k % len(targets)]), rng, nan=k == 5)
        assert up.frames[0] <= up.frames[1]


@pytest.mark.parametrize("long", [False, True])
def test_a_chain_of_updates_stays_equal_to_a_full_retarget(long):
    """Each update starts from the previous one (as in the editor, where the frame-by-frame
    stages are kept from update to update and only the edited frames redone)."""
    rng = np.random.default_rng(21 if long else 22)
    clip = long_clip(rng) if long else bundled_library().load("CHIN")
    target = get_character("Lili")
    res = retarget(clip, JOE, target)
    for k in range(6):
        new = edit(clip, rng, nan=k == 3)
        up = retarget_update(res, new, JOE, target, edited_frames(clip, new))
        assert up.full == "" and differences(up.result, retarget(new, JOE, target)) == []
        assert "frames" in up.result.trace
        clip, res = new, up.result


def long_clip(rng, n_words=6):
    lib = bundled_library()
    words = lib.glosses()
    parts = [lib.load(words[int(rng.integers(len(words)))]) for _ in range(n_words)]
    return Clip(dof=np.concatenate([p.dof for p in parts]), fps=30.0, character="Joe", gloss="LONG")


@pytest.mark.parametrize("smooth", [True, False])
def test_edits_in_a_long_clip_recompute_a_window_only(smooth):
    rng = np.random.default_rng(11 if smooth else 12)
    clip = long_clip(rng)
    st = RetargetSettings(smooth=smooth)
    R = reach(st, clip.fps, clip.n_frames)
    for name in ("Lisa", "Jali"):
        up = check(clip, get_character(name), rng, st)
        lo, hi = up.window
        assert hi - lo + 1 < clip.n_frames                   # not the whole clip
        assert up.frames[1] - up.frames[0] <= 5 + 2 * (R.front + R.fingers + R.no_harm) + 2 * R.follow \
            + 4 * R.joints


def test_reach_follows_the_settings():
    st = RetargetSettings()
    r = reach(st, 30.0, 60)
    assert (r.ramp, r.front, r.fingers, r.no_harm, r.joints) == (3, 13, 6, 18, 10)
    assert reach(RetargetSettings(joint_acc=0.0), 30.0, 60).front == 6
    assert (reach(RetargetSettings(), 30.0, 60).front, reach(RetargetSettings(), 30.0, 60).joints) == (13, 10)
    assert reach(st, 100.0, 60).ramp == 10
    r0 = reach(RetargetSettings(ramp=0.0, do_no_harm=False, all_contacts=False), 30.0, 60)
    assert (r0.front, r0.fingers, r0.no_harm) == (0, 0, 0)


def test_a_pin_with_frames_outside_the_window_keeps_its_number():
    rng = np.random.default_rng(3)
    clip = long_clip(rng)
    clip.pins = [ContactPin("r_carpal_distal_phalanx_2_tip", "menton_pt", 5, 30, name="early"),
                 ContactPin("r_carpal_distal_phalanx_2_tip", "pronasale_pt", 150, 170, name="late")]
    up = check(clip, get_character("Lisa"), np.random.default_rng(4))
    assert up.result.diagnostics["pin_warnings"] == []
    assert up.window[0] > 30 or up.window[1] < 150       # a pin lies outside the window


def test_nothing_changed_gives_the_previous_result():
    clip = bundled_library().load("HELLO")
    prev = retarget(clip, JOE, "Lisa")
    assert retarget_update(prev, clip, JOE, "Lisa", edited_frames(clip, clip.copy())).result is prev


def test_what_cannot_be_spliced_is_retargeted_whole():
    clip = bundled_library().load("HELLO")
    prev = retarget(clip, JOE, "Lisa")
    pinned = clip.copy(pins=[ContactPin("r_carpal_distal_phalanx_2_tip", "menton_pt", 3, 9)])
    cases = [(prev, pinned, None, "the pins changed"),
             (replace(prev, trace=None), clip, None, "no previous result with a trace"),
             (prev, clip, RetargetSettings(alpha=0.7), "other settings")]
    for old, new, st, why in cases:
        up = retarget_update(old, new, JOE, "Lisa", (2, 3), st)
        assert up.full == why
        assert differences(up.result, retarget(new, JOE, "Lisa", st)) == []
    assert retarget_update(prev, clip, JOE, "Jali", (2, 3)).full == "other characters"


def test_edited_frames():
    clip = bundled_library().load("HELLO")
    new = clip.copy(dof=clip.dof.copy())
    assert edited_frames(clip, new) is None
    new.dof[4, 10] += 0.1
    new.dof[9, 3] = np.nan
    assert edited_frames(clip, new) == (4, 9)
    with pytest.raises(ValueError, match="frame count"):
        edited_frames(clip, clip.copy(dof=clip.dof[:-1]))
    with pytest.raises(ValueError, match="pins"):
        edited_frames(clip, clip.copy(pins=[ContactPin("r_carpal_distal_phalanx_2_tip", "menton_pt", 1, 2)]))
