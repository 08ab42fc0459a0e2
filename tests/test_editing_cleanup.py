"""core.editing.cleanup.preview: what a recipe changes (gaps, spikes, clamping, RMS per
joint), the same result as clean(); and `signretarget clean` printing it."""

import numpy as np
import pytest

from core.cli import main
from core.editing.cleanup import preview
from core.editing.filters import FilterError, Recipe, clean
from core.model.skeleton import dof

from conftest import sweep_clip


@pytest.fixture
def noisy(joe):
    c = sweep_clip(60)
    el, wr = dof("r_elbow_flexion"), dof("r_wrist_flexion")
    c.dof[30, el] += np.radians(25.0)                 # one spike
    c.dof[10:13, wr] = np.nan                         # a three-frame dropout
    return c, el, wr


def test_preview_counts_what_each_stage_does(joe, noisy):
    c, el, wr = noisy
    r = Recipe(fill_gaps=True, despike=True)
    p = preview(c, joe.limits, r)
    assert p.gaps_filled == 3 and p.spikes_removed >= 1
    assert np.array_equal(p.after.dof, clean(c, joe.limits, r).dof)     # what Apply makes
    assert p.max_change[1] == "r_elbow_flexion" and p.max_change[2] == 30
    assert p.max_change[0] == pytest.approx(25.0, abs=1.0)
    assert max(p.joint_rms_deg, key=p.joint_rms_deg.get) == "r_elbow"
    assert p.changed and "gaps filled: 3 frames" in p.lines()[2]
    assert np.all(np.isnan(c.dof[10:13, wr]))                            # the input is untouched


def test_missing_samples_left_alone_are_no_change(joe, noisy):
    c, el, wr = noisy
    c.dof[30, el] -= np.radians(25.0)                 # only the dropout is left
    p = preview(c, joe.limits, Recipe(trim=(0, c.n_frames - 1)))   # a recipe that keeps every frame
    assert not p.changed and p.spikes_removed == 0 and p.clamped == 0


def test_preview_of_trim_and_resample_lines_up_with_the_input(joe):
    c = sweep_clip(60)
    p = preview(c, joe.limits, Recipe(trim=(10, 49), resample_fps=c.fps * 2))
    assert p.after.n_frames == 79 and p.after_x[0] == 10 and p.after_x[-1] == pytest.approx(49)
    assert max(p.joint_rms_deg.values()) < 0.05          # slerp of a smooth sweep: almost no change
    assert not preview(c, joe.limits, Recipe()).changed


def test_bad_parameters_are_refused(joe):
    with pytest.raises(FilterError, match="odd"):
        preview(sweep_clip(30), joe.limits, Recipe(savgol=(4, 2)))


def test_clean_prints_what_changed(tmp_path, capsys):
    c = sweep_clip(60)
    c.dof[30, dof("r_elbow_flexion")] += np.radians(25.0)
    c.dof[11:14] = c.dof[10]                          # a driver's sample-and-hold: 3 gap frames
    c.save(tmp_path / "in.sgclip")
    assert main(["clean", str(tmp_path / "in.sgclip"), "-o", str(tmp_path / "out"),
                 "--fill-gaps", "--despike"]) == 0
    out = capsys.readouterr().out
    assert "gaps filled: 3 frames" in out and "largest change" in out and "r_elbow_flexion" in out
