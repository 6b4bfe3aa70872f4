"""The shipped operators' batched forms against their per-trial forms, on a display the closed
loop seldom makes: one that drifts away after the operator has come to rest on the target.

The lock-step tests (``tests/sim/test_batch.py``) compare whole trials, where the display follows
the arm; a branch that only a drifting display reaches (``min_jerk`` correcting again after
resting outside the target) is driven here directly, slot by slot, bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest

from fittsbench.plugin import (
    BatchObservation,
    HumanContext,
    HumanModel,
    InputDevice,
    Observation,
    human_batch_form,
)
from fittsbench_human_models.intermittent import Intermittent, fold
from fittsbench_human_models.min_jerk import MinJerk
from fittsbench_human_models.speed_accuracy import SpeedAccuracy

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


@pytest.mark.parametrize(
    "cls", [Intermittent, SpeedAccuracy], ids=["intermittent", "speed_accuracy"]
)
def test_the_hand_is_held_at_the_sticks_stop_and_feels_it_in_both_forms(
    cls: type[HumanModel],
) -> None:
    """A display that moves a quarter as far as the hand, toward a target that needs the hand
    near the stick's edge, drives the operator's corrections past the stop: its hand stays
    inside the workspace (both forms, bit for bit), and its efference copy counts only the
    motion that happened, so its learnt gain is the display's and not the stop's."""
    device = InputDevice(scale=3.0, workspace_m=0.05)
    targets = np.array([[0.0, 0.0], [0.035, 0.0]])
    gain = 0.25
    n = 2
    params = {k: v[0] for k, v in cls.population_defaults.items()} | {"gain_prior_sd": 1.0}

    def ctx(s: int) -> HumanContext:
        rng = np.random.default_rng(30 + s)
        return HumanContext(params, targets, (0, 1), WIDTH, device, DT, rng, np.zeros(2))

    per_trial = [cls() for _ in range(n)]
    for s, op in enumerate(per_trial):
        op.reset(ctx(s))
    obs = BatchObservation.zeros(n)
    form = human_batch_form(cls, obs)
    assert form is not None
    for s in range(n):
        form.reset(s, ctx(s))
    slots = np.arange(n, dtype=np.int64)
    out = obs.hand_2d.copy()
    seen, hands = np.zeros((n, 2)), np.zeros((n, 2))
    at_stop = 0
    for k in range(int(6.0 / DT)):
        t = k * DT
        for s, op in enumerate(per_trial):
            hands[s] = op.step(Observation(t, seen[s].copy(), targets[1], 1, k == 0, hands[s]))
        obs.t_s[:] = t
        obs.seen_2d[:] = seen
        obs.target_2d[:] = targets[1]
        obs.active[:] = 1
        obs.activated[:] = k == 0
        assert not form.step(slots, out)
        obs.hand_2d[:] = out
        assert out.tobytes() == hands.tobytes(), f"step {k}"
        assert np.abs(hands).max() <= device.workspace_m
        at_stop += int(np.abs(hands[:, 0]).max() == device.workspace_m)
        for s in range(n):
            seen[s] = gain * device.command(hands[s], np.zeros(2))
    assert at_stop > 100  # the stop was met, and held
    for op in per_trial:
        # The gain learnt is the display's.
        assert op.gain == pytest.approx(gain, rel=0.3)


def test_a_stroke_folded_past_the_stop_leaves_the_hand_at_it_and_the_copy_short_by_as_much() -> (
    None
):
    # Inside: the displacements are the stroke's own, bit for bit.
    assert fold(0.01, 0.012, 0.02, 0.021, 0.05) == (0.01 + 0.02, 0.012 + 0.021, 0.02, 0.021)
    # Past the stop by 0.01: the hand ends at it, the intended hand 0.01 short of its stroke.
    base, ibase, d, di = fold(0.04, 0.041, 0.02, 0.021, 0.05)
    assert (base, d) == (0.05, pytest.approx(0.01))
    assert (ibase, di) == (pytest.approx(0.052), pytest.approx(0.011))
    base, _, d, di = fold(-0.045, -0.045, -0.02, -0.02, 0.05)
    assert (base, d, di) == (-0.05, pytest.approx(-0.005), pytest.approx(-0.005))
