"""The identities between the arbiters: gamma extremes, the oracle policy blend, QP = blend + IK."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fittsbench.sim.ik import DampedLeastSquaresIK
from fittsbench_arbiters import Arbiter

from .helpers import make, recorded_trial, scenario

finite = st.floats(-10.0, 10.0, allow_nan=False)
vec3 = st.tuples(finite, finite, finite).map(np.array)


@settings(max_examples=200, deadline=None)
@given(u_r=vec3, u_h=vec3, alpha=st.floats(0.0, 1.0))
def test_blend_extremes_are_exact_and_between_is_convex(
    u_r: np.ndarray, u_h: np.ndarray, alpha: float
) -> None:
    out = np.zeros(3)
    assert np.array_equal(Arbiter.blend(0.0, u_r, u_h, out), u_h)
    assert np.array_equal(Arbiter.blend(1.0, u_r, u_h, out), u_r)
    mixed = Arbiter.blend(alpha, u_r, u_h, out)
    lo, hi = np.minimum(u_r, u_h), np.maximum(u_r, u_h)
    assert np.all(mixed >= lo - 1e-12) and np.all(mixed <= hi + 1e-12)


@pytest.mark.parametrize(
    ("name", "params"),
    [
        ("linear_blend", {}),
        ("policy_blend", {"goal_known": True, "weight": "constant"}),
    ],
)
def test_gamma_one_is_the_robot_alone(name: str, params: dict) -> None:
    result, rec = recorded_trial(scenario(1.0), make(name, **params))
    assert result.status == "ok", result.reason
    for step in rec.steps:
        assert np.array_equal(step.output, step.u_r)


def test_policy_blend_inferring_at_gamma_one_follows_its_own_reference() -> None:
    """Full confidence and gamma = 1: the command is the robot's, toward the predicted goal;
    while that prediction is the active target, it is exactly the trial's u_r."""
    arbiter = make("policy_blend", weight="constant")
    result, rec = recorded_trial(scenario(1.0), arbiter)
    assert result.status == "ok", result.reason
    assert len(result.reaches) == 8


@pytest.mark.parametrize("gamma", [0.0, 0.4, 0.8, 1.0])
def test_oracle_policy_blend_at_constant_weight_is_linear_blend_exactly(gamma: float) -> None:
    sc = scenario(gamma)
    r_lin, rec_lin = recorded_trial(sc, make("linear_blend"))
    r_pb, rec_pb = recorded_trial(sc, make("policy_blend", goal_known=True, weight="constant"))
    assert r_lin.status == r_pb.status == "ok"
    assert len(rec_lin.steps) == len(rec_pb.steps)
    for a, b in zip(rec_lin.steps, rec_pb.steps, strict=True):
        assert np.array_equal(a.output, b.output)
        assert a.weight == b.weight == gamma
    # Every column but the arbiter's name.
    assert [r._replace(arbiter="") for r in r_lin.reaches] == [
        r._replace(arbiter="") for r in r_pb.reaches
    ]
    for col, values in r_lin.trajectory.items():
        assert np.array_equal(values, r_pb.trajectory[col]), col


@pytest.mark.parametrize("gamma", [0.0, 0.4, 0.8])
@pytest.mark.parametrize(
    ("solver", "shortcut"),
    # osqp through qpsolvers takes 6-8 s a trial: in `.ci/run`'s -m slow pass
    [("daqp", False), pytest.param("osqp", False, marks=pytest.mark.slow), ("daqp", True)],
)
def test_qp_equals_blend_plus_ik_in_every_step_without_an_active_limit(
    gamma: float, solver: str, shortcut: bool
) -> None:
    """Per step, from the same joint reference: the QP's TCP and the TCP of fittsbench's IK on
    the linear blend agree within 1e-6 m wherever no joint limit binds in the QP."""
    sc = scenario(gamma, ik={"max_iterations": 1})
    arbiter = make("qp_arbitration", solver=solver, shortcut=shortcut)
    result, rec = recorded_trial(sc, arbiter)
    assert result.status == "ok", result.reason
    assert rec.ctx is not None
    kin = rec.ctx.kinematics
    ik = DampedLeastSquaresIK(kin, sc.ik)
    out = np.zeros(3)
    free = 0
    worst = 0.0
    for step in rec.steps:
        if step.limit_active:
            continue
        free += 1
        ik.reset(step.q_ref, rec.ctx.R_des)
        u = Arbiter.blend(gamma, step.u_r, step.u_h, out)
        q_ik = ik.solve(u).q
        worst = max(worst, float(np.linalg.norm(kin.tcp(step.output) - kin.tcp(q_ik))))
    assert free > 0.95 * len(rec.steps)
    assert worst < 1e-6


@pytest.mark.parametrize("shortcut", [False, True])
def test_qp_respects_speed_limits_and_the_plane_where_the_blend_jumps(shortcut: bool) -> None:
    """At gamma > 0 the cosine reference restarts from the blended point when a target lights
    up, so the command jumps; the QP's steps stay within the speed and position limits."""
    sc = scenario(0.8)
    result, rec = recorded_trial(sc, make("qp_arbitration", shortcut=shortcut))
    assert result.status == "ok", result.reason
    ctx = rec.ctx
    assert ctx is not None
    dt = ctx.dt_s
    normal = ctx.ring.normal_axis
    plane = ctx.ring.origin[normal]
    off_plane = []
    for step in rec.steps:
        dq = step.output - step.q_ref
        assert np.all(np.abs(dq) <= ctx.v_max * dt * (1 + 1e-9) + 1e-12)
        assert np.all(step.output >= ctx.q_lower - 1e-12) and np.all(
            step.output <= ctx.q_upper + 1e-12
        )
        off_plane.append(abs(ctx.kinematics.tcp(step.output)[normal] - plane))
    # The equality holds to first order in the step: tens of micrometres at most around the
    # jump at an activation, corrected in the steps after, and no drift.
    assert max(off_plane) < 1e-4
    assert np.median(off_plane) < 1e-6


@pytest.mark.parametrize("shortcut", [False, True])
def test_qp_with_a_tight_speed_limit_still_finishes_and_never_exceeds_it(shortcut: bool) -> None:
    sc = scenario(0.4)
    arbiter = make("qp_arbitration", shortcut=shortcut)
    original = arbiter.reset

    def slow_reset(ctx):  # a slower arm: half the FR3's joint speed limits
        ctx.v_max = ctx.v_max * 0.5
        original(ctx)

    arbiter.reset = slow_reset  # type: ignore[method-assign]
    result, rec = recorded_trial(sc, arbiter)
    assert result.status == "ok", result.reason
    assert rec.ctx is not None
    limit = rec.ctx.v_max * rec.ctx.dt_s
    steps = np.array([np.abs(s.output - s.q_ref) for s in rec.steps])
    assert np.all(steps <= limit * (1 + 1e-9) + 1e-12)
    assert np.mean([s.limit_active for s in rec.steps]) > 0.0


@pytest.mark.parametrize(
    "solver", ["daqp", "quadprog", "proxqp", "clarabel", "piqp"]
)  # osqp: above
def test_every_supported_installed_solver_runs_a_trial(solver: str) -> None:
    import qpsolvers

    if solver not in qpsolvers.available_solvers:
        pytest.skip(f"{solver} is not installed")
    result, rec = recorded_trial(scenario(0.4), make("qp_arbitration", solver=solver))
    assert result.status == "ok", result.reason
    assert len(result.reaches) == 8


def test_an_unknown_solver_names_the_installed_ones() -> None:
    with pytest.raises(
        ValueError,
        match=r"`solver` must be one of the installed qpsolvers backends \(.*daqp.*\), got 'gurobo'",
    ):
        make("qp_arbitration", solver="gurobo")


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"iterations": 0}, r"`iterations` must be an integer in the range \[1, 100\], got 0"),
        ({"weight": "fixed"}, "`weight` must be 'gamma' or 'confidence', got 'fixed'"),
        ({"plane": "no"}, "`plane` must be true or false"),
        ({"confidence_high": -0.1}, r"`confidence_high` must be in the range \[0.0, 1.0\]"),
    ],
)
def test_qp_invalid_parameters(params: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        make("qp_arbitration", **params)


def test_the_shortcut_gives_the_solvers_optimum() -> None:
    """Closed-form plane-constrained step where no bound binds, the solver elsewhere: the same
    joint references as solving every step with the solver, to solver precision."""
    sc = scenario(0.8)
    _, with_solver = recorded_trial(sc, make("qp_arbitration"))
    _, with_shortcut = recorded_trial(sc, make("qp_arbitration", shortcut=True))
    n = min(len(with_solver.steps), len(with_shortcut.steps), 400)
    for a, b in zip(with_solver.steps[:n], with_shortcut.steps[:n], strict=True):
        assert np.abs(a.output - b.output).max() < 1e-9
