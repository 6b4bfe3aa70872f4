"""Compiled kernels of the QP arbiter (numba): the damped least-squares step as QP terms, the
application of a joint-velocity solution, the closed-form equality-constrained QP, and a
batch's QP iteration with DAQP's C function (:func:`qp_pass_native`)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from fittsbench.plugin.linalg import cholesky, orientation_error
from fittsbench_arbiters.daqp_native import solve_slot
from fittsbench_arbiters.linear_blend import blend_rows


@njit(cache=True, fastmath=False)
def dls_qp_terms(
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
    v_max: np.ndarray,
    w_o: float,
    lam2: float,
    gain: float,
    dt: float,
    P: np.ndarray,
    g: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """The damped least-squares step of ``dls_update`` as a QP in joint velocities v [rad/s].

    Fills ``P = Jw^T Jw + lam2 I`` and ``g = -(Jw^T ew + lam2 p) / dt`` (the cost
    ``|Jw v dt - ew|^2 + lam2 |v dt - p|^2`` divided by ``dt^2``, so its minimiser without bounds
    is ``dls_update``'s step over ``dt``), and the velocity bounds
    ``max(-v_max, (lower - q) / dt) <= v <= min(v_max, (upper - q) / dt)``.
    """
    n = q.shape[0]
    rot = orientation_error(R_des, R)
    e = np.empty(6)
    e[0], e[1], e[2] = dx, dy, dz
    e[3], e[4], e[5] = w_o * w_o * rot[0], w_o * w_o * rot[1], w_o * w_o * rot[2]  # Jw^T ew rows
    w2 = np.empty(6)
    for r in range(6):
        w2[r] = 1.0 if r < 3 else w_o * w_o
    for a in range(n):
        for b in range(a + 1):
            s = 0.0
            for r in range(6):
                s += w2[r] * J[r, a] * J[r, b]
            P[a, b] = s
            P[b, a] = s
        P[a, a] += lam2
        s = 0.0
        for r in range(6):
            s += J[r, a] * e[r]
        g[a] = -(s + lam2 * gain * (rest[a] - q[a])) / dt
        lo = (lower[a] - q[a]) / dt
        hi = (upper[a] - q[a]) / dt
        lb[a] = lo if lo > -v_max[a] else -v_max[a]
        ub[a] = hi if hi < v_max[a] else v_max[a]


@njit(cache=True, fastmath=False)
def qp_step_terms(
    J: np.ndarray,
    u: np.ndarray,
    T: np.ndarray,
    R_des: np.ndarray,
    q: np.ndarray,
    limits: np.ndarray,
    par: np.ndarray,
    normal: int,
    plane: bool,
    P: np.ndarray,
    terms: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
) -> bool:  # pragma: no cover - compiled
    """One QP step's terms from the TCP pose ``T`` (4 x 4) at ``q`` toward the blended point
    ``u``, in one call: False when the TCP is within the tolerance of ``u`` (nothing to solve);
    else :func:`dls_qp_terms` into ``P`` and the rows of ``terms`` (the linear term, the lower
    and the upper bounds), and, with ``plane``, the plane's row ``a = J[normal]`` and
    ``b = (plane value - p[normal]) / dt``.

    ``limits`` rows: the rest posture, the lower and upper joint limits, the speed limits;
    ``par``: the orientation weight, lambda^2, the posture gain, dt, the tolerance [m] and the
    plane's value [m]."""
    e0 = u[0] - T[0, 3]
    e1 = u[1] - T[1, 3]
    e2 = u[2] - T[2, 3]
    if math.sqrt(e0 * e0 + e1 * e1 + e2 * e2) < par[4]:
        return False
    dt = par[3]
    dls_qp_terms(
        J,
        e0,
        e1,
        e2,
        R_des,
        T[:3, :3],
        q,
        limits[0],
        limits[1],
        limits[2],
        limits[3],
        par[0],
        par[1],
        par[2],
        dt,
        P,
        terms[0],
        terms[1],
        terms[2],
    )
    if plane:
        for c in range(J.shape[1]):
            a[c] = J[normal, c]
        b[0] = (par[5] - T[normal, 3]) / dt
    return True


@njit(cache=True, fastmath=False)
def apply_velocity(
    q: np.ndarray, v: np.ndarray, lb: np.ndarray, ub: np.ndarray, dt: float
) -> float:  # pragma: no cover - compiled
    """``q += v dt`` for a QP solution ``v``; returns the smallest distance of ``v`` to its
    bounds [rad/s] (nan, and ``q`` untouched, when ``v`` is not finite)."""
    n = q.shape[0]
    margin = np.inf
    for c in range(n):
        if not math.isfinite(v[c]):
            return np.nan
        lo = v[c] - lb[c]
        hi = ub[c] - v[c]
        if lo < margin:
            margin = lo
        if hi < margin:
            margin = hi
    for c in range(n):
        q[c] += v[c] * dt
    return margin


@njit(cache=True, fastmath=False)
def equality_qp(
    P: np.ndarray, g: np.ndarray, a: np.ndarray, b: float, use_a: bool, v: np.ndarray
) -> bool:  # pragma: no cover - compiled
    """Minimiser of ``1/2 v^T P v + g^T v`` subject to ``a^T v = b`` (when ``use_a``), by
    Cholesky of the positive-definite ``P``: ``v0 = -P^-1 g``, then
    ``v = v0 - P^-1 a (a^T v0 - b) / (a^T P^-1 a)``. False when ``P`` is not positive definite.
    """
    n = g.shape[0]
    L = np.zeros((n, n))
    if not cholesky(P, L):
        return False
    x = np.empty(n)
    w = np.empty(n)
    # v0 = -P^-1 g and w = P^-1 a, two triangular solves each.
    for col in range(2):
        for i in range(n):
            s = -g[i] if col == 0 else a[i]
            for k in range(i):
                s -= L[i, k] * x[k]
            x[i] = s / L[i, i]
        for i in range(n - 1, -1, -1):
            s = x[i]
            for k in range(i + 1, n):
                s -= L[k, i] * x[k]
            x[i] = s / L[i, i]
        if col == 0:
            for i in range(n):
                v[i] = x[i]
        else:
            for i in range(n):
                w[i] = x[i]
    if use_a:
        av = 0.0
        aw = 0.0
        for i in range(n):
            av += a[i] * v[i]
            aw += a[i] * w[i]
        if aw <= 0.0:
            return False
        lam = (av - b) / aw
        for i in range(n):
            v[i] -= lam * w[i]
    return True


@njit(cache=True, fastmath=False)
def slot_terms(
    s: int,
    J: np.ndarray,
    pose: np.ndarray,
    u: np.ndarray,
    R_des: np.ndarray,
    q: np.ndarray,
    limits: np.ndarray,
    par: np.ndarray,
    normal: np.ndarray,
    plane: bool,
    P: np.ndarray,
    terms: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    bupper: np.ndarray,
    blower: np.ndarray,
) -> bool:  # pragma: no cover - compiled
    """:func:`qp_step_terms` for slot ``s`` of a batch (every array has a row per slot) and,
    where there is a QP to solve (True), DAQP's bounds of the slot as the per-trial arbiter
    fills them (the joint bounds, then the plane's row as an equality)."""
    if not qp_step_terms(
        J[s],
        u[s],
        pose[s],
        R_des[s],
        q[s],
        limits[s],
        par[s],
        normal[s],
        plane,
        P[s],
        terms[s],
        a[s, 0],
        b[s],
    ):
        return False
    nq = q.shape[1]
    for c in range(nq):
        bupper[s, c] = terms[s, 2, c]
        blower[s, c] = terms[s, 1, c]
    if plane:
        bupper[s, nq] = b[s, 0]
        blower[s, nq] = -1e30
    return True


@njit(cache=True, fastmath=False)
def qp_terms_rows(
    slots: np.ndarray,
    J: np.ndarray,
    pose: np.ndarray,
    u: np.ndarray,
    R_des: np.ndarray,
    q: np.ndarray,
    limits: np.ndarray,
    par: np.ndarray,
    normal: np.ndarray,
    plane: bool,
    P: np.ndarray,
    terms: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    bupper: np.ndarray,
    blower: np.ndarray,
    solve: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """:func:`slot_terms` for the slots ``slots`` of a batch. The slots with a QP to solve go
    to ``solve`` (may be ``slots`` itself, compacted in place); returns how many."""
    n_solve = 0
    for k in range(slots.shape[0]):
        s = slots[k]
        if slot_terms(
            s, J, pose, u, R_des, q, limits, par, normal, plane, P, terms, a, b, bupper, blower
        ):
            solve[n_solve] = s
            n_solve += 1
    return n_solve


@njit(cache=True, fastmath=False)
def apply_rows(
    slots: np.ndarray, q: np.ndarray, v: np.ndarray, terms: np.ndarray, par: np.ndarray
) -> np.ndarray:  # pragma: no cover - compiled
    """:func:`apply_velocity` for the slots ``slots`` (their rows of ``q``, the solutions ``v``
    and the bounds in ``terms``); the margins, one per entry of ``slots``."""
    margins = np.empty(slots.shape[0])
    for k in range(slots.shape[0]):
        s = slots[k]
        margins[k] = apply_velocity(q[s], v[s], terms[s, 1], terms[s, 2], par[s, 3])
    return margins


@njit(cache=True, fastmath=False)
def stale_rows(
    slots: np.ndarray, q_at: np.ndarray, q: np.ndarray, out: np.ndarray
) -> int:  # pragma: no cover - compiled
    """The slots among ``slots`` whose row of ``q`` differs from their row of ``q_at`` (the
    posture their Jacobian was computed at; nan: none yet) into ``out``, their ``q_at`` rows
    set to ``q``'s; returns how many."""
    n_out = 0
    nq = q.shape[1]
    for k in range(slots.shape[0]):
        s = slots[k]
        same = True
        for c in range(nq):
            if not q_at[s, c] == q[s, c]:  # nan: never the same
                same = False
                break
        if not same:
            for c in range(nq):
                q_at[s, c] = q[s, c]
            out[n_out] = s
            n_out += 1
    return n_out


@njit(cache=True, fastmath=False)
def shortcut_step(
    s: int,
    q: np.ndarray,
    q_saved: np.ndarray,
    v_eq: np.ndarray,
    terms: np.ndarray,
    par: np.ndarray,
) -> float:  # pragma: no cover - compiled
    """The ``shortcut`` of :func:`qp_pass_native` for slot ``s``: the plane-constrained optimum
    ``v_eq`` applied to ``q`` (its posture before kept in ``q_saved``); returns the margin to the
    bounds (nan: the step was not finite). Where a bound binds (a finite margin of at most 1e-6
    rad/s) the step is undone, for the solver to handle the bounds."""
    nq = q.shape[1]
    for c in range(nq):
        q_saved[s, c] = q[s, c]
    margin = apply_velocity(q[s], v_eq[s], terms[s, 1], terms[s, 2], par[s, 3])
    if margin <= 1e-6 and margin == margin:  # a bound binds: undone
        for c in range(nq):
            q[s, c] = q_saved[s, c]
    return margin


@njit(cache=True, fastmath=False)
def qp_pass_native(
    slots: np.ndarray,
    J: np.ndarray,
    pose: np.ndarray,
    u: np.ndarray,
    R_des: np.ndarray,
    q: np.ndarray,
    limits: np.ndarray,
    par: np.ndarray,
    normal: np.ndarray,
    plane: bool,
    P: np.ndarray,
    terms: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    bupper: np.ndarray,
    blower: np.ndarray,
    fn: Any,
    addr: tuple[int, int, int],
    flags: np.ndarray,
    x: np.ndarray,
    v: np.ndarray,
    count: np.ndarray,
    last_active: np.ndarray,
    moving: np.ndarray,
    failed: np.ndarray,
    shortcut: bool,
    v_eq: np.ndarray,
    q_saved: np.ndarray,
    reason: np.ndarray,
) -> tuple[int, int]:  # pragma: no cover - compiled
    """One QP iteration of the slots ``slots`` (every array has a row per slot), each slot as
    :func:`slot_terms`, DAQP's C function (:func:`fittsbench_arbiters.daqp_native.
    solve_slot`, its structs at ``addr``) and :func:`apply_rows` treat it, in one call: a slot
    within tolerance is left as it is; a solved one whose solution applies goes to ``moving``
    (``last_active`` set where a bound is within 1e-6 rad/s of it), one without a solution to
    ``failed`` (``reason`` 1; 2: the ``shortcut``'s step was not finite). Returns how many of
    each. ``moving`` may be ``slots`` itself.

    With ``shortcut``, as the per-trial arbiter's: the plane-constrained optimum first
    (:func:`equality_qp`, into ``v_eq``), which is the QP's solution where it lies more than
    1e-6 rad/s inside every bound; otherwise ``q`` is restored (from ``q_saved``) and DAQP
    solves the QP."""
    prob, res, settings = addr
    n_moving = 0
    n_failed = 0
    for k in range(slots.shape[0]):
        s = slots[k]
        if not slot_terms(
            s, J, pose, u, R_des, q, limits, par, normal, plane, P, terms, a, b, bupper, blower
        ):
            continue
        if shortcut and equality_qp(
            P[s], terms[s, 0], a[s, 0], b[s, 0] if plane else 0.0, plane, v_eq[s]
        ):
            margin = shortcut_step(s, q, q_saved, v_eq, terms, par)
            if margin > 1e-6:  # strictly inside every bound: the QP's solution
                moving[n_moving] = s
                n_moving += 1
                continue
            if margin != margin:
                failed[n_failed] = s
                reason[s] = 2
                n_failed += 1
                continue
        solve_slot(fn, s, prob, res, settings, flags, x, v, count)
        margin = apply_velocity(q[s], v[s], terms[s, 1], terms[s, 2], par[s, 3])
        if margin != margin:
            failed[n_failed] = s
            reason[s] = 1
            n_failed += 1
            continue
        if margin < 1e-6:
            last_active[s] = True
        moving[n_moving] = s
        n_moving += 1
    return n_moving, n_failed


@njit(cache=True, fastmath=False)
def qp_begin(
    slots: np.ndarray,
    alpha: np.ndarray,
    u_r: np.ndarray,
    u_h: np.ndarray,
    u: np.ndarray,
    q: np.ndarray,
    q_ref: np.ndarray,
    last_active: np.ndarray,
    q_at: np.ndarray,
    stale: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """A batched QP step's start for the slots ``slots``, in one call: the blend
    ``u = alpha u_r + (1 - alpha) u_h`` (:func:`~fittsbench_arbiters.linear_blend.blend_rows`),
    ``q`` from the last reference, ``last_active`` cleared, and the slots whose
    Jacobian is not at ``q`` (:func:`stale_rows`) into ``stale``; returns how many."""
    blend_rows(slots, alpha, u_r, u_h, u)
    nq = q.shape[1]
    for k in range(slots.shape[0]):
        s = slots[k]
        for c in range(nq):
            q[s, c] = q_ref[s, c]
        last_active[s] = False
    return stale_rows(slots, q_at, q, stale)


@njit(cache=True, fastmath=False)
def qp_finish(
    slots: np.ndarray, q: np.ndarray, out: np.ndarray, pose: np.ndarray, tcp: np.ndarray
) -> None:  # pragma: no cover - compiled
    """A batched QP step's end for the slots ``slots``: their joint targets ``q`` into ``out``
    and their TCP (the translation of their ``pose`` rows) into ``tcp``."""
    for k in range(slots.shape[0]):
        s = slots[k]
        for c in range(q.shape[1]):
            out[s, c] = q[s, c]
        for c in range(3):
            tcp[s, c] = pose[s, c, 3]
