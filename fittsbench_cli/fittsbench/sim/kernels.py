"""Compiled numeric kernels of the control loop (numba).

A dozen small NumPy operations a step cost more in call overhead than in arithmetic; one
compiled call does the same arithmetic in about a microsecond. Here: the damped least-squares
IK update (``dls_update``, ``dls_step``), the servo feed-forward, and the per-step effort
accumulators of a reach. The primitives the QP arbiter shares live in
:mod:`fittsbench.plugin.linalg`, its own kernels in ``fittsbench_arbiters.qp_kernels``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from fittsbench.plugin.linalg import cholesky, orientation_error


@njit(cache=True, fastmath=False)
def dls_update(
    J: np.ndarray,
    dx: float,
    dy: float,
    dz: float,
    R_des: np.ndarray,
    R: np.ndarray,
    q: np.ndarray,
    rest: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    w_o: float,
    lam2: float,
    gain: float,
) -> np.ndarray:  # pragma: no cover - compiled
    """One update ``q + p + Jw^T (Jw Jw^T + lam2 I)^-1 (ew - Jw p)``, clipped to the limits.

    ``J`` is the 6 x n world-aligned TCP Jacobian (linear rows first), ``(dx, dy, dz)`` the
    position error [m], ``R_des``/``R`` the desired and current TCP rotations, ``p`` the
    posture pull ``gain * (rest - q)``; orientation rows are weighted by ``w_o``.
    """
    n = q.shape[0]
    Jw = np.empty((6, n))
    for r in range(6):
        w = 1.0 if r < 3 else w_o
        for c in range(n):
            Jw[r, c] = w * J[r, c]
    rot = orientation_error(R_des, R)
    e = np.empty(6)
    e[0], e[1], e[2] = dx, dy, dz
    e[3], e[4], e[5] = w_o * rot[0], w_o * rot[1], w_o * rot[2]
    p = np.empty(n)
    for c in range(n):
        p[c] = gain * (rest[c] - q[c])
    for r in range(6):
        s = 0.0
        for c in range(n):
            s += Jw[r, c] * p[c]
        e[r] -= s
    # A = Jw Jw^T + lam2 I, Cholesky, solve A y = e.
    A = np.empty((6, 6))
    for a in range(6):
        for b in range(a + 1):
            s = 0.0
            for c in range(n):
                s += Jw[a, c] * Jw[b, c]
            A[a, b] = s
            A[b, a] = s
        A[a, a] += lam2
    L = np.zeros((6, 6))
    if not cholesky(A, L):
        return np.full(n, np.nan)
    y = np.empty(6)
    for a in range(6):
        s = e[a]
        for c in range(a):
            s -= L[a, c] * y[c]
        y[a] = s / L[a, a]
    for a in range(5, -1, -1):
        s = y[a]
        for c in range(a + 1, 6):
            s -= L[c, a] * y[c]
        y[a] = s / L[a, a]
    out = np.empty(n)
    for c in range(n):
        s = q[c] + p[c]
        for r in range(6):
            s += Jw[r, c] * y[r]
        if s < lower[c]:
            s = lower[c]
        elif s > upper[c]:
            s = upper[c]
        out[c] = s
    return out


@njit(cache=True, fastmath=False)
def feedforward(
    q_ref: np.ndarray, q_prev: np.ndarray, tau: np.ndarray, out: np.ndarray
) -> None:  # pragma: no cover - compiled
    """Servo command with velocity feed-forward: ``out = q_ref + tau * (q_ref - q_prev)``."""
    for c in range(q_ref.shape[0]):
        out[c] = q_ref[c] + tau[c] * (q_ref[c] - q_prev[c])


@njit(cache=True, fastmath=False)
def accumulate_effort(
    uh: np.ndarray,
    uh_prev: np.ndarray,
    ur: np.ndarray,
    goal: np.ndarray,
    inv_dt: float,
    acc: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """One step of a reach's effort measures (ring-plane offsets [m]).

    ``acc``: [sum of human input speed [m/s], its peak [m/s], sum of the robot's lead [m]
    (how much closer the robot's command is to the goal than the human's), steps]; then
    ``uh_prev`` takes ``uh``.
    """
    dx = uh[0] - uh_prev[0]
    dy = uh[1] - uh_prev[1]
    speed = math.sqrt(dx * dx + dy * dy) * inv_dt
    acc[0] += speed
    if speed > acc[1]:
        acc[1] = speed
    acc[2] += math.hypot(goal[0] - uh[0], goal[1] - uh[1]) - math.hypot(
        goal[0] - ur[0], goal[1] - ur[1]
    )
    acc[3] += 1.0
    uh_prev[0] = uh[0]
    uh_prev[1] = uh[1]


@njit(cache=True, fastmath=False)
def dls_step(
    J: np.ndarray,
    target: np.ndarray,
    x: np.ndarray,
    last_target: np.ndarray,
    R_des: np.ndarray,
    R: np.ndarray,
    q: np.ndarray,
    rest: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    w_o: float,
    lam2: float,
    gain: float,
    tol: float,
) -> tuple[np.ndarray, float, float]:  # pragma: no cover - compiled
    """One IK iteration from ``q`` at TCP position ``x``: ``(q_new, error, residual)``.

    ``error`` is ``|target - x|`` [m]; when it is below ``tol`` no update is made (``q_new`` is
    ``q``). ``residual`` is ``|last_target - x|`` [m], the error the previous solution left on
    its own target (nan before the first solve).
    """
    dx, dy, dz = target[0] - x[0], target[1] - x[1], target[2] - x[2]
    rx, ry, rz = last_target[0] - x[0], last_target[1] - x[1], last_target[2] - x[2]
    err = math.sqrt(dx * dx + dy * dy + dz * dz)
    residual = math.sqrt(rx * rx + ry * ry + rz * rz)
    if err < tol:
        return q, err, residual
    return (
        dls_update(J, dx, dy, dz, R_des, R, q, rest, lower, upper, w_o, lam2, gain),
        err,
        residual,
    )


@njit(cache=True, fastmath=False)
def _pair_bound(
    q: np.ndarray, q_c: np.ndarray, W: np.ndarray, slack: np.ndarray, p: int
) -> float:  # pragma: no cover - compiled
    """Pair ``p``'s lower bound on its distance less its threshold at posture ``q``:
    ``slack[p] - sum_j W[p, j] |q[j] - q_c[p, j]|`` (the contact guard's bound from the pair's
    reference ``q_c[p]``, :class:`fittsbench.sim.robot.ContactGuard`)."""
    s = slack[p]
    for j in range(q.shape[0]):
        s -= W[p, j] * abs(q[j] - q_c[p, j])
    return s


@njit(cache=True, fastmath=False)
def contact_clear(
    q: np.ndarray, q_c: np.ndarray, W: np.ndarray, slack: np.ndarray
) -> bool:  # pragma: no cover - compiled
    """Whether every pair's bound (:func:`_pair_bound`) stays positive at posture ``q``."""
    for p in range(W.shape[0]):
        if _pair_bound(q, q_c, W, slack, p) <= 0.0:
            return False
    return True


@njit(cache=True, fastmath=False)
def contact_failing(
    q: np.ndarray, q_c: np.ndarray, W: np.ndarray, slack: np.ndarray, out: np.ndarray
) -> int:  # pragma: no cover - compiled
    """The pairs whose bound (:func:`_pair_bound`) fails at ``q``: their indices into the
    start of ``out``; returns how many."""
    count = 0
    for p in range(W.shape[0]):
        if _pair_bound(q, q_c, W, slack, p) <= 0.0:
            out[count] = p
            count += 1
    return count


@njit(cache=True, fastmath=False)
def feedforward_guarded(
    q_ref: np.ndarray,
    q_prev: np.ndarray,
    tau: np.ndarray,
    out: np.ndarray,
    q: np.ndarray,
    q_c: np.ndarray,
    W: np.ndarray,
    slack: np.ndarray,
) -> bool:  # pragma: no cover - compiled
    """:func:`feedforward`, and :func:`contact_clear` of the posture ``q`` the step starts
    from, in one call (the loop's path with contacts off)."""
    for c in range(q_ref.shape[0]):
        out[c] = q_ref[c] + tau[c] * (q_ref[c] - q_prev[c])
    return contact_clear(q, q_c, W, slack)
