"""Rotation helpers, vectorised over leading axes.

Conventions (used everywhere in SignRetarget, see ``docs/conventions.md``):

* metres, right-handed world frame, **Y up**, the character faces **+Z**,
  the character's left is **+X**;
* column vectors: a rotation matrix ``R`` maps local to parent, ``v_parent = R @ v_local``;
* angles in radians inside the engine, degrees in files (clips, BVH, character limits);
* quaternions are ``(w, x, y, z)``.

Every function accepts arrays with arbitrary leading axes ``(...)`` and returns
float64 arrays.
"""

from __future__ import annotations

import numpy as np

AXES = {"X": 0, "Y": 1, "Z": 2}


def check_vectors(v, name="vectors"):
    """Return ``v`` as float64 with a last axis of length 3, else raise ValueError."""
    a = np.asarray(v, dtype=np.float64)
    if a.shape[-1:] != (3,):
        raise ValueError(f"Expected {name} of shape (..., 3), got {a.shape}")
    return a


def matrix_from_axis_index(axis: int, angle) -> np.ndarray:
    """Rotation matrices about principal axis ``axis`` (0=X, 1=Y, 2=Z) by ``angle``.

    ``angle`` has shape ``(...)``; the result has shape ``(..., 3, 3)``.
    """
    angle = np.asarray(angle, dtype=np.float64)
    c, s = np.cos(angle), np.sin(angle)
    out = np.zeros(angle.shape + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    out[..., axis, axis] = 1.0
    out[..., i, i] = c
    out[..., j, j] = c
    out[..., i, j] = -s
    out[..., j, i] = s
    return out


def matrix_from_axis_angle(axis, angle) -> np.ndarray:
    """Rodrigues: rotation about unit ``axis`` (..., 3) by ``angle`` (...)."""
    axis = check_vectors(axis, "axis")
    angle = np.asarray(angle, dtype=np.float64)
    x, y, z = axis[..., 0], axis[..., 1], axis[..., 2]
    c, s = np.cos(angle), np.sin(angle)
    C = 1.0 - c
    out = np.empty(np.broadcast(x, angle).shape + (3, 3))
    out[..., 0, 0] = c + x * x * C
    out[..., 0, 1] = x * y * C - z * s
    out[..., 0, 2] = x * z * C + y * s
    out[..., 1, 0] = y * x * C + z * s
    out[..., 1, 1] = c + y * y * C
    out[..., 1, 2] = y * z * C - x * s
    out[..., 2, 0] = z * x * C - y * s
    out[..., 2, 1] = z * y * C + x * s
    out[..., 2, 2] = c + z * z * C
    return out


def matrix_from_rotvec(rotvec) -> np.ndarray:
    """Rotation matrices from rotation vectors (axis * angle), (..., 3) -> (..., 3, 3)."""
    rotvec = check_vectors(rotvec, "rotation vectors")
    angle = np.linalg.norm(rotvec, axis=-1)
    safe = np.where(angle > 1e-12, angle, 1.0)
    axis = rotvec / safe[..., None]
    axis = np.where((angle > 1e-12)[..., None], axis, np.array([1.0, 0.0, 0.0]))
    return matrix_from_axis_angle(axis, angle)


def rotvec_from_matrix(R) -> np.ndarray:
    """Rotation vectors from rotation matrices (robust near 0 and pi)."""
    R = np.asarray(R, dtype=np.float64)
    q = quaternion_from_matrix(R)
    w = np.clip(q[..., 0], -1.0, 1.0)
    v = q[..., 1:]
    sign = np.where(w < 0, -1.0, 1.0)
    w, v = w * sign, v * sign[..., None]
    n = np.linalg.norm(v, axis=-1)
    angle = 2.0 * np.arctan2(n, w)
    scale = np.where(n > 1e-12, angle / np.where(n > 1e-12, n, 1.0), 2.0)
    return v * scale[..., None]


def euler_from_matrix(R, order: str) -> np.ndarray:
    """Intrinsic Euler angles for a sequence of three distinct axes, e.g. ``"XZY"``.

    Returns angles ``(a, b, c)`` with ``R = R_order[0](a) @ R_order[1](b) @ R_order[2](c)``,
    the middle angle in ``[-pi/2, pi/2]``. Shape ``(..., 3, 3) -> (..., 3)``.
    """
    R = np.asarray(R, dtype=np.float64)
    i, j, k = (AXES[c] for c in order)
    if len({i, j, k}) != 3:
        raise ValueError(f"Expected three distinct axes, got {order!r}")
    # parity: +1 for cyclic (XYZ, YZX, ZXY), -1 otherwise
    par = 1.0 if (j - i) % 3 == 1 else -1.0
    sb = np.clip(par * R[..., i, k], -1.0, 1.0)
    b = np.arcsin(sb)
    a = np.arctan2(-par * R[..., j, k], R[..., k, k])
    c = np.arctan2(-par * R[..., i, j], R[..., i, i])
    # gimbal lock: put everything into the first angle
    lock = np.abs(sb) > 1.0 - 1e-12
    if np.any(lock):
        a_l = np.arctan2(par * R[..., k, j], R[..., j, j])
        a = np.where(lock, a_l, a)
        c = np.where(lock, 0.0, c)
    return np.stack([a, b, c], axis=-1)


def matrix_from_euler(angles, order: str) -> np.ndarray:
    """Inverse of :func:`euler_from_matrix`."""
    angles = np.asarray(angles, dtype=np.float64)
    out = matrix_from_axis_index(AXES[order[0]], angles[..., 0])
    for n in range(1, len(order)):
        out = out @ matrix_from_axis_index(AXES[order[n]], angles[..., n])
    return out


def euler_two_from_matrix(R, order: str) -> tuple[np.ndarray, np.ndarray]:
    """Best two-axis decomposition ``R ~ R_order[0](a) @ R_order[1](b)``.

    Exact when ``R`` lies on that two-parameter family; otherwise the residual
    rotation about the third axis is dropped.
    """
    R = np.asarray(R, dtype=np.float64)
    k = 3 - AXES[order[0]] - AXES[order[1]]
    abc = euler_from_matrix(R, order[0] + order[1] + "XYZ"[k])
    return abc[..., 0], abc[..., 1]


def quaternion_from_matrix(R) -> np.ndarray:
    """Unit quaternions (w, x, y, z) from rotation matrices, w >= 0."""
    R = np.asarray(R, dtype=np.float64)
    m = R
    t = m[..., 0, 0] + m[..., 1, 1] + m[..., 2, 2]
    q = np.empty(R.shape[:-2] + (4,))
    cands = np.stack(
        [t, m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]], axis=-1
    )
    best = np.argmax(cands, axis=-1)
    # case w
    s = np.sqrt(np.maximum(1.0 + t, 1e-300)) * 2.0
    qw = np.stack([0.25 * s, (m[..., 2, 1] - m[..., 1, 2]) / s,
                   (m[..., 0, 2] - m[..., 2, 0]) / s, (m[..., 1, 0] - m[..., 0, 1]) / s], -1)
    s = np.sqrt(np.maximum(1.0 + m[..., 0, 0] - m[..., 1, 1] - m[..., 2, 2], 1e-300)) * 2.0
    qx = np.stack([(m[..., 2, 1] - m[..., 1, 2]) / s, 0.25 * s,
                   (m[..., 0, 1] + m[..., 1, 0]) / s, (m[..., 0, 2] + m[..., 2, 0]) / s], -1)
    s = np.sqrt(np.maximum(1.0 + m[..., 1, 1] - m[..., 0, 0] - m[..., 2, 2], 1e-300)) * 2.0
    qy = np.stack([(m[..., 0, 2] - m[..., 2, 0]) / s, (m[..., 0, 1] + m[..., 1, 0]) / s,
                   0.25 * s, (m[..., 1, 2] + m[..., 2, 1]) / s], -1)
    s = np.sqrt(np.maximum(1.0 + m[..., 2, 2] - m[..., 0, 0] - m[..., 1, 1], 1e-300)) * 2.0
    qz = np.stack([(m[..., 1, 0] - m[..., 0, 1]) / s, (m[..., 0, 2] + m[..., 2, 0]) / s,
                   (m[..., 1, 2] + m[..., 2, 1]) / s, 0.25 * s], -1)
    allq = np.stack([qw, qx, qy, qz], axis=-2)
    q = np.take_along_axis(allq, best[..., None, None], axis=-2)[..., 0, :]
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0, -q, q)


def matrix_from_quaternion(q) -> np.ndarray:
    """Rotation matrices from quaternions (w, x, y, z); normalises the input."""
    q = np.asarray(q, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out = np.empty(q.shape[:-1] + (3, 3))
    out[..., 0, 0] = 1 - 2 * (y * y + z * z)
    out[..., 0, 1] = 2 * (x * y - z * w)
    out[..., 0, 2] = 2 * (x * z + y * w)
    out[..., 1, 0] = 2 * (x * y + z * w)
    out[..., 1, 1] = 1 - 2 * (x * x + z * z)
    out[..., 1, 2] = 2 * (y * z - x * w)
    out[..., 2, 0] = 2 * (x * z - y * w)
    out[..., 2, 1] = 2 * (y * z + x * w)
    out[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return out


def normalize(v, eps: float = 1e-12) -> np.ndarray:
    """Unit vectors along the last axis; zero vectors stay zero."""
    v = np.asarray(v, dtype=np.float64)
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.maximum(n, eps)


def frame_from_two_vectors(a, b) -> np.ndarray:
    """Orthonormal frame with x along ``a`` and y in the (a, b) plane.

    Returns matrices whose columns are (x, y, z), shape (..., 3, 3).
    """
    x = normalize(a)
    y = normalize(b - np.sum(b * x, axis=-1, keepdims=True) * x)
    z = np.cross(x, y)
    return np.stack([x, y, z], axis=-1)


def cross3(a, b) -> np.ndarray:
    """Cross product along the last axis; much faster than ``np.cross`` for small batches."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out
