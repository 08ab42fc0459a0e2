"""A cleanup recipe tried on a clip: the result and a summary of what it changed.

:func:`preview` runs :func:`core.editing.filters.clean`'s stages one by one and
counts what each did -- the gap frames filled, the samples despiked, the
samples clamped to the joint limits -- and compares the result with the input
at the input's frame times (after a trim, over the kept frames; after a
resample, the result interpolated back onto them).  The Cleanup panel shows
it before *Apply*; ``ApplyFilter(doc, recipe_fn(recipe, character))`` makes the change.

Given the character, it also compares the source's contact distances before and after
on the frames that have contacts (:class:`.contacts.ContactChange`), and the recipe keeps
those contacts through the smoothing unless ``recipe.keep_contacts`` is off.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..model.clip import Clip
from ..model.skeleton import DOF_NAMES, JOINT_DOFS
from .filters import Recipe, finish, gap_frames, recipe_stages


@dataclass
class CleanupPreview:
    """What ``recipe`` makes of ``before``.

    Attributes
    ----------
    before, after : Clip
        The input and the cleaned, clamped result.
    after_x : (M,) float
        The frame of ``before`` each frame of ``after`` falls on (its time in
        ``before``'s frame numbering), for drawing both on one axis.
    gaps_filled : int
        Frames the gap filling replaced.
    spikes_removed : int
        (frame, DOF) samples the despike stage replaced.
    clamped : int
        (frame, DOF) samples clamped to the joint limits.
    joint_rms_deg : dict
        Joint name -> RMS change over its DOF and the compared frames, degrees.
    max_change : tuple
        (degrees, DOF name, frame of ``before``) of the largest change.
    """

    before: Clip
    after: Clip
    recipe: Recipe
    after_x: np.ndarray
    gaps_filled: int = 0
    spikes_removed: int = 0
    clamped: int = 0
    joint_rms_deg: dict = field(default_factory=dict)
    max_change: tuple = (0.0, "", 0)
    contacts: object = None          # ContactChange, when a character was given

    @cached_property
    def changed(self) -> bool:
        """Whether the recipe changes anything at all (computed once: a comparison of
        every sample, which a GUI computes in its worker)."""
        a, b = self.after, self.before
        return a.n_frames != b.n_frames or a.fps != b.fps or not np.array_equal(a.dof, b.dof, equal_nan=True)

    def lines(self, top: int = 5) -> list:
        """The summary as short lines for a panel: steps, frames, counts, the joints
        that changed most."""
        b, a = self.before, self.after
        out = [", ".join(self.recipe.steps()) or "no step chosen"]
        out.append(f"{b.n_frames} frames at {b.fps:g} fps -> {a.n_frames} frames at {a.fps:g} fps")
        out.append(f"gaps filled: {self.gaps_filled} frames; spikes removed: {self.spikes_removed} "
                   f"samples; clamped to limits: {self.clamped} samples")
        worst = sorted(self.joint_rms_deg.items(), key=lambda kv: -kv[1])[:top]
        if worst and worst[0][1] > 0:
            out.append("RMS change: " + ", ".join(f"{j} {v:.2f} deg" for j, v in worst if v > 0))
            deg, name, frame = self.max_change
            out.append(f"largest change: {deg:.2f} deg ({name}, frame {frame})")
        else:
            out.append("no joint angle changes")
        if self.contacts is not None:
            kept = (" (kept)" if self.recipe.keep_contacts and self.recipe.smooths()
                    and self.contacts.rows else "")
            out.append(self.contacts.line() + kept)
        return out


def recipe_fn(recipe: Recipe, character=None):
    """``fn(clip, limits) -> Clip`` running ``recipe`` (for :class:`~.commands.ApplyFilter`);
    with ``character``, keeping the source's contacts as the recipe says."""
    from .filters import clean
    return lambda clip, limits: clean(clip, limits, recipe, character)


def _changed(a: np.ndarray, b: np.ndarray) -> int:
    """Samples that differ between ``a`` and ``b`` (a missing sample in both is no change)."""
    return int(np.count_nonzero((a != b) & ~(np.isnan(a) & np.isnan(b))))


def preview(clip: Clip, limits: np.ndarray, recipe: Recipe, character=None) -> CleanupPreview:
    """Run ``recipe`` on ``clip`` stage by stage and summarise the change; with
    ``character`` the source's contacts are kept (``recipe.keep_contacts``) and their
    distances compared.

    Raises :class:`~.filters.FilterError` (one line) when a parameter cannot
    work on this clip.  ``clip`` is not modified.
    """
    out, counts = clip, {"gaps_filled": 0, "spikes_removed": 0}
    for name, fn in recipe_stages(recipe, character):
        if name == "fill_gaps":
            counts["gaps_filled"] = int(gap_frames(out).size)
        nxt = fn(out)
        if name == "despike":
            counts["spikes_removed"] = _changed(out.dof, nxt.dof)
        out = nxt
    done = finish(clip, out, limits, recipe)
    counts["clamped"] = _changed(out.dof, done.dof)
    start = _trim_start(clip, recipe)
    after_x = start + np.arange(done.n_frames) * (clip.fps / done.fps)
    rms, worst = _compare(clip, done, after_x, start)
    contacts = None
    if character is not None:
        from .contacts import compare
        contacts = compare(_measured(clip, recipe, limits), done, after_x, character)
    return CleanupPreview(clip, done, recipe, after_x, joint_rms_deg=rms, max_change=worst,
                          contacts=contacts, **counts)


def _measured(clip: Clip, recipe: Recipe, limits: np.ndarray) -> Clip:
    """The input as its contacts are measured: gaps filled when the recipe fills them (a
    dropped sample has no distance) and clamped to the joint limits, as every result is
    (so the comparison shows what the filters do, not the clamping)."""
    from .filters import clamp, fill_gaps
    return clamp(fill_gaps(clip) if recipe.fill_gaps else clip, limits)


def _trim_start(clip: Clip, recipe: Recipe) -> int:
    if not recipe.trim:
        return 0
    s = recipe.trim[0]
    return s + clip.n_frames if s < 0 else s


def _compare(before: Clip, after: Clip, after_x: np.ndarray, start: int) -> tuple:
    """Per-joint RMS change (degrees) and the largest change, on ``before``'s frames
    that ``after`` covers."""
    frames = np.arange(start, int(np.floor(after_x[-1] + 1e-9)) + 1)
    on_before = np.stack([np.interp(frames, after_x, after.dof[:, k])
                          for k in range(after.dof.shape[1])], axis=1)
    diff = np.degrees(on_before - before.dof[frames])
    diff = np.where(np.isfinite(diff), diff, 0.0)      # gaps: their filling is counted apart
    rms = {j: float(np.sqrt(np.mean(diff[:, cols] ** 2))) for j, cols in JOINT_DOFS.items() if cols}
    if diff.size == 0:
        return rms, (0.0, "", 0)
    f, k = np.unravel_index(int(np.argmax(np.abs(diff))), diff.shape)
    return rms, (float(abs(diff[f, k])), DOF_NAMES[k], int(frames[f]))
