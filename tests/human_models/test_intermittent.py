"""The intermittent operator moves like the study's people at gamma = 0, and the kinematics
procedure measures simulated and real logs the same way."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from fittsbench.analysis.calibration import calibration_scenario
from fittsbench.analysis.kinematics import (
    KinematicsOptions,
    movement_kinematics,
    study_raw_kinematics,
    summarize,
)
from fittsbench.sim.replay import kinematic_log
from fittsbench.sim.task import build_rings
from fittsbench_human_models.intermittent import Intermittent


def _min_jerk(t: np.ndarray, t0: float, duration: float) -> np.ndarray:
    tau = np.clip((t - t0) / duration, 0.0, 1.0)
    return tau**3 * (10 - 15 * tau + 6 * tau**2)


def test_kinematics_counts_separate_submovements_and_measures_a_straight_path() -> None:
    t = np.arange(0.0, 2.0, 0.025)
    one = 0.1 * _min_jerk(t, 0.2, 0.8)
    kin = movement_kinematics(t, np.zeros_like(t), one, np.zeros_like(t))
    assert len(kin) == 1
    row = kin.iloc[0]
    assert row["n_peaks"] == 1
    assert row["path_ratio"] == pytest.approx(1.0, abs=0.005)  # filter edge ripple
    assert row["time_to_peak_frac"] == pytest.approx(0.6 / 2.0, abs=0.03)
    assert row["peak_speed_mps"] == pytest.approx(1.875 * 0.1 / 0.8, rel=0.05)
    two = 0.1 * _min_jerk(t, 0.1, 0.5) + 0.03 * _min_jerk(t, 1.0, 0.4)  # a primary and a correction
    assert movement_kinematics(t, np.zeros_like(t), two, np.zeros_like(t)).iloc[0]["n_peaks"] == 2
    # A dip of less than the peak fraction between two maxima is one peak.
    merged = 0.1 * _min_jerk(t, 0.1, 0.6) + 0.1 * _min_jerk(t, 0.4, 0.6)
    assert (
        movement_kinematics(t, np.zeros_like(t), merged, np.zeros_like(t)).iloc[0]["n_peaks"] == 1
    )
    # Movements are split at target changes; a detour lengthens the path.
    target = (t > 1.0).astype(int)
    y = 0.02 * np.sin(np.pi * np.clip(t / 1.0, 0, 1))
    kin2 = movement_kinematics(t, target, one, y)
    assert list(kin2["movement"]) == [1, 2] and kin2.iloc[0]["path_ratio"] > 1.02


def test_kinematics_options_are_checked() -> None:
    with pytest.raises(ValueError, match="cutoff_hz"):
        KinematicsOptions(rate_hz=40.0, cutoff_hz=25.0)
    with pytest.raises(ValueError, match="peak_fraction"):
        KinematicsOptions(peak_fraction=1.5)


def test_the_study_raw_logs_give_the_published_kinematics(study_data: Path) -> None:
    kin = study_raw_kinematics(study_data / "raw_logs")
    g0 = kin[(kin["gamma"] == 0.0) & (kin["movement"] > 1)]
    assert len(g0) == 4 * 4 * 7  # participants 1-4, four rings, seven scored movements
    s = summarize(g0, []).iloc[0]
    assert s["n_peaks"] == pytest.approx(2.70, abs=0.05)
    assert s["single_peak"] == pytest.approx(0.18, abs=0.015)
    assert s["peak_speed_mps"] == pytest.approx(0.305, abs=0.006)
    assert s["time_to_peak_frac"] == pytest.approx(0.40, abs=0.04)
    assert s["path_ratio"] == pytest.approx(1.19, abs=0.02)


def _gamma0_kinematics(n: int) -> tuple[pd.DataFrame, pd.DataFrame]:
    sc = calibration_scenario()
    rings = build_rings(sc.task, sc.ring, sc.autonomy.duration_s)
    params = {k: v[0] for k, v in Intermittent.population_defaults.items()}
    kins, times = [], []
    for p in range(n):
        for j, ring in enumerate(rings):
            res, log = kinematic_log(
                Intermittent, params, ring, 0.0, np.random.default_rng([9, p, j])
            )
            assert res.completed
            kin = movement_kinematics(log[:, 0], log[:, 1], log[:, 2], log[:, 3])
            kins.append(kin[kin["movement"] > 1].assign(ring=ring.label))
            times += [{"participant": p, "ring": ring.label, "mt_s": t} for t in res.times_s[1:]]
    return pd.concat(kins), pd.DataFrame(times)


def test_intermittent_operator_corrects_like_people_at_gamma0() -> None:
    kin, times = _gamma0_kinematics(6)
    s = summarize(kin, []).iloc[0]
    # The study's figures (participants 1-4, gamma = 0): 2.70 peaks, 18 % single-peak
    # movements, 0.305 m/s. A model without corrective submovements gives about 1 and 85 %.
    assert s["n_peaks"] > 2.0
    assert s["single_peak"] < 0.35
    assert 0.2 < s["peak_speed_mps"] < 0.4
    # A right-skewed movement-time distribution (people: skewness 1.7 in three rings).
    from scipy.stats import skew

    assert skew(times["mt_s"]) > 0.5


def test_intermittent_operator_is_never_told_gamma() -> None:
    import ast
    import inspect

    from fittsbench_human_models import intermittent

    tree = ast.parse(inspect.getsource(intermittent))
    names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    names |= {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)}
    names |= {n.arg for n in ast.walk(tree) if isinstance(n, ast.arg)}
    assert not {n for n in names if "gamma" in n or n in ("u_r", "active", "alpha")}


def _home_through_gain(display_gain: float, params: dict[str, float], seed: int) -> tuple:
    """Drive the operator through a display that moves ``display_gain`` times its command (no
    robot, no blend: a pure gain change), between targets 0.06 m apart; returns the
    movement times and the gain the operator has learnt at the end."""
    from fittsbench.plugin import HumanContext, InputDevice, Observation

    dt, width = 0.002, 0.01
    angles = np.arange(6) * np.pi
    targets = np.c_[0.03 * np.sin(angles), 0.03 * np.cos(angles)]
    device = InputDevice()
    op = Intermittent()
    op.reset(
        HumanContext(
            params,
            targets,
            tuple(range(6)),
            width,
            device,
            dt,
            np.random.default_rng(seed),
            np.zeros(2),
        )
    )
    seen, cmd = np.zeros(2), np.zeros(2)
    times, k, t_start, t = [], 0, 0.0, 0.0
    activated = True
    while k < len(targets) and t < 60.0:
        hand = op.step(Observation(t, seen.copy(), targets[k], k, activated, np.zeros(2)))
        activated = False
        seen = display_gain * device.command(hand, cmd)
        if np.hypot(*(seen - targets[k])) < width / 2:
            times.append(t - t_start)
            k, t_start, activated = k + 1, t, True
        t += dt
    return times, op.gain


def test_intermittent_operator_learns_a_sluggish_display_and_keeps_the_unit_gain() -> None:
    params = {k: v[0] for k, v in Intermittent.population_defaults.items()}
    fixed = {**params, "gain_prior_sd": 0.0}
    learnt, fixed_times = [], []
    gains_at_one = []
    for seed in range(8):
        times, gain = _home_through_gain(0.5, params, seed)
        learnt.append(np.mean(times[1:]))
        # The learnt gain approaches the display's (it starts at 1).
        assert gain < 0.75
        slow, gain_fixed = _home_through_gain(0.5, fixed, seed)
        assert gain_fixed == 1.0
        fixed_times.append(np.mean(slow[1:]))
        gains_at_one.append(_home_through_gain(1.0, params, seed)[1])
    # Homing through a sluggish display is faster once the gain is learnt ...
    assert np.median(learnt) < 0.8 * np.median(fixed_times)
    # ... and with the unassisted display the estimate stays near 1: motor noise, and a slight
    # low bias (a correction that falls short is followed by another, measured again; one
    # that lands ends the movement), about 0.91 here and 0.98 in the study's rings.
    assert 0.85 < np.mean(gains_at_one) < 1.05
