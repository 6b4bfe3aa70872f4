"""Per-condition tables beside a result folder's reaches table.

Some measures are taken once per participant x condition rather than per movement: a live
study's questionnaires (``questionnaires.parquet``, one row per participant, arbiter, ring and
gamma). The reaches table keeps its one schema; these tables are joined onto its rows when a
result folder is read, so their columns score as ``--measure`` like any reach column (the
condition mean of a constant is the answer itself).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from fittsbench.core.errors import DataError

#: Per-condition tables a result folder may hold, joined in this order.
CONDITION_TABLES = ("questionnaires.parquet",)
#: The columns that identify a condition of a participant.
KEYS = ("participant", "arbiter", "ring", "gamma")


def _keyed(table: pd.DataFrame) -> pd.DataFrame:
    out = table.copy()
    out["participant"] = out["participant"].astype(str)
    out["arbiter"] = out["arbiter"].astype(str)
    out["ring"] = out["ring"].astype(str)
    out["gamma"] = out["gamma"].astype(float).round(6)
    return out


def merge_condition_columns(
    reaches: pd.DataFrame, conditions: pd.DataFrame, source: str
) -> tuple[pd.DataFrame, list[str]]:
    """Join a per-condition table's numeric columns onto every row of its condition.

    Columns the reaches table already has are left as they are. Conditions without a row get
    empty cells (so the ANOVA leaves those participants out, and says so).

    Returns:
        The joined table and the columns added.

    Raises:
        DataError: the table lacks a key column or repeats a condition.
    """
    missing = [k for k in KEYS if k not in conditions.columns]
    if missing:
        raise DataError(
            f"{source}: missing column(s) {missing}; a per-condition table needs {list(KEYS)}"
        )
    if not set(KEYS) <= set(reaches.columns):
        return reaches, []
    cond = _keyed(conditions)
    repeated = cond.duplicated(list(KEYS))
    if repeated.any():
        row = cond.loc[repeated, list(KEYS)].iloc[0].to_dict()
        raise DataError(f"{source}: condition {row} appears more than once")
    added = [
        str(c)
        for c in cond.columns
        if c not in KEYS
        and c not in reaches.columns
        and pd.api.types.is_numeric_dtype(cond[c])
        and not pd.api.types.is_bool_dtype(cond[c])
    ]
    if not added:
        return reaches, []
    # A left merge keeps the reaches' row order; the conditions are unique, so no row repeats.
    joined = _keyed(reaches[list(KEYS)]).merge(cond[[*KEYS, *added]], on=list(KEYS), how="left")
    out = reaches.reset_index(drop=True).copy()
    for c in added:
        out[c] = joined[c].to_numpy()
    return out, added


def read_condition_tables(folder: Path) -> list[tuple[str, pd.DataFrame]]:
    """Every per-condition table ``folder`` holds, by path."""
    tables = []
    for name in CONDITION_TABLES:
        path = folder / name
        if not path.is_file():
            continue
        try:
            tables.append((str(path), pd.read_parquet(path)))
        except (OSError, ValueError) as exc:
            raise DataError(f"{path}: cannot read the per-condition table ({exc})") from exc
    return tables


def with_condition_tables(
    reaches: pd.DataFrame, folder: Path
) -> tuple[pd.DataFrame, list[str], pd.DataFrame | None]:
    """Join every per-condition table of ``folder`` onto its reaches. Returns the joined
    reaches, the columns added, and the per-condition table itself when the folder holds one
    (``None`` otherwise), for the tests of its measures."""
    added: list[str] = []
    tables = read_condition_tables(folder)
    for path, table in tables:
        reaches, new = merge_condition_columns(reaches, table, path)
        added += new
    return reaches, added, tables[0][1] if len(tables) == 1 else None


def condition_rows(conditions: pd.DataFrame | None, measures: Sequence[str]) -> pd.DataFrame | None:
    """A per-condition table as the scoring's blocks read it: keyed like the condition means,
    with its analysis ``group``, and only the ``measures`` it holds (None: no table, or none of
    them). Its rows are the conditions answered, whatever their trials did, so a measure taken
    once per condition keeps every answer (a condition's mean from the reaches would lose the
    answers of a condition whose trials failed)."""
    from fittsbench.analysis.scoring.means import group_labels

    if conditions is None or not len(conditions):
        return None
    held = [m for m in measures if m in conditions.columns and m not in KEYS]
    if not held or not set(KEYS) <= set(conditions.columns):
        return None
    table = _keyed(conditions)
    table = table.assign(group=group_labels(table))
    return table[["group", *KEYS, *held]].reset_index(drop=True)
