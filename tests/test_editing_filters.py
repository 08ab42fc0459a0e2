"""core.editing.filters and `signretarget clean`: measured noise reduction, no phase lag,
spikes and gaps removed, rotations resampled on the sphere, the raw library cleaned."""

import json

import numpy as np
import pytest

from conftest import sweep_clip
from core.model.clip import Clip, load_clip
from core.editing import filters as F
from core.model.skeleton import N_DOF, dof, hand_dofs

FPS = 60.0
EL = dof("r_elbow_flexion")


def noisy(n=240, sigma=np.radians(2.0), seed=0):
    """A 1 Hz plus 0.4 Hz motion on the right elbow, with white noise."""
    t = np.arange(n) / FPS
    truth = np.radians(60.0) + np.radians(30.0) * np.sin(2 * np.pi * 1.0 * t) \
        + np.radians(15.0) * np.sin(2 * np.pi * 0.4 * t + 1.0)
    q = np.zeros((n, N_DOF))
    q[:, EL] = truth + np.random.default_rng(seed).normal(scale=sigma, size=n)
    return Clip(dof=q, fps=FPS), truth


def rms(a):
    return float(np.sqrt(np.mean(a ** 2)))


def lag_frames(x, y):
    """The lag of y behind x (frames, sub-frame by parabolic peak fit) from the cross-correlation."""
    x, y = x - x.mean(), y - y.mean()
    c = np.correlate(y, x, mode="full")
    k = int(np.argmax(c))
    d = 0.5 * (c[k - 1] - c[k + 1]) / (c[k - 1] - 2 * c[k] + c[k + 1])
    return k + d - (len(x) - 1)


@pytest.mark.parametrize("fn", [lambda c: F.lowpass(c, 4.0), lambda c: F.savgol(c, 15, 3)],
                         ids=["lowpass", "savgol"])
def test_smoothing_reduces_noise_without_lag(fn):
    clip, truth = noisy()
    out = fn(clip)
    before, after = rms(clip.dof[:, EL] - truth), rms(out.dof[:, EL] - truth)
    assert after < 0.5 * before, (before, after)
    assert abs(lag_frames(truth, out.dof[:, EL])) < 0.05
    assert np.array_equal(clip.dof[:, EL], noisy()[0].dof[:, EL])      # input untouched


def test_causal_filter_would_lag():
    """The lag measure can fail: a one-way Butterworth lags by frames."""
    from scipy.signal import butter, lfilter
    clip, truth = noisy()
    b, a = butter(4, 4.0 / (FPS / 2))
    assert lag_frames(truth, lfilter(b, a, clip.dof[:, EL] - truth[0]) + truth[0]) > 2


def test_despike_removes_spikes_and_keeps_the_rest():
    clip, truth = noisy(sigma=np.radians(0.3))
    spikes = [30, 31, 100, 170]
    clip.dof[spikes, EL] += np.radians([25.0, 25.0, -30.0, 20.0])
    out = F.despike(clip)
    assert np.degrees(np.abs(out.dof[spikes, EL] - truth[spikes])).max() < 2.0
    keep = np.setdiff1d(np.arange(clip.n_frames), spikes)
    changed = np.flatnonzero(out.dof[keep, EL] != clip.dof[keep, EL])
    assert changed.size < 0.05 * keep.size


def test_fill_gaps_nan_listed_and_held():
    clip, truth = noisy(sigma=0.0)
    clip.dof[50:53] = np.nan
    clip.dof[80:83] = clip.dof[79]               # sample-and-hold
    clip.extra = {"raw": {"dropped_frames": [120]}}
    clip.dof[120] = 0.0
    assert F.gap_frames(clip).tolist() == [50, 51, 52, 80, 81, 82, 120]
    out = F.fill_gaps(clip)
    assert np.all(np.isfinite(out.dof))
    assert np.degrees(np.abs(out.dof[:, EL] - truth)).max() < 1.0    # slerp: linear across a gap
    with pytest.raises(F.FilterError):
        F.lowpass(clip, 4.0)                     # NaN: fill first


def test_long_holds_are_not_gaps():
    c = sweep_clip(30)
    c.dof[10:20] = c.dof[9]                      # a deliberate 10-frame hold
    assert F.gap_frames(c).size == 0


def test_resample_slerps_joint_rotations():
    """A shoulder turning between two poses: the resampled middle frame is the geodesic
    midpoint of the joint rotation, not the midpoint of the Euler angles."""
    from scipy.spatial.transform import Rotation
    from core.editing.rotations import joint_rotation
    q = np.zeros((2, N_DOF))
    cols = [dof("r_shoulder_flexion"), dof("r_shoulder_abduction"), dof("r_shoulder_rotation")]
    q[0, cols] = np.radians([80.0, 10.0, -40.0])
    q[1, cols] = np.radians([10.0, 70.0, 50.0])
    out = F.resample(Clip(dof=q, fps=1.0), 2.0)
    assert out.n_frames == 3 and out.fps == 2.0
    r = joint_rotation("r_shoulder", out.dof)
    r0, r1 = joint_rotation("r_shoulder", q)
    mid = r0 * Rotation.from_rotvec((r0.inv() * r1).as_rotvec() / 2)
    assert (mid.inv() * r[1]).magnitude() < 1e-9
    naive = joint_rotation("r_shoulder", q.mean(axis=0, keepdims=True))
    assert (mid.inv() * naive[0]).magnitude() > np.radians(2.0)
    assert np.allclose(out.dof[[0, 2]], q, atol=1e-9)


def test_resample_keeps_duration_and_signal():
    clip, truth = noisy(sigma=0.0)
    out = F.resample(clip, 30.0)
    assert out.n_frames == 120
    assert np.abs(out.dof[:, EL] - truth[::2]).max() < 1e-9


def test_trim_and_clamp_and_errors(joe):
    c = sweep_clip(30)
    assert F.trim(c, 5, -6).n_frames == 20
    c.dof[3, EL] = 9.0
    assert F.clamp(c, joe.limits).dof[3, EL] == joe.limits[EL, 1]
    for bad in (lambda: F.trim(c, 20, 5), lambda: F.lowpass(c, 20.0), lambda: F.savgol(c, 4, 2),
                lambda: F.savgol(c, 31, 2), lambda: F.resample(c, -1)):
        with pytest.raises(F.FilterError):
            bad()


def _raw_errors(raw_dir, clean_dir, lib):
    """Joint-angle errors (degrees) of the noisy DOF against the clean library, all words."""
    from core.model.library import load_library
    rawlib = load_library(raw_dir)
    cols = np.array(sorted(set(range(6, N_DOF))))
    errs = []
    for e in rawlib.entries:
        got = load_clip(clean_dir / e.file)
        ref = lib.load(e.gloss)
        assert got.n_frames == ref.n_frames
        errs.append(np.degrees(np.abs(got.dof[:, cols] - ref.dof[:, cols])))
    return np.concatenate(errs)


def test_clean_brings_the_raw_library_closer(tmp_path, lib, capsys):
    from core.cli import main
    from core.io.resources import library_dir
    raw = library_dir() / "raw"
    assert main(["clean", str(raw), "-o", str(tmp_path / "clean"),
                 "--fill-gaps", "--despike", "--lowpass", "4"]) == 0
    before, after = _raw_errors(raw, raw, lib), _raw_errors(raw, tmp_path / "clean", lib)
    hand = np.isin(np.arange(6, N_DOF), hand_dofs("l") + hand_dofs("r"))
    report = {"median_before": np.median(before), "median_after": np.median(after),
              "rms_before": rms(before), "rms_after": rms(after),
              "arm_median_before": np.median(before[:, ~hand]), "arm_median_after": np.median(after[:, ~hand])}
    print(json.dumps(report))
    assert report["median_after"] < report["median_before"] - 0.2
    assert report["rms_after"] < 0.85 * report["rms_before"]
    assert report["arm_median_after"] < report["arm_median_before"]


def test_clean_cli_file_and_errors(tmp_path, capsys):
    from core.cli import main
    c = sweep_clip(30)
    c.save(tmp_path / "in.sgclip")
    assert main(["clean", str(tmp_path / "in.sgclip"), "-o", str(tmp_path / "out")]) == 0
    out = load_clip(tmp_path / "out.sgclip")
    assert out.provenance["cleanup"] == ["fill gaps", "despike (Hampel)", "low-pass 6 Hz"]
    assert main(["clean", str(tmp_path / "in.sgclip"), "-o", str(tmp_path / "x.sgclip"),
                 "--savgol", "41,3"]) == 2
    assert "longer than the clip" in capsys.readouterr().err
    assert not (tmp_path / "x.sgclip").exists()
    assert main(["clean", str(tmp_path / "in.sgclip"), "-o", str(tmp_path / "x.sgclip"),
                 "--trim", "oops"]) == 2
    assert main(["clean", str(tmp_path / "in.sgclip"), "-o", str(tmp_path / "r.sgclip"),
                 "--resample", "60", "--trim", "1:10"]) == 0   # frames 1..10, numbered as in the app
    assert load_clip(tmp_path / "r.sgclip").n_frames == 19
