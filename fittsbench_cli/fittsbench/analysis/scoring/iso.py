"""ISO 9241-411 effective width, effective ID and throughput (mean of means).

``We = k * SD(end-point deviation along the task axis)`` with ``k = 4.133`` (ISO's rounding of
``sqrt(2*pi*e)``), ``Ae`` = mean actual movement amplitude, ``IDe = log2(Ae/We + 1)`` and
``TPe = IDe / MT`` per participant x condition; the throughput reported is the mean over
participants of each participant's mean over conditions. The error rate is the share of
movements whose end point lies outside the target circle.

A reach rule that ends a movement as soon as the commanded point enters the target (the study's
``"command"`` rule) gives no end-point spread, so no throughput can be computed; callers say so
instead of printing a number.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from fittsbench.core.fitts import shannon_id

#: ISO 9241-411's constant for the effective width.
K_ISO = 4.133
#: The exact constant sqrt(2*pi*e) of the entropy of a normal distribution.
K_EXACT = math.sqrt(2.0 * math.pi * math.e)

ENDPOINT_COLUMNS = ("endpoint_along_m", "actual_amplitude_m")


def effective_width(sd_along: float, k: float = K_ISO) -> float:
    """Effective width ``We = k * SD`` (same unit as ``sd_along``)."""
    return k * sd_along


def effective_id(amplitude: float, width: float) -> float:
    """Effective index of difficulty ``IDe = log2(Ae/We + 1)`` [bits] (the Shannon ID of the
    effective amplitude and width, :func:`fittsbench.core.fitts.shannon_id`)."""
    return shannon_id(float(amplitude), float(width))


def throughput(ide_bits: float, mt_s: float) -> float:
    """Throughput ``IDe / MT`` [bits/s]."""
    return ide_bits / mt_s


@dataclass(frozen=True)
class IsoResult:
    """Effective throughput of one arbiter, or the reason it cannot be computed.

    Attributes:
        throughput_bps: Mean-of-means TPe [bits/s], ``None`` when unavailable.
        effective_id_bits: Mean IDe over participant x condition cells [bits].
        effective_width_m: Mean We over cells [m].
        error_rate: Share of movements ending outside the target (``None`` if unknown).
        reason: Why no throughput was computed ("" when it was).
        cells: Per participant x condition table (``participant, ring, gamma, We_m, Ae_m,
            IDe_bits, mt_s, TPe_bps, error_rate``).
    """

    throughput_bps: float | None
    effective_id_bits: float | None
    effective_width_m: float | None
    error_rate: float | None
    reason: str
    cells: pd.DataFrame


def _unavailable(reason: str) -> IsoResult:
    return IsoResult(None, None, None, None, reason, pd.DataFrame())


def iso_throughput(
    movements: pd.DataFrame, *, reach_rule: str = "command", k: float = K_ISO
) -> IsoResult:
    """ISO 9241-411 throughput of one group's movements.

    Args:
        movements: Scored movements (first movements already handled) with ``participant,
            ring, gamma, mt_s, width_m, endpoint_along_m, actual_amplitude_m`` and optionally
            ``endpoint_across_m``.
        reach_rule: ``"command"`` means the trial ends when the commanded point enters the
            target, which leaves no end-point spread.
        k: Effective-width constant (:data:`K_ISO` by default).

    Returns:
        An :class:`IsoResult`.
    """
    if reach_rule == "command":
        return _unavailable(
            "the reach rule is 'command' (a target counts as reached when the commanded "
            "position enters it), so every movement ends on the target's edge: there is no "
            "end-point spread, hence no effective width or throughput"
        )
    missing = [c for c in ENDPOINT_COLUMNS if c not in movements.columns]
    if missing:
        return _unavailable(f"the table has no end-point columns {missing}")
    data = movements.dropna(subset=list(ENDPOINT_COLUMNS) + ["mt_s"])
    if data.empty:
        return _unavailable("no movement has an end point")
    rows = []
    for (participant, ring, gamma), cell in data.groupby(["participant", "ring", "gamma"]):
        sd = (
            float(np.std(cell["endpoint_along_m"].to_numpy(float), ddof=1))
            if len(cell) > 1
            else 0.0
        )
        if sd <= 0:
            continue
        we = effective_width(sd, k)
        ae = float(cell["actual_amplitude_m"].mean())
        ide = effective_id(ae, we)
        mt = float(cell["mt_s"].mean())
        err = np.nan
        if "width_m" in cell.columns and cell["width_m"].notna().all():
            across = cell["endpoint_across_m"] if "endpoint_across_m" in cell.columns else 0.0
            dist = np.hypot(cell["endpoint_along_m"], across)
            err = float(np.mean(dist > cell["width_m"] / 2.0))
        rows.append(
            {
                "participant": participant,
                "ring": ring,
                "gamma": float(gamma),
                "We_m": we,
                "Ae_m": ae,
                "IDe_bits": ide,
                "mt_s": mt,
                "TPe_bps": throughput(ide, mt),
                "error_rate": err,
            }
        )
    if not rows:
        return _unavailable("the end points have no spread in any condition")
    cells = pd.DataFrame(rows)
    tp = float(cells.groupby("participant")["TPe_bps"].mean().mean())
    err_rate = float(cells["error_rate"].mean()) if cells["error_rate"].notna().any() else None
    return IsoResult(
        throughput_bps=tp,
        effective_id_bits=float(cells["IDe_bits"].mean()),
        effective_width_m=float(cells["We_m"].mean()),
        error_rate=err_rate,
        reason="",
        cells=cells,
    )
