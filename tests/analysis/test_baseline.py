"""The committed baseline of scenarios/quick.yaml: the same code and seed pass the regression
check, a deliberately perturbed arbiter fails it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from fittsbench.analysis.compare import check_baseline
from fittsbench.cli import app
from fittsbench.config.scenario import load_scenario
from fittsbench.runner.executor import ExecutorOptions
from fittsbench.scored_run import run_scenario
from fittsbench_arbiters.linear_blend import LinearBlend

from ..conftest import REPO

BASELINE = REPO / "results" / "baseline-quick"


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("quick") / "run"
    run_scenario(
        load_scenario(REPO / "scenarios" / "quick.yaml"),
        out,
        ExecutorOptions(jobs=2),
        progress=False,
    )
    return out


def test_the_baseline_is_committed() -> None:
    assert (BASELINE / "manifest.json").is_file() and (BASELINE / "coefficients.json").is_file()


def test_same_seed_passes_the_regression_check(quick_run: Path) -> None:
    result = CliRunner().invoke(app, ["compare", "--baseline", str(BASELINE), str(quick_run)])
    assert result.exit_code == 0, result.output


@pytest.mark.slow  # long end-to-end: `.ci/run` runs it (`-m slow`)
def test_a_perturbed_arbiter_fails_the_regression_check(tmp_path: Path, monkeypatch) -> None:
    """A regression in the reference arbiter: it gives the robot only half its share."""
    original = LinearBlend.command

    def perturbed(self, state):
        out = original(self, state)
        out += 0.5 * self._gamma * (np.asarray(state.u_h) - np.asarray(state.u_r))
        return out

    monkeypatch.setattr(LinearBlend, "command", perturbed)
    out = tmp_path / "perturbed"
    run_scenario(
        load_scenario(REPO / "scenarios" / "quick.yaml"),
        out,
        ExecutorOptions(jobs=1),
        progress=False,
    )
    ok, text = check_baseline(BASELINE, out)
    assert not ok, text
    result = CliRunner().invoke(app, ["compare", "--baseline", str(BASELINE), str(out)])
    assert result.exit_code == 1, result.output
