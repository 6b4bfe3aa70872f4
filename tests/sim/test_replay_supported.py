"""The arm-free replay refuses what it does not model: delays, an inferred or erring goal and
condition plug-ins change a movement time, so replaying without them would be silently wrong."""

from __future__ import annotations

import pytest

from fittsbench.analysis.validation import simulate
from fittsbench.config.scenario import load_scenario
from fittsbench.core.errors import ScenarioError
from fittsbench.sim.replay import kinematic_supported

from ..conftest import small_scenario_dict


@pytest.mark.parametrize(
    "overrides, reason",
    [
        ({}, ""),
        ({"limits": {"joint_speed_scale": 0.5}}, ""),  # the arm's limits: not the commands'
        ({"teleoperation": {"view_delay_s": 0.1}}, "teleoperation.view_delay_s must be 0"),
        ({"teleoperation": {"command_delay_s": 0.05}}, "teleoperation.command_delay_s must be 0"),
        ({"autonomy": {"goal": "inferred"}}, "autonomy.goal must be 'oracle' (got 'inferred')"),
        (
            {"autonomy": {"errors": {"noise_m": 0.01}}},
            "autonomy.errors must be off",
        ),
        (
            {"conditions": {"frame_drops": {"probability": 0.2}}},
            "conditions must be empty (got frame_drops)",
        ),
    ],
)
def test_what_the_replay_does_not_model_is_refused(
    write_scenario, overrides: dict, reason: str
) -> None:
    scenario = load_scenario(write_scenario(small_scenario_dict(**overrides)))
    got = kinematic_supported(scenario)
    assert got.startswith(reason) if reason else got == "", got
    if reason:
        with pytest.raises(ScenarioError, match="--engine kinematic: .*use --engine mujoco"):
            simulate(scenario, engine="kinematic")
