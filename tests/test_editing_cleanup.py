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


# ---- contacts through the cleanup (issue 24) ------------------------------------------------
def _raw(gloss):
    from core.io.resources import library_dir
    from core.model.library import load_library
    return load_library(library_dir() / "raw").load(gloss)


@pytest.mark.parametrize("gloss", ["EYE", "NOSE", "RECTANGLE"])
def test_cleanup_keeps_the_contacts_and_reports_their_distances(gloss, joe):
    """A 6 Hz low-pass on the raw capture moves the source's contacts apart; with the
    hold (on by default) the contact distances on the contact frames stay as before, and
    the summary says both."""
    from dataclasses import replace
    from core.editing.cleanup import preview
    from core.editing.filters import Recipe
    clip = _raw(gloss)
    r = Recipe(fill_gaps=True, lowpass_hz=6.0)
    assert r.keep_contacts
    kept = preview(clip, joe.limits, r, joe)
    loose = preview(clip, joe.limits, replace(r, keep_contacts=False), joe)
    k, lo = kept.contacts, loose.contacts
    assert k.rows > 0 and k.rows == lo.rows and k.before_cm == pytest.approx(lo.before_cm)
    assert lo.after_max_cm > lo.before_max_cm + 0.1          # the filter moved them apart
    assert k.after_cm == pytest.approx(k.before_cm, abs=1e-6)  # the hold keeps them
    assert k.after_max_cm == pytest.approx(k.before_max_cm, abs=1e-6)
    line = [x for x in kept.lines() if x.startswith("contacts on")]
    assert len(line) == 1 and "cm before" in line[0] and line[0].endswith("(kept)")
    # the hold is local: away from the contacts the motion is the filtered one
    far = np.ones(clip.n_frames, bool)
    from core.editing.contacts import contact_rows
    for f in contact_rows(clip, joe).frame:
        far[max(f - 6, 0):f + 7] = False
    if far.any():
        assert np.allclose(kept.after.dof[far], loose.after.dof[far])


def test_the_hold_is_exact_on_contact_frames(joe):
    from core.editing.contacts import contact_rows, distances
    from core.editing.filters import Recipe, clean, fill_gaps
    clip = fill_gaps(_raw("TONGUE"))
    rows = contact_rows(clip, joe)
    big = np.full_like(joe.limits, 0.0)
    big[:, 0], big[:, 1] = -10.0, 10.0                     # no clamping in the way
    out = clean(clip, big, Recipe(lowpass_hz=4.0, savgol=(7, 2)), joe)
    assert rows.size > 0
    assert np.allclose(distances(out, joe, rows.frame, rows.a, rows.b), rows.d, atol=1e-12)
    off = clean(clip, big, Recipe(lowpass_hz=4.0, savgol=(7, 2), keep_contacts=False), joe)
    assert not np.allclose(distances(off, joe, rows.frame, rows.a, rows.b), rows.d, atol=1e-4)


def test_clean_cli_keeps_contacts_unless_told(tmp_path, capsys):
    from core.cli import main
    from core.model.clip import load_clip
    _raw("EYE").save(tmp_path / "eye.sgclip")
    assert main(["clean", str(tmp_path / "eye.sgclip"), "-o", str(tmp_path / "kept"),
                 "--fill-gaps", "--lowpass", "6"]) == 0
    kept = capsys.readouterr().out
    assert main(["clean", str(tmp_path / "eye.sgclip"), "-o", str(tmp_path / "loose"),
                 "--fill-gaps", "--lowpass", "6", "--no-keep-contacts"]) == 0
    loose = capsys.readouterr().out
    line = lambda out: next(x for x in out.splitlines() if x.startswith("contacts on"))  # noqa: E731
    assert line(kept).endswith("(kept)") and not line(loose).endswith("(kept)")
    assert "- right eye" in line(loose)
    assert not np.allclose(load_clip(tmp_path / "kept.sgclip").dof, load_clip(tmp_path / "loose.sgclip").dof)
