"""``fittsbench run``'s session: the scoring stack imported while the trials run, not before
the workers start."""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from fittsbench.config.scenario import parse_scenario
from fittsbench.runner import results
from fittsbench.runner.executor import ExecutorOptions
from fittsbench.runner.session import run_scenario

from ..conftest import small_scenario_dict


def test_the_run_command_does_not_import_the_scoring_stack_before_its_trials() -> None:
    code = (
        "import sys, fittsbench.cli, fittsbench.scored_run, fittsbench.runner.session\n"
        "print(sorted(m for m in ('fittsbench.pipelines', 'statsmodels', 'pingouin', "
        "'matplotlib') if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize("progress", [False, True])
def test_prepare_runs_once_in_a_thread_after_the_first_trial_and_before_finish(
    tmp_path: Path, progress: bool
) -> None:
    sc = parse_scenario(small_scenario_dict())
    calls: list[tuple[str, int, bool]] = []

    def record(what: str) -> None:
        main = threading.current_thread() is threading.main_thread()
        calls.append((what, len(results.finished_trials(tmp_path / "run")), main))

    def prepare() -> None:
        time.sleep(0.5)  # an import that outlasts the trials: finish waits for it
        record("prepare")

    summary = run_scenario(
        sc,
        tmp_path / "run",
        ExecutorOptions(jobs=1, batch_size=1),
        progress=progress,
        finish=lambda run: record("finish"),
        prepare=prepare,
    )
    assert summary.n_trials == 2
    assert [c[0] for c in calls] == ["prepare", "finish"]
    assert calls[0][1] >= 1 and not calls[0][2]  # after the first trial, not in the main thread
    assert calls[1] == ("finish", 2, True)


def test_a_failing_prepare_stops_the_run_as_interrupted(tmp_path: Path) -> None:
    def prepare() -> None:
        raise ImportError("no scoring stack")

    with pytest.raises(ImportError, match="no scoring stack"):
        run_scenario(
            parse_scenario(small_scenario_dict()),
            tmp_path / "run",
            ExecutorOptions(jobs=1, batch_size=1),
            progress=False,
            finish=lambda run: None,
            prepare=prepare,
        )
    assert results.read_manifest(tmp_path / "run")["status"] == "interrupted"
