"""The editing commands: keys, ranges, poses, pins, sensitive points, whole-clip changes.

Frames are 0-based indices, ranges ``(start, end)`` inclusive; DOF values in
radians (``core.model.skeleton`` conventions); ``cols`` are DOF indices.  Every
command clamps what it writes to the character's joint limits and keeps an
exact copy of what it overwrites, so undo is bit for bit.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PchipInterpolator

from ..model.character import MAX_EXTRA_POINTS, POINT_INDEX, POINT_NAMES, ExtraPoint
from ..model.clip import ContactPin
from ..errors import SignRetargetError
from ..model.skeleton import DOF_INDEX, DOF_NAMES, JOINT_INDEX, N_DOF
from .stack import Command

METHODS = ("linear", "cubic")


class EditError(SignRetargetError, ValueError):
    """An edit that cannot be made (a frame outside the clip, an unknown point)."""


def _cols(cols) -> np.ndarray:
    c = np.arange(N_DOF) if cols is None else np.atleast_1d(np.asarray(cols, dtype=np.int64))
    if c.size == 0 or c.min() < 0 or c.max() >= N_DOF:
        raise EditError(f"DOF indices must lie in 0..{N_DOF - 1}")
    return c


def _frames(doc, frames) -> np.ndarray:
    f = np.atleast_1d(np.asarray(frames, dtype=np.int64))
    n = doc.clip.n_frames
    if f.size == 0 or f.min() < 0 or f.max() >= n:
        raise EditError(f"frames must lie in 1..{n}")
    return f


def _range(doc, start, end) -> tuple:
    n = doc.clip.n_frames
    s, e = int(start), int(end)
    if not 0 <= s <= e < n:
        raise EditError(f"frames {s + 1}..{e + 1} are not inside the clip's frames 1..{n}")
    return s, e


class _Patch(Command):
    """Writes a block of DOF values at (frames x cols); undo restores the old block."""

    def __init__(self, doc, frames, cols, new, text):
        self.f = _frames(doc, frames)
        self.c = _cols(cols)
        self.new = doc.clamp(np.broadcast_to(np.asarray(new, dtype=np.float64),
                                             (self.f.size, self.c.size)), self.c).copy()
        self.old = doc.clip.dof[np.ix_(self.f, self.c)].copy()
        self.text = text
        self.frames = (int(self.f.min()), int(self.f.max()))

    def do(self, doc):
        doc.clip.dof[np.ix_(self.f, self.c)] = self.new

    def undo(self, doc):
        doc.clip.dof[np.ix_(self.f, self.c)] = self.old


class SetKeys(_Patch):
    """Set DOF ``cols`` at ``frames`` to ``values`` (broadcast to (frames, cols)).

    Commands with the same ``merge_id`` on the same frames and DOF merge into
    one undo step (the steps of one drag).
    """

    def __init__(self, doc, frames, cols, values, merge_id=None):
        super().__init__(doc, frames, cols, values, "Set keys")
        self.merge_id = merge_id

    def merge(self, later):
        if not (isinstance(later, SetKeys) and np.array_equal(later.f, self.f)
                and np.array_equal(later.c, self.c)):
            return False
        self.new = later.new
        return True


class SetPose(SetKeys):
    """Set the whole pose (all DOF) at one frame."""

    def __init__(self, doc, frame, pose, merge_id=None):
        super().__init__(doc, [frame], None, np.asarray(pose, dtype=np.float64)[None, :], merge_id)
        self.text = "Set pose"


def _refill(t_known, y_known, t_new, method):
    if method not in METHODS:
        raise EditError(f"interpolation must be one of {', '.join(METHODS)}, got {method!r}")
    if len(t_known) == 1:
        return np.repeat(y_known[:1], len(t_new), axis=0)
    if method == "linear" or len(t_known) < 3:
        return np.stack([np.interp(t_new, t_known, y_known[:, k]) for k in range(y_known.shape[1])], 1)
    return PchipInterpolator(t_known, y_known, axis=0)(np.clip(t_new, t_known[0], t_known[-1]))


class DeleteKeys(_Patch):
    """Delete the keys of DOF ``cols`` at ``frames``: their values are
    re-interpolated from the frames left (``linear``, or ``cubic``: PCHIP)."""

    def __init__(self, doc, frames, cols, method="linear"):
        f, c = _frames(doc, frames), _cols(cols)
        keep = np.setdiff1d(np.arange(doc.clip.n_frames), f)
        if keep.size == 0:
            raise EditError("cannot delete every key of a curve")
        y = doc.clip.dof[np.ix_(keep, c)]
        super().__init__(doc, f, c, _refill(keep, y, f, method), "Delete keys")


class Interpolate(_Patch):
    """Replace the inside of frames ``start..end`` by an interpolation from its ends.

    ``linear``: a straight line between the two end keys; ``cubic``: a
    piecewise cubic Hermite (PCHIP: no overshoot, so no new extremes) through
    the end keys and their outer neighbours (when the clip has them), so the
    range joins its surroundings smoothly.
    """

    def __init__(self, doc, start, end, cols=None, method="linear"):
        s, e = _range(doc, start, end)
        if e - s < 2:
            raise EditError("an interpolated range needs at least one frame between its ends")
        c = _cols(cols)
        knots = [s, e] if method == "linear" else [k for k in (s - 1, s, e, e + 1)
                                                     if 0 <= k < doc.clip.n_frames]
        knots = np.array(knots)
        inside = np.arange(s + 1, e)
        vals = _refill(knots, doc.clip.dof[np.ix_(knots, c)], inside, method)
        super().__init__(doc, inside, c, vals, f"Interpolate ({method})")


@dataclass
class Block:
    """Copied DOF values: ``values`` (frames, len(cols)) of DOF ``cols``, radians."""

    cols: np.ndarray
    values: np.ndarray

    @property
    def n_frames(self) -> int:
        return int(self.values.shape[0])


def copy_range(doc, start, end, cols=None) -> Block:
    """The values of frames ``start..end`` of DOF ``cols`` (all by default)."""
    s, e = _range(doc, start, end)
    c = _cols(cols)
    return Block(c.copy(), doc.clip.dof[s:e + 1][:, c].copy())


class Paste(_Patch):
    """Paste a :class:`Block` at frame ``at`` (rows past the clip's end are dropped)."""

    def __init__(self, doc, at, block: Block):
        n = min(block.n_frames, doc.clip.n_frames - int(at))
        if n <= 0 or at < 0:
            raise EditError(f"cannot paste at frame {at + 1}: the clip has {doc.clip.n_frames} frames")
        super().__init__(doc, np.arange(at, at + n), block.cols, block.values[:n], "Paste")


def mirror_dof(rows: np.ndarray) -> np.ndarray:
    """The left-right mirror image of DOF rows (N, n_dof).

    Left and right DOF are swapped (one angle means the same anatomical motion
    on both sides, ``core.model.skeleton``); chest and head rotation and lateral
    bend change sign, flexion does not.
    """
    out = rows.copy()
    for i, name in enumerate(DOF_NAMES):
        if name.startswith("l_"):
            j = DOF_INDEX["r_" + name[2:]]
            out[:, i], out[:, j] = rows[:, j], rows[:, i]
        elif name.endswith(("_rotation", "_bend")) and not name.startswith("r_"):
            out[:, i] = -rows[:, i]
    return out


class Mirror(_Patch):
    """Mirror frames ``start..end`` left <-> right (:func:`mirror_dof`)."""

    def __init__(self, doc, start, end):
        s, e = _range(doc, start, end)
        f = np.arange(s, e + 1)
        super().__init__(doc, f, None, mirror_dof(doc.clip.dof[f]), "Mirror left/right")


# ---- whole-clip replacements ---------------------------------------------------
@dataclass
class ClipData:
    """The parts of a clip that change length: DOF, root motion, fps and pins."""

    dof: np.ndarray
    root: np.ndarray | None
    fps: float
    pins: list

    @classmethod
    def of(cls, clip) -> "ClipData":
        return cls(clip.dof.copy(), None if clip.root is None else clip.root.copy(),
                   clip.fps, copy.deepcopy(clip.pins))

    def put(self, clip) -> None:
        clip.dof = self.dof.copy()
        clip.root = None if self.root is None else self.root.copy()
        clip.fps = self.fps
        clip.pins = copy.deepcopy(self.pins)


class ReplaceClip(Command):
    """Replace DOF, root, fps and pins at once (filters, timing, trimming).

    ``new`` is a :class:`ClipData`; its DOF are clamped to the limits.
    """

    def __init__(self, doc, new: ClipData, text="Replace motion"):
        self.old = ClipData.of(doc.clip)
        new.dof = doc.clamp(new.dof, np.arange(N_DOF))
        if not np.all(np.isfinite(new.dof)):
            raise EditError("the new motion holds non-finite values")
        self.new = new
        self.text = text

    def do(self, doc):
        self.new.put(doc.clip)

    def undo(self, doc):
        self.old.put(doc.clip)


def _retime_pins(pins, fmap, n):
    """Pins with frames mapped by ``fmap(frame) -> new frame``; pins that fall out are dropped."""
    out = []
    for p in pins:
        s, e = max(0, fmap(p.start)), min(n - 1, fmap(p.end))
        if s <= e:
            out.append(ContactPin(p.a, p.b, s, e, p.weight, p.name))
    return out


class ScaleTiming(ReplaceClip):
    """Stretch (``factor`` > 1) or compress frames ``start..end`` in time.

    The range becomes ``round((end - start) * factor) + 1`` frames, resampled
    on joint rotations (:func:`core.editing.rotations.interp_dof`); later
    frames and pins move with it.
    """

    def __init__(self, doc, start, end, factor):
        from .rotations import interp_dof, interp_root
        s, e = _range(doc, start, end)
        if not (np.isfinite(factor) and factor > 0):
            raise EditError(f"a timing factor must be positive, got {factor!r}")
        c = doc.clip
        m = max(1, int(round((e - s) * factor)) + 1)
        t_dst = np.linspace(s, e, m)
        t_src = np.arange(s, e + 1, dtype=np.float64)
        mid = interp_dof(t_src, c.dof[s:e + 1], t_dst)
        dof = np.concatenate([c.dof[:s], mid, c.dof[e + 1:]])
        root = None if c.root is None else np.concatenate(
            [c.root[:s], interp_root(t_src, c.root[s:e + 1], t_dst), c.root[e + 1:]])
        shift = m - (e - s + 1)

        def fmap(f):
            if f < s:
                return f
            if f > e:
                return f + shift
            return s + int(round((f - s) * (m - 1) / max(e - s, 1)))

        pins = _retime_pins(c.pins, fmap, len(dof))
        super().__init__(doc, ClipData(dof, root, c.fps, pins), f"Scale timing x{factor:g}")
        self.frames = (s, len(dof) - 1)


class Trim(ReplaceClip):
    """Keep frames ``start..end`` only (pins move and are cut to them)."""

    def __init__(self, doc, start, end):
        s, e = _range(doc, start, end)
        c = doc.clip
        pins = _retime_pins(c.pins, lambda f: f - s, e - s + 1)
        root = None if c.root is None else c.root[s:e + 1].copy()
        super().__init__(doc, ClipData(c.dof[s:e + 1].copy(), root, c.fps, pins), f"Trim to {s}..{e}")


class ApplyFilter(ReplaceClip):
    """Apply a cleanup function ``fn(clip, limits) -> Clip`` (see :mod:`.filters`)."""

    def __init__(self, doc, fn, text="Clean up"):
        out = fn(doc.clip.copy(), doc.limits)
        super().__init__(doc, ClipData.of(out), text)


# ---- contact pins ------------------------------------------------------------------
def check_pin(doc, pin: ContactPin) -> ContactPin:
    names = set(POINT_NAMES) | {p.name for p in doc.extra_points}
    for p in (pin.a, pin.b):
        if p not in names:
            raise EditError(f"unknown sensitive point {p!r}")
    if pin.a == pin.b:
        raise EditError("a pin needs two different points")
    _range(doc, pin.start, pin.end)
    if not (np.isfinite(pin.weight) and pin.weight > 0):
        raise EditError(f"a pin's weight must be positive, got {pin.weight!r}")
    return copy.deepcopy(pin)


class AddPin(Command):
    """Add a contact pin (``core.model.clip.ContactPin``) to the clip."""

    text = "Add pin"

    def __init__(self, doc, pin):
        self.pin = check_pin(doc, pin)
        self.frames = (pin.start, pin.end)

    def do(self, doc):
        doc.clip.pins.append(copy.deepcopy(self.pin))

    def undo(self, doc):
        doc.clip.pins.pop()


class EditPin(Command):
    """Replace pin number ``index`` by ``pin``."""

    text = "Edit pin"

    def __init__(self, doc, index, pin):
        if not 0 <= index < len(doc.clip.pins):
            raise EditError(f"no pin number {index}")
        self.i, self.pin = index, check_pin(doc, pin)
        self.old = copy.deepcopy(doc.clip.pins[index])
        self.frames = (min(pin.start, self.old.start), max(pin.end, self.old.end))

    def do(self, doc):
        doc.clip.pins[self.i] = copy.deepcopy(self.pin)

    def undo(self, doc):
        doc.clip.pins[self.i] = copy.deepcopy(self.old)


class RemovePin(Command):
    """Remove pin number ``index``."""

    text = "Remove pin"

    def __init__(self, doc, index):
        if not 0 <= index < len(doc.clip.pins):
            raise EditError(f"no pin number {index}")
        self.i, self.old = index, copy.deepcopy(doc.clip.pins[index])
        self.frames = (self.old.start, self.old.end)

    def do(self, doc):
        del doc.clip.pins[self.i]

    def undo(self, doc):
        doc.clip.pins.insert(self.i, copy.deepcopy(self.old))


# ---- sensitive points ------------------------------------------------------------
def _joint(name):
    if name not in JOINT_INDEX:
        raise EditError(f"unknown joint {name!r}")
    return JOINT_INDEX[name]


def _offset(v):
    a = np.asarray(v, dtype=np.float64)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise EditError("an offset must be three finite numbers (metres)")
    return a


class SetPoint(Command):
    """Fix sensitive point ``name`` to ``joint`` at ``offset`` (joint frame, metres)."""

    text = "Move sensitive point"

    def __init__(self, doc, name, joint, offset, merge_id=None):
        if name not in POINT_INDEX:
            raise EditError(f"unknown sensitive point {name!r}")
        self.k = POINT_INDEX[name]
        from .names import point_name
        self.text = f"Move {point_name(name)}"
        self.new = (_joint(joint), _offset(offset))
        ch = doc.character
        self.old = (int(ch.point_joint[self.k]), ch.point_offset[self.k].copy())
        self.merge_id = merge_id

    def _put(self, doc, jo):
        doc.character.point_joint[self.k] = jo[0]
        doc.character.point_offset[self.k] = jo[1]

    def do(self, doc):
        self._put(doc, self.new)

    def undo(self, doc):
        self._put(doc, self.old)

    def merge(self, later):
        if isinstance(later, SetPoint) and later.k == self.k:
            self.new = later.new
            return True
        return False


class AddExtraPoint(Command):
    """Add a user point ``name`` on ``joint`` at ``offset``."""

    text = "Add point"

    def __init__(self, doc, name, joint, offset):
        name = str(name).strip()
        if not name or name in POINT_INDEX or any(p.name == name for p in doc.extra_points):
            raise EditError(f"a point needs a new, non-empty name (got {name!r})")
        if len(doc.extra_points) >= MAX_EXTRA_POINTS:
            raise EditError(f"a character holds at most {MAX_EXTRA_POINTS} user points")
        _joint(joint)
        self.point = ExtraPoint(name, joint, tuple(float(v) for v in _offset(offset)))

    def do(self, doc):
        doc.extra_points.append(copy.deepcopy(self.point))

    def undo(self, doc):
        doc.extra_points.pop()


class RemoveExtraPoint(Command):
    """Remove the user point ``name`` (pins that use it must be removed first)."""

    text = "Remove point"

    def __init__(self, doc, name):
        idx = [k for k, p in enumerate(doc.extra_points) if p.name == name]
        if not idx:
            raise EditError(f"no user point {name!r}")
        if any(name in (p.a, p.b) for p in doc.clip.pins):
            raise EditError(f"point {name!r} is used by a pin")
        self.i, self.old = idx[0], copy.deepcopy(doc.extra_points[idx[0]])

    def do(self, doc):
        del doc.extra_points[self.i]

    def undo(self, doc):
        doc.extra_points.insert(self.i, copy.deepcopy(self.old))


class SetExtraPoint(Command):
    """Move the user point ``name`` to ``joint`` at ``offset`` (joint frame, metres)."""

    text = "Move user point"

    def __init__(self, doc, name, joint, offset, merge_id=None):
        idx = [k for k, p in enumerate(doc.extra_points) if p.name == name]
        if not idx:
            raise EditError(f"no user point {name!r}")
        _joint(joint)
        self.i = idx[0]
        self.old = copy.deepcopy(doc.extra_points[self.i])
        self.new = ExtraPoint(name, joint, tuple(float(v) for v in _offset(offset)))
        self.merge_id = merge_id

    def do(self, doc):
        doc.extra_points[self.i] = copy.deepcopy(self.new)

    def undo(self, doc):
        doc.extra_points[self.i] = copy.deepcopy(self.old)

    def merge(self, later):
        if isinstance(later, SetExtraPoint) and later.i == self.i:
            self.new = later.new
            return True
        return False
