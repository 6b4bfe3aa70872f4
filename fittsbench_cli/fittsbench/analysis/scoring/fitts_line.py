"""Classical Fitts lines MT = a + b*ID and the effective ID under assistance.

The line per (arbiter, gamma) is fitted, as Fitts-law studies report it, on the condition
means: one point per ring (the mean over participants of their condition means), so ``r2`` is
the share of the variance of condition means that ID explains. Per-participant lines (fitted on
that participant's own condition means at gamma = 0) give the **effective ID under assistance**:
the ID that, on the participant's unassisted line, would produce the movement time observed
under assistance, ``IDeff = (MT - a_p) / b_p``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

#: Per-participant slopes at or below this value [s/bit] cannot be inverted meaningfully.
MIN_SLOPE_S_PER_BIT = 1e-6


@dataclass(frozen=True)
class FittsLine:
    """A least-squares line MT = a + b*ID.

    Attributes:
        a: Intercept [s].
        b: Slope [s/bit].
        r2: Coefficient of determination (NaN with fewer than 3 distinct points).
        n_points: Points fitted.
    """

    a: float
    b: float
    r2: float
    n_points: int


def fit_line(id_bits: np.ndarray, mt_s: np.ndarray) -> FittsLine:
    """Least-squares Fitts line through ``(id_bits, mt_s)``; NaN slope for a single ID."""
    x = np.asarray(id_bits, dtype=float)
    y = np.asarray(mt_s, dtype=float)
    keep = np.isfinite(x) & np.isfinite(y)
    x, y = x[keep], y[keep]
    n = len(x)
    if n == 0:
        return FittsLine(float("nan"), float("nan"), float("nan"), 0)
    if np.ptp(x) == 0:
        return FittsLine(float(np.mean(y)), float("nan"), float("nan"), n)
    b, a = np.polyfit(x, y, 1)
    fitted = a + b * x
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum((y - fitted) ** 2)) / ss_tot if ss_tot > 0 and n > 2 else float("nan")
    if ss_tot > 0 and n == 2:
        r2 = 1.0
    return FittsLine(float(a), float(b), r2, n)


def fitts_lines(means: pd.DataFrame, measure: str = "mt_s") -> pd.DataFrame:
    """Fitts line per group and gamma on the per-ring means over participants.

    Args:
        means: Condition means (``group, participant, ring, gamma, id_bits, measure``).
        measure: Movement-time column [s].

    Returns:
        Columns ``arbiter, gamma, a, b, r2, n_points, n_participants`` (``arbiter`` holds the
        analysis group label).
    """
    rows = []
    for (group, gamma), block in means.groupby(["group", "gamma"], sort=True):
        per_ring = block.groupby("ring").agg(id_bits=("id_bits", "first"), mt=(measure, "mean"))
        line = fit_line(per_ring["id_bits"].to_numpy(), per_ring["mt"].to_numpy())
        rows.append(
            {
                "arbiter": group,
                "gamma": float(gamma),
                "a": line.a,
                "b": line.b,
                "r2": line.r2,
                "n_points": line.n_points,
                "n_participants": int(block["participant"].nunique()),
            }
        )
    return pd.DataFrame(
        rows, columns=["arbiter", "gamma", "a", "b", "r2", "n_points", "n_participants"]
    )


def participant_lines(
    means: pd.DataFrame, measure: str = "mt_s", gamma: float = 0.0
) -> pd.DataFrame:
    """Each participant's own Fitts line at one autonomy level (default: no autonomy).

    Returns:
        Columns ``group, participant, a, b, r2, n_points``.
    """
    rows = []
    block = means[np.isclose(means["gamma"].astype(float), gamma)]
    for (group, participant), sub in block.groupby(["group", "participant"], sort=True):
        line = fit_line(sub["id_bits"].to_numpy(), sub[measure].to_numpy())
        rows.append(
            {
                "group": group,
                "participant": participant,
                "a": line.a,
                "b": line.b,
                "r2": line.r2,
                "n_points": line.n_points,
            }
        )
    return pd.DataFrame(rows, columns=["group", "participant", "a", "b", "r2", "n_points"])


def effective_id(means: pd.DataFrame, measure: str = "mt_s") -> pd.Series:
    """Effective ID under assistance of every condition mean [bits].

    MT is inverted through the participant's gamma = 0 line; NaN where the participant has no
    gamma = 0 line with a positive slope.
    """
    lines = participant_lines(means, measure).set_index(["group", "participant"])
    keys = pd.MultiIndex.from_frame(means[["group", "participant"]])
    a = lines["a"].reindex(keys).to_numpy()
    b = lines["b"].reindex(keys).to_numpy()
    b = np.asarray(b, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        value = (means[measure].to_numpy(float) - a) / b
        value[~(b > MIN_SLOPE_S_PER_BIT)] = np.nan  # also where b is NaN (no line)
    return pd.Series(value, index=means.index, name="effective_id_bits")
