"""Named hand shapes as values of the 25 finger DOF of one hand.

Angles are given in degrees for readability and returned in radians.  The DOF
signs are those of :mod:`core.model.skeleton` (positive flexion curls a digit toward
the palm, positive abduction spreads it away from the middle finger), so the
same shape means the same anatomy on both hands.  Every shape lies within the
default finger limits of :mod:`core.model.skeleton` (checked by the tests).
"""

from __future__ import annotations

import numpy as np

from ..model.skeleton import DIGITS, DOF_INDEX

_CURL = (90.0, 100.0, 60.0)         # MCP, PIP, DIP of a finger closed in a fist
_STRAIGHT = (0.0, 0.0, 0.0)
_THUMB_OVER = {"flexion": 35.0, "abduction": 20.0, "roll": 30.0, "2": 35.0, "3": 25.0}
_THUMB_OUT = {"flexion": -10.0, "abduction": 55.0, "roll": 0.0, "2": 0.0, "3": 0.0}
_THUMB_SIDE = {"flexion": 5.0, "abduction": 5.0, "roll": 0.0, "2": 5.0, "3": 5.0}


def _shape(fingers: dict, thumb: dict, spread: float = 0.0) -> dict:
    """{dof suffix: degrees} from per-finger (MCP, PIP, DIP) flexion and a thumb dict."""
    out = {}
    for d in DIGITS[1:]:
        m, p, t = fingers.get(d, _CURL)
        out[f"{d}1_flexion"] = m
        out[f"{d}2_flexion"] = p
        out[f"{d}3_flexion"] = t
        out[f"{d}1_abduction"] = {"index": 1.0, "middle": 0.0, "ring": 0.7, "pinky": 1.4}[d] * spread
        out[f"{d}1_roll"] = 0.0
    out["thumb1_flexion"] = thumb["flexion"]
    out["thumb1_abduction"] = thumb["abduction"]
    out["thumb1_roll"] = thumb["roll"]
    out["thumb2_flexion"] = thumb["2"]
    out["thumb3_flexion"] = thumb["3"]
    return out


_S = {d: _STRAIGHT for d in DIGITS[1:]}
_RELAXED = {d: (15.0, 20.0, 10.0) for d in DIGITS[1:]}

#: shape name -> {dof suffix (without side): degrees}
SHAPES = {
    # all fingers straight and together, thumb alongside ("B")
    "flat": _shape(_S, _THUMB_SIDE),
    # all fingers straight and spread, thumb out ("5")
    "open": _shape(_S, _THUMB_OUT, spread=12.0),
    # slightly curled, the hanging hand at rest
    "relaxed": _shape(_RELAXED, {"flexion": 10.0, "abduction": 15.0, "roll": 10.0, "2": 10.0, "3": 10.0}),
    # closed fist, thumb across the fingers ("S")
    "fist": _shape({}, _THUMB_OVER),
    # index finger extended, the others closed ("1")
    "index": _shape({"index": _STRAIGHT}, _THUMB_OVER),
    # index and middle extended and spread ("V", the number two)
    "v": _shape({"index": _STRAIGHT, "middle": _STRAIGHT}, _THUMB_OVER, spread=10.0),
    # index, middle and ring extended ("W", the number three)
    "w": _shape({"index": _STRAIGHT, "middle": _STRAIGHT, "ring": _STRAIGHT}, _THUMB_OVER, spread=8.0),
    # index extended and thumb out ("L"), for the rectangle and the heart
    "l": _shape({"index": _STRAIGHT}, _THUMB_OUT),
    # fist with the thumb up ("good")
    "thumb_up": _shape({}, {"flexion": -15.0, "abduction": 40.0, "roll": 0.0, "2": 0.0, "3": 0.0}),
    # cupped hand ("C")
    "cupped": _shape({d: (30.0, 45.0, 20.0) for d in DIGITS[1:]},
                     {"flexion": 15.0, "abduction": 45.0, "roll": 20.0, "2": 15.0, "3": 10.0}),
    # clawed, spread fingers (rain)
    "claw": _shape({d: (20.0, 70.0, 55.0) for d in DIGITS[1:]}, _THUMB_OUT, spread=10.0),
    # index hooked (friend)
    "hook": _shape({"index": (20.0, 80.0, 60.0)}, _THUMB_OVER),
    # thumb and index pinching, other fingers closed (earring)
    "pinch": _shape({"index": (45.0, 45.0, 25.0)},
                    {"flexion": 25.0, "abduction": 45.0, "roll": 40.0, "2": 10.0, "3": 10.0}),
}


def shape_dof(side: str, name: str) -> dict:
    """{DOF index: radians} of a named hand shape on side ``'l'`` or ``'r'``.

    Raises KeyError naming the known shapes for an unknown name.
    """
    if name not in SHAPES:
        raise KeyError(f"unknown hand shape {name!r} (known: {', '.join(SHAPES)})")
    return {DOF_INDEX[f"{side}_{k}"]: float(np.radians(v)) for k, v in SHAPES[name].items()}


def apply_shape(q: np.ndarray, side: str, name: str) -> np.ndarray:
    """A copy of the DOF vector ``q`` (70,) with the hand of ``side`` in shape ``name``."""
    out = np.array(q, dtype=np.float64)
    for i, v in shape_dof(side, name).items():
        out[i] = v
    return out
