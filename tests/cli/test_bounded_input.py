"""Bounded input and a schema without gaps: YAML bombs and deep nesting refused while parsing,
messages that quote a few hundred characters at most, cost limits checked before allocating,
finite values, ranges that keep a trial finite, valid target indices, distinct rings."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from fittsbench.cli import app
from fittsbench.config.scenario import load_scenario, shipped_scenarios
from fittsbench.core.yamlsafe import MAX_DEPTH, load_yaml
from fittsbench.runner.limits import MAX_CONDITIONS, check_costs

from ..conftest import small_scenario_dict

runner = CliRunner()

BOMB = (
    'a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n'
    "b: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a]\n"
    "c: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b]\n"
    "d: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c]\n"
    "e: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d]\n"
    "f: &f [*e,*e,*e,*e,*e,*e,*e,*e,*e]\n"
    "g: &g [*f,*f,*f,*f,*f,*f,*f,*f,*f]\n"
    "h: &h [*g,*g,*g,*g,*g,*g,*g,*g,*g]\n"
    "i: &i [*h,*h,*h,*h,*h,*h,*h,*h,*h]\n"
    "name: *i\n"
)


def _run(path: Path, out: Path):
    t0 = time.perf_counter()
    result = runner.invoke(app, ["run", str(path), "--out", str(out), "-q", "-j", "1"])
    return result, time.perf_counter() - t0


@pytest.mark.parametrize(
    ("text", "words"),
    [
        (BOMB, "expands to more than"),
        ("name: " + "[" * 5000 + "]" * 5000 + "\n", f"nested more than {MAX_DEPTH}"),
        ("name: &x [1, *x]\n", "refers to the node that contains it"),
        ("name: " + ",".join(["*a"] * 300) + "\n", "alias"),
    ],
    ids=["alias-bomb", "deep-nesting", "recursive-alias", "many-aliases"],
)
def test_hostile_yaml_is_refused_quickly(write_scenario, tmp_path, text, words) -> None:
    result, wall = _run(write_scenario(text), tmp_path / "never")
    assert result.exit_code == 2, result.output
    assert words in result.output and "Traceback" not in result.output
    assert len(result.output) < 3000
    assert wall < 60
    assert not (tmp_path / "never").exists()


def test_a_huge_value_is_quoted_in_part(write_scenario, tmp_path) -> None:
    data = small_scenario_dict(name=["x" * 50] * 20_000)
    result, _ = _run(write_scenario(data), tmp_path / "never")
    assert result.exit_code == 2
    assert "name" in result.output and len(result.output) < 3000


def test_the_loader_still_reads_anchors_within_limits() -> None:
    assert load_yaml("a: &x {r: 1}\nb: *x\n") == {"a": {"r": 1}, "b": {"r": 1}}


_RING = {"radius_m": 0.06, "width_m": 0.02, "reference_duration_s": 0.8}


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"task": {"trial_timeout_s": float("inf")}}, "task.trial_timeout_s"),
        ({"task": {"trial_timeout_s": 1e12}}, "task.trial_timeout_s"),
        ({"task": {"rings": [{"width_m": 0.01, "id_bits": 2000}]}}, "id_bits"),
        ({"task": {"rings": [{"radius_m": 1e-300, "width_m": 0.02}]}}, "radius_m"),
        ({"robot": {"timestep_s": 1e-300}}, "robot.timestep_s"),
        ({"robot": {"timestep_s": 1e-9}}, "robot.timestep_s"),
        ({"rates": {"control_hz": 1e-6, "log_hz": 1e-7}}, "rates.control_hz"),
        ({"human": {"workspace_m": float("inf")}}, "human.workspace_m"),
        ({"autonomy": {"duration_s": float("nan"), "levels": [0.0]}}, "autonomy.duration_s"),
        ({"task": {"order": [0, -1, 2]}}, "negative index"),
        ({"ring": {"origin_m": [0.5, float("inf"), 0.4]}}, "ring.origin_m"),
    ],
    ids=[
        "timeout-inf",
        "timeout-1e12",
        "id-2000",
        "radius-1e-300",
        "timestep-1e-300",
        "timestep-1e-9",
        "control-1e-6",
        "workspace-inf",
        "duration-nan",
        "negative-order",
        "origin-inf",
    ],
)
def test_values_that_would_crash_or_hang_are_refused(write_scenario, tmp_path, change, words):
    data = small_scenario_dict(**change)
    result, wall = _run(write_scenario(data), tmp_path / "never")
    assert result.exit_code == 2, result.output
    assert words in result.output and "Traceback" not in result.output
    assert wall < 60
    assert not (tmp_path / "never").exists()


@pytest.mark.parametrize(
    ("change", "words"),
    [
        (
            {
                "task": {"rings": [_RING, {**_RING, "reference_duration_s": 1.3}]},
            },
            "are the same condition R0.06-W0.02",
        ),
        (
            {"task": {"rings": [_RING, {**_RING, "radius_m": 0.060004}]}},
            "are the same condition",
        ),
        ({"task": {"rings": [{"radius_m": 0.006, "width_m": 0.02}]}}, "inside its target"),
        (
            {
                "task": {
                    "rings": [{"radius_m": 0.03 + 0.0005 * k, "width_m": 0.005} for k in range(100)]
                },
                "autonomy": {"levels": [k / 99 for k in range(100)]},
            },
            f"10,000 conditions (100 rings x 100 levels); the limit is {MAX_CONDITIONS:,}",
        ),
        (
            {
                "human": {"participants": 100_000},
                "autonomy": {"levels": [0.0, 0.1, 0.2, 0.3, 0.4, 0.5]},
            },
            "600,000 trials",
        ),
        (
            {
                "task": {"trial_timeout_s": 3600},
                "rates": {"control_hz": 10000},
                "robot": {"timestep_s": 1e-4},
            },
            "control steps per trial",
        ),
        (
            {
                "task": {"trial_timeout_s": 3600},
                "rates": {"control_hz": 50},
                "robot": {"timestep_s": 1e-5},
            },
            "MuJoCo steps per trial",
        ),
    ],
    ids=[
        "equal-rings",
        "colliding-labels",
        "overlapping-targets",
        "10000-conditions",
        "trials",
        "steps",
        "physics",
    ],
)
def test_costs_and_conditions_are_checked_before_any_trial(write_scenario, tmp_path, change, words):
    result, wall = _run(write_scenario(small_scenario_dict(**change)), tmp_path / "never")
    assert result.exit_code == 2, result.output
    assert words in result.output and "Traceback" not in result.output
    assert wall < 120
    assert not (tmp_path / "never").exists()


def test_every_shipped_scenario_is_within_the_limits() -> None:
    for path in shipped_scenarios():
        check_costs(load_scenario(path))


def test_a_scenario_file_that_is_not_text_is_refused(tmp_path) -> None:
    path = tmp_path / "s.yaml"
    path.write_bytes(b"\xff\xfe\x00garbage")
    result, _ = _run(path, tmp_path / "never")
    assert result.exit_code == 2 and "UTF-8" in result.output


def test_yaml_limits_apply_to_population_files(write_scenario, tmp_path) -> None:
    (tmp_path / "people.yaml").write_text(BOMB)
    data = small_scenario_dict(human={"population": "people.yaml"})
    result, _ = _run(write_scenario(data), tmp_path / "never")
    assert result.exit_code == 2, result.output
    assert "human.population" in result.output and "expands to more than" in result.output


def test_the_bomb_is_small() -> None:
    assert len(BOMB) < 500
    with pytest.raises(yaml.YAMLError):
        load_yaml(BOMB)


@pytest.mark.parametrize(
    ("args", "option", "limit"),
    [
        (["run", "quick", "-j", "100000000000000000000"], "--jobs", "1024"),
        (["run", "quick", "--batch-size", "100000000000"], "--batch-size", "1024"),
        (
            ["calibrate", "x.csv", "-m", "min_jerk", "-o", "p.yaml", "--design", "99999999"],
            "--design",
            "10000",
        ),
        (
            ["calibrate", "x.csv", "-m", "min_jerk", "-o", "p.yaml", "--trials", "99999999"],
            "--trials",
            "100",
        ),
        (["validate", "x.csv", "--seeds", "100000000"], "--seeds", "1000"),
        (["validate", "x.csv", "--participants", "10000000"], "--participants", "100000"),
        (["power", "quick", "--arbiters", "a,b", "--draws", "10000000"], "--draws", "100000"),
        (["power", "quick", "--arbiters", "a,b", "--pool", "10000000"], "--pool", "100000"),
    ],
    ids=[
        "jobs",
        "batch",
        "design",
        "trials",
        "seeds",
        "participants",
        "draws",
        "pool",
    ],
)
def test_every_count_option_has_an_upper_bound(tmp_path, args, option, limit) -> None:
    t0 = time.perf_counter()
    out = ["--out", str(tmp_path / "o")] if args[0] == "run" else []
    result = runner.invoke(app, [*args, *out])
    assert time.perf_counter() - t0 < 30
    assert result.exit_code == 2, result.output
    if option:
        assert option in result.output and limit in result.output
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("grid", ["0", "0,0", ",", "1,8", "8,1000000"])
def test_power_participants_are_bounded(tmp_path, grid) -> None:
    result = runner.invoke(
        app,
        [
            "power",
            "quick",
            "--arbiters",
            "linear_blend,linear_blend",
            "--participants",
            grid,
            "--out",
            str(tmp_path / "o"),
        ],
    )
    assert result.exit_code == 2, result.output
    assert "--participants" in result.output and "valid:" in result.output
    assert "Traceback" not in result.output and not (tmp_path / "o").exists()
