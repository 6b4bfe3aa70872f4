"""The QP arbiter's direct DAQP call gives what the same solver gives through qpsolvers."""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers

from .helpers import make, recorded_trial, scenario


def _problem(rng: np.random.Generator, n: int = 7) -> tuple[np.ndarray, ...]:
    """A strictly convex problem whose unconstrained optimum lies outside its box."""
    M = rng.normal(size=(n, n))
    P = M @ M.T + 1e-3 * np.eye(n)
    qv = rng.normal(size=n) * 10.0
    lb = -np.full(n, 0.5)
    ub = np.full(n, 0.5)
    A = rng.normal(size=(1, n))
    b = np.array([0.1])
    return P, qv, A, b, lb, ub


@pytest.mark.parametrize("plane", [True, False])
def test_direct_daqp_equals_qpsolvers_on_problems_with_active_bounds(plane: bool) -> None:
    arbiter = make("qp_arbitration", plane=plane)
    assert arbiter.direct
    arbiter._daqp_arrays(7)  # the work arrays reset() makes, without a trial
    rng = np.random.default_rng(4)
    active = 0
    for _ in range(20):
        P, qv, A, b, lb, ub = _problem(rng)
        if not plane:
            A = b = None
        expected = qpsolvers.solve_qp(P, qv, None, None, A, b, lb, ub, solver="daqp")
        inputs = [x.copy() for x in (P, qv, lb, ub, arbiter._sense)]
        got = arbiter._daqp(P, qv, A, b, lb, ub)
        # The work arrays are reused between calls: DAQP must leave its inputs unchanged.
        after = (P, qv, lb, ub, arbiter._sense)
        assert all(np.array_equal(x, y) for x, y in zip(inputs, after, strict=True))
        assert expected is not None and got is not None
        assert np.array_equal(got, expected)
        on_bound = np.isclose(got, lb, atol=1e-9) | np.isclose(got, ub, atol=1e-9)
        active += int(on_bound.any())
        if plane:
            assert abs(float(A[0] @ got) - b[0]) < 1e-9
    assert active == 20  # every problem had a bound active at its optimum


def test_a_trial_with_binding_speed_limits_is_the_same_through_either_call(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A slower arm (half the FR3's speed limits): bounds bind at the activations; the joint
    references of every step are identical through the direct call and through qpsolvers."""

    def slowed(arbiter):
        original = arbiter.reset

        def slow_reset(ctx):
            ctx.v_max = ctx.v_max * 0.5
            original(ctx)

        arbiter.reset = slow_reset
        return arbiter

    sc = scenario(0.4)
    res_direct, direct = recorded_trial(monkeypatch, sc, slowed(make("qp_arbitration")))
    res_wrapped, wrapped = recorded_trial(
        monkeypatch, sc, slowed(make("qp_arbitration", via_qpsolvers=True))
    )
    assert direct.inner.direct and not wrapped.inner.direct
    assert res_direct.status == res_wrapped.status and res_direct.status.value == "ok"
    assert len(direct.steps) == len(wrapped.steps)
    assert any(s.limit_active for s in direct.steps)
    for a, b in zip(direct.steps, wrapped.steps, strict=True):
        assert np.array_equal(a.output, b.output)
    assert res_direct.reaches == res_wrapped.reaches


def test_via_qpsolvers_must_be_a_boolean() -> None:
    with pytest.raises(ValueError, match="`via_qpsolvers` must be true or false"):
        make("qp_arbitration", via_qpsolvers="yes")
