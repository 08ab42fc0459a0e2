"""Plausibility of imported motion: checks on world positions that a human body passes.

Pure numpy, shared by the BVH import (:mod:`core.formats.bvh.plausibility`, which runs
every check on a file) and the cleanup (:func:`core.editing.filters.despike`, which
repairs :func:`jump_frames`).  A failed check is a :class:`Finding`, printed as a
warning by ``info``, ``retarget`` and ``batch`` and shown in the window; ``--strict``
makes them errors (:func:`strict_error`).

The limits (see ``docs/bvh.md``):

* stature :data:`STATURE_M` (0.5-2.5 m);
* upright: the hips-to-head direction within :data:`UPRIGHT_DEG` of up in the most
  upright tenth of the clip's frames (a figure lying on its side is 80-90 deg off in
  all of them; a take that bends down or lies down for a while starts or ends upright);
* the upper-arm joints on the shoulders: above the hips, not above the head top, within
  :data:`SHOULDER_REACH` of the stature from the hips-head line;
* no frame-to-frame jump of the hips faster than :data:`MAX_SPEED` m/s (a sprinter
  reaches about 10 m/s).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import FormatError

STATURE_M = (0.5, 2.5)
UPRIGHT_DEG = 35.0
SHOULDER_REACH = 0.3
MAX_SPEED = 15.0      # m/s
JUMP_SLACK = 0.05     # m, on top of MAX_SPEED * dt (capture noise)


@dataclass(frozen=True)
class Finding:
    """One failed check: ``check`` (stature, units, upright, shoulders, jumps,
    stretching), a one-line ``message`` and the ``frames`` concerned (may be empty)."""

    check: str
    message: str
    frames: tuple = ()

    def to_dict(self) -> dict:
        return {"check": self.check, "message": self.message, "frames": list(self.frames)}


def jump_frames(X: np.ndarray, fps: float, max_speed: float = MAX_SPEED,
                slack: float = JUMP_SLACK) -> np.ndarray:
    """Frames of a track ``X`` (N, 3), metres, that cannot be reached from the good frames
    around them at ``max_speed``: walked forward and back from the frame nearest the
    track's median, a frame is good when it lies within ``max_speed * dt + slack`` of the
    last good one."""
    X = np.asarray(X, float)
    n = X.shape[0]
    if n < 2:
        return np.zeros(0, dtype=np.int64)
    ok = np.all(np.isfinite(X), axis=1)
    if ok.all() and np.all(np.linalg.norm(np.diff(X, axis=0), axis=1)
                           <= max_speed / fps + slack):
        return np.zeros(0, dtype=np.int64)           # the common case, without the walk
    med = np.median(X[ok], axis=0) if ok.any() else np.zeros(3)
    d = np.where(ok, np.linalg.norm(np.where(ok[:, None], X, 0.0) - med, axis=1), np.inf)
    start = int(np.argmin(d))
    bad = ~ok
    dt = 1.0 / fps
    for step in (1, -1):
        last = start
        f = start + step
        while 0 <= f < n:
            if ok[f] and np.linalg.norm(X[f] - X[last]) <= max_speed * dt * abs(f - last) + slack:
                last = f
            else:
                bad[f] = True
            f += step
    return np.flatnonzero(bad)


def _runs(frames) -> str:
    """'3-7, 12' for frames [3, 4, 5, 6, 7, 12]."""
    out, frames = [], list(frames)
    i = 0
    while i < len(frames):
        j = i
        while j + 1 < len(frames) and frames[j + 1] == frames[j] + 1:
            j += 1
        out.append(f"{frames[i]}" if i == j else f"{frames[i]}-{frames[j]}")
        i = j + 1
    return ", ".join(out[:6]) + (" ..." if len(out) > 6 else "")


def check_jumps(X: np.ndarray, fps: float, what: str = "the hips") -> list:
    """[:class:`Finding`] when a track jumps faster than :data:`MAX_SPEED`."""
    bad = jump_frames(X, fps)
    if bad.size == 0:
        return []
    good = np.setdiff1d(np.arange(len(X)), bad)
    ref = X[good] if good.size else X
    dist = float(np.nanmax(np.linalg.norm(X[bad] - np.median(ref, axis=0), axis=1)))
    return [Finding("jumps", f"frames {_runs(bad.tolist())}: {what} jump by up to "
                             f"{dist:,.4g} m between frames, faster than a body can move "
                             f"({MAX_SPEED:g} m/s); 'signretarget clean --despike' repairs them",
                    tuple(int(f) for f in bad))]


def check_stature(stature_m: float, unit_words: str) -> list:
    lo, hi = STATURE_M
    if lo <= stature_m <= hi:
        return []
    return [Finding("stature", f"the figure is {stature_m:.3g} m tall read in {unit_words}, "
                               f"outside {lo:g}-{hi:g} m: give the unit with --units "
                               f"(a name or metres per unit)")]


def check_upright(hips: np.ndarray, head: np.ndarray, up=(0.0, 1.0, 0.0)) -> list:
    """Hips (N, 3) and head (N, 3) positions; up: the world up axis."""
    v = np.asarray(head, float) - np.asarray(hips, float)
    nv = np.linalg.norm(v, axis=1)
    ok = nv > 1e-9
    if not ok.any():
        return [Finding("upright", "the head is at the hips: no up direction")]
    cos = (v[ok] @ np.asarray(up, float)) / nv[ok]
    ang = np.degrees(np.arccos(np.clip(cos, -1, 1)))
    best = float(np.percentile(ang, 10))
    if best <= UPRIGHT_DEG:
        return []
    return [Finding("upright", f"not upright: hips-to-head is {best:.0f} deg or more from up "
                               f"in 90 % of the frames (a standing body is within "
                               f"{UPRIGHT_DEG:g}): the zero pose may not be a rest pose")]


def check_shoulders(hips, head_top_y, neck, shoulders: dict, stature: float) -> list:
    """Rest positions (our axes, metres): the hips, the head top height, the neck (skull
    base) and ``shoulders`` side -> upper-arm joint position."""
    hips, neck = np.asarray(hips, float), np.asarray(neck, float)
    axis = neck - hips
    axis = axis / max(np.linalg.norm(axis), 1e-9)
    out = []
    for side, p in shoulders.items():
        p = np.asarray(p, float)
        r = p - hips
        off = float(np.linalg.norm(r - (r @ axis) * axis))
        high = p[1] > hips[1] and p[1] <= head_top_y + 0.02 * stature
        if not high or off > SHOULDER_REACH * stature:
            name = {"l": "left", "r": "right"}.get(side, side)
            out.append(Finding("shoulders", f"the {name} arm is not on the shoulders: its "
                                            f"upper-arm joint is {off:.2f} m from the spine"
                                            + ("" if high else " and not between hips and head")))
    return out


def strict_error(findings, path) -> FormatError:
    """The error ``--strict`` raises for failed checks (exit status 2)."""
    first = findings[0].message
    more = f" (and {len(findings) - 1} more)" if len(findings) > 1 else ""
    return FormatError(f"implausible ({findings[0].check}): {first}{more} [--strict]", path)


def warning_lines(findings, path) -> list:
    """'warning: FILE: message' lines for the CLI."""
    return [f"warning: {path}: {f.message}" for f in findings]
