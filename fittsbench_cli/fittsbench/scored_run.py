"""A run session scored as it ends: :func:`run_scenario` (``fittsbench run``).

Light to import: the scoring stack (pandas' statistics, statsmodels, pingouin, matplotlib;
over a second) is imported in this process only once the trial workers have started, while
they run, instead of before them.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from fittsbench.config.scenario import Scenario
    from fittsbench.runner.executor import ExecutorOptions
    from fittsbench.runner.session import RunSummary, RunTables


def run_scenario(
    scenario: Scenario,
    out_dir: Path,
    options: ExecutorOptions,
    *,
    resume: bool = False,
    progress: bool = True,
) -> RunSummary:
    """Run every (missing) trial of ``scenario`` into ``out_dir`` and score the result: the
    session of :func:`fittsbench.runner.session.run_scenario` (the same arguments and errors)
    with the scoring as its ``finish`` and the scoring stack's import as its ``prepare``."""
    from fittsbench.runner import session

    return session.run_scenario(
        scenario,
        out_dir,
        options,
        resume=resume,
        progress=progress,
        finish=_score,
        prepare=_import_scoring,
    )


def _import_scoring() -> None:
    import fittsbench.pipelines  # noqa: F401


def _score(run: RunTables) -> None:
    from fittsbench.pipelines import score_run

    score_run(run)
