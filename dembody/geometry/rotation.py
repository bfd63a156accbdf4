"""Unit quaternions (w, x, y, z) and rotation matrices."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


def quaternion_to_matrix(q) -> np.ndarray:
    """Rotation matrix [3, 3] of the quaternion q = (w, x, y, z), normalised here."""
    return quaternions_to_matrices(q)[0]


def matrix_to_quaternion(m) -> np.ndarray:
    """Unit quaternion (w, x, y, z) with w >= 0 of a rotation matrix."""
    return matrices_to_quaternions(m)[0]


def axis_angle_matrix(axis, angle: float) -> np.ndarray:
    """Rotation matrix of `angle` [rad] about `axis` (normalised here): Rodrigues,
    I + sin(angle) K + (1 - cos(angle)) K^2 with K the cross-product matrix of the unit axis (written
    out with scalars: prescribed motions call this every step)."""
    x, y, z = (float(c) for c in np.asarray(axis, float).reshape(3))
    norm = math.sqrt(x * x + y * y + z * z)
    x, y, z = x / norm, y / norm, z / norm
    s, u = math.sin(angle), 1.0 - math.cos(angle)
    return np.array([[1.0 - u * (y * y + z * z), u * x * y - s * z, u * x * z + s * y],
                     [u * x * y + s * z, 1.0 - u * (x * x + z * z), u * y * z - s * x],
                     [u * x * z - s * y, u * y * z + s * x, 1.0 - u * (x * x + y * y)]])


@njit(cache=True, inline="always")
def quaternion_row_to_matrix(q, i, out):
    """out[i] = rotation matrix of quaternion q[i] = (w, x, y, z), normalised here."""
    norm = math.sqrt(q[i, 0] * q[i, 0] + q[i, 1] * q[i, 1] + q[i, 2] * q[i, 2] + q[i, 3] * q[i, 3])
    w, x, y, z = q[i, 0] / norm, q[i, 1] / norm, q[i, 2] / norm, q[i, 3] / norm
    out[i, 0, 0] = 1 - 2 * (y * y + z * z)
    out[i, 0, 1] = 2 * (x * y - w * z)
    out[i, 0, 2] = 2 * (x * z + w * y)
    out[i, 1, 0] = 2 * (x * y + w * z)
    out[i, 1, 1] = 1 - 2 * (x * x + z * z)
    out[i, 1, 2] = 2 * (y * z - w * x)
    out[i, 2, 0] = 2 * (x * z - w * y)
    out[i, 2, 1] = 2 * (y * z + w * x)
    out[i, 2, 2] = 1 - 2 * (x * x + y * y)


@njit(cache=True, inline="always")
def matrix_row_to_quaternion(m, i, out):
    """out[i] = unit quaternion (w, x, y, z) with w >= 0 of rotation matrix m[i], from the
    best-conditioned of the four formulas (the one whose root is largest)."""
    trace = m[i, 0, 0] + m[i, 1, 1] + m[i, 2, 2]
    case = 0   # 0: the trace, 1 + k: diagonal element k (first of equals, as numpy's argmax)
    best = trace
    for k in range(3):
        if m[i, k, k] > best:
            best = m[i, k, k]
            case = 1 + k
    if case == 0:
        s = 2.0 * math.sqrt(trace + 1.0)
        out[i, 0] = 0.25 * s
        out[i, 1] = (m[i, 2, 1] - m[i, 1, 2]) / s
        out[i, 2] = (m[i, 0, 2] - m[i, 2, 0]) / s
        out[i, 3] = (m[i, 1, 0] - m[i, 0, 1]) / s
    else:
        k = case - 1
        a, b = (k + 1) % 3, (k + 2) % 3
        s = 2.0 * math.sqrt(1.0 + m[i, k, k] - m[i, a, a] - m[i, b, b])
        out[i, 0] = (m[i, b, a] - m[i, a, b]) / s
        out[i, 1 + k] = 0.25 * s
        out[i, 1 + a] = (m[i, a, k] + m[i, k, a]) / s
        out[i, 1 + b] = (m[i, b, k] + m[i, k, b]) / s
    norm = math.sqrt(out[i, 0] * out[i, 0] + out[i, 1] * out[i, 1] + out[i, 2] * out[i, 2] + out[i, 3] * out[i, 3])
    sign = -1.0 if out[i, 0] / norm < 0 else 1.0
    for c in range(4):
        out[i, c] = sign * (out[i, c] / norm)


@njit(cache=True)
def _quaternions_to_matrices(q, out):
    for i in range(q.shape[0]):
        quaternion_row_to_matrix(q, i, out)


@njit(cache=True)
def _matrices_to_quaternions(m, out):
    for i in range(m.shape[0]):
        matrix_row_to_quaternion(m, i, out)


def quaternions_to_matrices(q) -> np.ndarray:
    """Rotation matrices [N, 3, 3] of quaternions [N, 4] = (w, x, y, z), normalised here."""
    q = np.ascontiguousarray(np.asarray(q, float).reshape(-1, 4))
    out = np.empty((len(q), 3, 3))
    _quaternions_to_matrices(q, out)
    return out


def matrices_to_quaternions(m) -> np.ndarray:
    """Unit quaternions [N, 4] (w, x, y, z) with w >= 0 of rotation matrices [N, 3, 3] (each row from
    the best-conditioned of the four formulas, the one whose root is largest)."""
    m = np.ascontiguousarray(np.asarray(m, float).reshape(-1, 3, 3))
    out = np.empty((len(m), 4))
    _matrices_to_quaternions(m, out)
    return out
