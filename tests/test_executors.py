"""Serial, local processes and a Dask cluster give byte-identical tables."""

from __future__ import annotations

from pathlib import Path

import pytest
from fittsbench.config.scenario import parse_scenario
from fittsbench.pipelines import run_scenario
from fittsbench.runner.executor import ExecutorOptions

from .conftest import small_scenario_dict


def test_dask_cluster_matches_serial(tmp_path: Path) -> None:
    distributed = pytest.importorskip(
        "distributed", reason="the optional extra fittsbench[dask] is not installed"
    )
    sc = parse_scenario(small_scenario_dict(human={"participants": 2}))
    serial = tmp_path / "serial"
    run_scenario(sc, serial, ExecutorOptions(jobs=1), progress=False)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        out = tmp_path / "dask"
        summary = run_scenario(
            sc,
            out,
            ExecutorOptions(executor="dask", scheduler=cluster.scheduler_address),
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
