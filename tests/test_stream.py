"""The single-frame streaming path gives the clip path's results, without clips."""

import numpy as np
import pytest

from core.model.clip import Clip
from core.retarget import RetargetSettings, kernel
from core.retarget.arms import Context
from core.retarget.pipeline import retarget_steps
from core.retarget.stream import StreamRetargeter


def _run(gen):
    while True:
        try:
            next(gen)
        except StopIteration as stop:
            return stop.value


def _frames(lib, glosses):
    return np.concatenate([lib.load(g).dof for g in glosses])


def _same_relations(a, b, atol):
    """Relation dicts equal: names, points and kinds exactly, numbers within atol."""
    assert len(a) == len(b)
    for ra, rb in zip(a, b):
        assert ra.keys() == rb.keys()
        for k, v in rb.items():
            if isinstance(v, float):
                assert abs(ra[k] - v) <= atol, (k, ra[k], v)
            else:
                assert ra[k] == v, k


def _compare_with_clip_path(lib, joe, target, frames, atol):
    st = RetargetSettings(g_good=0.95)
    sr = StreamRetargeter(joe, target, st)
    ctx, state = Context(sr.source, sr.target, st), {}
    for i, q in enumerate(frames):
        got = sr.step(q).copy()
        res = _run(retarget_steps(Clip(dof=q[None], fps=100.0), joe, target, st, state, ctx))
        np.testing.assert_allclose(got, res.clip.dof[0], rtol=0, atol=atol, err_msg=str(i))
        if i % 7 == 0:
            a, b = sr.frame_info(), res.frame_info(0)
            _same_relations(a["relations"], b["relations"], atol)
            for s in "rl":
                for k, v in b[s].items():
                    np.testing.assert_allclose(a[s][k], v, rtol=0, atol=atol, err_msg=f"{i} {s} {k}")


@pytest.mark.parametrize("target", ["Lisa", "YuXin", "Lili"])
def test_stream_equals_the_one_frame_clip_path(lib, joe, target):
    """Frame by frame the angles and diagnostics of retargeting each frame as a
    one-frame clip with the stream state carried (the clip path), bit for bit: both
    run the compiled forward kinematics."""
    frames = _frames(lib, ["MOTHER", "CLAP", "HESITATE", "RECTANGLE"])[::2]
    _compare_with_clip_path(lib, joe, target, frames, 0.0)


@pytest.mark.cpu_sensitive
def test_stream_on_the_numpy_reference_is_the_clip_path_bit_for_bit(lib, joe):
    old = kernel.set_backend("numpy")
    try:
        _compare_with_clip_path(lib, joe, "Lili", _frames(lib, ["CLAP", "HESITATE"])[::3], 0.0)
    finally:
        kernel.set_backend(old)


def test_stream_makes_no_clips_and_no_diagnostics(lib, joe, monkeypatch):
    sr = StreamRetargeter(joe, "Susan")
    frames = _frames(lib, ["EYE"])

    def forbidden(*a, **k):
        raise AssertionError("the streaming path made a clip")

    monkeypatch.setattr(Clip, "__init__", forbidden)
    monkeypatch.setattr(Clip, "copy", forbidden)
    for q in frames[:10]:
        out = sr.step(q)
        assert out.shape == (70,) and np.isfinite(out).all()
    assert "relations" not in sr._job.diag          # computed only when asked for
    monkeypatch.undo()
    info = sr.frame_info()
    assert info["frame"] == 0 and "relations" in info and "r" in info


def test_bad_frames_hold_the_last_valid_one(lib, joe):
    frames = _frames(lib, ["HEAD"])
    sr = StreamRetargeter(joe, "Lili")
    for q in frames[:5]:
        last = sr.step(q).copy()
    bad = frames[5].copy()
    bad[3] = np.nan
    held = sr.step(bad)
    assert sr.invalid and np.isfinite(held).all()
    ref = StreamRetargeter(joe, "Lili")
    for q in frames[:5]:
        ref.step(q)
    assert np.allclose(held, ref.step(frames[4]), atol=1e-9) and np.allclose(held, last, atol=0.05)
    assert sr.frame_info()["frame"] == 0
    sr.step(frames[6])
    assert not sr.invalid


def test_direct_method_and_reset(lib, joe):
    q = _frames(lib, ["EAR"])[3]
    sr = StreamRetargeter(joe, "Jali", RetargetSettings(method="direct"))
    assert np.array_equal(sr.step(q), q) and sr.frame_info() == {}
    sr = StreamRetargeter(joe, "Jali")
    sr.step(q)
    assert sr.state
    sr.reset()
    assert sr.state == {} and sr.frame_info() == {}


def test_bench_row_times_the_path_and_its_peer(lib, joe):
    """The bench's streaming row: wall and thread CPU p50 / p99 / max of the compiled
    path and of its numpy-kinematics peer, on the same frames."""
    from tools.bench_engine_stream import format_stream, stream_row
    row = stream_row(joe, "Lisa", _frames(lib, ["EYE"])[:30])
    assert row["target"] == "Lisa" and row["frames"] == 30
    keys = ("p50_ms", "p99_ms", "max_ms", "cpu_p50_ms", "cpu_p99_ms", "cpu_max_ms")
    for r in (row, row["reference"]):
        assert all(0 < r[k] < 1000 for k in keys[:3])         # wall time
        assert all(0 <= r[k] < 1000 for k in keys[3:])        # thread CPU time: coarse on some platforms
        assert r["p50_ms"] <= r["p99_ms"] <= r["max_ms"] and r["cpu_p50_ms"] <= r["cpu_p99_ms"] <= r["cpu_max_ms"]
    assert row["speedup_p50"] > 0 and len(format_stream(row)) == 4
