"""Serial, local processes and a Dask cluster give byte-identical tables."""

from __future__ import annotations

from pathlib import Path

import pytest

from fittsbench.config.scenario import parse_scenario
from fittsbench.runner.executor import ExecutorOptions, batch_chunks, expand_trials
from fittsbench.scored_run import run_scenario

from ..conftest import small_scenario_dict


@pytest.mark.parametrize("batch_size", [1, 3])
@pytest.mark.slow  # long end-to-end: `.ci/run` runs it (`-m slow`)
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


def test_lock_step_tasks_hold_every_trial_once() -> None:
    sc = parse_scenario(
        small_scenario_dict(
            human={"participants": 20},
            arbiters=[{"name": "linear_blend"}, {"name": "policy_blend"}],
        )
    )
    specs = expand_trials(sc)  # 80 trials
    chunks = batch_chunks(specs, 4, 2)
    assert sorted(s.trial for c in chunks for s in c) == [s.trial for s in specs]  # each once
    assert all([s.trial for s in c] == list(range(c[0].trial, c[0].trial + len(c))) for c in chunks)
    # Tasks of 4 batches (trials 0-15, 16-31, 32-47 of the first arbiter, 48-63 and 64-79 of the
    # second), handed out taking the arbiters in turn; the last two cut into one batch each.
    assert [c[0].trial for c in chunks[:3]] == [0, 48, 16]
    assert [c[0].arbiter_index for c in chunks[:3]] == [0, 1, 0]
    assert [len(c) for c in chunks] == [16] * 3 + [4] * 8
    assert [c[0].trial for c in chunks[3:]] == [64, 68, 72, 76, 32, 36, 40, 44]
    assert [len(c) for c in batch_chunks(specs, 4, 16)] == [5] * 16  # fewer trials than that
    assert [len(c) for c in batch_chunks(specs[:3], 4, 2)] == [2, 1]  # both workers busy
