"""Unit quaternions (w, x, y, z) and rotation matrices."""

from __future__ import annotations

import numpy as np


def quaternion_to_matrix(q) -> np.ndarray:
    """Rotation matrix [3, 3] of the unit quaternion q = (w, x, y, z)."""
    w, x, y, z = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def matrix_to_quaternion(m) -> np.ndarray:
    """Unit quaternion (w, x, y, z) with w >= 0 of a rotation matrix."""
    m = np.asarray(m, float)
    t = np.trace(m)
    if t > 0:
        s = 2.0 * np.sqrt(t + 1.0)
        q = np.array([0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s])
    else:
        k = int(np.argmax(np.diag(m)))
        i, j = (k + 1) % 3, (k + 2) % 3
        s = 2.0 * np.sqrt(1.0 + m[k, k] - m[i, i] - m[j, j])
        q = np.zeros(4)
        q[0] = (m[j, i] - m[i, j]) / s
        q[1 + k] = 0.25 * s
        q[1 + i] = (m[i, k] + m[k, i]) / s
        q[1 + j] = (m[j, k] + m[k, j]) / s
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def axis_angle_matrix(axis, angle: float) -> np.ndarray:
    """Rotation matrix of `angle` [rad] about the unit `axis` (Rodrigues)."""
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)


def quaternions_to_matrices(q) -> np.ndarray:
    """Rotation matrices [N, 3, 3] of quaternions [N, 4] = (w, x, y, z), normalised here (vectorised)."""
    q = np.asarray(q, float).reshape(-1, 4)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    m = np.empty((len(q), 3, 3))
    m[:, 0, 0] = 1 - 2 * (y * y + z * z)
    m[:, 0, 1] = 2 * (x * y - w * z)
    m[:, 0, 2] = 2 * (x * z + w * y)
    m[:, 1, 0] = 2 * (x * y + w * z)
    m[:, 1, 1] = 1 - 2 * (x * x + z * z)
    m[:, 1, 2] = 2 * (y * z - w * x)
    m[:, 2, 0] = 2 * (x * z - w * y)
    m[:, 2, 1] = 2 * (y * z + w * x)
    m[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return m


def matrices_to_quaternions(m) -> np.ndarray:
    """Unit quaternions [N, 4] (w, x, y, z) with w >= 0 of rotation matrices [N, 3, 3] (vectorised
    `matrix_to_quaternion`: each row uses the best-conditioned of the four formulas, the one whose
    root is largest)."""
    m = np.asarray(m, float).reshape(-1, 3, 3)
    diag = np.stack([m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]], axis=1)
    trace = diag.sum(axis=1)
    case = np.argmax(np.column_stack([trace, diag]), axis=1)   # 0: trace, 1 + k: diagonal element k
    q = np.empty((len(m), 4))
    rows = case == 0
    s = 2.0 * np.sqrt(trace[rows] + 1.0)
    mr = m[rows]
    q[rows] = np.column_stack([0.25 * s, (mr[:, 2, 1] - mr[:, 1, 2]) / s, (mr[:, 0, 2] - mr[:, 2, 0]) / s,
                               (mr[:, 1, 0] - mr[:, 0, 1]) / s])
    for k in range(3):
        rows = case == 1 + k
        i, j = (k + 1) % 3, (k + 2) % 3
        mr = m[rows]
        s = 2.0 * np.sqrt(1.0 + mr[:, k, k] - mr[:, i, i] - mr[:, j, j])
        q[rows, 0] = (mr[:, j, i] - mr[:, i, j]) / s
        q[rows, 1 + k] = 0.25 * s
        q[rows, 1 + i] = (mr[:, i, k] + mr[:, k, i]) / s
        q[rows, 1 + j] = (mr[:, j, k] + mr[:, k, j]) / s
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 0] < 0] *= -1.0
    return q
