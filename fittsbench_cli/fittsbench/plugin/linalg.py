"""Compiled linear-algebra primitives (numba) shared by the IK and by arbiters that solve IK
themselves: the SO(3) logarithm, the orientation error and a small Cholesky factorisation."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, fastmath=False)
def log3(R: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover - compiled
    """Rotation vector of a rotation matrix (the SO(3) logarithm) into ``out`` [rad]."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    c = 0.5 * (tr - 1.0)
    if c > 1.0:
        c = 1.0
    elif c < -1.0:
        c = -1.0
    theta = math.acos(c)
    vx = R[2, 1] - R[1, 2]
    vy = R[0, 2] - R[2, 0]
    vz = R[1, 0] - R[0, 1]
    if theta < 1e-6:
        k = 0.5 + theta * theta / 12.0
    elif theta > math.pi - 1e-6:
        # Near pi: axis from the symmetric part.
        k = 0.0
        d = np.array([R[0, 0], R[1, 1], R[2, 2]])
        i = int(np.argmax(d))
        a = np.zeros(3)
        a[i] = math.sqrt(max((d[i] - c) / (1.0 - c), 0.0))
        for j in range(3):
            if j != i:
                a[j] = (R[i, j] + R[j, i]) / (2.0 * (1.0 - c) * a[i])
        out[0], out[1], out[2] = theta * a[0], theta * a[1], theta * a[2]
        return
    else:
        k = theta / (2.0 * math.sin(theta))
    out[0], out[1], out[2] = k * vx, k * vy, k * vz


@njit(cache=True, fastmath=False)
def cholesky(A: np.ndarray, L: np.ndarray) -> bool:  # pragma: no cover - compiled
    """Lower-triangular ``L`` with ``L L^T = A`` (into ``L``, zeroed above the diagonal);
    False when ``A`` is not positive definite."""
    n = A.shape[0]
    for i in range(n):
        for j in range(i + 1):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            if i == j:
                if s <= 0.0:
                    return False
                L[i, i] = math.sqrt(s)
            else:
                L[i, j] = s / L[j, j]
    return True


@njit(cache=True, fastmath=False)
def orientation_error(
    R_des: np.ndarray, R: np.ndarray
) -> np.ndarray:  # pragma: no cover - compiled
    """Rotation vector ``log(R_des R^T)`` [rad] taking ``R`` to ``R_des``."""
    Rd = np.empty((3, 3))
    for a in range(3):
        for b in range(3):
            Rd[a, b] = R_des[a, 0] * R[b, 0] + R_des[a, 1] * R[b, 1] + R_des[a, 2] * R[b, 2]
    rot = np.empty(3)
    log3(Rd, rot)
    return rot
