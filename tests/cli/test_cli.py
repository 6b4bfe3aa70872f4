"""The command line, end to end, with Typer's runner."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from fittsbench.cli import app

from ..conftest import small_scenario_dict

runner = CliRunner()


def test_run_writes_a_scored_result_folder(write_scenario, tmp_path: Path) -> None:
    path = write_scenario(small_scenario_dict())
    out = tmp_path / "out"
    result = runner.invoke(app, ["run", str(path), "--out", str(out), "--jobs", "1", "--quiet"])
    assert result.exit_code == 0, result.output
    assert "2 trials" in result.output
    coeffs = json.loads((out / "coefficients.json").read_text())
    assert "linear_blend" in coeffs["arbiters"]


def test_malformed_scenario_exits_2_naming_the_field(write_scenario, tmp_path: Path) -> None:
    path = write_scenario(small_scenario_dict(autonomy={"levels": [0.0, 2.0]}))
    out = tmp_path / "never"
    result = runner.invoke(app, ["run", str(path), "--out", str(out)])
    assert result.exit_code == 2, result.output
    assert "autonomy.levels" in result.output and "2.0" in result.output
    assert "Traceback" not in result.output
    assert not out.exists()  # nothing written


def test_seed_override_changes_the_manifest(write_scenario, tmp_path: Path) -> None:
    path = write_scenario(small_scenario_dict(autonomy={"levels": [0.8]}))
    out = tmp_path / "s"
    result = runner.invoke(
        app, ["run", str(path), "--out", str(out), "-j", "1", "-q", "--seed", "11"]
    )
    assert result.exit_code == 0, result.output
    assert json.loads((out / "manifest.json").read_text())["seed"] == 11


def test_existing_folder_is_not_overwritten(write_scenario, tmp_path: Path) -> None:
    path = write_scenario(small_scenario_dict())
    out = tmp_path / "busy"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    result = runner.invoke(app, ["run", str(path), "--out", str(out), "-q"])
    assert result.exit_code == 2
    assert "--resume" in result.output
    assert (out / "keep.txt").read_text() == "mine"


def test_scenarios_lists_the_shipped_ones() -> None:
    result = runner.invoke(app, ["scenarios"])
    assert result.exit_code == 0, result.output
    assert "pan2025" in result.output and "quick" in result.output
