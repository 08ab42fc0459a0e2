"""Finger-chain IK for secondary sensitive points (Ge et al. 2005, section 6).

With shoulder, elbow and wrist already solved, a secondary point that lies on
a finger is moved to its mapped target by the five DOF of that digit
(joint 1: flexion, abduction, roll; joints 2 and 3: flexion), within the
finger's limits, keeping every other hand DOF.  Damped least squares with a
fading pull towards the original angles (so the hand shape changes as
little as possible), projected onto the limits; vectorised over frames.  The
normal equations of each step are compiled (:mod:`.kernel_finger`) beside this
numpy reference (:func:`_chain_point`).
"""

from __future__ import annotations

import numpy as np

from ..model.skeleton import DIGITS, DOFS, JOINT_INDEX, JOINT_NAMES, digit_dofs
from ..model.transforms import cross3, matrix_from_axis_index
from . import kernel, kernel_finger


def _joint_digit(j):
    """(side, digit, level 1..3) of finger joint j, or None."""
    name = JOINT_NAMES[j]
    for d in DIGITS:
        for lvl in (1, 2, 3):
            if name.endswith(f"_{d}{lvl}") and name[1] == "_":
                return name[0], d, lvl
    return None


_JOINT_DIGIT = tuple(_joint_digit(j) for j in range(len(JOINT_NAMES)))
#: per side, the digit number (0..4, in DIGITS order) of each joint on one of its fingers, -1 elsewhere
JOINT_DIGIT_NUMBER = {s: np.array([DIGITS.index(d[1]) if d is not None and d[0] == s else -1 for d in _JOINT_DIGIT])
                      for s in "rl"}


def point_digit(character, k):
    """(side, digit, joint level 1..3) of the finger joint point k hangs on, or None."""
    return _JOINT_DIGIT[int(character.point_joint[k])]


def _chain(character, side, digit):
    """Static description of one digit: per level the joint offset and its DOF (column, axis, sign)."""
    idx = digit_dofs(side, digit)
    levels = []
    for level in (1, 2, 3):
        j = JOINT_INDEX[f"{side}_{digit}{level}"]
        dofs = []
        for c, i in enumerate(idx):
            if DOFS[i].joint == JOINT_NAMES[j]:
                ax = np.array(DOFS[i].axis)
                a = int(np.argmax(np.abs(ax)))
                dofs.append((c, a, float(np.sign(ax[a]))))
        levels.append((character.offsets[j], dofs))
    return levels


def _chain_point(levels, lvl, p_local, Rw, W, qd, jacobian=False):
    """World position of a point on a digit for digit DOF qd (M, 5), wrist frame (Rw, W).

    With ``jacobian`` also returns dP/dqd (M, 3, 5): for a revolute DOF the
    column is (world axis) x (P - joint position).
    """
    R, pos = Rw, W
    axes, origins = [], []
    for level, (off, dofs) in enumerate(levels, start=1):
        pos = pos + (R @ off[:, None])[..., 0]
        for c, a, sg in dofs:
            axes.append((c, sg * R[:, :, a]))
            origins.append(pos)
            R = R @ matrix_from_axis_index(a, sg * qd[:, c])
        if level == lvl:
            P = pos + (R @ p_local[:, None])[..., 0]
            if not jacobian:
                return P
            J = np.zeros(P.shape + (qd.shape[1],))
            for (c, ax), o in zip(axes, origins):
                J[:, :, c] = cross3(ax, P - o)
            return P, J
    raise AssertionError


def _numpy_steps(levels, lvl, pl, Rw, W, x0, target, damping):
    """The reference's (system, point) functions of :func:`solve_finger`'s loop."""
    n = x0.shape[1]

    def system(x, mu):
        P, Jm = _chain_point(levels, lvl, pl, Rw, W, x, jacobian=True)   # (M, 3), (M, 3, n)
        r = P - target
        A = np.swapaxes(Jm, 1, 2) @ Jm + (damping + mu) * np.eye(n)
        b = -(np.einsum("mji,mj->mi", Jm, r) + mu * (x - x0))
        return A, b
    return system, lambda x: _chain_point(levels, lvl, pl, Rw, W, x)


def _compiled_steps(levels, lvl, pl, Rw, W, x0, target, damping):
    """The same functions on the compiled kernel (:mod:`.kernel_finger`)."""
    c = np.ascontiguousarray
    digit = kernel_finger.pack_digit(levels)
    pl, Rw, W, target, x0 = c(pl, dtype=np.float64), c(Rw), c(W), c(target, dtype=np.float64), c(x0)

    def system(x, mu):
        return kernel_finger.system(*digit, lvl, pl, Rw, W, c(x), x0, target, mu, damping + mu)
    return system, lambda x: kernel_finger.points(*digit, lvl, pl, Rw, W, c(x))


def solve_finger(character, q, pose, k, target, iters=20, damping=1e-6, pull=0.01):
    """Move point ``k`` (on a finger) of frames ``q`` (M, 70) towards ``target`` (M, 3).

    ``pose`` is the forward-kinematics Pose of ``q``.  Returns (q_new, error (M,)).
    Frames whose point is not on a finger are returned unchanged with error NaN.
    The normal equations of each step are built by the compiled kernel
    (:mod:`.kernel_finger`) unless the numpy reference is selected
    (:func:`.kernel.backend`); both give the same steps.
    """
    info = point_digit(character, k)
    q = np.array(q, dtype=np.float64)
    if info is None:
        return q, np.full(q.shape[0], np.nan)
    side, digit, lvl = info
    idx = np.array(digit_dofs(side, digit))
    lo, hi = character.limits[idx, 0], character.limits[idx, 1]
    w = JOINT_INDEX[f"{side}_wrist"]
    Rw, W = pose.rotations[:, w], pose.positions[:, w]
    x0 = q[:, idx].copy()
    x = x0.copy()
    steps = _compiled_steps if kernel.backend() == "numba" else _numpy_steps
    system, point = steps(_chain(character, side, digit), lvl, character.point_offset[k], Rw, W, x0,
                          target, damping)
    for it in range(iters):
        mu = pull * 0.5 ** it  # the pull fades so the target is reached when it can be
        A, b = system(x, mu)
        dx = np.linalg.solve(A, b[..., None])[..., 0]
        x = np.clip(x + dx, lo, hi)
    q[:, idx] = x
    err = np.linalg.norm(point(x) - target, axis=1)
    return q, err
