"""The reaches table has one declared schema, ``fittsbench.core.schema.ReachRecord``.

It is pinned here against the documentation (so renaming a field is a visible change of the
result folder's format), and a result folder is checked against it where it is written (the
parts, the assembled tables) and where it is read (``fittsbench.load``; what scoring makes of
it): a renamed column is refused by name instead of turning into an all-NaN column downstream.
"""

from __future__ import annotations

import math
import re
import shutil
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from fittsbench import load
from fittsbench.analysis.scoring.means import condition_means
from fittsbench.analysis.scoring.study_data import load_table
from fittsbench.config.scenario import parse_scenario
from fittsbench.core.errors import ResultsError
from fittsbench.core.fitts import shannon_id
from fittsbench.core.schema import REACH_COLUMNS, REACH_TYPES, reach_columns_problem
from fittsbench.runner import results
from fittsbench.runner.executor import ExecutorOptions
from fittsbench.runner.session import run_scenario

from ..conftest import REPO, small_scenario_dict

ARROW_TYPES = {
    int: pa.int64(),
    float: pa.float64(),
    bool: pa.bool_(),
    str: (pa.string(), pa.large_string()),
}


def _documented_reach_columns() -> list[str]:
    text = (REPO / "docs" / "results.md").read_text(encoding="utf-8")
    section = text.split("## `reaches`", 1)[1].split("\n## ", 1)[0]
    columns = []
    for line in section.splitlines():
        if line.startswith("| `"):
            first_cell = line.split("|")[1]
            columns += re.findall(r"`([a-z0-9_]+)`", first_cell)
    return columns


def test_reach_record_is_the_documented_schema() -> None:
    assert tuple(_documented_reach_columns()) == REACH_COLUMNS
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    row = next(line for line in readme.splitlines() if line.startswith("| `reaches.parquet`"))
    listed = re.search(r"one row per movement: `([^`]*)`", row)
    assert listed, row
    assert tuple(c.strip() for c in listed.group(1).split(",")) == REACH_COLUMNS


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("schema") / "run"
    run_scenario(
        parse_scenario(small_scenario_dict()), out, ExecutorOptions(jobs=1), progress=False
    )
    return out


def _assert_schema(schema: pa.Schema, where: str) -> None:
    assert tuple(schema.names) == REACH_COLUMNS, where
    for name in REACH_COLUMNS:
        expected = ARROW_TYPES[REACH_TYPES[name]]
        ok = schema.field(name).type in (expected if isinstance(expected, tuple) else (expected,))
        assert ok, (where, name, schema.field(name).type)


def test_written_reaches_follow_the_schema(run_dir: Path) -> None:
    for part in sorted((run_dir / "parts").glob("*.reaches.parquet")):
        _assert_schema(pq.read_schema(part), part.name)
    _assert_schema(pq.read_schema(run_dir / "reaches.parquet"), "reaches.parquet")
    header = (run_dir / "reaches.csv").read_text(encoding="utf-8").splitlines()[0]
    assert tuple(header.split(",")) == REACH_COLUMNS
    table = pd.read_parquet(run_dir / "reaches.parquet")
    empty = [c for c in table.columns if table[c].isna().all()]
    assert not empty, f"all-empty reach columns: {empty}"


def test_written_reaches_hold_the_scenario_geometry(run_dir: Path) -> None:
    """Each value lands in its own column (the trial fills the record by position)."""
    table = pd.read_parquet(run_dir / "reaches.parquet")
    assert set(table["scenario"]) == {"small"}
    assert set(table["arbiter"]) == {"linear_blend"}
    assert set(table["participant"]) == {1}
    assert table["radius_m"].eq(0.06).all() and table["width_m"].eq(0.02).all()
    amplitude = 2 * 0.06 * math.sin(math.radians(80))
    assert table["amplitude_m"].to_numpy() == pytest.approx(amplitude)
    assert table["id_bits"].to_numpy() == pytest.approx(shannon_id(amplitude, 0.02))
    assert sorted(set(table["gamma"])) == [0.0, 0.8]
    assert (table["mt_s"] == table["t_reach_s"] - table["t_start_s"]).all()
    assert (
        table.groupby("trial")["movement"].apply(list).map(lambda m: m == list(range(1, 9))).all()
    )


def test_read_reaches_follow_the_schema(run_dir: Path) -> None:
    reaches = load(run_dir).reaches
    assert tuple(reaches.columns) == REACH_COLUMNS
    table, _ = load_table(run_dir)
    assert set(REACH_COLUMNS) <= set(table.columns)
    means = condition_means(table, ["mt_s"]).means
    for column in ("radius_m", "width_m", "id_bits", "mt_s"):
        assert means[column].notna().all(), column


def _rename_column(path: Path, old: str, new: str) -> None:
    table = pq.read_table(path)
    pq.write_table(table.rename_columns([new if c == old else c for c in table.column_names]), path)


def test_a_renamed_column_is_refused_where_a_folder_is_read(run_dir: Path, tmp_path) -> None:
    out = tmp_path / "run"
    shutil.copytree(run_dir, out)
    _rename_column(out / "reaches.parquet", "radius_m", "ring_radius_m")
    (out / "reaches.csv").unlink()
    with pytest.raises(ResultsError, match=r"missing \['radius_m'\].*unexpected \['ring_radius_m'"):
        load(out)


def test_a_renamed_column_is_refused_where_a_folder_is_written(run_dir: Path, tmp_path) -> None:
    out = tmp_path / "run"
    shutil.copytree(run_dir, out)
    part = results.part_stem(out, 1).with_suffix(".reaches.parquet")
    _rename_column(part, "robot_lead_m", "robot_lead")
    with pytest.raises(
        ResultsError, match=r"trial-000001\.reaches\.parquet.*missing \['robot_lead_m'\]"
    ):
        results.assemble(out, [0, 1])


def test_reach_columns_problem_names_what_differs() -> None:
    assert reach_columns_problem(REACH_COLUMNS) == ""
    assert reach_columns_problem(list(REACH_COLUMNS)[:-1]).endswith(
        "missing ['actual_amplitude_m']"
    )
    assert "unexpected ['extra']" in reach_columns_problem([*REACH_COLUMNS, "extra"])
    assert "order" in reach_columns_problem(list(reversed(REACH_COLUMNS)))


def test_a_renamed_column_is_refused_where_a_folder_is_scored(run_dir: Path, tmp_path) -> None:
    from typer.testing import CliRunner

    from fittsbench.cli import app
    from fittsbench.core.errors import DataError

    out = tmp_path / "run"
    shutil.copytree(run_dir, out)
    _rename_column(out / "reaches.parquet", "width_m", "target_width_m")
    with pytest.raises(DataError, match=r"missing \['width_m'\].*unexpected \['target_width_m'"):
        load_table(out)
    result = CliRunner().invoke(app, ["score", str(out), "--out", str(tmp_path / "s")])
    assert result.exit_code == 2 and "width_m" in result.output, result.output
    # The untouched folder is read as before.
    assert len(load_table(run_dir)[0]) > 0
