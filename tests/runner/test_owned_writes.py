"""Every writer keeps to what it owns: compare --out, render, plot-trial and the API's score
refuse another kind of folder or a user's file (--force moves it aside), one writer per folder
(a lock, not a race), and --resume continues only an unfinished run."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

import fittsbench
from fittsbench.cli import app
from fittsbench.core.errors import ResultsError
from fittsbench.core.locks import LOCK_NAME, folder_lock
from fittsbench.core.outputs import SCORE, claim_folder, move_aside

from ..conftest import small_scenario_dict

runner = CliRunner()


@pytest.fixture
def run_b(run_a, tmp_path) -> Path:
    return Path(shutil.copytree(run_a, tmp_path / "run_b"))


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()
    }


def test_compare_out_refuses_a_folder_it_does_not_own(run_a, run_b, tmp_path) -> None:
    home = tmp_path / "home"
    home.mkdir()
    (home / "notes.txt").write_text("mine")
    for target, what in ((home, "a folder of other files"), (run_b, "a run folder")):
        before = _snapshot(target)
        result = runner.invoke(app, ["compare", str(run_a), str(run_a), "--out", str(target)])
        assert result.exit_code == 2, result.output
        assert what in result.output and "--force" in result.output
        assert _snapshot(target) == before


def test_the_api_score_does_not_write_into_a_run(run_a, run_b, tmp_path) -> None:
    before = _snapshot(run_b)
    reaches = pd.read_parquet(run_a / "reaches.parquet")
    with pytest.raises(ResultsError, match="a run folder"):
        fittsbench.score(reaches, out=run_b)
    assert _snapshot(run_b) == before
    fittsbench.score(reaches, out=run_b, force=True)
    aside = next(p for p in run_b.parent.iterdir() if p.name.startswith("run_b.replaced-"))
    assert _snapshot(aside) == before
    assert (run_b / "coefficients.json").is_file() and not (run_b / "manifest.json").exists()


@pytest.mark.parametrize("command", ["plot-trial", "render"])
def test_an_image_of_the_user_is_not_overwritten(run_a, tmp_path, command) -> None:
    image = tmp_path / "holiday.png"
    image.write_bytes(b"\x89PNG my photo")
    result = runner.invoke(app, [command, str(run_a), "--trial", "0", "--out", str(image)])
    assert result.exit_code == 2, result.output
    assert "--force" in result.output and image.read_bytes() == b"\x89PNG my photo"


def test_plot_trial_force_moves_the_users_image_aside(run_a, tmp_path) -> None:
    image = tmp_path / "holiday.png"
    image.write_bytes(b"\x89PNG my photo")
    argv = ["plot-trial", str(run_a), "--trial", "0", "--out", str(image), "--force"]
    result = runner.invoke(app, argv)
    assert result.exit_code == 0, result.output
    assert next(tmp_path.glob("holiday.replaced-*.png")).read_bytes() == b"\x89PNG my photo"
    assert image.read_bytes()[:4] == b"\x89PNG" and image.stat().st_size > 1000


@pytest.mark.parametrize(
    ("command", "extra"),
    [
        ("plot-trial", ["--trial", "999"]),  # no such trial
        ("render", ["--trial", "999"]),
        ("render", ["--trial", "0", "--frame", "100000"]),  # the trial has no such frame
    ],
)
def test_a_forced_image_command_that_fails_leaves_the_old_image(
    run_a, tmp_path, command, extra
) -> None:
    image = tmp_path / "holiday.png"
    image.write_bytes(b"\x89PNG my photo")
    argv = [command, str(run_a), *extra, "--out", str(image), "--force"]
    result = runner.invoke(app, argv)
    assert result.exit_code == 2, result.output
    assert image.read_bytes() == b"\x89PNG my photo"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["holiday.png"]


def test_a_second_writer_of_a_folder_is_refused(run_a, tmp_path) -> None:
    out = tmp_path / "scored"
    with folder_lock(out):
        assert (out / LOCK_NAME).read_text() == str(os.getpid())
        with pytest.raises(
            ResultsError, match=f"being written by another fittsbench .process {os.getpid()}"
        ):
            with claim_folder(out, SCORE):
                pass
        result = runner.invoke(app, ["score", str(run_a), "--out", str(out)])
        assert result.exit_code == 2, result.output
        assert "being written by another fittsbench" in result.output
        assert [p.name for p in out.iterdir()] == [LOCK_NAME]
    assert not out.exists()  # created for the lock, empty: removed


@pytest.mark.parametrize("protocol", [[], ["--protocol", "participants"]])
def test_validate_is_refused_while_another_writes_its_folder(run_a, tmp_path, protocol) -> None:
    out = tmp_path / "validation"
    data = run_a / "reaches.csv"
    with folder_lock(out):
        result = runner.invoke(app, ["validate", "--data", str(data), "--out", str(out), *protocol])
        assert result.exit_code == 2, result.output
        assert "being written by another fittsbench" in result.output
        assert [p.name for p in out.iterdir()] == [LOCK_NAME]


def test_a_run_is_refused_while_another_writes_its_folder(tmp_path, write_scenario) -> None:
    out = tmp_path / "run"
    scenario = write_scenario(small_scenario_dict())
    with folder_lock(out):
        result = runner.invoke(app, ["run", str(scenario), "--out", str(out), "-q", "-j", "1"])
    assert result.exit_code == 2, result.output
    assert "being written by another fittsbench" in result.output
    assert not out.exists()


def test_force_never_moves_a_folder_being_written(run_b) -> None:
    before = _snapshot(run_b)
    with folder_lock(run_b):
        with pytest.raises(ResultsError, match="being written"):
            move_aside(run_b)
    assert _snapshot(run_b) == before
    assert not list(run_b.parent.glob("run_b.replaced-*"))


def test_the_lock_is_gone_after_a_command(run_a, tmp_path) -> None:
    out = tmp_path / "scored"
    result = runner.invoke(app, ["score", str(run_a), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert not (out / LOCK_NAME).exists() and (out / "coefficients.json").is_file()


def _resume(folder: Path, *extra: str):
    return runner.invoke(app, ["run", "--resume", str(folder), "-q", "-j", "1", *extra])


def test_resume_of_a_finished_run_or_a_baseline_or_a_scoring_is_refused(run_a, run_b, tmp_path):
    baseline = tmp_path / "baseline"
    assert runner.invoke(app, ["baseline", str(run_a), "--out", str(baseline)]).exit_code == 0
    scored = tmp_path / "scored"
    assert runner.invoke(app, ["score", str(run_a), "--out", str(scored)]).exit_code == 0
    for folder, what in (
        (run_b, "a finished run"),
        (baseline, "a baseline folder"),
        (scored, "manifest.json is missing"),
    ):
        before = _snapshot(folder)
        result = _resume(folder)
        assert result.exit_code == 2, result.output
        assert what in result.output, result.output
        assert _snapshot(folder) == before


def test_resume_with_another_out_is_refused(run_b, tmp_path) -> None:
    manifest = json.loads((run_b / "manifest.json").read_text())
    manifest["status"] = "interrupted"
    (run_b / "manifest.json").write_text(json.dumps(manifest))
    before = _snapshot(run_b)
    result = _resume(run_b, "--out", str(tmp_path / "elsewhere"))
    assert result.exit_code == 2, result.output
    assert "--resume" in result.output and "--out" in result.output
    assert _snapshot(run_b) == before and not (tmp_path / "elsewhere").exists()
