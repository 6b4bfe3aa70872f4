"""Bad scenarios: one clear message naming the field, the value and what is valid."""

from __future__ import annotations

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fittsbench.config.scenario import load_scenario, parse_scenario, shipped_scenarios
from fittsbench.core.errors import ScenarioError
from fittsbench.runner.executor import preflight

from ..conftest import small_scenario_dict


@pytest.mark.parametrize("path", shipped_scenarios(), ids=lambda p: p.stem)
def test_every_shipped_scenario_loads(path) -> None:
    sc = load_scenario(path)
    assert sc.name and sc.task.rings


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (
            {"task": {"rings": [{"radius_m": -0.06, "width_m": 0.02}]}},
            ["task.rings[0].radius_m", "-0.06", "greater than or equal to 0.0001"],
        ),
        (
            {"task": {"rings": [{"radius_m": 0.06, "width_m": 0}]}},
            ["task.rings[0].width_m", "greater than or equal to 0.0001"],
        ),
        ({"autonomy": {"levels": [0.0, 1.4]}}, ["autonomy.levels", "1.4", "[0, 1]"]),
        (
            {"rates": {"control_hz": 500, "log_hz": 1000}},
            ["rates", "log_hz 1000", "log_hz <= control_hz"],
        ),
        (
            {"task": {"rings": [{"radius_m": 0.06, "width_m": 0.02}], "colour": "red"}},
            ["task.colour", "unknown key"],
        ),
        ({"seed": "abc"}, ["seed", "'abc'", "integer"]),
        (
            {"task": {"rings": [{"radius_m": 0.06, "width_m": 0.02}], "step": 3}},
            ["task", "not coprime"],
        ),
    ],
)
def test_bad_values_name_field_value_and_valid_range(change, expected) -> None:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(small_scenario_dict(**change))
    msg = str(info.value)
    for part in expected:
        assert part in msg, msg


def test_malformed_yaml_gives_line_and_column(write_scenario) -> None:
    path = write_scenario("name: x\ntask:\n  rings: [ {radius_m: 0.06\n")
    with pytest.raises(ScenarioError, match=r"malformed YAML at line \d+, column \d+"):
        load_scenario(path)


def test_missing_file_lists_shipped_scenarios(tmp_path) -> None:
    with pytest.raises(ScenarioError, match="pan2025"):
        load_scenario(tmp_path / "nope.yaml")


def test_the_documented_scenario_paths_find_the_shipped_ones_from_any_folder(
    tmp_path, monkeypatch
) -> None:
    """``fittsbench run scenarios/quick.yaml`` (as the docs write it) runs the shipped scenario
    from a folder without a scenarios/ of its own; a file of that name there comes first."""
    from fittsbench.config.scenario import SHIPPED_DIR

    monkeypatch.chdir(tmp_path)
    assert load_scenario("scenarios/quick.yaml").sha256() == (
        load_scenario(SHIPPED_DIR / "quick.yaml").sha256()
    )
    with pytest.raises(ScenarioError, match="scenarios/nope.yaml.*pan2025"):
        load_scenario("scenarios/nope.yaml")
    with pytest.raises(ScenarioError, match="other/quick.yaml"):
        load_scenario("other/quick.yaml")
    own = tmp_path / "scenarios"
    own.mkdir()
    text = (SHIPPED_DIR / "quick.yaml").read_text(encoding="utf-8")
    (own / "quick.yaml").write_text(text.replace("seed: 7", "seed: 8"), encoding="utf-8")
    assert load_scenario("scenarios/quick.yaml").seed == 8


@pytest.mark.parametrize(
    ("field", "spec", "expected"),
    [
        ("arbiters", [{"name": "linear_blnd"}], "Did you mean 'linear_blend'"),
        ("human", {"name": "min_jrk", "participants": 1}, "Did you mean 'min_jerk'"),
        ("arbiters", [{"name": "linear_blend", "params": {"gain": 2}}], "arbiters[0].params"),
        ("arbiters", [{"name": "no_such_module.sub:Thing"}], "cannot import module"),
    ],
)
def test_unknown_plugins_fail_before_any_trial(field, spec, expected) -> None:
    sc = parse_scenario(small_scenario_dict(**{field: spec}))
    with pytest.raises(ScenarioError) as info:
        preflight(sc)
    assert expected in str(info.value)


def test_unreachable_ring_is_caught_before_any_trial() -> None:
    sc = parse_scenario(small_scenario_dict(ring={"origin_m": [1.5, 0.0, 0.4]}))
    with pytest.raises(ScenarioError, match=r"task.rings\[0\].*out of the arm's reach"):
        preflight(sc)


_yaml_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-5, 5)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=5),
    lambda kids: (
        st.lists(kids, max_size=3) | st.dictionaries(st.text(max_size=6), kids, max_size=3)
    ),
    max_leaves=8,
)


@settings(
    max_examples=150, suppress_health_check=[HealthCheck.function_scoped_fixture], deadline=None
)
@given(
    key=st.sampled_from(
        ["seed", "task", "autonomy", "arbiters", "human", "rates", "ring", "robot", "ik", "extra"]
    ),
    value=_yaml_values,
)
def test_fuzzed_scenarios_either_load_or_raise_scenario_error(key, value) -> None:
    data = small_scenario_dict()
    data[key] = value
    try:
        parse_scenario(data)
    except ScenarioError as err:
        assert str(err).strip()


@settings(max_examples=100, deadline=None)
@given(text=st.text(max_size=60))
def test_fuzzed_yaml_text_either_loads_or_raises_scenario_error(tmp_path_factory, text) -> None:
    path = tmp_path_factory.mktemp("fuzz") / "s.yaml"
    path.write_text(text, encoding="utf-8")
    try:
        load_scenario(path)
    except ScenarioError as err:
        assert str(err).strip()


def test_yaml_roundtrip_of_shipped_scenario_is_stable() -> None:
    sc = load_scenario("pan2025")
    again = parse_scenario(yaml.safe_load(yaml.safe_dump(sc.canonical())))
    assert again.sha256() == sc.sha256()


def test_ring_beyond_the_sticks_workspace_is_caught() -> None:
    sc = parse_scenario(small_scenario_dict(task={"rings": [{"radius_m": 0.2, "width_m": 0.02}]}))
    with pytest.raises(ScenarioError, match=r"task.rings\[0\].*beyond the stick's reach of 0.15 m"):
        preflight(sc)


def test_unknown_population_names_the_shipped_ones() -> None:
    from fittsbench.runner.executor import expand_trials

    sc = parse_scenario(small_scenario_dict(human={"population": "min_jrk", "participants": 1}))
    with pytest.raises(ScenarioError, match=r"human.population: 'min_jrk'.*min_jerk"):
        expand_trials(sc)
