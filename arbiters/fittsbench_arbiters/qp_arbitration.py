"""QP arbitration: the blend and the IK solved as one constrained quadratic program a step."""

from __future__ import annotations

from collections.abc import Mapping
from ctypes import c_int
from typing import Any, ClassVar

import daqp
import numpy as np
import qpsolvers
import scipy.sparse as spa

from fittsbench.plugin import (
    Arbiter,
    ArbiterContext,
    BatchArbiter,
    BatchStepState,
    PerTrialArbiters,
    StepState,
    TrialFault,
)
from fittsbench.plugin.goal_inference import GoalInference, confidence_ramp, toward
from fittsbench.plugin.placement import Placements, poses_into
from fittsbench_arbiters import daqp_native
from fittsbench_arbiters.qp_kernels import (
    apply_rows,
    apply_velocity,
    equality_qp,
    qp_begin,
    qp_finish,
    qp_pass_native,
    qp_step_terms,
    qp_terms_rows,
    stale_rows,
)


def _osqp_polish_key() -> str:
    """OSQP renamed ``polish`` to ``polishing`` in 1.0."""
    try:
        from importlib.metadata import version

        return "polishing" if int(version("osqp").split(".")[0]) >= 1 else "polish"
    except Exception:
        return "polish"


_OSQP_POLISH = _osqp_polish_key()

#: Accuracy settings per solver, so that every supported solver meets the 1e-6 m identity with
#: the linear blend + IK (the solvers' defaults are far looser for some, e.g. OSQP's 1e-3).
SOLVER_SETTINGS: dict[str, dict[str, Any]] = {
    "osqp": {
        "eps_abs": 1e-8,
        "eps_rel": 1e-8,
        _OSQP_POLISH: True,
        "max_iter": 20000,
        **({"raise_error": False} if _OSQP_POLISH == "polishing" else {}),
    },
    "proxqp": {"eps_abs": 1e-9, "eps_rel": 0.0},
    "clarabel": {"tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-12},
    "piqp": {"eps_abs": 1e-7, "eps_rel": 1e-9, "max_iter": 5000},
    "daqp": {},
    "quadprog": {},
}


def _backend_failed(solver: str, err: Exception) -> TrialFault:
    """The trial's fault when the QP backend raised."""
    return TrialFault("qp", f"{solver} failed: {err}")


def _no_solution(solver: str) -> TrialFault:
    """The trial's fault when the backend found no solution (or a non-finite one)."""
    return TrialFault("qp", f"{solver} found no joint velocities within the limits and the plane")


class QPArbitrationBatch(BatchArbiter):
    """:class:`QPArbitration` for a lock-step batch, where it calls DAQP through its own API
    with the blend's weight gamma (the defaults, with or without the ``shortcut``; any other
    configuration is called trial by trial, :class:`PerTrialArbiters`): the blend of all slots
    in one compiled call; per QP
    iteration, the Jacobians and TCP poses slot by slot (the per-trial calls of the trial's
    kinematics), then the QP terms and DAQP's bounds, DAQP's C function
    (:mod:`~fittsbench_arbiters.daqp_native`) and the solutions' application for all slots in
    one compiled call (:func:`qp_pass_native`); where the C function cannot be called, the
    terms in one compiled call (:func:`qp_terms_rows`), ``daqp.solve`` slot by slot and the
    solutions applied in one compiled call (:func:`apply_rows`). Each slot's trial is
    reset by a per-trial instance (its parameters, limits and hand orientation are copied from
    there), so every number is the per-trial arbiter's, bit for bit.

    The Jacobian at each slot's joint targets is taken at the end of the step: its TCP
    placement is the targets' TCP (:attr:`target_tcp`, so the batch computes no forward
    kinematics of them), and the next step's QP starts from those targets unless they were
    clipped, so its first Jacobian is that one (:func:`stale_rows` finds the slots where it is
    not). Pinocchio's Jacobian call places the frame exactly as its forward kinematics does
    (a test checks it), so the numbers stay the per-trial arbiter's."""

    output = "joints"

    def __init__(self, prototype: Arbiter, state: BatchStepState) -> None:
        super().__init__(prototype, state)
        if not isinstance(prototype, QPArbitration):
            raise TypeError(f"QPArbitrationBatch needs a QPArbitration, got {prototype!r}")
        proto = prototype
        self.cls = type(proto)
        self.params = dict(proto.params)
        self.inner: PerTrialArbiters | None = None
        self.shortcut = proto.shortcut
        # DAQP's C function, called from one compiled loop over the slots where it can be
        # (daqp_native.entry); daqp.solve slot by slot otherwise (without the shortcut).
        self.fn = daqp_native.entry() if not proto.settings else None
        if not proto.direct or proto.use_confidence or (proto.shortcut and self.fn is None):
            self.inner = PerTrialArbiters(
                lambda: self.cls(**self.params), self.cls(**self.params), state
            )
            return
        self.solver = proto.solver
        self.settings = proto.settings
        self.iterations = proto.iterations
        self.plane = proto.plane
        self.arbiters: list[QPArbitration | None] = [None] * self.n_slots
        self.nq = 0

    def _rows(self, n: int) -> None:
        """The per-slot rows for ``n`` joints."""
        B, m = self.n_slots, n + (1 if self.plane else 0)
        self.nq = n
        self.alpha = np.zeros(B)
        self.u = np.zeros((B, 3))
        self.q = np.zeros((B, n))
        self.R_des = np.zeros((B, 3, 3))
        self.limits = np.zeros((B, 4, n))
        self.par = np.zeros((B, 6))
        self.normal = np.zeros(B, dtype=np.int64)
        self.P = np.zeros((B, n, n))
        self.terms = np.zeros((B, 3, n))
        self.A = np.zeros((B, 1, n))
        self.b = np.zeros((B, 1))
        self.bupper = np.zeros((B, m))
        self.blower = np.full((B, m), -1e30)
        self.v = np.zeros((B, n))
        self.J = np.zeros((B, 6, n))
        self.Jrows = list(self.J)
        self.pose = np.zeros((B, 4, 4))
        self.places = Placements(B)
        self.q_at = np.full((B, n), np.nan)  # the posture of each slot's J and pose rows
        self.tcp = np.zeros((B, 3))
        self.target_tcp = self.tcp
        self.ids = np.zeros(B, dtype=np.int64)
        self.stale = np.zeros(B, dtype=np.int64)
        self.moving = np.zeros(B, dtype=np.int64)
        self.failed = np.zeros(B, dtype=np.int64)
        self.reason = np.zeros(B, dtype=np.int64)
        self.v_eq = np.zeros((B, n))
        self.q_saved = np.zeros((B, n))
        self.sense = np.zeros(m, dtype=c_int)
        self.sense[n:] = 5
        self.no_rows = np.zeros((0, n))
        self.last_active = np.zeros(B, dtype=np.bool_)
        self.qp_count = np.zeros(B, dtype=np.int64)
        self.jacobians: list[Any] = [None] * B  # each slot's Jacobian call
        fn = self.fn
        self.native = (
            None
            if fn is None
            else daqp_native.NativeRows(
                fn,
                self.P,
                self.terms[:, 0],
                self.A if self.plane else None,
                self.bupper,
                self.blower,
                self.sense,
            )
        )
        # Per slot, the arrays daqp.solve takes (views of the slot's rows, made once).
        self.qp_args = [
            (
                self.P[s],
                self.terms[s, 0],
                self.A[s] if self.plane else self.no_rows,
                self.bupper[s],
                self.blower[s],
                self.sense,
            )
            for s in range(B)
        ]

    def reset(self, slot: int, ctx: ArbiterContext) -> None:
        if self.inner is not None:
            self.inner.reset(slot, ctx)
            return
        arb = self.cls(**self.params)
        arb.reset(ctx)
        if arb.nq != self.nq:
            self._rows(arb.nq)
        self.arbiters[slot] = arb
        self.alpha[slot] = arb._alpha
        self.R_des[slot] = arb.R_des
        self.limits[slot] = arb._limits
        self.par[slot] = arb._par
        self.normal[slot] = arb._normal
        self.last_active[slot] = False
        self.qp_count[slot] = 0
        self.q_at[slot] = np.nan
        # The trial's kinematics: its Jacobian call bound to the slot's row of q, and the TCP
        # placement, a live view (last_pose()): taken once per trial.
        kin = arb.kin
        self.jacobians[slot] = kin.jacobian_at(self.q[slot])
        self.places.set(slot, kin.last_pose())

    def command(self, slots: np.ndarray, out: np.ndarray) -> Mapping[int, Exception] | None:
        if self.inner is not None:
            return self.inner.command(slots, out)
        st, q, stale = self.state, self.q, self.stale
        # The blend, the QP's start from the last reference, and the slots whose Jacobian is
        # not at it (those whose targets were clipped).
        n_stale = qp_begin(
            slots, self.alpha, st.u_r, st.u_h, self.u, q, st.q_ref, self.last_active, self.q_at,
            stale,
        )  # fmt: skip
        errors: dict[int, Exception] = {}
        pending = slots
        # The arrays of the QP terms and bounds, rows per slot (slot_terms' arguments).
        rows: tuple[Any, ...] = (
            self.J, self.pose, self.u, self.R_des, q, self.limits, self.par, self.normal,
            self.plane, self.P, self.terms, self.A, self.b, self.bupper, self.blower,
        )  # fmt: skip
        one_pass = self._native_pass if self.native is not None else self._python_pass
        for it in range(self.iterations):
            # The Jacobians and poses not at the slots' postures (after the first iteration:
            # every slot still iterating has moved).
            if it:
                n_stale = stale_rows(pending, self.q_at, q, stale)
            self._jacobians(stale[:n_stale])
            pending = one_pass(pending, rows, errors)
            if len(pending) == 0:
                break
        done = slots
        if errors:
            done = np.array([s for s in slots.tolist() if s not in errors], dtype=np.int64)
        # The Jacobians at the targets: their TCP now, the next step's first Jacobian.
        self._jacobians(stale[: stale_rows(done, self.q_at, q, stale)])
        qp_finish(done, q, out, self.pose, self.tcp)
        return errors or None

    def _native_pass(
        self, pending: np.ndarray, rows: tuple[Any, ...], errors: dict[int, Exception]
    ) -> np.ndarray:
        """One iteration of the slots ``pending`` in one compiled call; the slots still moving."""
        native = self.native
        assert native is not None
        # (the compiled kernel's arity is checked by numba, not by a variadic tuple's type)
        n, n_failed = qp_pass_native(  # type: ignore[call-arg]
            pending, *rows, native.fn, native.addr, native.flags, native.x, self.v,
            self.qp_count, self.last_active, self.moving, self.failed, self.shortcut, self.v_eq,
            self.q_saved, self.reason,
        )  # fmt: skip
        for s in self.failed[:n_failed].tolist():
            errors[s] = (
                _no_solution(self.solver)
                if self.reason[s] == 1
                else TrialFault("qp", "the equality-constrained step is not finite")
            )
        return self.moving[:n]

    def _python_pass(
        self, pending: np.ndarray, rows: tuple[Any, ...], errors: dict[int, Exception]
    ) -> np.ndarray:
        """One iteration of the slots ``pending``, a solver call per slot through qpsolvers'
        backend; the slots still moving."""
        ids, v, solve = self.ids, self.v, daqp.solve
        n = qp_terms_rows(pending, *rows, ids)  # type: ignore[call-arg]
        if n == 0:
            return ids[:0]
        solved: list[int] = []
        for s in ids[:n].tolist():
            try:
                x, _, exitflag, _ = solve(*self.qp_args[s], **self.settings)
            except Exception as err:  # a backend's own error: this trial's fault
                errors[s] = _backend_failed(self.solver, err)
                continue
            self.qp_count[s] += 1
            if exitflag > 0:
                v[s] = x
            else:
                v[s] = np.nan
            solved.append(s)
        done = np.array(solved, dtype=np.int64)
        margins = apply_rows(done, self.q, v, self.terms, self.par)
        going = []
        for s, margin in zip(done.tolist(), margins.tolist(), strict=True):
            if margin != margin:
                errors[s] = _no_solution(self.solver)
                continue
            if margin < 1e-6:
                self.last_active[s] = True
            going.append(s)
        return np.array(going, dtype=np.int64)

    def _jacobians(self, slots: np.ndarray) -> None:
        """The rows of ``J`` and ``pose`` of ``slots`` at their rows of ``q``: the call the
        trial's ``Kinematics.jacobian`` makes, which also updates the placement (a live view,
        read in one compiled call: :mod:`fittsbench.plugin.placement`)."""
        if not len(slots):
            return
        Jrows, jacobians, places = self.Jrows, self.jacobians, self.places
        for s in slots.tolist():
            Jrows[s][...] = jacobians[s]()
            if places.copies:
                places.copy(s)
        poses_into(slots, places.places, self.pose)

    def weight(self, slot: int) -> float:
        if self.inner is not None:
            return self.inner.weight(slot)
        arb = self.arbiters[slot]
        assert arb is not None
        return arb.weight()


class QPArbitration(Arbiter):
    """Joint velocities from one QP a control step: tracking of both commands, limits, plane.

    With the Jacobian J of the TCP at the last joint reference q (position rows Jp, rotation
    rows Jo), the TCP position p and rotation R, the step dt and v the joint velocities [rad/s]:

        minimise   w_r |Jp v dt - (u_r - p)|^2 + w_h |Jp v dt - (u_h - p)|^2
                   + k_o^2 |Jo v dt - log(R_des R^T)|^2 + lambda^2 |v dt - k_p (q_rest - q)|^2
        subject to max(-v_max, (q_lower - q) / dt) <= v <= min(v_max, (q_upper - q) / dt)
                   n^T (p + Jp v dt) = n^T o                  (the TCP stays in the ring plane)

    and sends q + v dt to the servos. w_r = alpha and w_h = 1 - alpha, alpha = gamma (or, with
    ``weight: confidence``, gamma times the confidence ramp of ``policy_blend``, the robot then
    tracking its command toward the goal it infers). k_o, lambda and k_p are the IK's
    ``orientation_weight``, ``damping`` and ``posture_gain`` and R_des its hand orientation.

    Why this equals the linear blend followed by the IK when no limit is active: the two
    tracking terms add up to |Jp v dt - (u - p)|^2 plus a constant, with u the linear blend;
    and the damped least-squares step with null-space posture that the IK takes,
    dq = J+ e + (I - J+ J) k_p (q_rest - q) with the damped pseudo-inverse J+, is exactly the
    minimiser of |J dq - e|^2 + lambda^2 |dq - k_p (q_rest - q)|^2 (because
    (J^T J + lambda^2 I)(I - J+ J) = lambda^2 I). The plane equality only removes the IK's
    residual error normal to the plane, far below a micrometre. Like the IK, the QP is skipped
    when the TCP is already within ``ik.tolerance_m`` of the blend, and it may be repeated
    (``iterations``, each one QP from the updated point) where the IK iterates.

    Parameters:
        solver: qpsolvers backend (default ``daqp``: see ``docs/arbiters.md`` for the
            measurement; ``osqp`` is supported and tested). ``daqp`` is called through its own
            API (``daqp.solve``, with the arrays qpsolvers would pass it, built once per trial
            and refilled in place): the same solution, without qpsolvers' per-call wrapping.
        via_qpsolvers: ``true`` to call ``daqp`` through qpsolvers too (the other solvers
            always are); default ``false``.
        iterations: QPs per control step, >= 1 (default 1: one QP a step; the linearisation
            error it leaves is second order in the step, well below a micrometre here).
        weight: ``"gamma"`` (alpha = gamma) or ``"confidence"`` (see above).
        rationality, confidence_low, confidence_high, weight_rate_per_s: as in
            ``policy_blend``, for
            ``weight: confidence``.
        plane: ``true`` (default) to hold the TCP in the ring plane by an equality constraint.
        shortcut: ``true`` to solve the equality-constrained problem in closed form first
            (Cholesky of P, one projection onto the plane) and call the solver only when that
            optimum violates a bound; the result is the same QP optimum (the problem is convex),
            at a fraction of the per-step cost. ``false`` (default): every step goes through
            qpsolvers.
    """

    output = "joints"
    batched = QPArbitrationBatch
    defaults: ClassVar[dict[str, Any]] = {
        "solver": "daqp",
        "iterations": 1,
        "weight": "gamma",
        "rationality": 12.0,
        "confidence_low": 0.5,
        "confidence_high": 0.8,
        "weight_rate_per_s": 5.0,
        "plane": True,
        "shortcut": False,
        "via_qpsolvers": False,
    }

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        p = self.params
        solver = p["solver"]
        if solver not in qpsolvers.available_solvers:
            valid = ", ".join(sorted(qpsolvers.available_solvers))
            hint = "" if solver in SOLVER_SETTINGS else " (not supported by fittsbench)"
            raise ValueError(
                f"`solver` must be one of the installed qpsolvers backends ({valid}), got "
                f"{solver!r}{hint}; install its package (e.g. `pip install {solver}`) to use it"
            )
        self.solver = solver
        self.settings = dict(SOLVER_SETTINGS.get(solver, {}))
        # Sparse-only backends get CSC matrices (qpsolvers would convert them, with a warning).
        self.sparse = solver not in qpsolvers.dense_solvers
        it = p["iterations"]
        if isinstance(it, bool) or not isinstance(it, int) or not 1 <= it <= 100:
            raise ValueError(f"`iterations` must be an integer in the range [1, 100], got {it!r}")
        self.iterations = it
        if p["weight"] not in ("gamma", "confidence"):
            raise ValueError(f"`weight` must be 'gamma' or 'confidence', got {p['weight']!r}")
        self.use_confidence = p["weight"] == "confidence"
        rationality = self.check_range("rationality", p["rationality"], 0.0, 1e6)
        self.low = self.check_range("confidence_low", p["confidence_low"], 0.0, 1.0)
        self.high = self.check_range("confidence_high", p["confidence_high"], 0.0, 1.0)
        if not self.low < self.high:
            raise ValueError(
                f"`confidence_low` must be below `confidence_high`, got {self.low} >= {self.high}"
            )
        self.rate = self.check_range("weight_rate_per_s", p["weight_rate_per_s"], 1e-3, 1e9)
        if not isinstance(p["plane"], bool):
            raise ValueError(f"`plane` must be true or false, got {p['plane']!r}")
        self.plane = p["plane"]
        if not isinstance(p["shortcut"], bool):
            raise ValueError(f"`shortcut` must be true or false, got {p['shortcut']!r}")
        self.shortcut = p["shortcut"]
        if not isinstance(p["via_qpsolvers"], bool):
            raise ValueError(f"`via_qpsolvers` must be true or false, got {p['via_qpsolvers']!r}")
        self.direct = solver == "daqp" and not p["via_qpsolvers"]
        self.inference = GoalInference(rationality)

    def reset(self, ctx: ArbiterContext) -> None:
        super().reset(ctx)
        kin = ctx.kinematics
        self.kin = kin
        n = kin.nq
        self.nq = n
        self.dt = ctx.dt_s
        self.lam2 = ctx.ik.damping**2
        self.k_post = ctx.ik.posture_gain
        self.tol = ctx.ik.tolerance_m
        self.rest = np.array(kin.home_q, dtype=float)
        self.R_des = np.array(ctx.R_des, dtype=float)
        self.q = np.array(ctx.q_start, dtype=float)
        self.lower = np.asarray(ctx.q_lower, dtype=float)
        self.upper = np.asarray(ctx.q_upper, dtype=float)
        self.v_max = np.asarray(ctx.v_max, dtype=float)
        self._w_o = ctx.ik.orientation_weight
        self._normal = ctx.ring.normal_axis
        self._plane_value = float(ctx.ring.origin[ctx.ring.normal_axis])
        self._gamma = ctx.gamma
        self._alpha = ctx.gamma
        if self.use_confidence:
            self.inference.reset(ctx)
            self._alpha = 0.0
        # Work arrays (no per-step allocation where numpy allows it).
        self._u = np.zeros(3)
        self._P = np.zeros((n, n))
        # The linear term and the bounds, rows of one array (qp_step_terms fills them).
        self._terms = np.zeros((3, n))
        self._qv, self._lb, self._ub = self._terms
        self._limits = np.array([self.rest, self.lower, self.upper, self.v_max])
        self._par = np.array(
            [self._w_o, self.lam2, self.k_post, self.dt, self.tol, self._plane_value]
        )
        self._A = np.zeros((1, n))
        self._b = np.zeros(1)
        self._v = np.zeros(n)
        self._q_saved = np.zeros(n)
        self._daqp_arrays(n)
        self.last_active = False  # whether a bound was active at the last solution
        self.qp_count = 0

    def command(self, state: StepState) -> np.ndarray:
        if self.use_confidence:
            inf = self.inference
            inf.update(state)
            target = self._gamma * confidence_ramp(inf.confidence, self.low, self.high)
            self._alpha = toward(target, self._alpha, self.rate * self.dt)
            u = self.blend(self._alpha, inf.robot_command(state.t_s), state.u_h, self._u)
        else:
            u = self.blend(self._alpha, state.u_r, state.u_h, self._u)
        # The last reference is where the servos are headed (the IK also starts there).
        q = self.q
        q[:] = state.q_ref
        self.last_active = False
        for _ in range(self.iterations):
            if not self._step(q, u):
                break
        return q

    def _step(self, q: np.ndarray, u: np.ndarray) -> bool:
        """One QP from ``q`` toward the blended point ``u``; updates ``q``. False when the TCP
        is already within tolerance (nothing solved)."""
        kin = self.kin
        J = kin.jacobian(q)
        # Cost 1/2 v^T P v + qv^T v, scaled by 1 / dt^2 (v in rad/s keeps the numbers O(1)):
        # P = Jw^T Jw + lambda^2 I, qv = -(Jw^T ew + lambda^2 k_p (q_rest - q)) / dt, the same
        # damped least-squares step as the IK's; and the plane's row: one compiled call.
        P, qv, lb, ub = self._P, self._qv, self._lb, self._ub
        if not qp_step_terms(
            J,
            u,
            kin.last_pose().homogeneous,
            self.R_des,
            q,
            self._limits,
            self._par,
            self._normal,
            self.plane,
            P,
            self._terms,
            self._A[0],
            self._b,
        ):
            return False
        dt = self.dt
        A = b = None
        if self.plane:
            A, b = self._A, self._b
        v: np.ndarray | None = None
        if self.shortcut and equality_qp(
            P, qv, self._A[0], 0.0 if b is None else b[0], A is not None, self._v
        ):
            self._q_saved[:] = q
            margin = apply_velocity(q, self._v, lb, ub, dt)
            if margin > 1e-6:
                # The plane-constrained optimum lies strictly inside every bound: it is the
                # QP's solution (the problem is convex), no solver call needed.
                return True
            if margin != margin:
                raise TrialFault("qp", "the equality-constrained step is not finite")
            q[:] = self._q_saved  # a bound binds: undo, and let the solver handle the bounds
        try:
            if self.direct:
                v = self._daqp(P, qv, A, b, lb, ub)
            elif self.sparse:  # sparse-only backends get CSC matrices
                problem = qpsolvers.Problem(
                    spa.csc_matrix(P),
                    qv,
                    None,
                    None,
                    None if A is None else spa.csc_matrix(A),
                    b,
                    lb,
                    ub,
                )
                solution = qpsolvers.solve_problem(problem, solver=self.solver, **self.settings)
                v = solution.x if solution.found else None
            else:
                # solve_qp skips solve_problem's checks: about half the call's cost here.
                v = qpsolvers.solve_qp(
                    P, qv, None, None, A, b, lb, ub, solver=self.solver, **self.settings
                )
        except Exception as err:  # a backend's own error: report it as this trial's fault
            raise _backend_failed(self.solver, err) from None
        self.qp_count += 1
        margin = np.nan if v is None else apply_velocity(q, v, lb, ub, dt)
        if margin != margin:
            raise _no_solution(self.solver)
        # A bound within 1e-6 rad/s of the solution counts as active (iterative solvers stop
        # that close to a bound they hold; 1e-6 rad/s is 2e-9 rad in a 2 ms step).
        if margin < 1e-6:
            self.last_active = True
        return True

    def _daqp_arrays(self, n: int) -> None:
        """DAQP's own form of the problem, as qpsolvers builds it: the ``n`` bounds first,
        then the plane's row as an equality (sense 5); -1e30 is DAQP's "no lower bound"."""
        self.nq = n
        m = n + (1 if self.plane else 0)
        self._bupper = np.zeros(m)
        self._blower = np.full(m, -1e30)
        self._sense = np.zeros(m, dtype=c_int)
        self._sense[n:] = 5
        self._no_rows = np.zeros((0, n))

    def _daqp(
        self,
        P: np.ndarray,
        qv: np.ndarray,
        A: np.ndarray | None,
        b: np.ndarray | None,
        lb: np.ndarray,
        ub: np.ndarray,
    ) -> np.ndarray | None:
        """``daqp.solve`` on the arrays ``qpsolvers.solve_qp(P, qv, None, None, A, b, lb, ub,
        solver="daqp")`` passes it (its ``daqp_solve_problem``), refilled in place (DAQP copies
        its inputs, and leaves them as they were: a test checks it)."""
        n = self.nq
        bupper, blower = self._bupper, self._blower
        bupper[:n] = ub
        blower[:n] = lb
        if A is not None and b is not None:
            bupper[n] = b[0]
            blower[n] = -1e30
        x, _, exitflag, _ = daqp.solve(
            P, qv, self._no_rows if A is None else A, bupper, blower, self._sense, **self.settings
        )
        return x if exitflag > 0 else None


#: This module's arbiter (registered as the module's name: fittsbench_arbiters).
ARBITER = QPArbitration
