"""Real short trials on the simulated FR3."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fittsbench.config.scenario import parse_scenario
from fittsbench.runner.executor import expand_trials, preflight, trial_rng
from fittsbench.sim.trial import run_trial

from ..conftest import small_scenario_dict


@pytest.mark.parametrize("gamma", [0.0, 0.8])
def test_a_trial_reaches_all_nine_targets(gamma: float) -> None:
    sc = parse_scenario(small_scenario_dict(autonomy={"levels": [gamma]}))
    env = preflight(sc)
    spec = expand_trials(sc)[0]
    res = run_trial(env, spec, trial_rng(sc, spec))
    assert res.status == "ok", res.reason
    assert [r.movement for r in res.reaches] == list(range(1, 9))
    assert [r.target for r in res.reaches] == [5, 1, 6, 2, 7, 3, 8, 4]
    mts = np.array([r.mt_s for r in res.reaches])
    assert np.all(mts > 0.1) and np.all(mts < 10)
    assert [r.excluded for r in res.reaches] == [True] + [False] * 7
    # The command point was inside each target when it counted as reached.
    for r in res.reaches:
        assert np.hypot(r.endpoint_along_m, r.endpoint_across_m) < 0.01
    # The arm followed: the TCP stayed in the ring plane and close to the command.
    traj = res.trajectory
    assert np.abs(traj["tcp_x"] - 0.5059).max() < 2e-3
    lag = np.hypot(traj["tcp_y"] - traj["u_y"], traj["tcp_z"] - 0.4346 - traj["u_z"])
    assert lag.max() < 0.02
    assert res.max_ik_error_m < 1e-4


def test_gamma_one_follows_the_robot_alone() -> None:
    """With full autonomy the command is the robot's reference: the robot-alone entry time."""
    sc = parse_scenario(small_scenario_dict(autonomy={"levels": [1.0]}))
    env = preflight(sc)
    spec = expand_trials(sc)[0]
    res = run_trial(env, spec, trial_rng(sc, spec))
    assert res.status == "ok", res.reason
    # Cosine over A = 0.118 m in 0.8 s enters a 2 cm target when s = 1 - (W/2)/A.
    a, half_w, dur = 2 * 0.06 * math.sin(math.radians(80)), 0.01, 0.8
    expected = dur * math.acos(1 - 2 * (1 - half_w / a)) / math.pi
    mts = [r.mt_s for r in res.reaches]
    assert mts[0] == pytest.approx(expected, abs=0.0021)  # starts at the first target's centre
    # Later reaches start from the previous entry point, up to W/2 off the centre.
    assert mts[1:] == pytest.approx([expected] * 7, abs=0.02)


def test_timeout_is_recorded_not_raised() -> None:
    sc = parse_scenario(small_scenario_dict(task={"trial_timeout_s": 0.5}))
    env = preflight(sc)
    spec = expand_trials(sc)[0]
    res = run_trial(env, spec, trial_rng(sc, spec))
    assert res.status == "failed"
    assert res.reason.startswith("timeout")


@pytest.mark.parametrize(
    ("rule", "observes"),
    [("end_effector", None), ("end_effector", "command"), ("command", "end_effector")],
)
def test_reach_rule_and_view_on_the_tcp(rule: str, observes: str | None) -> None:
    """The TCP as the reached point and/or the operator's view: all targets still reached, and
    with the TCP rule each reach point lies inside the target."""
    sc = parse_scenario(
        small_scenario_dict(
            task={"reach_rule": rule},
            human={"participants": 1, "observes": observes},
            autonomy={"levels": [0.4]},
        )
    )
    env = preflight(sc)
    spec = expand_trials(sc)[0]
    res = run_trial(env, spec, trial_rng(sc, spec))
    assert res.status == "ok", res.reason
    assert [r.target for r in res.reaches] == [5, 1, 6, 2, 7, 3, 8, 4]
    for r in res.reaches:
        assert np.hypot(r.endpoint_along_m, r.endpoint_across_m) < 0.01
