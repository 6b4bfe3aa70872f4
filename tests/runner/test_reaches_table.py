"""A part's reaches table, built column by column, is the table a data frame of the records
gives (``_frame_table``): the same Arrow types, schema metadata and Parquet bytes, so the run's
tables do not depend on which way a part was written."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from fittsbench.core.schema import ReachRecord
from fittsbench.runner.results import PARTS, _frame_table, reaches_table


def _parquet(table: pa.Table) -> bytes:
    buf = io.BytesIO()
    pq.write_table(table, buf)
    return buf.getvalue()


def _records(path: Path) -> list[ReachRecord]:
    frame = pq.read_table(path).to_pandas()
    return [
        ReachRecord(*(v.item() if hasattr(v, "item") else v for v in row))
        for row in frame.itertuples(index=False)
    ]


def _same(rows: list[ReachRecord]) -> None:
    fast, frame = reaches_table(rows), _frame_table(rows)
    assert fast.equals(frame, check_metadata=True)
    assert _parquet(fast) == _parquet(frame)


def test_a_runs_parts_give_the_frames_table(run_a: Path) -> None:
    parts = sorted((run_a / PARTS).glob("trial-*.reaches.parquet"))
    assert parts
    for path in parts:
        rows = _records(path)
        assert rows
        _same(rows)
        _same(rows[:1])
    _same([])


def test_odd_values_convert_as_astype_converts_them(run_a: Path) -> None:
    row = _records(next((run_a / PARTS).glob("trial-*.reaches.parquet")))[0]
    odd = [
        row._replace(mt_s=float("nan"), robot_lead_m=None, t_start_s=np.float32(1.5)),  # type: ignore[arg-type]
        row._replace(radius_m=1, excluded=np.bool_(True), participant=np.int64(3)),  # type: ignore[arg-type]
        row._replace(excluded=None, ring=None, arbiter=float("nan"), gamma=np.inf),  # type: ignore[arg-type]
    ]
    _same(odd)
    table = reaches_table(odd).to_pandas()
    assert np.isnan(table["mt_s"][0]) and np.isnan(table["robot_lead_m"][0])
    assert table["ring"].isna()[2] and not table["excluded"][2]
