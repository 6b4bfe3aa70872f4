"""No folder overwritten: a command writes into a new or empty folder or its own kind of output;
--force moves the old content aside (renamed, never deleted)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from fittsbench.cli import app
from fittsbench.core.outputs import BASELINE, RUN, SCORE, folder_kind, move_aside

from ..conftest import REPO, small_scenario_dict

runner = CliRunner()


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()
    }


@pytest.fixture
def run_b(run_a, tmp_path) -> Path:
    return Path(shutil.copytree(run_a, tmp_path / "run_b"))


def test_folder_kinds(run_a, tmp_path) -> None:
    assert folder_kind(run_a) == RUN
    assert folder_kind(tmp_path / "missing") is None
    assert folder_kind(REPO / "results" / "baseline-quick") == BASELINE
    (tmp_path / "s").mkdir()
    (tmp_path / "s" / "coefficients.json").write_text("{}")
    assert folder_kind(tmp_path / "s") == SCORE


@pytest.mark.parametrize(
    "command",
    [
        ["score", "{a}", "--out", "{b}"],
        ["baseline", "{a}", "--out", "{b}"],
        ["validate", "--data", "{a}", "--out", "{b}"],
        ["run", "{scenario}", "--out", "{b}", "-q", "-j", "1"],
    ],
    ids=["score", "baseline", "validate", "run"],
)
def test_another_run_is_never_overwritten(run_a, run_b, write_scenario, command) -> None:
    before = _snapshot(run_b)
    scenario = write_scenario(small_scenario_dict())
    args = [c.format(a=run_a, b=run_b, scenario=scenario) for c in command]
    result = runner.invoke(app, args)
    assert result.exit_code == 2, result.output
    assert "run folder" in result.output and "--force" in result.output
    assert "Traceback" not in result.output
    assert _snapshot(run_b) == before


def test_force_moves_the_old_folder_aside(run_a, run_b) -> None:
    before = _snapshot(run_b)
    result = runner.invoke(app, ["baseline", str(run_a), "--out", str(run_b), "--force"])
    assert result.exit_code == 0, result.output
    aside = [p for p in run_b.parent.iterdir() if p.name.startswith("run_b.replaced-")]
    assert len(aside) == 1 and _snapshot(aside[0]) == before
    assert folder_kind(run_b) == BASELINE
    assert "moved to" in " ".join(result.output.split())  # the console wraps long paths


def test_own_kind_is_updated(run_a, tmp_path) -> None:
    base = tmp_path / "base"
    for _ in range(2):
        result = runner.invoke(app, ["baseline", str(run_a), "--out", str(base)])
        assert result.exit_code == 0, result.output
    assert not [p for p in tmp_path.iterdir() if "replaced" in p.name]


def test_a_folder_of_other_files_is_refused(run_a, tmp_path) -> None:
    other = tmp_path / "thesis"
    other.mkdir()
    (other / "chapter1.tex").write_text("mine")
    result = runner.invoke(app, ["score", str(run_a), "--out", str(other)])
    assert result.exit_code == 2, result.output
    assert "other files" in result.output
    assert (other / "chapter1.tex").read_text() == "mine"


def test_output_inside_the_input_is_refused(run_a, run_b) -> None:
    result = runner.invoke(app, ["score", str(run_b / "reaches.csv"), "--out", str(run_b)])
    assert result.exit_code == 2, result.output
    result = runner.invoke(app, ["score", str(run_b), "--out", str(run_b), "--force"])
    assert result.exit_code == 2, result.output
    assert "input" in result.output
    assert (run_b / "manifest.json").is_file()


def test_a_run_into_an_existing_run_names_resume_and_force(run_a, run_b, write_scenario) -> None:
    scenario = write_scenario(small_scenario_dict(autonomy={"levels": [0.0]}))
    result = runner.invoke(app, ["run", str(scenario), "--out", str(run_b), "-q", "-j", "1"])
    assert result.exit_code == 2 and "--resume" in result.output
    before = _snapshot(run_b)
    result = runner.invoke(
        app, ["run", str(scenario), "--out", str(run_b), "-q", "-j", "1", "--force"]
    )
    assert result.exit_code == 0, result.output
    aside = next(p for p in run_b.parent.iterdir() if p.name.startswith("run_b.replaced-"))
    assert _snapshot(aside) == before
    assert (run_b / "reaches.csv").read_bytes() == (run_a / "reaches.csv").read_bytes()


def test_file_outputs(run_a, run_b, tmp_path, write_scenario) -> None:
    scenario = write_scenario(small_scenario_dict())
    text = scenario.read_text()
    result = runner.invoke(
        app, ["calibrate", str(run_a), "--model", "min_jerk", "--out", str(scenario)]
    )
    assert result.exit_code == 2, result.output
    assert scenario.read_text() == text
    plot = run_b / "plots" / "mine.png"
    plot.parent.mkdir(exist_ok=True)
    plot.write_bytes(b"\x89PNG old")
    result = runner.invoke(app, ["plot-trial", str(run_b), "--trial", "0", "--out", str(plot)])
    assert result.exit_code == 2, result.output
    assert "belongs to a run folder" in result.output and plot.read_bytes() == b"\x89PNG old"
    result = runner.invoke(
        app, ["plot-trial", str(run_b), "--trial", "0", "--out", str(plot), "--force"]
    )
    assert result.exit_code == 0, result.output
    assert list(plot.parent.glob("mine.replaced-*.png"))[0].read_bytes() == b"\x89PNG old"


def test_impossible_names_are_user_errors(run_a, tmp_path) -> None:
    result = runner.invoke(app, ["score", str(run_a), "--out", str(tmp_path / ("x" * 300))])
    assert result.exit_code == 2 and "at most 255" in result.output
    blocker = tmp_path / "file"
    blocker.write_text("")
    result = runner.invoke(app, ["score", str(run_a), "--out", str(blocker / "sub")])
    assert result.exit_code == 2 and "is a file" in result.output


def test_move_aside_never_reuses_a_name(tmp_path) -> None:
    names = set()
    for _ in range(3):
        (tmp_path / "f.png").write_bytes(b"x")
        names.add(move_aside(tmp_path / "f.png").name)
    assert len(names) == 3
