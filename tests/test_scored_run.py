"""``fittsbench run``'s session: the scoring stack imported while the trials run, not before
the workers start."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from fittsbench.config.scenario import parse_scenario
from fittsbench.runner import results
from fittsbench.runner.executor import ExecutorOptions
from fittsbench.runner.session import RunTables, run_scenario

from .conftest import small_scenario_dict


def test_the_run_command_does_not_import_the_scoring_stack_before_its_trials() -> None:
    code = (
        "import sys, fittsbench.cli, fittsbench.scored_run, fittsbench.runner.session\n"
        "print(sorted(m for m in ('fittsbench.pipelines', 'statsmodels', 'pingouin', "
        "'matplotlib') if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize("progress", [False, True])
def test_prepare_runs_once_after_the_first_trial_and_before_finish(
    tmp_path: Path, progress: bool
) -> None:
    sc = parse_scenario(small_scenario_dict())
    calls: list[tuple[str, int]] = []

    def parts() -> int:
        return len(results.finished_trials(tmp_path / "run"))

    def finish(run: RunTables) -> None:
        calls.append(("finish", parts()))

    summary = run_scenario(
        sc,
        tmp_path / "run",
        ExecutorOptions(jobs=1, batch_size=1),
        progress=progress,
        finish=finish,
        prepare=lambda: calls.append(("prepare", parts())),
    )
    assert summary.n_trials == 2
    assert [c[0] for c in calls] == ["prepare", "finish"]
    assert calls[0][1] == 1  # after the first trial, while the second has yet to run
    assert calls[1][1] == 2
