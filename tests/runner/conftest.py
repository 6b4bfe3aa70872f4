"""The runner tests' shared finished run."""

from __future__ import annotations

from pathlib import Path

import pytest

from fittsbench.config.scenario import parse_scenario
from fittsbench.runner.executor import ExecutorOptions
from fittsbench.scored_run import run_scenario

from ..conftest import small_scenario_dict


@pytest.fixture(scope="session")
def run_a(tmp_path_factory) -> Path:
    """A small finished run (one ring, gamma 0), which the tests read and must leave as it is
    (the write-ownership tests check its every byte)."""
    out = tmp_path_factory.mktemp("runner") / "run_a"
    run_scenario(
        parse_scenario(small_scenario_dict(autonomy={"levels": [0.0]})),
        out,
        ExecutorOptions(jobs=1),
        progress=False,
    )
    return out
