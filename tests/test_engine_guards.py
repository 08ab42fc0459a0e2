"""Engine: the torso guard keeps hands and forearms out of the target's chest."""

from pathlib import Path

import numpy as np
import pytest

from core.evaluation.penetration import penetration
from core.model.volumes import torso_box
from core.model.characters import get_character
from core.model.kinematics import forward
from core.model.library import load_library
from core.model.skeleton import JOINT_INDEX
from core.retarget import RetargetSettings, retarget
from core.retarget.guards import FOREARM_SAMPLES, torso_depth

OFF = RetargetSettings(avoid_torso=False)
ON = RetargetSettings()


def _forearm_depth(character, q):
    """(N,) deepest forearm sample of either arm inside the character's chest, metres."""
    P = forward(character, q)
    v = JOINT_INDEX["vl1"]
    parts = []
    for s in "rl":
        E, W = P.positions[:, JOINT_INDEX[f"{s}_elbow"]], P.positions[:, JOINT_INDEX[f"{s}_wrist"]]
        parts.append(E[:, None] + np.array(FOREARM_SAMPLES)[:, None] * (W - E)[:, None])
    centre, half = torso_box(character)
    return torso_depth(np.concatenate(parts, 1), P.positions[:, v], P.rotations[:, v], centre, half)


def test_solved_forearm_stays_out_of_the_chest(lib, joe):
    """CLAP on the child Lili: holding the clap pushes the forearm 11 mm into the chest
    without the guard; with it, no deeper than the source's (0) + 2 mm slack."""
    clip, lili = lib.load("CLAP"), get_character("Lili")
    src = _forearm_depth(joe, clip.dof)
    off = _forearm_depth(lili, retarget(clip, joe, lili, OFF).clip.dof)
    res = retarget(clip, joe, lili, ON)
    on = _forearm_depth(lili, res.clip.dof)
    assert (off - src).max() > 0.008
    assert (on - src).max() <= 0.0025
    for s in "rl":                                   # the clap itself is still held
        ke = res.diagnostics[s]["key_error"]
        assert np.nanmax(np.r_[ke, 0]) <= 1e-4


@pytest.mark.parametrize("gloss,target", [("CHEST-UPPER-R-INDEX-TIP", "YuXin"),
                                          ("NEAR-CHEST-MIDDLE", "Lili")])
def test_direct_copy_in_the_chest_gets_a_goal_out_of_it(joe, gloss, target):
    """Signs at the chest, which no hand-head or hand-hand constraint moves: the direct
    copy puts the fingertip 10-13 mm deeper into a child's chest than Joe's is in his;
    the hand is taken out to the source's depth (+ 2 mm), flagged ``out_of_chest``."""
    clip = load_library(Path(__file__).resolve().parents[1] / "resources" / "library_large").load(gloss)
    tgt = get_character(target)
    src = penetration(joe, forward(joe, clip.dof))["torso"]
    direct = penetration(tgt, forward(tgt, clip.dof))["torso"]
    res = retarget(clip, joe, tgt, ON)
    after = penetration(tgt, forward(tgt, res.clip.dof))["torso"]
    assert (direct - src).max() > 0.008
    assert (after - src).max() <= 0.0025
    flagged = res.diagnostics["r"]["out_of_chest"] | res.diagnostics["l"]["out_of_chest"]
    assert flagged.any() and not (retarget(clip, joe, tgt, OFF).diagnostics["r"]["out_of_chest"]).any()
    for s in "rl":
        d = res.diagnostics[s]
        assert np.all(d["key_error"][d["out_of_chest"]] <= 1e-4)
