"""A small real result folder shared by the render, trajectory-plot and HTML-report tests."""

from __future__ import annotations

from pathlib import Path

from fittsbench.config.scenario import parse_scenario
from fittsbench.runner.executor import ExecutorOptions
from fittsbench.scored_run import run_scenario

from .conftest import small_scenario_dict


def make_result_folder(root: Path) -> Path:
    """Run two participants x one ring x gamma {0, 0.8} (4 trials, a few seconds)."""
    scenario = parse_scenario(small_scenario_dict(name="viz", human={"participants": 2}))
    out = root / "viz"
    run_scenario(scenario, out, ExecutorOptions(jobs=1), progress=False)
    return out
