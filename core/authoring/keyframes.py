"""Keyframe specifications of signs, solved on a character and interpolated.

A sign is a list of :class:`Key` (time in seconds, a pose for each arm).  An
arm pose :class:`Arm` names a hand shape and, optionally, a sensitive point of
that hand placed at a target :class:`At`: a head point (pushed ``out`` metres
along the head ellipsoid's outward normal, plus a world ``offset``), a point of
the other hand (plus an ``offset`` in the other hand's wrist frame), or a
position relative to a joint of the body (world ``offset``).  The wrist
orientation is requested as world directions of the fingers and of the palm
(see :func:`core.authoring.ik.hand_rotation`).

For hand-hand targets the other hand is placed first, then this hand reaches
the point computed from the other hand's placed point.  DOF values between
keys are interpolated per DOF with a monotone cubic (PCHIP): C1-smooth, equal
neighbouring keys give an exact hold, and values never overshoot the keys, so
an interpolated pose stays within the joint limits whenever the keys do.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..model.character import POINT_INDEX
from ..model.clip import Clip
from ..model.kinematics import forward
from ..model.skeleton import DOF_INDEX, JOINT_INDEX, N_DOF
from .handshapes import apply_shape
from .ik import hand_rotation, reach

FPS = 30.0


@dataclass(frozen=True)
class At:
    """Where a hand point goes.

    kind : ``"head"`` (``name`` a head point), ``"hand"`` (``name`` a point of the
        other hand without side prefix), ``"body"`` (``name`` a joint; for
        ``"shoulder"`` the shoulder of the moving arm's side) or ``"arm"``
        (``name`` ``"forearm"`` or ``"upper_arm"`` of the other arm, ``out``
        the fraction of the way from its proximal to its distal joint).
    out : metres along the head surface's outward normal (head targets).
    surface : head targets: the point plus ``offset`` is first moved onto the
        head ellipsoid along the ray from its centre (a stroke along the head).
    offset : metres; world axes for head and body targets, the other hand's
        wrist frame for hand targets.
    world : metres, a further offset in world axes (any kind).
    """

    kind: str
    name: str
    out: float = 0.0
    offset: tuple = (0.0, 0.0, 0.0)
    world: tuple = (0.0, 0.0, 0.0)
    surface: bool = False


@dataclass(frozen=True)
class Arm:
    """Pose of one arm: a hand shape, and optionally ``point`` (hand point without side) ``at`` a target."""

    shape: str = "relaxed"
    point: str | None = None
    at: At | None = None
    fingers: tuple | None = None   # world direction of the fingers
    palm: tuple | None = None      # world direction the palm faces


@dataclass(frozen=True)
class Key:
    t: float
    r: Arm = Arm()
    l: Arm = Arm()


@dataclass(frozen=True)
class Contact:
    """An intended contact of two sensitive points (full names) from ``t0`` to ``t1`` seconds."""

    t0: float
    t1: float
    a: str
    b: str


@dataclass
class Sign:
    gloss: str
    meaning: str
    contact_class: str
    keys: list
    contacts: list = field(default_factory=list)
    how: str = ""           # one line: how it was authored


#: neutral arm DOF (degrees): elbows bent, hands relaxed in front of the thighs
NEUTRAL = {"shoulder_flexion": 12.0, "shoulder_abduction": 10.0, "shoulder_rotation": 10.0,
           "elbow_flexion": 55.0, "elbow_pronation": 10.0, "wrist_flexion": 5.0}


def neutral_arm(q: np.ndarray, side: str) -> np.ndarray:
    out = np.array(q, dtype=np.float64)
    for k, v in NEUTRAL.items():
        out[DOF_INDEX[f"{side}_{k}"]] = np.radians(v)
    return out


def head_normal(character, name: str, pose=None) -> np.ndarray:
    """Outward unit normal of the head ellipsoid at (the projection of) head point ``name``."""
    pose = pose if pose is not None else forward(character, np.zeros(N_DOF))
    sk = JOINT_INDEX["skullbase"]
    R = pose.rotations[0, sk]
    c = pose.positions[0, sk] + R @ np.asarray(character.body["head"]["centre"])
    radii = np.asarray(character.body["head"]["radii"])
    x = R.T @ (pose.points[0, POINT_INDEX[name]] - c)
    n = R @ (x / radii ** 2)
    return n / np.linalg.norm(n)


class AuthoringError(RuntimeError):
    """A keyframe could not be posed (unreachable target)."""


def _target(character, q, side, at: At) -> np.ndarray:
    return _base_target(character, q, side, at) + np.asarray(at.world, dtype=np.float64)


def _base_target(character, q, side, at: At) -> np.ndarray:
    pose = forward(character, q)
    if at.kind == "head" and at.surface:
        return _on_head(character, pose, pose.points[0, POINT_INDEX[at.name]] + np.asarray(at.offset), at.out)
    if at.kind == "head":
        p = pose.points[0, POINT_INDEX[at.name]]
        return p + at.out * head_normal(character, at.name, pose) + np.asarray(at.offset)
    if at.kind == "arm":
        other = "l" if side == "r" else "r"
        a, b = ("shoulder", "elbow") if at.name == "upper_arm" else ("elbow", "wrist")
        pa, pb = (pose.positions[0, JOINT_INDEX[f"{other}_{j}"]] for j in (a, b))
        return pa + at.out * (pb - pa) + np.asarray(at.offset)
    if at.kind == "hand":
        other = "l" if side == "r" else "r"
        p = pose.points[0, POINT_INDEX[f"{other}_{at.name}"]]
        R = pose.rotations[0, JOINT_INDEX[f"{other}_wrist"]]
        return p + R @ np.asarray(at.offset)
    if at.kind == "body":
        j = f"{side}_shoulder" if at.name == "shoulder" else at.name
        return pose.positions[0, JOINT_INDEX[j]] + np.asarray(at.offset)
    raise ValueError(f"unknown target kind {at.kind!r}")


def _on_head(character, pose, p, out) -> np.ndarray:
    """``p`` moved onto the head ellipsoid along the ray from its centre, then ``out`` metres along the normal."""
    sk = JOINT_INDEX["skullbase"]
    R = pose.rotations[0, sk]
    c = pose.positions[0, sk] + R @ np.asarray(character.body["head"]["centre"])
    radii = np.asarray(character.body["head"]["radii"])
    x = R.T @ (p - c)
    x = x / np.linalg.norm(x / radii)
    n = R @ (x / radii ** 2)
    return c + R @ x + out * n / np.linalg.norm(n)


def _pose_arm(character, q, side, arm: Arm, where: str, solver=reach) -> np.ndarray:
    q = apply_shape(q, side, arm.shape)
    if arm.point is None:
        return neutral_arm(q, side)
    R = None
    if arm.fingers is not None:
        R = hand_rotation(side, arm.fingers, arm.palm)
    target = _target(character, q, side, arm.at)
    q, ok = solver(character, q, side, f"{side}_{arm.point}", target, R)
    if not ok:
        raise AuthoringError(f"{where}: {side}_{arm.point} cannot reach its target")
    return q


def solve_keys(character, sign: Sign, solver=reach) -> list:
    """DOF vectors (70,) radians for every key of ``sign``, each seeded by the previous one.

    ``solver(character, q, side, point, target, hand_rotation) -> (q, ok)``
    places a hand point: the engine's ``reach`` (the bundled library) or
    :func:`core.authoring.fksolve.place` (the large library).
    """
    q = neutral_arm(neutral_arm(np.zeros(N_DOF), "l"), "r")
    out = []
    for k, key in enumerate(sign.keys):
        if k and (key.r, key.l) == (sign.keys[k - 1].r, sign.keys[k - 1].l):
            out.append(q.copy())   # a hold: exactly the previous pose
            continue
        order = ("l", "r") if (key.r.at is not None and key.r.at.kind in ("hand", "arm")) else ("r", "l")
        for side in order:
            q = _pose_arm(character, q, side, getattr(key, side), f"{sign.gloss} key {k}", solver)
        out.append(q.copy())
    return out


def interpolate(times, poses, fps: float = FPS) -> np.ndarray:
    """(N, 70) DOF at ``fps`` from key ``times`` (s) and key ``poses`` by monotone cubic interpolation."""
    from scipy.interpolate import PchipInterpolator

    frames = np.array([round(t * fps) for t in times], dtype=np.float64)
    if np.any(np.diff(frames) <= 0):
        raise ValueError("keys must be at least one frame apart and in time order")
    f = PchipInterpolator(frames, np.asarray(poses), axis=0)
    return f(np.arange(int(frames[-1]) + 1, dtype=np.float64))


def build_clip(character, sign: Sign, fps: float = FPS, solver=reach,
               generator: str = "core.authoring.build_library") -> Clip:
    """The clip of ``sign`` on ``character`` with its keyframes and intended contacts in ``extra``."""
    poses = solve_keys(character, sign, solver)
    dof = interpolate([k.t for k in sign.keys], poses, fps)
    contacts = [{"frames": [int(round(c.t0 * fps)), int(round(c.t1 * fps))], "points": [c.a, c.b]}
                for c in sign.contacts]
    return Clip(dof=dof, fps=fps, gloss=sign.gloss, meaning=sign.meaning,
                contact_class=sign.contact_class, character=character.name,
                provenance={"kind": "authored", "generator": generator},
                extra={"keyframes": [int(round(k.t * fps)) for k in sign.keys],
                       "contacts": contacts, "how": sign.how})
