"""The engine bench's throughput row: an untimed warm-up, then a cold call and the median of
the repetitions after it, wall and thread CPU (what ``signretarget bench`` reports)."""

import numpy as np

from core.model.characters import get_character
from core.model.library import bundled_library
from core.retarget import retarget_batch
from tools.bench_engine import throughput, warm_up


def test_throughput_reports_the_cold_call_and_the_median_of_the_others():
    clips = [bundled_library().load(g) for g in ("CLAP", "MOTHER")]
    joe, lisa = get_character("Joe"), get_character("Lisa")
    assert warm_up(clips, joe, lisa) > 0.0
    results, row = throughput(clips, joe, lisa, reps=3)
    nf = sum(c.n_frames for c in clips)
    assert len(row["frames_per_s_reps"]) == 4
    assert row["frames_per_s_cold"] == row["frames_per_s_reps"][0]
    assert np.isclose(row["frames_per_s"], np.median(row["frames_per_s_reps"][1:]))   # an odd count
    assert np.isclose(row["seconds"], nf / row["frames_per_s"])
    assert row["frames_per_s_cpu"] > 0 and row["frames_per_s_cold_cpu"] > 0
    # the results are those of a plain call (the timing changes nothing)
    for a, b in zip(results, retarget_batch(clips, joe, lisa)):
        assert np.array_equal(a.clip.dof, b.clip.dof)
