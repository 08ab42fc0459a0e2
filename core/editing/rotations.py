"""Joint rotations from and back to DOF values, and interpolation on rotations.

A joint's DOF are rotations about fixed axes of its own frame applied in the
order of :data:`core.model.skeleton.JOINT_DOFS` (intrinsic, see
:mod:`core.model.skeleton`).  Interpolating each DOF angle separately is not
interpolating the joint's rotation; :func:`interp_dof` slerps each joint's
rotation (scipy ``Slerp``) and decomposes the result back into that joint's
DOF, picking the Euler branch and the multiple of 2 pi closest to the
linearly interpolated angles.  One-DOF joints are interpolated linearly (that
is the slerp about a fixed axis).  Two-DOF joints are decomposed with the
missing axis last, which is dropped (slerp between rotations of two axes can
leave that surface by a small angle).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from ..model.skeleton import DOFS, JOINT_DOFS

_AXIS = "XYZ"


def _axes(joint):
    """[(dof index, axis 0..2, sign)] of a joint in application order."""
    out = []
    for i in JOINT_DOFS[joint]:
        ax = np.asarray(DOFS[i].axis)
        k = int(np.argmax(np.abs(ax)))
        out.append((i, k, float(np.sign(ax[k]))))
    return out


#: joints with two or three DOF (the ones interpolated on rotations)
MULTI = {j: _axes(j) for j in JOINT_DOFS if len(JOINT_DOFS[j]) >= 2}


def _seq(axes):
    ks = [k for _, k, _ in axes]
    return "".join(_AXIS[k] for k in ks + [k for k in range(3) if k not in ks])


def joint_rotation(joint: str, dof: np.ndarray) -> Rotation:
    """Local rotations of ``joint`` for DOF rows ``dof`` (N, n_dof), radians."""
    axes = MULTI[joint]
    ang = np.zeros((dof.shape[0], 3))
    for c, (i, _k, s) in enumerate(axes):
        ang[:, c] = s * dof[:, i]
    return Rotation.from_euler(_seq(axes), ang)


def joint_angles(joint: str, rot: Rotation, reference: np.ndarray) -> np.ndarray:
    """DOF values (M, n) of ``joint`` for rotations ``rot``, nearest to ``reference`` (M, n)."""
    axes = MULTI[joint]
    e = np.atleast_2d(rot.as_euler(_seq(axes)))
    alt = np.stack([e[:, 0] + np.pi, np.pi - e[:, 1], e[:, 2] + np.pi], axis=1)
    signs = np.array([s for _, _, s in axes])
    n = len(axes)
    cands = [(c[:, :n] * signs) for c in (e, alt)]
    cands = [reference + _wrap(c - reference) for c in cands]
    err = [np.abs(c - reference).sum(axis=1) for c in cands]
    return np.where((err[0] <= err[1])[:, None], cands[0], cands[1])


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def interp_dof(t_src, dof_src, t_dst) -> np.ndarray:
    """DOF rows at times ``t_dst`` from rows ``dof_src`` at increasing times ``t_src``.

    Each joint with several DOF is slerped on its rotation; one-DOF joints and
    anything outside ``t_src``'s span (held at the end values) are linear.
    """
    t_src = np.asarray(t_src, dtype=np.float64)
    t_dst = np.clip(np.asarray(t_dst, dtype=np.float64), t_src[0], t_src[-1])
    dof_src = np.asarray(dof_src, dtype=np.float64)
    lin = np.stack([np.interp(t_dst, t_src, dof_src[:, i]) for i in range(dof_src.shape[1])], axis=1)
    if len(t_src) < 2:
        return lin
    out = lin.copy()
    for joint, axes in MULTI.items():
        cols = [i for i, _, _ in axes]
        rot = Slerp(t_src, joint_rotation(joint, dof_src))(t_dst)
        out[:, cols] = joint_angles(joint, rot, lin[:, cols])
    return out


def interp_root(t_src, root_src, t_dst) -> np.ndarray:
    """Root motion rows (tx, ty, tz metres, rotation vector) at ``t_dst``: translation
    linear, rotation slerped."""
    t_src = np.asarray(t_src, dtype=np.float64)
    t_dst = np.clip(np.asarray(t_dst, dtype=np.float64), t_src[0], t_src[-1])
    out = np.stack([np.interp(t_dst, t_src, root_src[:, i]) for i in range(6)], axis=1)
    if len(t_src) >= 2:
        out[:, 3:] = Slerp(t_src, Rotation.from_rotvec(root_src[:, 3:]))(t_dst).as_rotvec()
    return out
