"""Files fittsbench writes are readable by the group the umask lets read them (atomic writes
must not leave the private mode of their temporary file)."""

from __future__ import annotations

import os
import stat

import pandas as pd
import pytest

from fittsbench.core.io import current_umask, write_csv_atomic, write_text_atomic


@pytest.fixture
def umask():
    """Set the process's umask for one test and restore it."""
    previous = os.umask(0o022)
    os.umask(previous)

    def set_mask(mask: int) -> None:
        os.umask(mask)

    yield set_mask
    os.umask(previous)


@pytest.mark.parametrize(("mask", "mode"), [(0o022, 0o644), (0o002, 0o664), (0o077, 0o600)])
def test_atomic_writes_follow_the_umask(tmp_path, umask, mask, mode) -> None:
    umask(mask)
    assert current_umask() == mask
    text = write_text_atomic(tmp_path / "report.md", "# report\n")
    table = write_csv_atomic(tmp_path / "fitts.csv", pd.DataFrame({"a": [1.0]}))
    for path in (text, table):
        assert stat.S_IMODE(path.stat().st_mode) == mode, oct(path.stat().st_mode)
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_a_scored_folder_is_group_readable(tmp_path, umask) -> None:
    from fittsbench.pipelines import ScoreOptions, score_tables

    umask(0o002)
    rows = [
        {"participant": p, "gamma": g, "ring": r, "id_bits": i, "mt_s": 0.3 + 0.2 * i - 0.1 * g}
        for p in "abcd"
        for g in (0.0, 0.5)
        for r, i in (("r1", 2.0), ("r2", 3.0))
    ]
    table = pd.DataFrame(rows).assign(arbiter="data", excluded=False)
    table["mt_s"] += [0.01 * (k % 5) for k in range(len(table))]
    score_tables(table, tmp_path / "out", ScoreOptions(figure_formats=("png", "pdf")))
    files = [p for p in (tmp_path / "out").rglob("*") if p.is_file()]
    assert len(files) > 8
    for path in files:
        assert stat.S_IMODE(path.stat().st_mode) == 0o664, (path.name, oct(path.stat().st_mode))
