"""policy_blend: goal inference without the active target, the arbitration ramp, parameters."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fittsbench.plugin.goal_inference import GoalInference, confidence_ramp
from fittsbench_arbiters import ARBITERS, StepState

from .helpers import environment, make, recorded_trial, scenario


class _Blindfold:
    """Forwards a StepState but fails on any read of the active target."""

    def __init__(self, state: StepState) -> None:
        object.__setattr__(self, "_state", state)

    def __getattr__(self, name: str):
        if name == "active":
            raise AssertionError("the arbiter read state.active")
        return getattr(self._state, name)


@pytest.mark.parametrize(
    ("name", "params"),
    [
        ("policy_blend", {}),
        ("policy_blend", {"weight": "constant"}),
        ("qp_arbitration", {"weight": "confidence"}),
    ],
)
def test_inferring_arbiters_never_read_the_active_target(
    monkeypatch: pytest.MonkeyPatch, name: str, params: dict
) -> None:
    inner = make(name, **params)
    original = inner.command
    monkeypatch.setattr(inner, "command", lambda state: original(_Blindfold(state)))
    result, rec = recorded_trial(scenario(0.8), inner)
    assert result.status == "ok", result.reason
    assert len(result.reaches) == 8


def test_the_prediction_ends_each_movement_on_the_active_target_with_confidence(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    arbiter = make("policy_blend")
    inference = arbiter.inference
    predicted: list[tuple[int, int, float, np.ndarray]] = []
    original = arbiter.command

    def spy(state: StepState) -> np.ndarray:
        out = original(state)
        predicted.append(
            (
                state.active,
                inference.predicted,
                inference.confidence,
                inference.robot_command(state.t_s).copy(),
            )
        )
        return out

    monkeypatch.setattr(arbiter, "command", spy)
    result, rec = recorded_trial(scenario(0.4), arbiter)
    assert result.status == "ok", result.reason
    # The step before each reach: the command is inside the active target.
    ends = [i - 1 for i, s in enumerate(rec.steps) if s.activated and i > 0] + [len(rec.steps) - 1]
    for i in ends:
        active, guess, confidence, _ = predicted[i]
        assert guess == active
        assert confidence > 0.5
    # Whenever the prediction is right, the robot's command is the trial's u_r exactly.
    right = 0
    for (active, guess, _, u_r), step in zip(predicted, rec.steps, strict=True):
        if guess == active:
            right += 1
            assert np.allclose(u_r, step.u_r, atol=1e-12, rtol=0)
    assert right > len(rec.steps) / 4


def test_uniform_before_the_operator_moves_and_the_previous_target_excluded() -> None:
    sc = scenario(0.8)
    env = environment(sc)
    from fittsbench.plugin import ArbiterContext

    ring = env.rings[0]
    targets = np.array([ring.to_world(p) for p in ring.targets_2d])
    ctx = ArbiterContext(
        gamma=0.8,
        ring=ring,
        targets_world=targets,
        kinematics=env.kin,
        dt_s=0.002,
        q_lower=env.robot.q_lower,
        q_upper=env.robot.q_upper,
        v_max=env.robot.v_max,
        rng=np.random.default_rng(0),
        q_start=env.robot.home_q,
    )
    inf = GoalInference(12.0)
    inf.reset(ctx)
    state = StepState()
    state.u_h[:] = targets[0]
    state.start_u[:] = targets[0]
    state.previous = 0
    state.activated = True
    inf.update(state)
    assert inf.probabilities[0] == 0.0
    assert np.allclose(inf.probabilities[1:], 1.0 / 8.0)
    assert inf.confidence == pytest.approx(1.0 / 8.0)
    # Moving straight toward target 5 makes it the most likely, more so the further one goes.
    state.activated = False
    last = 0.0
    for frac in (0.2, 0.5, 0.9):
        state.u_h[:] = targets[0] + frac * (targets[5] - targets[0])
        inf.update(state)
        assert inf.predicted == 5
        assert inf.confidence > last
        last = inf.confidence
    assert math.isclose(inf.probabilities.sum(), 1.0)


@pytest.mark.parametrize(
    ("c", "expected"), [(0.0, 0.0), (0.4, 0.0), (0.6, 0.5), (0.8, 1.0), (1.0, 1.0)]
)
def test_confidence_ramp(c: float, expected: float) -> None:
    assert confidence_ramp(c, 0.4, 0.8) == pytest.approx(expected)


def test_the_robot_share_is_capped_at_gamma() -> None:
    result, rec = recorded_trial(scenario(0.4), make("policy_blend"))
    assert result.status == "ok", result.reason
    weights = np.array([s.weight for s in rec.steps])
    assert weights.min() == 0.0
    assert weights.max() == pytest.approx(0.4)
    assert np.all(weights <= 0.4 + 1e-15)


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"confidence_low": 1.5}, r"`confidence_low` must be in the range \[0.0, 1.0\], got 1.5"),
        (
            {"confidence_low": 0.9, "confidence_high": 0.5},
            "`confidence_low` must be below `confidence_high`",
        ),
        ({"rationality": -1}, r"`rationality` must be in the range"),
        ({"rationality": "high"}, r"`rationality` must be a number"),
        ({"weight": "sigmoid"}, "`weight` must be 'ramp' or 'constant', got 'sigmoid'"),
        ({"goal_known": "yes"}, "`goal_known` must be true or false"),
    ],
)
def test_invalid_parameters_name_the_parameter_value_and_range(params: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        ARBITERS.get("policy_blend")(**params)


def test_a_bad_parameter_in_a_scenario_is_a_user_error_before_any_trial() -> None:
    from fittsbench.core.errors import ScenarioError
    from fittsbench.runner.executor import preflight

    sc = scenario(0.4, arbiters=[{"name": "policy_blend", "params": {"confidence_high": 2}}])
    with pytest.raises(
        ScenarioError, match=r"arbiters\[0\]\.params \(policy_blend\): `confidence_high`"
    ):
        preflight(sc)


@pytest.mark.parametrize(
    ("name", "params"), [("policy_blend", {}), ("qp_arbitration", {"weight": "confidence"})]
)
def test_the_share_changes_at_a_bounded_rate(name: str, params: dict) -> None:
    arbiter = make(name, weight_rate_per_s=5.0, **params)
    result, rec = recorded_trial(scenario(0.8), arbiter)
    assert result.status == "ok", result.reason
    weights = np.array([s.weight for s in rec.steps])
    assert np.abs(np.diff(weights)).max() <= 5.0 * 0.002 + 1e-12
    assert weights.max() > 0.5


def test_the_command_stays_continuous_for_the_arm() -> None:
    """No jump larger than the linear blend's own (its reference restarts at activation)."""
    sc = scenario(0.8)
    jumps = {}
    for name in ("linear_blend", "policy_blend"):
        result, rec = recorded_trial(sc, make(name))
        assert result.status == "ok", result.reason
        out = np.array([s.output for s in rec.steps])
        jumps[name] = np.linalg.norm(np.diff(out, axis=0), axis=1).max()
    assert jumps["policy_blend"] <= 1.5 * jumps["linear_blend"]
