"""Trial outcomes of a comparison: successes and failures per arbiter and cell, their test, and
the movement times with failures penalised.

A failed trial is an outcome, not a gap. Dropping it makes an arbiter that gives up on hard
movements look fast, so a comparison:

* counts, per arbiter x ring x gamma cell, the trials run, succeeded and failed, with the
  failure kinds (``timeout``, ``ik``, ``unstable``, ``numerical``, ``error``: the part of the
  reason before its first colon);
* tests each arbiter's success against the reference's with an exact paired test: the trials
  are paired by participant and condition (common random numbers), and McNemar's exact test
  asks whether the discordant pairs (one arbiter succeeded where the other failed) split
  evenly (a two-sided binomial test on them, Holm over the arbiters);
* analyses time with a **stated penalty**: each scored movement that a failed trial did not
  complete counts the trial time-out (``task.trial_timeout_s``), the longest the trial could
  have taken; the completed movements of the trial keep their own times. The cell mean is
  then over the movements the trial asks for, as for a trial that succeeded.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from fittsbench.analysis.paired_design import holm
from fittsbench.core.errors import DataError

#: Columns of a trial-outcome table (one row per trial).
OUTCOME_COLUMNS = ("arbiter", "participant", "ring", "id_bits", "gamma", "status", "reason")


@dataclass(frozen=True)
class Penalty:
    """The rule applied to the movements of a failed trial.

    Attributes:
        timeout_s: Movement time a movement the trial did not complete counts [s].
        scored_movements: Movements of a trial that count toward its cell mean (after the
            first-movement rule).
    """

    timeout_s: float
    scored_movements: int

    def describe(self) -> str:
        """One sentence for the verdict's notes."""
        return (
            f"time is analysed with failures penalised: each of a failed trial's "
            f"{self.scored_movements} scored movements it did not complete counts the trial "
            f"time-out, {self.timeout_s:g} s (its completed movements keep their times)"
        )


def failure_kind(reason: object) -> str:
    """The kind of a failure reason: the text before its first colon (``timeout``, ``ik``,
    ``unstable``, ``numerical``, ``error``), or ``other``."""
    text = str(reason or "").strip()
    head = text.split(":", 1)[0].strip()
    return head if head and len(head) <= 20 and " " not in head else "other"


def normalise_outcomes(trials: pd.DataFrame) -> pd.DataFrame:
    """The outcome columns of a trials table, typed as the verdict's means are."""
    missing = [c for c in OUTCOME_COLUMNS if c not in trials.columns]
    if missing:
        raise DataError(f"the trials table lacks column(s) {missing}")
    out = trials[list(OUTCOME_COLUMNS)].copy()
    out["participant"] = out["participant"].astype(str)
    out["ring"] = out["ring"].astype(str)
    out["gamma"] = out["gamma"].astype(float).round(6)
    out["status"] = out["status"].astype(str)
    out["reason"] = out["reason"].fillna("").astype(str)
    return out


def outcome_table(outcomes: pd.DataFrame, names: Sequence[str]) -> pd.DataFrame:
    """Trials run, succeeded and failed per arbiter x ring x gamma, with the failure kinds.

    Returns:
        Columns ``arbiter, ring, id_bits, gamma, run, ok, failed, failure_rate, kinds``
        (``kinds``: ``"timeout 3, ik 1"``), the arbiters in ``names`` order, the cells by ID.
    """
    rows = []
    for name in names:
        block = outcomes[outcomes["arbiter"] == name]
        for (ring, gamma), cell in block.groupby(["ring", "gamma"], sort=False):
            failed = cell[cell["status"] != "ok"]
            kinds = failed["reason"].map(failure_kind).value_counts()
            rows.append(
                {
                    "arbiter": name,
                    "ring": ring,
                    "id_bits": float(cell["id_bits"].iloc[0]),
                    "gamma": float(gamma),
                    "run": len(cell),
                    "ok": int((cell["status"] == "ok").sum()),
                    "failed": len(failed),
                    "failure_rate": len(failed) / len(cell),
                    "kinds": ", ".join(f"{k} {int(n)}" for k, n in sorted(kinds.items())),
                }
            )
    table = pd.DataFrame(
        rows,
        columns=[
            "arbiter",
            "ring",
            "id_bits",
            "gamma",
            "run",
            "ok",
            "failed",
            "failure_rate",
            "kinds",
        ],
    )
    if table.empty:
        return table
    table["_a"] = table["arbiter"].map({n: i for i, n in enumerate(names)})
    table = table.sort_values(["_a", "id_bits", "ring", "gamma"], kind="stable")
    return table.drop(columns="_a").reset_index(drop=True)


def success_tests(outcomes: pd.DataFrame, names: Sequence[str]) -> pd.DataFrame:
    """Each arbiter's successes against the reference's (``names[0]``): McNemar's exact test
    on the trials paired by participant, ring and gamma.

    Returns:
        One row per compared arbiter: ``arbiter, pairs, run, failed, ref_failed,
        only_arbiter_failed, only_reference_failed, p, p_holm``.
    """
    key = ["participant", "ring", "gamma"]
    ref = outcomes[outcomes["arbiter"] == names[0]].set_index(key)["status"]
    rows = []
    for name in names[1:]:
        other = outcomes[outcomes["arbiter"] == name].set_index(key)["status"]
        joined = pd.concat([ref.rename("ref"), other.rename("arb")], axis=1, join="inner")
        ref_ok = joined["ref"] == "ok"
        arb_ok = joined["arb"] == "ok"
        only_arb = int((ref_ok & ~arb_ok).sum())
        only_ref = int((~ref_ok & arb_ok).sum())
        discordant = only_arb + only_ref
        p = float(stats.binomtest(only_arb, discordant, 0.5).pvalue) if discordant else 1.0
        rows.append(
            {
                "arbiter": name,
                "pairs": len(joined),
                "run": int((outcomes["arbiter"] == name).sum()),
                "failed": int((~arb_ok).sum()),
                "ref_failed": int((~ref_ok).sum()),
                "only_arbiter_failed": only_arb,
                "only_reference_failed": only_ref,
                "p": p,
            }
        )
    table = pd.DataFrame(
        rows,
        columns=[
            "arbiter",
            "pairs",
            "run",
            "failed",
            "ref_failed",
            "only_arbiter_failed",
            "only_reference_failed",
            "p",
        ],
    )
    table["p_holm"] = holm(table["p"].to_numpy(float)) if len(table) else []
    return table


def penalised_means(
    reaches: pd.DataFrame,
    outcomes: pd.DataFrame,
    trials: pd.DataFrame,
    means: pd.DataFrame,
    penalty: Penalty,
    first_movement: str,
) -> pd.DataFrame:
    """``means`` (cells of succeeded trials) completed with the cells of failed trials, whose
    movement time is penalised (:class:`Penalty`); a ``failed`` column marks them.

    Args:
        reaches: Every movement of the run, failed trials' included.
        outcomes: :func:`normalise_outcomes` of ``trials``.
        trials: The run's trials table (``trial`` numbers of the failed ones).
        means: Condition means of the succeeded trials (``arbiter``, ``participant``, ``ring``,
            ``gamma``, ``id_bits``, ``mt_s``, ...).
        penalty: The stated rule.
        first_movement: ``exclude`` drops the first movement of a trial from its cell.
    """
    means = means.assign(failed=False)
    failed = trials[trials["status"].astype(str) != "ok"]
    if failed.empty:
        return means
    rows = []
    reach_by_trial = {t: block for t, block in reaches.groupby("trial")}
    for index, trial in failed.iterrows():
        outcome = outcomes.loc[index]
        done = reach_by_trial.get(trial["trial"], reaches.iloc[0:0])
        if first_movement == "exclude" and "excluded" in done.columns:
            done = done[~done["excluded"].fillna(False).astype(bool)]
        completed = done["mt_s"].to_numpy(float)[: penalty.scored_movements]
        missing = penalty.scored_movements - len(completed)
        mt = (completed.sum() + missing * penalty.timeout_s) / penalty.scored_movements
        rows.append(
            {
                "arbiter": outcome["arbiter"],
                "participant": outcome["participant"],
                "ring": outcome["ring"],
                "gamma": outcome["gamma"],
                "id_bits": float(outcome["id_bits"]),
                "radius_m": float(trial.get("radius_m", math.nan)),
                "width_m": float(trial.get("width_m", math.nan)),
                "mt_s": float(mt),
                "n_rows": int(len(completed)),
                "failed": True,
            }
        )
    extra = pd.DataFrame(rows)
    key = ["arbiter", "participant", "ring", "gamma"]
    # A cell is one trial in fittsbench's designs; where a cell also holds succeeded trials
    # (repeated conditions), the failed trial's penalised mean joins them weighted by trials.
    merged = pd.concat([means, extra], ignore_index=True)
    merged["participant"] = merged["participant"].astype(str)
    if merged.duplicated(key).any():
        agg = {c: "first" for c in merged.columns if c not in key}
        agg.update(mt_s="mean", failed="max", n_rows="sum")
        merged = merged.groupby(key, sort=False).agg(agg).reset_index()
    return merged


def failure_counts(
    data: pd.DataFrame, names: Sequence[str], participants: Sequence[str]
) -> np.ndarray:
    """Failed cells per arbiter x participant (``data`` has a boolean ``failed`` column)."""
    counts = np.zeros((len(names), len(participants)))
    if "failed" not in data.columns:
        return counts
    pos = {p: i for i, p in enumerate(participants)}
    for j, name in enumerate(names):
        block = data[(data["arbiter"] == name) & data["failed"].astype(bool)]
        for p, n in block.groupby("participant").size().items():
            if p in pos:
                counts[j, pos[p]] = n
    return counts
