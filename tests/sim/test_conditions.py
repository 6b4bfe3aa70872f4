"""Conditions where arbiters can differ: goal knowledge, imperfect autonomy, delays, limits."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fittsbench.config.scenario import load_scenario, parse_scenario
from fittsbench.core.errors import ScenarioError
from fittsbench.plugin import HumanContext, HumanModel, Observation
from fittsbench.runner.executor import expand_trials, preflight, trial_rng
from fittsbench.sim.conditions import DelayLine, JointLimiter
from fittsbench.sim.trial import run_trial

from ..conftest import small_scenario_dict

REPO = Path(__file__).resolve().parents[2]

TWO_RINGS = [
    {"radius_m": 0.06, "width_m": 0.02, "reference_duration_s": 0.8},
    {"radius_m": 0.12, "width_m": 0.01, "reference_duration_s": 1.3},
]


def _mts(data: dict) -> dict[int, np.ndarray]:
    """Movement times per arbiter index, trial by trial in order."""
    sc = parse_scenario(data)
    env = preflight(sc)
    out: dict[int, list[float]] = {}
    for spec in expand_trials(sc):
        res = run_trial(env, spec, trial_rng(sc, spec))
        assert res.status.value == "ok", res.reason
        out.setdefault(spec.arbiter_index, []).extend(r.mt_s for r in res.reaches)
    return {k: np.array(v) for k, v in out.items()}


def _scenario(**changes) -> dict:
    return small_scenario_dict(task={"rings": TWO_RINGS}, **changes)


def test_defaults_keep_the_hash_and_the_canonical_form_of_earlier_scenarios() -> None:
    manifest = json.loads((REPO / "results" / "baseline-quick" / "manifest.json").read_text())
    quick = load_scenario(REPO / "scenarios" / "quick.yaml")
    assert quick.sha256() == manifest["scenario_sha256"]
    canonical = quick.canonical()
    assert "teleoperation" not in canonical and "limits" not in canonical
    assert "goal" not in canonical["autonomy"] and "errors" not in canonical["autonomy"]
    assert not quick.conditions_active
    changed = parse_scenario(
        _scenario(autonomy={"goal": "inferred"}, limits={"joint_speed_scale": 0.5})
    )
    assert changed.canonical()["autonomy"]["goal"] == "inferred"
    assert changed.canonical()["limits"]["joint_speed_scale"] == 0.5
    assert changed.conditions_active


@pytest.mark.parametrize(
    ("changes", "key"),
    [
        ({"autonomy": {"goal": "psychic"}}, "autonomy.goal"),
        ({"autonomy": {"errors": {"wrong_goal_probability": 1.5}}}, "wrong_goal_probability"),
        ({"teleoperation": {"view_delay_s": -0.1}}, "teleoperation.view_delay_s"),
        ({"limits": {"joint_speed_scale": 0.0}}, "limits.joint_speed_scale"),
        ({"limits": {"joint_margin": 0.1}}, "limits.joint_margin"),
    ],
)
def test_bad_condition_values_name_the_key(changes, key) -> None:
    with pytest.raises(ScenarioError, match=key.replace(".", r"\.")):
        parse_scenario(_scenario(**changes))


def test_inferred_goal_is_the_inference_of_policy_blend_for_every_arbiter() -> None:
    """linear_blend given the inferred goal's reference moves exactly as policy_blend at a
    constant weight, which runs the same inference itself."""
    mts = _mts(
        _scenario(
            autonomy={"levels": [0.8], "goal": "inferred"},
            arbiters=[
                {"name": "linear_blend"},
                {"name": "policy_blend", "params": {"weight": "constant"}},
            ],
        )
    )
    assert np.array_equal(mts[0], mts[1])
    oracle = _mts(_scenario(autonomy={"levels": [0.8]}))
    assert not np.array_equal(oracle[0], mts[0])  # the robot no longer knows the goal


def test_autonomy_errors_are_the_same_for_every_arbiter_and_slow_the_blend() -> None:
    errors = {"wrong_goal_probability": 0.5, "wrong_goal_duration_s": 0.4}
    arbiters = [{"name": "linear_blend"}, {"name": "linear_blend", "label": "again"}]
    mts = _mts(_scenario(autonomy={"levels": [0.8], "errors": errors}, arbiters=arbiters))
    assert np.array_equal(mts[0], mts[1])  # common random numbers: the same wrong goals
    clean = _mts(_scenario(autonomy={"levels": [0.8]}))
    assert mts[0][1:].mean() > clean[0][1:].mean()
    noisy = _mts(
        _scenario(autonomy={"levels": [0.8], "errors": {"noise_m": 0.01, "bias_m": [0.005, 0.0]}})
    )
    assert not np.array_equal(noisy[0], clean[0])


class _Recorder(HumanModel):
    """Holds the stick still and records what it sees every step."""

    def reset(self, ctx: HumanContext) -> None:
        super().reset(ctx)
        self.seen: list[float] = []
        self.hand = np.array(ctx.hand_start_2d, dtype=float)
        self.i = 0

    def step(self, obs: Observation) -> np.ndarray:
        self.seen.append(float(obs.seen_2d[0]))
        self.hand[0] = self.ctx.hand_start_2d[0] + 1e-4 * self.i  # a ramp on the stick
        self.i += 1
        return self.hand


def _seen_and_sent(view: int, command: int) -> tuple[np.ndarray, np.ndarray]:
    """What the operator saw every step, and the blended command the arm was sent (logged), of
    a 0.1 s trial at gamma 0 whose operator ramps the stick whatever it sees, under a view and
    a command delay of ``view`` and ``command`` control steps."""
    sc = parse_scenario(
        small_scenario_dict(
            task={"trial_timeout_s": 0.1},
            autonomy={"levels": [0.0]},
            rates={"control_hz": 500, "log_hz": 500},
            teleoperation={"view_delay_s": view * 0.002, "command_delay_s": command * 0.002},
        )
    )
    env = preflight(sc)
    (spec,) = expand_trials(sc)
    human = _Recorder()
    result = run_trial(env, spec, trial_rng(sc, spec), human=human)
    assert result.reason.startswith("timeout")  # the ramp reaches no target
    return np.array(human.seen), result.trajectory["u_y"]


@pytest.mark.parametrize(("view", "command"), [(5, 0), (0, 3), (4, 7)])
def test_delays_replay_the_display_and_the_command_whole_steps_late(view, command) -> None:
    """The trial loop's delay lines: with a view delay the operator sees, at step i, what it
    would have seen at step i - view without one (the start before); with a command delay
    the arm is sent, at step i, the command of step i - command (the stick's start before)."""
    seen0, sent0 = _seen_and_sent(0, 0)
    seen, sent = _seen_and_sent(view, command)
    n = len(seen0)
    assert len(seen) == n and len(sent0) == len(sent) > 40
    start = seen0[0]
    if command == 0:
        assert np.array_equal(seen[view:], seen0[: n - view])
        assert np.all(seen[:view] == start)
    assert np.array_equal(sent[command:], sent0[: len(sent) - command])
    assert np.all(sent[:command] == sent0[0])
    if view and command:  # the operator sees the delayed command's display, view steps late
        assert np.array_equal(seen[view + command :], seen0[: n - view - command])


def test_delay_line_and_joint_limiter() -> None:
    line = DelayLine(2, np.zeros(2))
    out = np.zeros(2)
    got = [float(line.push(np.array([v, 0.0]), out)[0]) for v in (1.0, 2.0, 3.0, 4.0)]
    assert got == [0.0, 0.0, 1.0, 2.0]
    limiter = JointLimiter(np.full(2, -1.0), np.full(2, 1.0), np.full(2, 2.0), 0.5, 0.2, 0.01)
    assert np.allclose(limiter.v_max, 1.0) and np.allclose(limiter.upper, 0.8)
    assert limiter.clip(np.array([0.005, 0.0]), np.zeros(2)) is None
    assert np.allclose(limiter.clip(np.array([0.5, -0.5]), np.zeros(2)), [0.01, -0.01])
    assert np.allclose(limiter.clip(np.array([0.85, 0.0]), np.array([0.795, 0.0])), [0.8, 0.0])
    # a joint already outside the shrunk range is held, not pulled in at once
    assert np.allclose(limiter.clip(np.array([0.95, 0.0]), np.array([0.9, 0.0])), [0.9, 0.0])
    with pytest.raises(ValueError, match="joint_margin_rad"):
        JointLimiter(np.zeros(1), np.ones(1), np.ones(1), 1.0, 0.6, 0.01)


def test_binding_limits_make_the_qp_arbiter_differ_from_the_blend() -> None:
    arbiters = [{"name": "linear_blend"}, {"name": "qp_arbitration", "params": {"shortcut": True}}]
    free = _mts(_scenario(autonomy={"levels": [0.8]}, arbiters=arbiters))
    assert np.allclose(free[0], free[1], atol=0.0021)  # no limit binds: the QP is the blend
    bound = _mts(
        _scenario(autonomy={"levels": [0.8]}, arbiters=arbiters, limits={"joint_speed_scale": 0.1})
    )
    assert not np.allclose(bound[0], bound[1], atol=0.0021)
