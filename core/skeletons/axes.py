"""Up and forward axes, units and rest pose of an imported skeleton, from its rest offsets.

Our conventions: Y up, the character faces +Z, its left is +X, metres.  A
file's axes are found from its rest pose: *up* is the direction from the hips
to the head, *left* the direction from the right to the left upper-arm joint
(made perpendicular to up); each is snapped to the nearest file axis when it
lies within :data:`SNAP_DEG` of it, and forward = left x up.  ``C`` (3, 3)
takes file vectors to ours: its rows are the file's left, up and forward.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..formats.bvh import reader as B

SNAP_DEG = 20.0
AXIS = ("X", "Y", "Z")


@dataclass(frozen=True)
class Axes:
    """Axis conversion of a file: ``C @ v_file = v_ours``."""

    C: np.ndarray
    up: str         # the file's up axis, e.g. "+Z"
    forward: str    # the file's facing axis, e.g. "+Y"
    snapped: bool   # both axes lay within SNAP_DEG of a file axis


def _name(v) -> str:
    k = int(np.argmax(np.abs(v)))
    a = np.degrees(np.arccos(min(1.0, abs(float(v[k])))))
    s = ("+" if v[k] > 0 else "-") + AXIS[k]
    return s if a < 0.5 else f"{s} ({a:.0f} deg off)"


def _snap(v):
    v = v / np.linalg.norm(v)
    k = int(np.argmax(np.abs(v)))
    if np.degrees(np.arccos(min(1.0, abs(float(v[k]))))) <= SNAP_DEG:
        out = np.zeros(3)
        out[k] = np.sign(v[k])
        return out, True
    return v, False


def detect_axes(up_vec, left_vec) -> Axes:
    """Axes from the rest hips->head and right->left upper-arm vectors (file units)."""
    if np.linalg.norm(up_vec) < 1e-12:
        up_vec = np.array([0.0, 1.0, 0.0])
    up, s1 = _snap(np.asarray(up_vec, float))
    lv = np.asarray(left_vec, float)
    lv = lv - (lv @ up) * up
    if np.linalg.norm(lv) < 1e-9:          # no left-right information: conventional
        lv = np.array([1.0, 0.0, 0.0]) if abs(up[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
        lv = lv - (lv @ up) * up
    left, s2 = _snap(lv)
    if abs(left @ up) > 1e-9:              # snapped onto up's axis: keep exact
        left, s2 = lv / np.linalg.norm(lv), False
    fwd = np.cross(left, up)
    C = np.stack([left, up, fwd])
    return Axes(C, _name(up), _name(fwd), s1 and s2)


def stature(rest: np.ndarray, ends: np.ndarray, root: int = 0) -> tuple:
    """(estimated standing height, how) from rest points already in our axes (Y up).

    The rule of :meth:`core.formats.bvh.reader.Bvh.stature`, applied along the detected up axis.
    """
    y = np.concatenate([rest[:, 1], ends[:, 1]]) if ends.size else rest[:, 1]
    top, low, r = float(y.max()), float(y.min()), float(rest[root, 1])
    if r - low > 0.5 * (top - r):
        return top - low, "vertical extent of the rest pose"
    return (top - r) / B.VERTEX_ABOVE_HIP, f"no legs: top above the hips / {B.VERTEX_ABOVE_HIP}"


def resolve_units(bvh: B.Bvh, units, rest, ends, root) -> tuple:
    """(unit, metres per unit, source, reason) as :func:`core.formats.bvh.reader.resolve_units`, with the
    height measured along the detected up axis."""
    if units not in (None, "auto") or (bvh.header or {}).get("units") in B.UNITS:
        return B.resolve_units(bvh, units)
    h, how = stature(rest, ends, root)
    unit, why = B.infer_from_height(h, how, bvh.names)
    return unit, B.UNITS[unit], "inferred", why
