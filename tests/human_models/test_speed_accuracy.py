"""The speed-accuracy operator: its mechanism on a pure-gain display, stroke cancellation, and
its response to assistance in the arm-free replay."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from fittsbench.analysis.kinematics import movement_kinematics
from fittsbench.config.scenario import SHIPPED_DIR, load_scenario
from fittsbench.plugin import HumanContext, InputDevice, Observation
from fittsbench.sim.replay import KinematicSetup, ReplayTrial, replay_many
from fittsbench.sim.task import build_rings
from fittsbench_human_models import HUMAN_MODELS
from fittsbench_human_models.intermittent import Intermittent
from fittsbench_human_models.speed_accuracy import SpeedAccuracy, _cancel, _min_jerk

DT = 0.002


def _params(**over: float) -> dict[str, float]:
    p = {k: v[0] for k, v in SpeedAccuracy.population_defaults.items()}
    p.update(over)
    return p


def _pure_gain_trial(gain: float, params: dict[str, float], seed: int = 0) -> dict[str, float]:
    """The operator homes in on targets through a display that moves ``gain`` times the hand
    (no robot): returns its learnt gain and the duration of its strokes."""
    device = InputDevice()
    targets = np.array([[0.04 * (k % 2), 0.0] for k in range(9)])
    op = SpeedAccuracy()
    op.reset(
        HumanContext(
            params,
            targets,
            tuple(range(9)),
            0.01,
            device,
            DT,
            np.random.default_rng(seed),
            np.zeros(2),
        )
    )
    obs = Observation(seen_2d=np.zeros(2), target_2d=targets[1], active=1, activated=True)
    k, primaries = 1, []
    for i in range(int(30.0 / DT)):
        obs.t_s = i * DT
        n = len(op.strokes)
        hand = op.step(obs)
        obs.hand_2d = hand
        if len(op.strokes) > n and op.strokes[-1][8] == 1.0:
            primaries.append(op.strokes[-1][1])
        obs.activated = False
        obs.seen_2d = gain * device.command(hand, np.zeros(2))
        if np.hypot(*(obs.seen_2d - obs.target_2d)) < 0.005:
            if k == 8:
                break
            k += 1
            obs.target_2d = targets[k]
            obs.active, obs.activated = k, True
    return {"gain": op.gain, "primaries": len(primaries)}


def test_the_operator_learns_the_display_gain() -> None:
    p = _params(precision_exponent=0.5, gain_prior_sd=1.0, drift_horizon_s=0.0)
    for seed in range(3):
        assert _pure_gain_trial(1.0, p, seed)["gain"] == pytest.approx(1.0, abs=0.1)
        assert _pure_gain_trial(0.4, p, seed)["gain"] == pytest.approx(0.4, abs=0.06)


def test_a_stroke_is_faster_and_noisier_by_the_learnt_gain_to_the_precision_exponent() -> None:
    from fittsbench_human_models.intermittent import _StrokeConstants
    from fittsbench_human_models.speed_accuracy import _stroke

    c = _StrokeConstants.of(_params(), 3.0)

    def stroke(gain: float, n: int = 200) -> tuple[float, float]:
        rng = np.random.default_rng(1)
        s = [_stroke(0.0, 1.0, 0.0, 0.09, True, gain, c, 0.5, rng) for _ in range(n)]
        return s[0][1], float(np.std([x[4] for x in s]))

    t1, sd1 = stroke(1.0)
    t4, sd4 = stroke(0.4)
    assert t4 / t1 == pytest.approx(0.4**0.5, rel=1e-9)
    assert sd4 / sd1 == pytest.approx(0.4**-0.5, rel=1e-6)  # same draws, scaled


def test_without_the_trade_the_operator_is_the_intermittent_one() -> None:
    """At exponents and drift 0 it makes the intermittent operator's strokes (the primary aimed
    from the hand instead of the display differs only by rounding at gamma = 0)."""
    sc = load_scenario(SHIPPED_DIR / "pan2025.yaml")
    rings = build_rings(sc.task, sc.ring, sc.autonomy.duration_s)
    setup = KinematicSetup.from_scenario(sc)
    base = {k: v[0] for k, v in Intermittent.population_defaults.items()}
    p = {**base, "precision_exponent": 0.0, "undershoot_exponent": 0.0, "drift_horizon_s": 0.0}
    trials = [ReplayTrial(p, r, 0.0, np.random.default_rng([3, j])) for j, r in enumerate(rings)]
    a = replay_many(Intermittent, trials, setup)
    trials = [ReplayTrial(p, r, 0.0, np.random.default_rng([3, j])) for j, r in enumerate(rings)]
    b = replay_many(SpeedAccuracy, trials, setup)
    for (ra, _), (rb, _) in zip(a, b, strict=True):
        assert np.allclose(ra.times_s, rb.times_s, atol=0.02)


def test_a_cancelled_correction_keeps_its_position_and_stops_within_cancel_s() -> None:
    stroke = [1.0, 0.6, 0.03, -0.01, 0.031, -0.012, 0.0, 0.0, 0.0]
    t, cancel = 1.25, 0.1
    before = _min_jerk((t - 1.0) / 0.6) * np.array(stroke[4:6])
    _cancel(stroke, t, cancel)
    after = _min_jerk((t - 1.0) / stroke[1]) * np.array(stroke[4:6])
    assert np.allclose(before, after, rtol=1e-12)
    assert stroke[0] + stroke[1] == pytest.approx(t + cancel)
    # Not started yet: emptied. Nearly done: left alone.
    late = [2.0, 0.5, 0.02, 0.0, 0.02, 0.0, 0.0, 0.0, 0.0]
    _cancel(late, 1.9, cancel)
    assert late[2:8] == [0.0] * 6
    ending = [1.0, 0.3, 0.02, 0.0, 0.02, 0.0, 0.0, 0.0, 0.0]
    _cancel(ending, 1.25, cancel)
    assert ending[1] == 0.3 and ending[2] == 0.02


def _peak_speed(name: str, gamma: float, over: dict[str, float]) -> tuple[float, float]:
    sc = load_scenario(SHIPPED_DIR / "pan2025.yaml")
    rings = build_rings(sc.task, sc.ring, sc.autonomy.duration_s)
    setup = KinematicSetup.from_scenario(sc)
    cls = HUMAN_MODELS.get(name)
    p = {**{k: v[0] for k, v in cls.population_defaults.items()}, **over}
    trials = [
        ReplayTrial(p, r, gamma, np.random.default_rng([i, j]))
        for i in range(3)
        for j, r in enumerate(rings)
    ]
    res = replay_many(cls, trials, setup, log_hz=40.0)
    kin = pd.concat([movement_kinematics(lg[:, 0], lg[:, 1], lg[:, 2], lg[:, 3]) for _, lg in res])
    mt = np.mean([np.mean(r.times_s[1:]) for r, _ in res])
    return float(kin[kin["movement"] > 1]["peak_speed_mps"].mean()), float(mt)


def test_under_assistance_the_hand_moves_faster_only_through_the_trade() -> None:
    """The issue's mechanism, at the model's defaults: with the trade the hand's peak speed rises
    at gamma 0.8 (people's rises 34-94 %); without it (exponents 0) it does not."""
    on = {"precision_exponent": 0.6, "gain_prior_sd": 1.0}
    off = {"precision_exponent": 0.0, "gain_prior_sd": 1.0}
    v0, _ = _peak_speed("speed_accuracy", 0.0, on)
    v8, _ = _peak_speed("speed_accuracy", 0.8, on)
    w0, _ = _peak_speed("speed_accuracy", 0.0, off)
    w8, _ = _peak_speed("speed_accuracy", 0.8, off)
    assert v8 / v0 > 1.15
    assert w8 / w0 < v8 / v0 - 0.1
    assert math.isfinite(w8 / w0)
