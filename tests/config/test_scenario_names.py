"""Scenario values that would run but be silently wrong: gamma levels one cell apart, a control
rate the physics step cannot serve, names that are paths, labels a CSV file would change."""

from __future__ import annotations

import pytest

from fittsbench.config.scenario import parse_scenario
from fittsbench.core.errors import ScenarioError

from ..conftest import small_scenario_dict


def _refused(**change) -> str:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(small_scenario_dict(**change))
    return str(info.value)


def test_gamma_levels_that_score_as_one_cell_are_refused() -> None:
    msg = _refused(autonomy={"levels": [0.0, 0.4, 0.40000000001]})
    assert "autonomy.levels" in msg and "0.40000000001" in msg and "one cell" in msg
    assert "6th decimal" in msg
    # one step of the resolution apart: two cells, accepted
    sc = parse_scenario(small_scenario_dict(autonomy={"levels": [0.0, 0.4, 0.400001]}))
    assert len(sc.autonomy.levels) == 3


@pytest.mark.parametrize(("control_hz", "timestep_s"), [(1000, 0.002), (300, 0.002), (600, 0.001)])
def test_a_control_rate_the_physics_step_cannot_serve_is_refused(control_hz, timestep_s) -> None:
    msg = _refused(rates={"control_hz": control_hz}, robot={"timestep_s": timestep_s})
    assert f"rates.control_hz {control_hz}" in msg and f"robot.timestep_s {timestep_s:g}" in msg
    assert "control_hz = 1 / (n x timestep_s)" in msg


@pytest.mark.parametrize(("control_hz", "timestep_s"), [(500, 0.002), (250, 0.002), (1000, 0.001)])
def test_control_rates_of_whole_physics_steps_are_accepted(control_hz, timestep_s) -> None:
    sc = parse_scenario(
        small_scenario_dict(rates={"control_hz": control_hz}, robot={"timestep_s": timestep_s})
    )
    assert sc.rates.control_hz == control_hz


@pytest.mark.parametrize(
    ("name", "words"),
    [
        ("../../../escape", "is a path"),
        ("/abs", "is a path"),
        ("a/b", "is a path"),
        ("a\\b", "is a path"),
        ("..", "is a path"),
        ("a\x00b", "null byte"),
        ("a\nb", "control character"),
        ("x" * 500, "500 characters"),
        ("NA", "empty cell"),
    ],
    ids=["dotdot", "absolute", "nested", "backslash", "parent", "nul", "newline", "long", "na"],
)
def test_scenario_names_that_are_paths_or_unstorable_are_refused(name, words) -> None:
    msg = _refused(name=name)
    assert "name:" in msg and words in msg and "valid:" in msg


@pytest.mark.parametrize("label", ["NA", "None", "null", "nan", "NaN", "", "N/A", " x", "a\tb"])
def test_labels_a_csv_round_trip_would_change_are_refused(label) -> None:
    msg = _refused(arbiters=[{"name": "linear_blend", "label": label}])
    assert "arbiters[0].label" in msg and repr(label) in msg and "valid:" in msg


def test_human_model_names_are_checked_too() -> None:
    msg = _refused(human={"name": "min_jerk", "label": "null", "participants": 2})
    assert "human.label" in msg and "empty cell" in msg


def test_labels_that_map_to_one_file_name_are_refused() -> None:
    arbiters = [{"name": "linear_blend", "label": "a b"}, {"name": "linear_blend", "label": "a_b"}]
    msg = _refused(arbiters=arbiters)
    assert "'a b' and 'a_b'" in msg and "one file name" in msg
