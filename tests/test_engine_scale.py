"""Engine at scale: batches streamed clip by clip in bounded memory."""

import numpy as np
import pytest

from core.model.library import bundled_library
from core.retarget import RetargetSettings, retarget_batch, retarget_batch_iter
from core.retarget.pipeline import retarget_batch_iter as pipeline_iter


@pytest.fixture(scope="module")
def clips():
    lib = bundled_library()
    return [lib.load(g) for g in ("EYE", "CLAP", "HEART", "CHIN", "HELLO", "THINK")]


def test_streamed_batch_equals_the_list_form(clips):
    want = retarget_batch(clips, "Joe", "Lili")
    got = list(retarget_batch_iter(iter(clips), "Joe", "Lili"))
    assert [r.clip.gloss for r in got] == [c.gloss for c in clips]
    for a, b in zip(want, got):
        np.testing.assert_array_equal(b.clip.dof, a.clip.dof)
        np.testing.assert_array_equal(b.diagnostics["r"]["key_error"], a.diagnostics["r"]["key_error"])


def test_clips_are_read_one_block_ahead_of_the_results(clips):
    """A generator of clips is consumed block by block, not all at once."""
    pulled = []

    def source():
        for c in clips:
            pulled.append(c.gloss)
            yield c

    block = clips[0].n_frames + clips[1].n_frames      # the first two clips make a block
    it = pipeline_iter(source(), "Joe", "Susan", RetargetSettings(), block_frames=block)
    first, res = next(it)
    assert first.gloss == "EYE" and res.clip.n_frames == first.n_frames
    assert pulled == ["EYE", "CLAP", "HEART"]           # the block and the clip that closed it
    rest = [c.gloss for c, _ in it]
    assert rest == ["CLAP", "HEART", "CHIN", "HELLO", "THINK"]


def test_a_pool_started_beside_other_threads_uses_a_fork_server(tmp_path):
    """From a thread (as the GUI's batch runs) workers come from a fork server, not a
    fork of a threaded process, and the files equal a serial run's."""
    import threading

    from core.batch import run_batch
    from core.batch.runner import pool_context
    from core.model.library import load_library, write_library
    lib = bundled_library()
    five = write_library(tmp_path / "five", [lib.load(g) for g in ("EYE", "CLAP", "HEART", "CHIN")],
                         name="Four", character="Joe")
    seen = {}

    def job():
        seen["method"] = pool_context().get_start_method()
        for _ in run_batch(five, ["Jali"], tmp_path / "pool", workers=2, chunk=1):
            pass

    th = threading.Thread(target=job)
    th.start()
    th.join()
    assert seen["method"] == "forkserver"
    for _ in run_batch(five, ["Jali"], tmp_path / "serial", workers=1):
        pass
    pool, serial = (load_library(tmp_path / d / "four-jali") for d in ("pool", "serial"))
    for (_, a), (_, b) in zip(pool.clips(), serial.clips()):
        np.testing.assert_array_equal(a.dof, b.dof)
    assert len(pool) == 4


def test_the_ikpy_peer_solves_the_same_arm_as_ours():
    """The ikpy chain built from a target's bones moves the key point exactly as our
    forward kinematics does; both solvers reach a reachable goal near the direct copy."""
    pytest.importorskip("ikpy")
    from core.model.character import POINT_INDEX
    from core.model.characters import get_character
    from core.model.kinematics import forward
    from tools.bench_engine_peer import _problem, ikpy_chain, peer_row
    clip = bundled_library().load("EYE")
    lili, joe = get_character("Lili"), get_character("Joe")
    k = POINT_INDEX["r_carpal_distal_phalanx_2_tip"]
    rng = np.random.default_rng(3)
    for i in (0, 25):
        q = clip.dof[i].copy()
        pr = _problem(lili, joe, q, "r", k, np.zeros(3))
        chain = ikpy_chain(lili, "r", pr["f"])
        q[pr["ch"].dof_idx] += rng.uniform(-0.3, 0.3, 7)
        P = forward(lili, q[None])
        full = np.zeros(9)
        full[1:8] = q[pr["ch"].dof_idx]
        fk = chain.forward_kinematics(full)
        Rl = pr["Rpar"].T
        np.testing.assert_allclose(fk[:3, 3], Rl @ (P.points[0, k] - pr["S"]), atol=1e-12)
        np.testing.assert_allclose(fk[:3, :3], Rl @ P.rotations[0, pr["ch"].wrist], atol=1e-12)
    P = forward(lili, clip.dof[[10]])
    sample = [("Lili", 0, 10, "r", k, P.points[0, k] + [0.01, 0.0, 0.01])]
    row = peer_row(sample, [clip], joe, get_character)
    assert row["goals"] == 1 and row["ours_within_0.1mm"] == 1.0
    assert row["ours_solves_per_s"] > 0 and row["peer_solves_per_s"] > 0
    assert 0.9 < row["ours_mean_G"] <= 1.0
