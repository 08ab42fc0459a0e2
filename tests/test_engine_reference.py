"""Engine: refactors keep results identical.

``tests/data/engine_reference.npz`` holds every third clip of the bundled library
(source angles) and the engine's output on the five bundled targets, written by
the engine as of commit db64a3c (before the pipeline was split into stages):
per target the flat indices and values of ``retargeted - source`` where non-zero.
The reference was written on another machine: angles are compared within 1e-6 rad
(another CPU or OpenBLAS kernel rounds otherwise; docs/testing.md).
"""

from pathlib import Path

import numpy as np
import pytest

from core.model.clip import Clip
from core.retarget import RetargetSettings, retarget_batch

OFF = RetargetSettings(all_contacts=False, do_no_harm=False, avoid_torso=False, joint_acc=0.0)
REF = Path(__file__).parent / "data" / "engine_reference.npz"


@pytest.fixture(scope="module")
def ref():
    d = np.load(REF)
    cuts = np.cumsum(d["lengths"])[:-1]
    clips = [Clip(dof=q, fps=float(f), gloss=str(g))
             for q, f, g in zip(np.split(d["source"], cuts), d["fps"], d["glosses"])]
    return d, clips


@pytest.mark.cpu_sensitive
@pytest.mark.parametrize("target", ["Lisa", "Jali", "YuXin", "Susan", "Lili"])
def test_output_equals_the_reference(ref, target):
    """With the features added since (all contacts, do no harm) switched off."""
    d, clips = ref
    want = d["source"].copy().ravel()
    want[d[f"{target}_idx"]] += d[f"{target}_val"]
    got = np.concatenate([r.clip.dof for r in retarget_batch(clips, "Joe", target, OFF)]).ravel()
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-6)


def test_blocks_give_the_same_result_as_one_pass(ref):
    """retarget_batch in blocks of a few clips equals one pass over all of them."""
    from core.io.progress import run_to_end as _run
    from core.retarget.pipeline import clip_blocks, retarget_batch_steps
    _, clips = ref
    clips = clips[:8]
    assert len(list(clip_blocks(clips, 100))) > 3
    one = _run(retarget_batch_steps(clips, "Joe", "YuXin", RetargetSettings(), block_frames=10 ** 9))
    blocks = _run(retarget_batch_steps(clips, "Joe", "YuXin", RetargetSettings(), block_frames=100))
    for a, b in zip(one, blocks):
        np.testing.assert_allclose(b.clip.dof, a.clip.dof, rtol=0, atol=1e-9)
        for s in "rl":
            np.testing.assert_allclose(b.diagnostics[s]["key_error"], a.diagnostics[s]["key_error"], atol=1e-9)
        assert [[(r["relation"], r["key"], r["held_from"]) for r in f] for f in b.diagnostics["relations"]] == \
            [[(r["relation"], r["key"], r["held_from"]) for r in f] for f in a.diagnostics["relations"]]
