"""Resuming a result folder: only with the scenario it was run with, and only trusting parts
that are whole (status file *and* both tables)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from fittsbench.cli import app
from fittsbench.config.scenario import parse_scenario
from fittsbench.core.errors import ResultsError
from fittsbench.runner import results
from fittsbench.runner.executor import ExecutorOptions
from fittsbench.runner.session import run_scenario

from ..conftest import small_scenario_dict

PART_FILES = (".json", ".reaches.parquet", ".traj.parquet")


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    """A finished two-trial run (no scoring)."""
    out = tmp_path_factory.mktemp("resume") / "run"
    summary = run_scenario(
        parse_scenario(small_scenario_dict()), out, ExecutorOptions(jobs=1), progress=False
    )
    assert summary.n_trials == 2 and summary.n_failed == 0
    return out


def _copy(src: Path, dst: Path) -> Path:
    """A copy of a run, marked interrupted (a finished run is not resumed)."""
    shutil.copytree(src, dst)
    manifest = json.loads((dst / "manifest.json").read_text())
    manifest["status"] = "interrupted"
    (dst / "manifest.json").write_text(json.dumps(manifest, indent=2) + "\n")
    return dst


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


@pytest.mark.parametrize(
    "change",
    [{"seed": 4}, {"autonomy": {"levels": [0.0, 0.4]}}],
    ids=["seed", "autonomy-levels"],
)
def test_resume_with_a_changed_scenario_is_refused(finished, tmp_path, change) -> None:
    out = _copy(finished, tmp_path / "run")
    before = _snapshot(out)
    other = parse_scenario(small_scenario_dict(**change))
    with pytest.raises(ResultsError, match="another scenario"):
        run_scenario(other, out, ExecutorOptions(jobs=1), resume=True, progress=False)
    assert _snapshot(out) == before  # nothing written


def test_resume_of_a_hand_edited_manifest_is_refused(finished, tmp_path) -> None:
    """``fittsbench run --resume`` takes the scenario from the manifest: an edited scenario no
    longer matches the recorded sha256, and the command refuses (exit 2)."""
    out = _copy(finished, tmp_path / "run")
    manifest = json.loads((out / "manifest.json").read_text())
    manifest["scenario"]["autonomy"]["levels"] = [0.0, 0.4]
    (out / "manifest.json").write_text(json.dumps(manifest))
    before = _snapshot(out)
    result = CliRunner().invoke(app, ["run", "--resume", str(out), "-j", "1", "-q"])
    assert result.exit_code == 2, result.output
    assert "another scenario" in result.output
    assert _snapshot(out) == before


@pytest.mark.parametrize("missing", PART_FILES)
def test_a_trial_with_a_missing_part_file_is_not_finished(finished, tmp_path, missing) -> None:
    out = _copy(finished, tmp_path / "run")
    assert results.finished_trials(out) == {0, 1}
    results.part_stem(out, 1).with_suffix(missing).unlink()
    assert results.finished_trials(out) == {0}


def test_a_trial_with_an_unreadable_status_file_is_not_finished(finished, tmp_path) -> None:
    out = _copy(finished, tmp_path / "run")
    results.part_stem(out, 0).with_suffix(".json").write_bytes(b"\xff\xfe not json")
    assert results.finished_trials(out) == {1}


@pytest.mark.parametrize("missing", PART_FILES)
def test_resume_reruns_the_trial_whose_part_file_is_missing(finished, tmp_path, missing) -> None:
    out = _copy(finished, tmp_path / "run")
    part = results.part_stem(out, 1).with_suffix(missing)
    part.unlink()
    summary = run_scenario(
        parse_scenario(small_scenario_dict()),
        out,
        ExecutorOptions(jobs=1),
        resume=True,
        progress=False,
    )
    assert summary.n_run == 1 and summary.n_failed == 0
    assert part.is_file()
    assert (out / "reaches.csv").read_bytes() == (finished / "reaches.csv").read_bytes()
    assert (out / "trials.csv").read_text().count("\n") == 3  # header + two trials
    assert results.read_manifest(out)["status"] == "complete"
