"""Workers write their own trials' parts: the main process only counts, and the result folder
is the same as a serial run's, byte for byte."""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd
import pytest

from fittsbench.config.scenario import parse_scenario
from fittsbench.runner import executor, results
from fittsbench.runner.executor import ExecutorOptions
from fittsbench.scored_run import run_scenario

from ..conftest import small_scenario_dict


def _spy_on_part_writers(monkeypatch: pytest.MonkeyPatch, log: Path) -> None:
    """Every write of a part appends the writing process's id to ``log`` (the pool forks its
    workers, so they run the same wrapper)."""
    real = results.write_part

    def write_part(folder, scenario, rings, result) -> None:  # type: ignore[no-untyped-def]
        with log.open("a") as fh:
            fh.write(f"{os.getpid()}\n")
        real(folder, scenario, rings, result)

    monkeypatch.setattr(executor, "write_part", write_part)


@pytest.mark.parametrize("batch_size", [1, 2])
def test_parts_are_written_by_the_workers_and_match_a_serial_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, batch_size: int
) -> None:
    sc = parse_scenario(small_scenario_dict(human={"participants": 2}))
    serial = tmp_path / "serial"
    run_scenario(sc, serial, ExecutorOptions(jobs=1), progress=False)
    log = tmp_path / "writers.txt"
    _spy_on_part_writers(monkeypatch, log)
    out = tmp_path / "pool"
    summary = run_scenario(sc, out, ExecutorOptions(jobs=2, batch_size=batch_size), progress=False)
    assert summary.n_failed == 0 and summary.n_run == summary.n_trials == 4
    writers = [int(line) for line in log.read_text().split()]
    assert len(writers) == 4  # one write per trial
    assert os.getpid() not in writers  # none by the main process
    assert len(set(writers)) == 2  # both workers wrote
    assert (serial / "reaches.csv").read_bytes() == (out / "reaches.csv").read_bytes()
    assert (serial / "trajectories.parquet").read_bytes() == (
        out / "trajectories.parquet"
    ).read_bytes()
    a, b = (pd.read_csv(p / "trials.csv").drop(columns="wall_s") for p in (serial, out))
    pd.testing.assert_frame_equal(a, b)


def test_a_serial_run_writes_its_parts_in_its_own_process(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    log = tmp_path / "writers.txt"
    _spy_on_part_writers(monkeypatch, log)
    sc = parse_scenario(small_scenario_dict())
    run_scenario(sc, tmp_path / "run", ExecutorOptions(jobs=1), progress=False)
    assert [int(line) for line in log.read_text().split()] == [os.getpid()] * 2
