"""Serial, local processes and a Dask cluster give byte-identical tables."""

from __future__ import annotations

from pathlib import Path

import pytest
from fittsbench.config.scenario import parse_scenario
from fittsbench.pipelines import run_scenario
from fittsbench.runner.executor import ExecutorOptions, batch_chunks, expand_trials

from .conftest import small_scenario_dict


@pytest.mark.parametrize("batch_size", [1, 3])
def test_dask_cluster_matches_serial(tmp_path: Path, batch_size: int) -> None:
    """One trial per task, or queues of trials that each Dask worker runs in lock-step
    batches of 3: the tables of one trial after another in this process."""
    distributed = pytest.importorskip(
        "distributed", reason="the optional extra fittsbench[dask] is not installed"
    )
    sc = parse_scenario(small_scenario_dict(human={"participants": 4}))
    serial = tmp_path / "serial"
    run_scenario(sc, serial, ExecutorOptions(jobs=1, batch_size=1), progress=False)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        out = tmp_path / "dask"
        summary = run_scenario(
            sc,
            out,
            ExecutorOptions(
                executor="dask", scheduler=cluster.scheduler_address, batch_size=batch_size
            ),
            progress=False,
        )
    assert summary.n_failed == 0
    for name in ("reaches.csv", "trials.csv"):
        a, b = (serial / name).read_text(), (out / name).read_text()
        if name == "trials.csv":  # wall_s differs by nature; every other column must match
            import pandas as pd

            da, db = (pd.read_csv(p / name).drop(columns="wall_s") for p in (serial, out))
            pd.testing.assert_frame_equal(da, db)
        else:
            assert a == b
    assert (serial / "trajectories.parquet").read_bytes() == (
        out / "trajectories.parquet"
    ).read_bytes()


def test_lock_step_tasks_hold_every_trial_once_in_mixed_shrinking_queues() -> None:
    sc = parse_scenario(
        small_scenario_dict(
            human={"participants": 20},
            arbiters=[{"name": "linear_blend"}, {"name": "policy_blend"}],
        )
    )
    specs = expand_trials(sc)  # 80 trials, arbiter by arbiter
    chunks = batch_chunks(specs, 4, 2)
    flat = [s.trial for c in chunks for s in c]
    assert sorted(flat) == [s.trial for s in specs]  # each trial once
    sizes = [len(c) for c in chunks]
    assert max(sizes) == 16 and sizes == sorted(sizes, reverse=True)
    assert sizes[-1] <= 4 and all(len(c) >= 4 for c in chunks[:-1])
    assert {s.arbiter_index for s in chunks[0]} == {0, 1}  # a mix, not one arbiter's trials
    assert batch_chunks(specs, 4, 2) == chunks  # the same cut every time
