"""The QP arbiter's direct DAQP call gives what the same solver gives through qpsolvers."""

from __future__ import annotations

from typing import Any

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


def test_a_trial_with_binding_speed_limits_is_the_same_through_either_call() -> None:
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
    res_direct, direct = recorded_trial(sc, slowed(make("qp_arbitration")))
    res_wrapped, wrapped = recorded_trial(sc, slowed(make("qp_arbitration", via_qpsolvers=True)))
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


@pytest.mark.parametrize("plane", [True, False])
def test_the_compiled_call_of_daqps_c_function_equals_daqp_solve(plane: bool) -> None:
    """NativeRows (DAQP's C function from compiled code) on a batch of problems with active
    bounds, one of them infeasible: the solution of each slot bit for bit ``daqp.solve``'s,
    nan where DAQP finds none, its inputs left unchanged."""
    from ctypes import c_int

    import daqp

    from fittsbench_arbiters import daqp_native

    fn = daqp_native.entry()
    assert fn is not None, "the installed DAQP has no checked C entry point"
    B, n = 6, 7
    m = n + (1 if plane else 0)
    P = np.zeros((B, n, n))
    terms = np.zeros((B, 3, n))  # the arbiter's layout: the linear term is row 0
    A = np.zeros((B, 1, n))
    bupper = np.zeros((B, m))
    blower = np.full((B, m), -1e30)
    sense = np.zeros(m, dtype=c_int)
    sense[n:] = 5
    rng = np.random.default_rng(11)
    for s in range(B):
        P_s, qv, A_s, b, lb, ub = _problem(rng)
        P[s], terms[s, 0], A[s] = P_s, qv, A_s
        bupper[s, :n], blower[s, :n] = ub, lb
        if plane:
            bupper[s, n] = b[0]
    bupper[4, 2], blower[4, 2] = -1.0, 1.0  # slot 4: no point within its bounds
    rows = daqp_native.NativeRows(fn, P, terms[:, 0], A if plane else None, bupper, blower, sense)
    v = np.zeros((B, n))
    count = np.zeros(B, dtype=np.int64)
    before = [x.copy() for x in (P, terms, A, bupper, blower, sense)]
    slots = np.array([5, 0, 4, 2, 1, 3], dtype=np.int64)
    rows.solve(slots, v, count)
    assert all(
        np.array_equal(x, y)
        for x, y in zip(before, (P, terms, A, bupper, blower, sense), strict=True)
    )
    assert count.tolist() == [1] * B
    assert not rows.ok(4)
    for s in range(B):
        x, _, flag, _ = daqp.solve(
            P[s], terms[s, 0], A[s] if plane else np.zeros((0, n)), bupper[s], blower[s], sense
        )
        assert rows.ok(s) == (flag > 0)
        if flag > 0:
            assert v[s].tobytes() == np.asarray(x).tobytes()
        else:
            assert s == 4 and np.isnan(v[s]).all()


def test_daqps_c_function_is_called_only_for_checked_versions(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from types import SimpleNamespace

    from fittsbench_arbiters import daqp_native
    from fittsbench_arbiters.qp_arbitration import QPArbitrationBatch

    def native_of_a_batch() -> object:
        state: Any = SimpleNamespace(n_slots=2)  # the form's rows need only the batch's size
        form = QPArbitrationBatch(make("qp_arbitration"), state)
        form._rows(7)
        return form.native

    monkeypatch.setattr(daqp_native, "_version", lambda: "0.12.0")
    daqp_native.entry.cache_clear()
    try:
        assert daqp_native.entry() is None
        assert native_of_a_batch() is None  # daqp.solve slot by slot, then
    finally:
        monkeypatch.undo()
        daqp_native.entry.cache_clear()
    assert daqp_native.entry() is not None
    assert native_of_a_batch() is not None
