"""Learning across sessions or blocks: does movement time change from one block to the next?

A lab that runs several sessions or blocks per participant gives them in a ``block`` column.
Conditions may be spread unevenly over blocks, so each movement time is first taken relative to
its condition: ``MT - mean MT of its (ring, gamma) cell`` over every participant and block (plus
the grand mean, to stay in seconds). Per block: the mean of these adjusted times over
participants, with the SE over participants. The learning effect is each participant's
least-squares slope of their adjusted block means on the block's position (1, 2, ...), and a
one-sample t-test of those slopes against 0 (negative: faster with practice).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

LEARNING_COLUMNS = ["arbiter", "block", "position", "n_participants", "n_rows", "mean_mt_s", "se_s"]


@dataclass(frozen=True)
class Learning:
    """Movement time per block and the trend over blocks of one group.

    Attributes:
        blocks: Rows with :data:`LEARNING_COLUMNS`.
        slope_s_per_block: Mean over participants of their slopes [s per block].
        se: Its standard error [s per block].
        t, df, p: One-sample t-test of the slopes against 0.
        n_participants: Participants with at least two blocks.
        note: Why no trend was tested ("" when it was).
    """

    blocks: pd.DataFrame
    slope_s_per_block: float
    se: float
    t: float
    df: float
    p: float
    n_participants: int
    note: str = ""

    def as_dict(self) -> dict:
        """JSON form (without the per-block table)."""
        return {
            "slope_s_per_block": self.slope_s_per_block,
            "se": self.se,
            "t": self.t,
            "df": self.df,
            "p": self.p,
            "n_participants": self.n_participants,
            "note": self.note,
        }


def _order(values: pd.Series) -> list:
    levels = list(pd.unique(values.dropna()))
    numeric = pd.to_numeric(pd.Series(levels), errors="coerce")
    if numeric.notna().all():
        return [lev for _, lev in sorted(zip(numeric, levels, strict=True), key=lambda x: x[0])]
    return sorted(levels, key=str)


def learning_effects(movements: pd.DataFrame, group: str, measure: str = "mt_s") -> Learning:
    """Movement time per block and the learning trend of one group's scored rows."""
    data = movements[["participant", "ring", "gamma", "block", measure]].dropna()
    order = _order(data["block"])
    position = {lev: i + 1 for i, lev in enumerate(order)}
    data = data.assign(position=data["block"].map(position))
    cell_mean = data.groupby(["ring", "gamma"])[measure].transform("mean")
    data = data.assign(adjusted=data[measure] - cell_mean + float(data[measure].mean()))
    per = (
        data.groupby(["participant", "position"])
        .agg(adjusted=("adjusted", "mean"), n_rows=(measure, "size"))
        .reset_index()
    )
    rows = []
    for lev in order:
        sub = per[per["position"] == position[lev]]
        n = len(sub)
        rows.append(
            {
                "arbiter": group,
                "block": str(lev),
                "position": position[lev],
                "n_participants": n,
                "n_rows": int(sub["n_rows"].sum()),
                "mean_mt_s": float(sub["adjusted"].mean()) if n else np.nan,
                "se_s": float(sub["adjusted"].std(ddof=1) / np.sqrt(n)) if n > 1 else np.nan,
            }
        )
    blocks = pd.DataFrame(rows, columns=LEARNING_COLUMNS)
    slopes = []
    for _, sub in per.groupby("participant"):
        if sub["position"].nunique() >= 2:
            slopes.append(float(np.polyfit(sub["position"], sub["adjusted"], 1)[0]))
    nan = float("nan")
    if len(order) < 2:
        return Learning(blocks, nan, nan, nan, nan, nan, len(slopes), "a single block")
    if len(slopes) < 2:
        return Learning(
            blocks,
            nan,
            nan,
            nan,
            nan,
            nan,
            len(slopes),
            "fewer than two participants with two blocks",
        )
    values = np.array(slopes)
    mean, se = float(values.mean()), float(values.std(ddof=1) / np.sqrt(len(values)))
    if se == 0:
        return Learning(blocks, mean, 0.0, nan, nan, nan, len(values), "every slope is the same")
    t = mean / se
    df = float(len(values) - 1)
    return Learning(blocks, mean, se, t, df, float(2 * stats.t.sf(abs(t), df)), len(values))
