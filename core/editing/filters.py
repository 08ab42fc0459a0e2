"""Cleanup filters for captured motion: low-pass, Savitzky-Golay, despike, gap filling,
resampling, trimming.

Every filter takes a :class:`~core.model.clip.Clip` and returns a new one (the input
is not modified); angles are DOF values in radians, filtered per DOF along
time; root motion, when present, is filtered alongside (translation per
component, rotation vector per component, except resampling which slerps).
:func:`clean` runs a recipe in a fixed order (trim, fill gaps, despike,
low-pass, Savitzky-Golay, resample) and clamps the result to the joint limits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import butter, filtfilt, savgol_filter

from ..model.clip import Clip, ContactPin
from ..errors import SignRetargetError
from .rotations import interp_dof, interp_root

#: longest run of exactly repeated frames taken for a dropout (sample-and-hold)
MAX_HOLD = 4


class FilterError(SignRetargetError, ValueError):
    """Filter parameters that cannot work on this clip (one-line message)."""


def _apply(clip: Clip, fn) -> Clip:
    out = clip.copy()
    out.dof = fn(clip.dof)
    if clip.root is not None:
        out.root = fn(clip.root)
    return out


def _require_finite(clip: Clip, what: str) -> None:
    if not np.all(np.isfinite(clip.dof)):
        raise FilterError(f"{what} needs finite samples: fill the gaps first (--fill-gaps)")


def lowpass(clip: Clip, cutoff_hz: float, order: int = 4) -> Clip:
    """Zero-phase Butterworth low-pass (``scipy.signal.butter`` run forward and back with
    ``filtfilt``, so no lag; the effective order is twice ``order``).

    ``cutoff_hz`` must lie below half the clip's frame rate.
    """
    nyq = clip.fps / 2.0
    if not 0.0 < cutoff_hz < nyq:
        raise FilterError(f"low-pass cut-off must lie between 0 and {nyq:g} Hz (half of "
                          f"{clip.fps:g} fps), got {cutoff_hz:g}")
    _require_finite(clip, "the low-pass filter")
    b, a = butter(order, cutoff_hz / nyq)
    pad = min(3 * max(len(a), len(b)), clip.n_frames - 1)
    if pad < 1:
        return clip.copy()
    return _apply(clip, lambda x: filtfilt(b, a, x, axis=0, padlen=pad, padtype="odd"))


def savgol(clip: Clip, window: int, order: int) -> Clip:
    """Savitzky-Golay smoothing: a least-squares polynomial of ``order`` over ``window``
    frames (odd), centred, so no lag."""
    if window % 2 == 0 or window < 3:
        raise FilterError(f"Savitzky-Golay window must be an odd number of frames >= 3, got {window}")
    if not 0 <= order < window:
        raise FilterError(f"Savitzky-Golay order must lie in 0..{window - 1}, got {order}")
    if window > clip.n_frames:
        raise FilterError(f"Savitzky-Golay window ({window}) is longer than the clip "
                          f"({clip.n_frames} frames)")
    _require_finite(clip, "Savitzky-Golay smoothing")
    return _apply(clip, lambda x: savgol_filter(x, window, order, axis=0, mode="interp"))


def hampel(x: np.ndarray, half_window: int = 3, n_sigmas: float = 3.0,
           floor: float = np.radians(0.5)) -> np.ndarray:
    """Hampel filter of ``x`` (N, k) along axis 0, on a local robust line.

    Each window of ``2 * half_window + 1`` samples is detrended by its
    Theil-Sen line (the median of the pairwise slopes), so a joint that moves
    steadily is not taken for noise; the sample is compared with the window's
    robust centre (the median of the detrended window) and replaced by it when
    further than ``n_sigmas`` robust standard deviations (1.4826 MAD of the
    detrended window, at least ``floor``, so quantised stretches are left
    alone).  Spikes of up to about ``half_window - 1`` samples are removed.
    """
    from numpy.lib.stride_tricks import sliding_window_view
    h = half_window
    win = sliding_window_view(np.pad(x, ((h, h), (0, 0)), mode="edge"), 2 * h + 1, axis=0)
    i, j = np.triu_indices(2 * h + 1, 1)
    slope = np.median((win[..., j] - win[..., i]) / (j - i), axis=-1)
    flat = win - slope[..., None] * (np.arange(2 * h + 1) - h)
    centre = np.median(flat, axis=-1)
    scale = 1.4826 * np.median(np.abs(flat - centre[..., None]), axis=-1)
    out = x.copy()
    bad = np.abs(x - centre) > n_sigmas * np.maximum(scale, floor)
    out[bad] = centre[bad]
    return out


def despike(clip: Clip, half_window: int = 3, n_sigmas: float = 3.0) -> Clip:
    """Remove spikes per DOF with a Hampel filter (:func:`hampel`); first, root positions
    no body can reach (:func:`core.model.plausibility.jump_frames`: runs of garbage frames
    longer than the Hampel window can hold) are re-interpolated from the frames around."""
    _require_finite(clip, "despiking")
    if clip.root is not None and clip.n_frames > 2:
        from ..model.plausibility import jump_frames
        bad = jump_frames(clip.root[:, :3], clip.fps)
        good = np.setdiff1d(np.arange(clip.n_frames), bad)
        if bad.size and good.size:
            clip = clip.copy()
            clip.root[bad] = interp_root(good, clip.root[good], bad)
    return _apply(clip, lambda x: hampel(x, half_window, n_sigmas))


def gap_frames(clip: Clip, detect_holds: bool = True) -> np.ndarray:
    """Frames taken for dropped or invalid samples.

    A frame with a non-finite value, a frame listed in
    ``clip.extra["raw"]["dropped_frames"]`` and (``detect_holds``) a frame in a
    run of 1 to :data:`MAX_HOLD` frames exactly equal to the frame before it
    (a driver's sample-and-hold) are gaps.
    """
    n = clip.n_frames
    bad = ~np.all(np.isfinite(clip.dof), axis=1)
    listed = (clip.extra.get("raw") or {}).get("dropped_frames") or []
    bad[[f for f in listed if isinstance(f, int) and 0 <= f < n]] = True
    if detect_holds and n > 1:
        same = np.concatenate([[False], np.all(clip.dof[1:] == clip.dof[:-1], axis=1)])
        k = 1
        while k < n:
            if same[k]:
                run = k
                while run < n and same[run]:
                    run += 1
                if run - k <= MAX_HOLD:
                    bad[k:run] = True
                k = run
            else:
                k += 1
    return np.flatnonzero(bad)


def fill_gaps(clip: Clip, detect_holds: bool = True) -> Clip:
    """Replace the samples of :func:`gap_frames` by interpolation from the good frames
    around them, on joint rotations (:func:`core.editing.rotations.interp_dof`);
    gaps at either end take the nearest good frame."""
    gaps = gap_frames(clip, detect_holds)
    out = clip.copy()
    if gaps.size == 0:
        return out
    good = np.setdiff1d(np.arange(clip.n_frames), gaps)
    if good.size == 0:
        raise FilterError("every frame of the clip is invalid: nothing to fill the gaps from")
    out.dof[gaps] = interp_dof(good, clip.dof[good], gaps)
    if clip.root is not None:
        finite = good[np.all(np.isfinite(clip.root[good]), axis=1)]
        out.root[gaps] = interp_root(finite, clip.root[finite], gaps)
    if "raw" in out.extra:
        out.extra["raw"] = dict(out.extra["raw"], dropped_frames=[])
    return out


def resample(clip: Clip, fps: float) -> Clip:
    """The clip at ``fps`` frames per second over the same duration (first to last
    frame), each joint's rotation slerped (:func:`~core.editing.rotations.interp_dof`);
    pins keep their times."""
    if not (np.isfinite(fps) and 0 < fps <= 1000):
        raise FilterError(f"frame rate must lie in (0, 1000] fps, got {fps:g}")
    _require_finite(clip, "resampling")
    span = (clip.n_frames - 1) / clip.fps
    m = int(np.floor(span * fps + 1e-9)) + 1
    t_src = np.arange(clip.n_frames) / clip.fps
    t_dst = np.arange(m) / fps
    out = clip.copy(fps=float(fps))
    out.dof = interp_dof(t_src, clip.dof, t_dst)
    out.root = None if clip.root is None else interp_root(t_src, clip.root, t_dst)
    k = fps / clip.fps
    out.pins = [p for p in (ContactPin(p.a, p.b, int(round(p.start * k)), min(m - 1, int(round(p.end * k))),
                                       p.weight, p.name) for p in clip.pins) if p.start <= p.end]
    if "raw" in out.extra:
        out.extra["raw"] = dict(out.extra["raw"], dropped_frames=[])
    return out


def trim(clip: Clip, start: int, end: int) -> Clip:
    """Frames ``start..end`` (inclusive, 0-based; negative counts from the end)."""
    n = clip.n_frames
    s, e = (start + n if start < 0 else start), (end + n if end < 0 else end)
    if not 0 <= s <= e < n:
        raise FilterError(f"trim range {start}:{end} is not inside the clip's frames 0..{n - 1}")
    out = clip.copy()
    out.dof = clip.dof[s:e + 1].copy()
    out.root = None if clip.root is None else clip.root[s:e + 1].copy()
    out.pins = [ContactPin(p.a, p.b, max(0, p.start - s), min(e - s, p.end - s), p.weight, p.name)
                for p in clip.pins if p.end >= s and p.start <= e]
    return out


def clamp(clip: Clip, limits: np.ndarray) -> Clip:
    """DOF values clamped to ``limits`` (n_dof, 2), radians."""
    out = clip.copy()
    out.dof = np.clip(clip.dof, limits[:, 0], limits[:, 1])
    return out


@dataclass
class Recipe:
    """Which cleanup steps to run, with their parameters (``None``/False: skip)."""

    trim: tuple | None = None          # (start, end) frames
    fill_gaps: bool = False
    despike: bool = False
    lowpass_hz: float | None = None
    savgol: tuple | None = None        # (window, order)
    resample_fps: float | None = None

    def steps(self) -> list:
        """The steps as human-readable strings, in the order they run."""
        out = []
        if self.trim:
            out.append(f"trim {self.trim[0]}:{self.trim[1]}")
        if self.fill_gaps:
            out.append("fill gaps")
        if self.despike:
            out.append("despike (Hampel)")
        if self.lowpass_hz:
            out.append(f"low-pass {self.lowpass_hz:g} Hz")
        if self.savgol:
            out.append(f"Savitzky-Golay {self.savgol[0]},{self.savgol[1]}")
        if self.resample_fps:
            out.append(f"resample {self.resample_fps:g} fps")
        return out


#: what ``signretarget clean`` runs when no step is named
DEFAULT_RECIPE = Recipe(fill_gaps=True, despike=True, lowpass_hz=6.0)


def recipe_stages(recipe: Recipe) -> list:
    """The steps of ``recipe`` as ``(name, fn(clip) -> Clip)`` in the order they run
    (names: trim, fill_gaps, despike, lowpass, savgol, resample)."""
    r, out = recipe, []
    if r.trim:
        out.append(("trim", lambda c: trim(c, *r.trim)))
    if r.fill_gaps:
        out.append(("fill_gaps", fill_gaps))
    if r.despike:
        out.append(("despike", despike))
    if r.lowpass_hz:
        out.append(("lowpass", lambda c: lowpass(c, r.lowpass_hz)))
    if r.savgol:
        out.append(("savgol", lambda c: savgol(c, *r.savgol)))
    if r.resample_fps:
        out.append(("resample", lambda c: resample(c, r.resample_fps)))
    return out


def finish(clip: Clip, out: Clip, limits: np.ndarray, recipe: Recipe) -> Clip:
    """``out`` (the recipe's result on ``clip``) clamped to ``limits``, with provenance."""
    out = clamp(out, limits)
    out.provenance = {"kind": "edited", "from": clip.provenance, "cleanup": recipe.steps()}
    return out


def clean(clip: Clip, limits: np.ndarray, recipe: Recipe = DEFAULT_RECIPE) -> Clip:
    """Run ``recipe`` on ``clip`` and clamp the result to ``limits`` (radians)."""
    out = clip
    for _name, fn in recipe_stages(recipe):
        out = fn(out)
    return finish(clip, out, limits, recipe)
