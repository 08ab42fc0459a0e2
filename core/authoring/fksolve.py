"""An authoring solver independent of the retargeting engine: numerical search over joint angles, checked by FK.

:func:`place` moves the seven arm DOF of one side (shoulder flexion,
abduction, rotation, elbow flexion, pronation, wrist flexion, deviation)
so that a sensitive point of that hand lies on a world target, exactly,
while the wrist frame comes as close as the joint limits allow to a wanted
rotation.  It is a constrained minimisation (scipy's SLSQP: orientation
error as the objective, the point's position as an equality constraint,
the character's joint limits as bounds) over plain forward kinematics
(:func:`core.model.kinematics.forward`), tried from the current pose and from a
few fixed starting poses until one is good.  It shares nothing with the engine's analytic arm IK
(:mod:`core.retarget.armik`), so a library authored with it does not flatter
that IK.  Same signature as the engine's ``reach``: ``(q_new, ok)``.

:func:`close_fingers` bends two fingers of one hand (their flexion DOF) until
two of its sensitive points touch: hand shapes with a pinch are solved, not
guessed.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize

from ..model.character import POINT_INDEX
from ..model.kinematics import forward
from ..model.skeleton import DOF_INDEX, JOINT_INDEX, hand_dofs

#: position tolerance of an accepted solution, metres
TOLERANCE = 1e-4
_ARM = ("shoulder_flexion", "shoulder_abduction", "shoulder_rotation", "elbow_flexion",
        "elbow_pronation", "wrist_flexion", "wrist_deviation")
#: further starting poses (degrees, ``_ARM`` order) tried when the current pose's solution is poor
_SEEDS = np.radians([[30.0, 20.0, 10.0, 80.0, 10.0, 0.0, 0.0],
                     [90.0, 30.0, 0.0, 90.0, 0.0, 0.0, 0.0],
                     [60.0, -10.0, 40.0, 120.0, 30.0, 0.0, 0.0]])
#: orientation objective (squared Frobenius norm) accepted without trying further seeds (about 6 degrees)
GOOD_ENOUGH = 0.03


def arm_indices(side: str) -> np.ndarray:
    return np.array([DOF_INDEX[f"{side}_{n}"] for n in _ARM])


def _solve(character, q, side, k, target, rotation, x0):
    """SLSQP from ``x0``: (arm DOF, position error m, orientation objective)."""
    idx = arm_indices(side)
    wrist = JOINT_INDEX[f"{side}_wrist"]
    lo, hi = character.limits[idx, 0], character.limits[idx, 1]
    cache = {}

    def pose(x):
        key = x.tobytes()
        if key not in cache:
            qq = q.copy()
            qq[idx] = x
            p = forward(character, qq[None])
            cache.clear()
            cache[key] = (p.points[0, k], p.rotations[0, wrist])
        return cache[key]

    def objective(x):
        if rotation is None:
            return float(np.sum((x - x0) ** 2))
        return float(np.sum((pose(x)[1] - rotation) ** 2))

    def position(x):
        return (pose(x)[0] - target) * 100.0          # centimetres: well scaled for SLSQP

    res = minimize(objective, np.clip(x0, lo, hi), method="SLSQP", bounds=list(zip(lo, hi)),
                   constraints=[{"type": "eq", "fun": position}],
                   options={"maxiter": 300, "ftol": 1e-12})
    x = np.clip(res.x, lo, hi)
    return x, float(np.linalg.norm(pose(x)[0] - target)), objective(x)


def place(character, q, side, point, target, hand_rotation=None):
    """Arm DOF of ``side`` moved so that ``point`` (full name) is at ``target`` (world, m).

    ``hand_rotation``: wanted world rotation of the wrist frame (3x3) or None
    (stay near the current angles).  Returns ``(q_new, ok)``; ``ok`` when the
    point is within :data:`TOLERANCE` of the target inside the joint limits.
    """
    q = np.asarray(q, dtype=np.float64)
    idx = arm_indices(side)
    k = POINT_INDEX[point]
    target = np.asarray(target, dtype=np.float64)
    R = None if hand_rotation is None else np.asarray(hand_rotation, dtype=np.float64)
    best = None
    for x0 in (q[idx], *_SEEDS):
        x, err, obj = _solve(character, q, side, k, target, R, x0)
        if best is None or (err <= TOLERANCE, -obj) > (best[1] <= TOLERANCE, -best[2]):
            best = (x, err, obj)
        if best[1] <= TOLERANCE and best[2] <= GOOD_ENOUGH:
            break
    out = q.copy()
    out[idx] = best[0]
    return out, best[1] <= TOLERANCE


def close_fingers(character, q, side, a, b, dofs):
    """Bend ``dofs`` (DOF names without side) of one hand until points ``a`` and ``b`` (names without side) touch.

    Least change of those DOF from ``q`` with |a - b| = 0 as the constraint,
    within the joint limits.  Returns ``(q_new, distance m)``.
    """
    q = np.asarray(q, dtype=np.float64)
    idx = np.array([DOF_INDEX[f"{side}_{d}"] for d in dofs])
    assert set(idx.tolist()) <= set(hand_dofs(side))
    ka, kb = POINT_INDEX[f"{side}_{a}"], POINT_INDEX[f"{side}_{b}"]
    lo, hi = character.limits[idx, 0], character.limits[idx, 1]

    def gap(x):
        qq = q.copy()
        qq[idx] = x
        p = forward(character, qq[None]).points[0]
        return (p[ka] - p[kb]) * 100.0

    res = minimize(lambda x: float(np.sum((x - q[idx]) ** 2)), np.clip(q[idx], lo, hi), method="SLSQP",
                   bounds=list(zip(lo, hi)), constraints=[{"type": "eq", "fun": gap}],
                   options={"maxiter": 300, "ftol": 1e-12})
    out = q.copy()
    out[idx] = np.clip(res.x, lo, hi)
    return out, float(np.linalg.norm(gap(out[idx]))) / 100.0
