"""Each condition's batched form against its per-trial form, bit for bit.

The trial loop runs the conditions only in their batched forms (a trial alone is a batch of
one slot); the per-trial forms state what they compute. Here each pair is driven with the same
inputs, several slots at once with some slots skipped on some steps, and every output must be
the same float.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from fittsbench.config.scenario import parse_scenario
from fittsbench.runner.executor import expand_trials, preflight, trial_rng
from fittsbench.sim.conditions import (
    NOISE_BLOCK,
    BatchReferences,
    ConditionedReference,
    DelayLine,
    JointLimiter,
    delay_rows,
    limit_slot,
)
from fittsbench.sim.step import TrialStep
from fittsbench.sim.trial_setup import TrajectoryLog, TrialSetup, make_human

from ..conftest import small_scenario_dict


def test_the_delay_rows_are_the_delay_line() -> None:
    rng = np.random.default_rng(1)
    B, steps = 3, 4
    starts = rng.normal(size=(B, 2))
    lines = [DelayLine(steps, starts[s]) for s in range(B)]
    buffer = np.repeat(starts[:, None, :], steps + 1, axis=1)
    at = np.zeros(B, dtype=np.int64)
    out = np.zeros((B, 2))
    for i in range(40):
        slots = np.array([s for s in range(B) if (i + s) % 3], dtype=np.int64)  # some skip
        value = rng.normal(size=(B, 2))
        delay_rows(slots, value, buffer, at, out)
        for s in slots.tolist():
            expected = lines[s].push(value[s], np.zeros(2))
            assert out[s].tobytes() == expected.tobytes(), (i, s)


def test_limit_slot_is_the_joint_limiter() -> None:
    rng = np.random.default_rng(2)
    nq = 7
    limiter = JointLimiter(np.full(nq, -1.0), np.full(nq, 1.0), np.full(nq, 2.0), 0.5, 0.1, 0.01)
    clipped = 0
    for i in range(400):
        q_prev = rng.uniform(-1.2, 1.2, size=(2, nq))  # some outside the shrunk range
        q_ref = q_prev + rng.normal(scale=0.01, size=(2, nq))
        if i % 7 == 0:
            q_ref[1, i % nq] = np.nan
        if i % 11 == 0:
            q_prev[1, (i + 1) % nq] = np.nan
        expected = limiter.clip(q_ref[1].copy(), q_prev[1].copy())
        changed = limit_slot(1, q_ref, q_prev, limiter.step_max, limiter.lower, limiter.upper)
        assert changed == (expected is not None), i
        if expected is not None:
            clipped += 1
            assert q_ref[1].tobytes() == expected.tobytes(), i
    assert 50 < clipped < 400  # both branches met


CONDITIONS: list[dict[str, Any]] = [
    {"goal": "inferred"},
    {"errors": {"wrong_goal_probability": 1.0, "wrong_goal_duration_s": 0.3}},
    {
        "goal": "inferred",
        "errors": {
            "wrong_goal_probability": 0.5,
            "wrong_goal_duration_s": 0.2,
            "noise_m": 0.003,
            "bias_m": [0.002, -0.001],
        },
    },
]


def _step(autonomy: dict[str, Any]) -> TrialStep:
    """A trial's step whose reference is the scenario's conditioned one (its own draws)."""
    sc = parse_scenario(small_scenario_dict(autonomy={"levels": [0.8], **autonomy}))
    env = preflight(sc)
    spec = expand_trials(sc)[0]
    log = TrajectoryLog(sc.task.trial_timeout_s, sc.rates.log_hz)
    setup = TrialSetup(env, spec, trial_rng(sc, spec), log)
    step = setup.make_step(make_human(sc), np.zeros(2), np.zeros(2))
    assert type(step.reference) is ConditionedReference
    return step


@pytest.mark.parametrize("autonomy", CONDITIONS, ids=["inferred", "wrong-goal", "all"])
def test_the_batch_references_are_the_conditioned_reference(autonomy: dict[str, Any]) -> None:
    """Over more steps than a noise block and through several activations, the batch's
    compiled references give every step the per-trial reference's command."""
    per_trial, batched = _step(autonomy), _step(autonomy)
    refs = BatchReferences(3)
    refs.load(1, batched.reference)
    ids = np.array([1], dtype=np.int64)
    t_s, uh, out = np.zeros(3), np.zeros((3, 2)), np.zeros((3, 2))
    rng = np.random.default_rng(3)
    dt, hand = 0.002, per_trial.start_2d.copy()
    activations = 0
    for i in range(NOISE_BLOCK + 300):
        t = i * dt
        hand += 0.02 * (per_trial.goal_2d - hand) + rng.normal(scale=2e-4, size=2)
        per_trial.uh_2d[:] = hand
        expected = per_trial.reference.command(t)
        t_s[1], uh[1] = t, hand
        refs.command(ids, t_s, uh, out)
        assert out[1].tobytes() == expected.tobytes(), i
        if i % 150 == 149:  # a reach: the next target activates in both
            for step in (per_trial, batched):
                step.advance(t, hand.copy(), hand.copy())
            refs.activated(1, batched.reference)
            activations += 1
    assert activations >= 5
