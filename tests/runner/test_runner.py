"""A whole small run: folder layout, determinism across worker counts, counterbalancing."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from fittsbench.config.scenario import parse_scenario
from fittsbench.runner.executor import ExecutorOptions, expand_trials, williams_square
from fittsbench.runner.results import REACH_COLUMNS, SCHEMA_VERSION
from fittsbench.scored_run import run_scenario

from ..conftest import small_scenario_dict


@pytest.mark.parametrize("n", [2, 3, 4, 12])
def test_williams_square_is_latin_and_balanced(n: int) -> None:
    rows = williams_square(n)
    for row in rows:
        assert sorted(row) == list(range(n))
    for col in range(n):
        assert sorted(r[col] for r in rows[:n]) == list(range(n))
    follows = {}
    for row in rows:
        for a, b in zip(row, row[1:], strict=False):
            follows[(a, b)] = follows.get((a, b), 0) + 1
    assert len(set(follows.values())) == 1


def test_same_seed_same_table_with_one_or_two_workers(tmp_path: Path) -> None:
    sc = parse_scenario(small_scenario_dict(human={"participants": 2}))
    outs = []
    for jobs in (1, 2):
        out = tmp_path / f"j{jobs}"
        summary = run_scenario(sc, out, ExecutorOptions(jobs=jobs), progress=False)
        assert summary.n_failed == 0
        outs.append(out)
    a, b = ((o / "reaches.csv").read_bytes() for o in outs)
    assert a == b
    pa_, pb = (pd.read_parquet(o / "reaches.parquet") for o in outs)
    pd.testing.assert_frame_equal(pa_, pb)
    assert (outs[0] / "trajectories.parquet").read_bytes() == (
        outs[1] / "trajectories.parquet"
    ).read_bytes()


def test_result_folder_layout(tmp_path: Path) -> None:
    sc = parse_scenario(small_scenario_dict())
    out = tmp_path / "run"
    run_scenario(sc, out, ExecutorOptions(jobs=1), progress=False)
    for name in (
        "manifest.json",
        "reaches.parquet",
        "reaches.csv",
        "trials.csv",
        "trajectories.parquet",
        "coefficients.json",
        "report.md",
    ):
        assert (out / name).is_file(), name
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["schema_version"] == SCHEMA_VERSION
    assert manifest["seed"] == 3 and len(manifest["scenario_sha256"]) == 64
    assert manifest["scenario"]["name"] == "small" and manifest["status"] == "complete"
    assert "mujoco" in manifest["versions"] and manifest["finished"]
    reaches = pd.read_parquet(out / "reaches.parquet")
    assert tuple(reaches.columns) == REACH_COLUMNS
    assert len(reaches) == 2 * 8
    traj = pd.read_parquet(out / "trajectories.parquet")
    assert {"t_s", "uh_y", "ur_y", "u_y", "tcp_x", "target", "trial"} <= set(traj.columns)
    dt = traj[traj.trial == 0].t_s.diff().dropna()
    assert dt.mean() == pytest.approx(1 / 40, rel=0.02)


def test_conditions_are_counterbalanced() -> None:
    sc = parse_scenario(
        small_scenario_dict(
            human={"participants": 4},
            task={
                "rings": [{"radius_m": 0.06, "width_m": 0.02}, {"radius_m": 0.12, "width_m": 0.01}]
            },
        )
    )
    specs = expand_trials(sc)
    first = {(s.ring_index, s.gamma_index) for s in specs if s.order == 1}
    assert len(first) == 4  # every condition comes first for someone
