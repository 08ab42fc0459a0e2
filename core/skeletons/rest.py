"""What an imported skeleton's rest pose is: arms (T, A at an angle, down), palms, elbows.

All directions are taken from the rest positions in our axes (after
:mod:`.axes`): the upper arm's angle below the horizontal (0: T-pose, 90:
arms hanging), its forward angle, the rest bend of the elbow, and the palm's
facing from the hand's rest twist (:func:`core.skeletons.align.hand_twist`),
and how curled each digit is.
"""

from __future__ import annotations

import numpy as np

from .align import hand_alignment

#: elevation below the horizontal (degrees) up to which the arms are a T-pose; arms
#: steeper than ARMS_DOWN hang
T_POSE, ARMS_DOWN = 15.0, 75.0

_FACING = {(1, 1): "up", (1, -1): "down", (2, 1): "forward", (2, -1): "back"}


def _deg(x) -> float:
    return round(float(np.degrees(x)), 1)


def arm_pose(sk, s: str) -> dict:
    """Rest description of one arm (``s`` is ``"l"`` or ``"r"``)."""
    P, idx = sk.rest, sk.idx
    up = P[idx[f"{s}_elbow"]] - P[idx[f"{s}_shoulder"]]
    fo = P[idx[f"{s}_wrist"]] - P[idx[f"{s}_elbow"]]
    if min(np.linalg.norm(up), np.linalg.norm(fo)) < 1e-9:
        return {"pose": "unknown (a zero-length arm bone)", "palm": "unknown"}
    u = up / np.linalg.norm(up)
    elev = _deg(np.arcsin(np.clip(-u[1], -1, 1)))
    fwd = _deg(np.arcsin(np.clip(u[2], -1, 1)))
    bend = _deg(np.arccos(np.clip(u @ fo / np.linalg.norm(fo), -1, 1)))
    if abs(fwd) > 60:
        kind = "arms forward" if fwd > 0 else "arms back"
    elif elev < T_POSE:
        kind = "T-pose"
    elif elev < ARMS_DOWN:
        kind = f"A-pose ({elev:g} deg below horizontal)"
    else:
        kind = "arms down"
    out = {"pose": kind, "below_horizontal_deg": elev, "forward_deg": fwd,
           "elbow_bend_deg": bend, "palm": palm_facing(sk, s)}
    if sk.mapping.has_fingers(s):
        out["finger_curl_deg"] = finger_curl(sk, s)
    return out


def finger_curl(sk, s: str) -> dict:
    """Rest curl of each digit (degrees): the angle between its first bone and the
    direction from its last joint to its tip (0: straight)."""
    P, idx = sk.rest, sk.idx
    out = {}
    for d in ("thumb", "index", "middle", "ring", "pinky"):
        a = P[idx[f"{s}_{d}2"]] - P[idx[f"{s}_{d}1"]]
        b = sk.tip(idx[f"{s}_{d}3"])
        if b is None or min(np.linalg.norm(a), np.linalg.norm(b)) < 1e-9:
            continue
        out[d] = _deg(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)))
    return out


def _direction(n, sx) -> str:
    """The word for a unit vector's dominant axis (our axes; ``sx`` +1 left, -1 right)."""
    k = int(np.argmax(np.abs(n)))
    if k == 0:
        return "in" if n[0] * sx < 0 else "out"
    return _FACING[(k, int(np.sign(n[k])))]


def palm_facing(sk, s: str) -> str:
    """Where the palm faces at rest: down, up, forward, back, in (toward the body), out,
    or two of them (``down-in``: between, the first more) when the second axis holds more
    than half of the direction; ``unknown (no fingers)`` without finger joints."""
    if not sk.mapping.has_fingers(s):
        return "unknown (no fingers)"
    sx = 1.0 if s == "l" else -1.0
    n = hand_alignment(None, sk, s) @ np.array([-sx, 0.0, 0.0])   # our palm faces the thigh
    first = _direction(n, sx)
    rest = n.copy()
    rest[int(np.argmax(np.abs(n)))] = 0.0
    if np.abs(rest).max() > 0.5:
        return f"{first}-{_direction(rest, sx)}"
    return first


def rest_pose(sk) -> dict:
    """Both arms, and a one-word summary when they agree."""
    arms = {side: arm_pose(sk, s) for s, side in (("l", "left"), ("r", "right"))}
    kinds = {a["pose"].split(" (")[0] for a in arms.values()}
    palms = {a["palm"] for a in arms.values()}
    summary = kinds.pop() if len(kinds) == 1 else "mixed"
    if len(palms) == 1 and not next(iter(palms)).startswith("unknown"):
        summary += f", palms {next(iter(palms))}"
    return {"summary": summary, **arms}
