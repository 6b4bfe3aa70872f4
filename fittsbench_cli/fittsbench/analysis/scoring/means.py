"""Per participant x condition means, the unit every statistic of the study is computed on.

The first-movement rule is an explicit argument: the study's text drops the first movement of
each trial, but the means behind its published figures average all 8 movements.
"""

from __future__ import annotations

import difflib
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from fittsbench.core.counts import MAX_SCORED_PARTICIPANTS
from fittsbench.core.errors import DataError
from fittsbench.core.fitts import GAMMA_DECIMALS

FIRST_MOVEMENT_RULES = ("exclude", "include")

#: Columns identifying one condition mean.
CELL_KEYS = ["group", "participant", "ring", "gamma"]


@dataclass(frozen=True)
class MeansResult:
    """Condition means and the bookkeeping the report states.

    Attributes:
        means: One row per group x participant x ring x gamma with ``radius_m``, ``width_m``,
            ``id_bits``, ``n_rows`` (rows averaged) and one column per measure.
        first_movement: The rule applied (``"exclude"`` or ``"include"``).
        n_rows_in: Rows of the input table.
        n_rows_used: Rows left after dropping failed trials and, if asked, first movements.
        n_failed_trials: Trials dropped because their status was not ``"ok"``.
        groups: Group labels (arbiter, or ``arbiter+human_model`` when an arbiter was run
            with several human models).
    """

    means: pd.DataFrame
    first_movement: str
    n_rows_in: int
    n_rows_used: int
    n_failed_trials: int
    groups: tuple[str, ...]


def group_labels(table: pd.DataFrame) -> pd.Series:
    """Analysis group of each row: the arbiter, qualified by the human model when needed."""
    arbiter = table["arbiter"].astype(str)
    if "human_model" not in table.columns:
        return arbiter
    human = table["human_model"].astype(str)
    per_arbiter = human.groupby(arbiter).nunique()
    several = arbiter.map(per_arbiter) > 1
    return arbiter.where(~several, arbiter + "+" + human)


def check_measures(table: pd.DataFrame, measures: Sequence[str], source: str) -> list[str]:
    """Return ``measures`` as a list after checking each is a numeric column of ``table``."""
    numeric = [
        str(c)
        for c in table.columns
        if pd.api.types.is_numeric_dtype(table[c]) and not pd.api.types.is_bool_dtype(table[c])
    ]
    bad = [m for m in measures if m not in numeric]
    if bad:
        hints = []
        for m in bad:
            close = difflib.get_close_matches(m, numeric, n=1, cutoff=0.6)
            if m in table.columns:
                hints.append(f"{m!r} is not numeric")
            elif close:
                hints.append(f"did you mean {close[0]!r} for {m!r}?")
        hint = f" ({'; '.join(hints)})" if hints else ""
        raise DataError(
            f"{source}: measure(s) {bad} are not numeric columns of the table{hint}; "
            f"valid measures are {numeric}"
        )
    if not measures:
        raise DataError(f"{source}: no measure to score; pass at least one, e.g. mt_s")
    return list(dict.fromkeys(measures))


def condition_means(
    reaches: pd.DataFrame,
    measures: Sequence[str],
    *,
    first_movement: str = "exclude",
    trials: pd.DataFrame | None = None,
    source: str = "reaches table",
) -> MeansResult:
    """Average each measure per group x participant x ring x gamma.

    Args:
        reaches: Reaches-schema table (one row per movement, or already per condition).
        measures: Numeric columns to average; ``mt_s`` is always included.
        first_movement: ``"exclude"`` drops rows flagged ``excluded`` (the first movement of
            each trial) before averaging; ``"include"`` keeps every movement.
        trials: Optional trials table; only reaches of trials whose ``status`` is ``"ok"`` are
            used.
        source: Name of the input for error messages.

    Returns:
        A :class:`MeansResult`.

    Raises:
        DataError: Missing columns, an unknown rule, or an ID that varies within a ring.
    """
    if first_movement not in FIRST_MOVEMENT_RULES:
        raise DataError(
            f"first-movement rule {first_movement!r} is not valid; use one of "
            f"{list(FIRST_MOVEMENT_RULES)}"
        )
    required = ["arbiter", "participant", "ring", "gamma", "id_bits", "mt_s"]
    missing = [c for c in required if c not in reaches.columns]
    if missing:
        raise DataError(f"{source}: missing column(s) {missing}; scoring needs {required}")
    measures = check_measures(reaches, ["mt_s", *measures], source)
    table = reaches.copy()
    n_in = len(table)

    table, n_failed = _ok_trials_only(table, trials, source)
    if first_movement == "exclude" and "excluded" in table.columns:
        flags = table["excluded"].fillna(False).astype(bool)
        table = table[~flags]

    table = table.assign(group=group_labels(table), ring=table["ring"].astype(str))
    table["gamma"] = table["gamma"].astype(float).round(GAMMA_DECIMALS)
    table = table.assign(**{c: np.nan for c in ("radius_m", "width_m") if c not in table})

    spread = table.groupby(["group", "ring"])["id_bits"].agg(lambda s: s.max() - s.min())
    if (spread > 1e-6).any():
        bad = spread[spread > 1e-6].index.tolist()
        raise DataError(f"{source}: id_bits varies within ring(s) {bad}; one ID per ring expected")

    if table.empty:
        raise DataError(
            f"{source}: no rows left to score after dropping failed trials and first movements"
        )
    check_scorable(table, source)
    means = _cell_means(table, measures)
    return MeansResult(
        means=means,
        first_movement=first_movement,
        n_rows_in=n_in,
        n_rows_used=len(table),
        n_failed_trials=n_failed,
        groups=tuple(sorted(means["group"].unique())),
    )


def _ok_trials_only(
    table: pd.DataFrame, trials: pd.DataFrame | None, source: str
) -> tuple[pd.DataFrame, int]:
    """The rows of the trials whose status is ``"ok"`` (every row without a trials table),
    and how many trials were not."""
    if trials is None or not len(trials):
        return table, 0
    if "trial" not in table.columns or not {"trial", "status"} <= set(trials.columns):
        raise DataError(
            f"{source}: to drop failed trials the reaches table needs a 'trial' column and "
            "the trials table 'trial' and 'status' columns"
        )
    ok = set(trials.loc[trials["status"].astype(str) == "ok", "trial"])
    n_failed = int((trials["status"].astype(str) != "ok").sum())
    return table[table["trial"].isin(ok)], n_failed


def _cell_means(table: pd.DataFrame, measures: Sequence[str]) -> pd.DataFrame:
    """One row per cell (:data:`CELL_KEYS`): its arbiter, ring geometry and ID, the rows it
    averages (``n_rows``) and each measure's mean."""
    agg: dict[str, tuple[str, str]] = {
        "arbiter": ("arbiter", "first"),
        "radius_m": ("radius_m", "first"),
        "width_m": ("width_m", "first"),
        "id_bits": ("id_bits", "first"),
        "n_rows": ("mt_s", "size"),
    }
    agg.update({m: (m, "mean") for m in measures})
    return table.groupby(CELL_KEYS, sort=True).agg(**agg).reset_index()


def check_scorable(table: pd.DataFrame, source: str) -> None:
    """Refuse a table scoring cannot use or cannot finish in bounded time: movement times
    (:func:`check_movement_times`) and participants per arbiter (``MAX_SCORED_PARTICIPANTS``).

    Raises:
        DataError: naming the column or the arbiter, the figure and the limit.
    """
    check_movement_times(table["mt_s"], source)
    counts = table.groupby("group")["participant"].nunique()
    if len(counts) and counts.max() > MAX_SCORED_PARTICIPANTS:
        raise DataError(
            f"{source}: {counts.idxmax()!s} has {int(counts.max()):,} participants; the limit is "
            f"{MAX_SCORED_PARTICIPANTS:,} per arbiter (the mixed model's time grows with them: "
            "about 100 s at 1,000); score a subset of the participants"
        )


def check_movement_times(mt: pd.Series, source: str) -> None:
    """Refuse movement times no fit can use: infinite or not above zero (a sign or unit error),
    or none finite at all (an empty cell is missing data; a table of them is nothing).

    Raises:
        DataError: naming the column, how many rows and the first bad value.
    """
    values = pd.to_numeric(mt, errors="coerce").to_numpy(dtype=float)
    finite = np.isfinite(values)
    if not finite.any():
        raise DataError(
            f"{source}: column mt_s has no finite value in its {len(values):,} row(s) "
            f"(first: {float(values[0])!r}); valid: movement times > 0 s"
        )
    bad = (np.isinf(values)) | (finite & (values <= 0.0))
    if bad.any():
        raise DataError(
            f"{source}: column mt_s has {int(bad.sum()):,} value(s) infinite or not above 0 "
            f"(first: {float(values[bad][0])!r}, row {mt.index[bad][0]}); "
            "valid: movement times > 0 s (an empty cell is read as missing)"
        )


def gamma_key(gamma: float) -> str:
    """JSON key of an autonomy level, e.g. ``0.4`` -> ``"0.4"``."""
    return f"{float(gamma):.6g}" if float(gamma) != int(gamma) else f"{float(gamma):.1f}"
