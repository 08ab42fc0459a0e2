"""Making contact pins from what a frame shows (the key pair the analysis found)."""

from __future__ import annotations

from ..model.character import point_label
from ..model.frames import number
from ..model.clip import ContactPin
from .commands import EditError


def frame_key_pairs(info: dict) -> list[tuple[str, str]]:
    """The key pairs ``(hand point, other point)`` of one frame's diagnostics
    (``RetargetResult.frame_info(i)``), strongest relation first."""
    rels = sorted(info.get("relations") or [], key=lambda r: -float(r.get("weight", 0.0)))
    out = []
    for r in rels:
        key = r.get("key") or []
        if len(key) == 2 and all(isinstance(k, str) for k in key):   # one pair [a, b]
            key = [key]
        out += [tuple(p) for p in key]
    return out


def pin_from_frame(info: dict, start: int, end: int, weight: float = 1.0) -> ContactPin:
    """A pin on the strongest key pair of a frame, over frames ``start..end``."""
    pairs = frame_key_pairs(info)
    if not pairs:
        f = info.get("frame")
        raise EditError(f"frame {number(f) if isinstance(f, int) else '?'} has no key pair to pin")
    a, b = pairs[0]
    return ContactPin(a=a, b=b, start=int(start), end=int(end), weight=float(weight),
                      name=f"{point_label(a)} on {point_label(b)}")
