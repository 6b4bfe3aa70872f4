"""The shipped operators' batched forms against their per-trial forms, on a display the closed
loop seldom makes: one that drifts away after the operator has come to rest on the target.

The lock-step tests (``tests/test_batch.py``) compare whole trials, where the display follows
the arm; a branch that only a drifting display reaches (``min_jerk`` correcting again after
resting outside the target) is driven here directly, slot by slot, bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest
from fittsbench.human_models import Intermittent, MinJerk, SpeedAccuracy
from fittsbench.plugin import (
    BatchObservation,
    HumanContext,
    HumanModel,
    InputDevice,
    Observation,
    human_batch_form,
)

DT = 0.002
WIDTH = 0.02
TARGETS = np.array([[0.0, 0.0], [0.03, 0.05]])
#: Per slot: when the display starts to drift [s] and its drift velocity [m/s].
DRIFTS = [(1.8, (0.02, 0.0)), (2.2, (0.0, -0.03)), (1.5, (-0.015, 0.015))]


def _context(cls: type[HumanModel], seed: int, device: InputDevice) -> HumanContext:
    params = {k: v[0] for k, v in cls.population_defaults.items()}
    return HumanContext(
        params, TARGETS, (0, 1), WIDTH, device, DT, np.random.default_rng(seed), np.zeros(2)
    )


def _display(hand: np.ndarray, t: float, slot: int, device: InputDevice) -> np.ndarray:
    start, (vx, vy) = DRIFTS[slot]
    seen = device.command(hand, np.zeros(2))
    if t > start:
        seen += (t - start) * np.array([vx, vy])
    return seen


@pytest.mark.parametrize(
    "cls",
    [MinJerk, Intermittent, SpeedAccuracy],
    ids=["min_jerk", "intermittent", "speed_accuracy"],
)
def test_a_batched_operator_follows_a_drifting_display_as_its_per_trial_form(
    cls: type[HumanModel],
) -> None:
    device = InputDevice()
    n = len(DRIFTS)
    per_trial = [cls() for _ in range(n)]
    for s, op in enumerate(per_trial):
        op.reset(_context(cls, 10 + s, device))
    obs = BatchObservation.zeros(n)
    form = human_batch_form(cls, obs)
    assert form is not None
    for s in range(n):
        form.reset(s, _context(cls, 10 + s, device))
    slots = np.arange(n, dtype=np.int64)
    out = obs.hand_2d.copy()
    seen = np.zeros((n, 2))
    hands = np.zeros((n, 2))
    rested_then_replanned = 0
    for k in range(int(4.0 / DT)):
        t = k * DT
        activated = k == 0  # target 1 stays active: the operator rests on it, then it drifts
        for s, op in enumerate(per_trial):
            resting = isinstance(op, MinJerk) and not op.moving and op.plan_at == np.inf and k > 0
            hand = op.step(Observation(t, seen[s].copy(), TARGETS[1], 1, activated, hands[s]))
            if resting and op.plan_at != np.inf:
                rested_then_replanned += 1
            hands[s] = hand
        obs.t_s[:] = t
        obs.seen_2d[:] = seen
        obs.target_2d[:] = TARGETS[1]
        obs.active[:] = 1
        obs.activated[:] = activated
        assert not form.step(slots, out)
        obs.hand_2d[:] = out
        assert out.tobytes() == hands.tobytes(), f"step {k}"
        for s in range(n):
            seen[s] = _display(hands[s], t, s, device)
    # Every slot came to rest and was drawn away, and its operator went after the target.
    for s in range(n):
        assert np.hypot(*(seen[s] - TARGETS[1])) < 0.03
    if cls is MinJerk:
        assert rested_then_replanned >= n  # the branch this test is for
