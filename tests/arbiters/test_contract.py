"""Contract tests over every registered arbiter, in real short trials on the simulated FR3."""

from __future__ import annotations

import numpy as np
import pytest
from fittsbench.arbiters import ARBITERS, Arbiter

from .helpers import make, recorded_trial, scenario

NAMES = ARBITERS.names()


def test_the_shipped_arbiters_are_registered() -> None:
    assert {"linear_blend", "policy_blend", "qp_arbitration"} <= set(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_declares_output_and_defaults(name: str) -> None:
    cls = ARBITERS.get(name)
    assert issubclass(cls, Arbiter)
    assert cls.output in ("tcp", "joints")
    assert isinstance(cls.defaults, dict)
    cls(**cls.defaults)  # the defaults are valid parameters


@pytest.mark.parametrize("name", NAMES)
def test_unknown_parameter_is_a_value_error_naming_it(name: str) -> None:
    with pytest.raises(ValueError, match="no_such_parameter"):
        make(name, no_such_parameter=1)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("gamma", [0.0, 0.8])
def test_real_trial_finite_output_of_the_right_shape(
    monkeypatch: pytest.MonkeyPatch, name: str, gamma: float
) -> None:
    sc = scenario(gamma)
    arbiter = make(name)
    result, rec = recorded_trial(monkeypatch, sc, arbiter)
    assert result.status == "ok", result.reason
    assert len(result.reaches) == 8
    assert rec.ctx is not None
    size = 3 if arbiter.output == "tcp" else rec.ctx.kinematics.robot.nq
    for step in rec.steps:
        assert step.output.shape == (size,)
        assert np.all(np.isfinite(step.output))
        assert 0.0 <= step.weight <= 1.0
    assert np.all(np.isfinite(result.trajectory["alpha"]))


@pytest.mark.parametrize("name", NAMES)
def test_deterministic_same_trial_same_commands(monkeypatch: pytest.MonkeyPatch, name: str) -> None:
    sc = scenario(0.4)
    runs = []
    for _ in range(2):
        result, rec = recorded_trial(monkeypatch, sc, make(name))
        assert result.status == "ok", result.reason
        runs.append((result, np.array([s.output for s in rec.steps])))
    (r1, o1), (r2, o2) = runs
    assert o1.shape == o2.shape
    assert np.array_equal(o1, o2)
    assert [m.mt_s for m in r1.reaches] == [m.mt_s for m in r2.reaches]


@pytest.mark.parametrize("name", NAMES)
def test_reusing_an_instance_for_a_second_trial_gives_the_same_commands(
    monkeypatch: pytest.MonkeyPatch, name: str
) -> None:
    """reset() starts a trial afresh: no state leaks from the previous trial."""
    sc = scenario(0.8)
    arbiter = make(name)
    outs = []
    for _ in range(2):
        result, rec = recorded_trial(monkeypatch, sc, arbiter)
        assert result.status == "ok", result.reason
        outs.append(np.array([s.output for s in rec.steps]))
    assert np.array_equal(outs[0], outs[1])


@pytest.mark.parametrize("name", NAMES)
def test_gamma_zero_is_the_human_alone(monkeypatch: pytest.MonkeyPatch, name: str) -> None:
    """gamma = 0: a TCP arbiter returns the human's command exactly; a joint arbiter puts the
    TCP on it (within the IK's tolerance, in steps where no joint limit binds)."""
    sc = scenario(0.0)
    arbiter = make(name)
    result, rec = recorded_trial(monkeypatch, sc, arbiter)
    assert result.status == "ok", result.reason
    assert rec.ctx is not None
    for step in rec.steps:
        assert step.weight == 0.0
        if arbiter.output == "tcp":
            assert np.array_equal(step.output, step.u_h)
        elif not step.limit_active:
            tcp = rec.ctx.kinematics.tcp(step.output)
            assert np.linalg.norm(tcp - step.u_h) < 1e-5
