"""Arbiter verdicts: several arbiters compared on one design, their differences, a ranking.

The arbiters of a comparison were run on the same synthetic participants with common random
numbers (one result folder holding several arbiters, or folders run on the same scenario and
seed with other arbiters), so the comparison is a within-subject design, and its default
model is the design's own (``paired``, :mod:`.paired_design`): per participant, the adapted
Fitts' law ``MT = a + b1 ID + b2 gamma + b3 gamma ID`` fitted to its cell means under each
arbiter, the differences from the reference taken participant by participant, Student's t
over participants. ``bench/verdict_calibration.py`` checks by simulation that its intervals
cover and its tests hold their level. The study's mixed models (``MT ~ (ID * gamma) *
arbiter`` with participant random effects, :data:`RANDOM_EFFECTS`) remain available; their
fits are checked and refused when broken (:mod:`.verdict_mixed`), and what was used is
recorded.

Failed trials are outcomes (:mod:`.outcomes`): the verdict counts them per arbiter and cell,
tests the success rates paired (McNemar's exact test), analyses time with a stated penalty for
the movements a failed trial did not complete, and ranks an arbiter that failed more cells
behind one that failed fewer, whatever its time.

What a :class:`Verdict` holds:

* ``outcomes``, ``success``: trials run, succeeded and failed per arbiter x cell (failure
  kinds), and the paired test of each arbiter's successes against the reference's;
* ``differences``: each delta with its standard error, t 95 % interval, p-value, effect size
  (d_z), the Holm-adjusted p-value (the family: every delta and every mean-MT difference), the
  smallest difference detectable at 80 % power, ``(t.975 + t.8) * SE``, and with a margin the
  two one-sided tests of equivalence (TOST);
* ``mean_mt``: each arbiter's mean MT over the design's cells and its difference from the
  reference (same columns);
* ``ranking``: arbiters by failed cells, then mean MT, with a bootstrap of the participants
  (probability of being best, mean rank, 95 % intervals), overall and per gamma level;
* ``cells``: paired contrasts of MT per ring x gamma cell, with t intervals, effect sizes,
  paired t-tests, Holm-adjusted p-values (the family: every cell) and, with a margin, TOST.

Everything is deterministic: the rows are sorted before fitting and the bootstrap draws come
from a generator seeded by ``VerdictOptions.seed``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from fittsbench.analysis.outcomes import (
    Penalty,
    normalise_outcomes,
    outcome_table,
    penalised_means,
    success_tests,
)
from fittsbench.analysis.paired_design import (
    PairedData,
    TStat,
    bootstrap_ranking,
    holm,
    paired_array,
    participant_coefficients,
    t_summary,
)
from fittsbench.analysis.scoring.means import condition_means
from fittsbench.analysis.verdict_mixed import fit_checked
from fittsbench.core.errors import DataError

#: Random-effects structures of the verdict model (per participant).
RANDOM_EFFECTS: dict[str, str] = {
    "paired": "each participant's cells paired across arbiters: per-participant differences, "
    "t over participants (the design's own model)",
    "intercept": "a random intercept per participant (the study's model)",
    "intercept+id": "random intercept and ID slope (correlated)",
    "intercept+gamma": "random intercept and gamma slope (correlated)",
    "intercept+gamma+id": "random intercept, gamma and ID slopes (correlated)",
    "intercept+arbiter": "random intercept per participant and per participant x arbiter",
    "intercept+cell": "random intercept per participant and per participant x ring x gamma "
    "cell (the pairing of common random numbers)",
}

#: Two-sided 95 % and one-sided 80 % normal quantiles.
Z_975 = float(stats.norm.ppf(0.975))
Z_80 = float(stats.norm.ppf(0.80))
#: Multiplier of a standard error giving the smallest difference detectable at 80 % power.
MDD_FACTOR = Z_975 + Z_80

TERMS = ("a", "b1", "b2", "b3")
TERM_UNITS = {"a": "s", "b1": "s/bit", "b2": "s", "b3": "s/bit"}
TERM_MEANING = {
    "a": "intercept",
    "b1": "ID slope",
    "b2": "gamma effect",
    "b3": "gamma x ID",
}


@dataclass(frozen=True)
class VerdictOptions:
    """Options of :func:`fit_verdict`.

    Attributes:
        reference: The reference arbiter (default: the first one given).
        random_effects: One of :data:`RANDOM_EFFECTS`.
        margin_s: Equivalence margin for movement-time differences [s] (mean MT, cells,
            delta a, delta b2); ``None``: no TOST.
        margin_s_per_bit: Equivalence margin for slope differences [s/bit] (delta b1, b3).
        bootstrap: Bootstrap draws (resampled participants) for the ranking.
        seed: Seed of the bootstrap.
    """

    reference: str | None = None
    random_effects: str = "paired"
    margin_s: float | None = None
    margin_s_per_bit: float | None = None
    bootstrap: int = 4000
    seed: int = 0

    def __post_init__(self) -> None:
        if self.random_effects not in RANDOM_EFFECTS:
            raise DataError(
                f"random effects {self.random_effects!r} is not valid; valid: "
                f"{', '.join(RANDOM_EFFECTS)}"
            )
        for name in ("margin_s", "margin_s_per_bit"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value > 0):
                raise DataError(f"{name} must be a number > 0, got {value!r}")
        if not 100 <= self.bootstrap <= 1_000_000:
            raise DataError(f"bootstrap must be in [100, 1000000], got {self.bootstrap}")


@dataclass
class Verdict:
    """The comparison of several arbiters (see the module docstring).

    Attributes:
        reference: The reference arbiter.
        arbiters: Every arbiter, the reference first.
        random_effects: The structure used (``paired``, or a mixed model that passed its
            checks); ``options.random_effects`` is the one asked for.
        converged: True (a verdict never rests on a fit that failed its checks).
        model: ``adapted`` (all four terms), ``fitts_line`` (one gamma level), ``gamma_line``
            (one ID level) or ``mean`` (one cell).
        n_participants: Participants (every cell under every arbiter).
        n_observations: Participant x condition x arbiter means analysed.
        ids: ID levels of the design [bits]; gammas: its gamma levels.
        coefficients: Per arbiter, its own a, b1, b2, b3 with intervals.
        differences, mean_mt, ranking, ranking_by_gamma, cells: The tables.
        precision: Per compared arbiter, the smallest detectable delta b3 [s/bit] and
            difference in mean MT [s] at 80 % power.
        notes: Things the reader must know (the failure rule, refused fits, dropped
            participants, ...).
        outcomes: Trials run / succeeded / failed per arbiter x cell (empty: not counted).
        success: The paired test of each arbiter's successes against the reference's.
        fit_attempts: Each mixed-model fit tried and why it was refused or accepted.
        measures: Shared-control measures per arbiter and their paired differences from the
            reference (t intervals, d_z, Holm over the table).
        optimizer: The optimiser of the accepted mixed-model fit ("" for ``paired``).
    """

    reference: str
    arbiters: list[str]
    random_effects: str
    converged: bool
    model: str
    n_participants: int
    n_observations: int
    ids: list[float]
    gammas: list[float]
    residual_variance: float
    coefficients: pd.DataFrame
    differences: pd.DataFrame
    mean_mt: pd.DataFrame
    ranking: pd.DataFrame
    ranking_by_gamma: pd.DataFrame
    cells: pd.DataFrame
    precision: dict[str, dict[str, float]]
    options: VerdictOptions
    notes: list[str] = field(default_factory=list)
    outcomes: pd.DataFrame = field(default_factory=pd.DataFrame)
    success: pd.DataFrame = field(default_factory=pd.DataFrame)
    fit_attempts: list[str] = field(default_factory=list)
    optimizer: str = ""
    measures: pd.DataFrame = field(default_factory=pd.DataFrame)

    # --- output ----------------------------------------------------------------------------

    def model_text(self) -> str:
        """One sentence: the model used, and how it was chosen."""
        if self.random_effects == "paired":
            how = (
                "paired design: per participant, the adapted Fitts' law fitted to its cell means "
                "under each arbiter; differences from the reference taken participant by "
                f"participant; Student's t over participants ({self.n_participants - 1} df)"
            )
        else:
            how = (
                f"mixed model MT ~ (ID * gamma) * arbiter, random effects "
                f"'{self.random_effects}' ({RANDOM_EFFECTS[self.random_effects]}), REML "
                f"({self.optimizer}; every check passed); t with {self.n_participants - 1} df"
            )
        return (
            f"{how}; {self.n_participants} participants paired across arbiters, "
            f"{self.n_observations} condition means ({self.model})"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (NaN as ``None``)."""
        return {
            "reference": self.reference,
            "arbiters": list(self.arbiters),
            "model": self.model_text(),
            "terms": self.model,
            "random_effects": self.random_effects,
            "random_effects_asked": self.options.random_effects,
            "fit_attempts": list(self.fit_attempts),
            "optimizer": self.optimizer,
            "converged": self.converged,
            "n_participants": self.n_participants,
            "n_observations": self.n_observations,
            "ids_bits": self.ids,
            "gammas": self.gammas,
            "residual_variance": _clean(self.residual_variance),
            "options": {
                "random_effects": self.options.random_effects,
                "margin_s": self.options.margin_s,
                "margin_s_per_bit": self.options.margin_s_per_bit,
                "bootstrap": self.options.bootstrap,
                "seed": self.options.seed,
                "holm_family": "differences: every delta and every mean-MT difference; "
                "cells: every cell; success: every compared arbiter",
                "ranking": "fewer failed cells first, then lower mean MT (bootstrap of "
                "participants)",
            },
            "precision": self.precision,
            "outcomes": _records(self.outcomes),
            "success": _records(self.success),
            "coefficients": _records(self.coefficients),
            "differences": _records(self.differences),
            "mean_mt": _records(self.mean_mt),
            "ranking": _records(self.ranking),
            "ranking_by_gamma": _records(self.ranking_by_gamma),
            "cells": _records(self.cells),
            "measures": _records(self.measures),
            "notes": list(self.notes),
        }

    def to_json(self) -> str:
        """The verdict as JSON text (sorted keys, stable across runs)."""
        return json.dumps(self.to_dict(), indent=2, sort_keys=True)

    def verdict_labels(self) -> dict[str, dict[str, str]]:
        """Per compared arbiter and value (a, b1, b2, b3, mean MT): ``higher`` / ``lower``
        (Holm p < .05, by the sign of the difference) or ``n.s.``."""
        out: dict[str, dict[str, str]] = {}
        for row in self.differences.itertuples():
            out.setdefault(row.arbiter, {})[row.term] = _label(row.estimate, row.p_holm)
        for row in self.mean_mt.itertuples():
            if row.arbiter != self.reference:
                out.setdefault(row.arbiter, {})["mean_mt"] = _label(row.diff, row.p_holm)
        return out

    def precision_lines(self) -> list[str]:
        """One sentence per compared arbiter: the differences the run could detect."""
        lines = []
        for arbiter, p in self.precision.items():
            b3 = p.get("b3_s_per_bit")
            b3_text = f"{b3:.3f} s/bit in b3 and " if b3 is not None and math.isfinite(b3) else ""
            lines.append(
                f"{arbiter} vs {self.reference}: with {self.n_participants} participants this "
                f"comparison detects, at 80 % power and two-sided alpha = .05, a difference of "
                f"{b3_text}{p['mean_mt_s']:.3f} s in mean MT ((t.975 + t.8) x SE)."
            )
        return lines

    def outcome_totals(self) -> pd.DataFrame:
        """Trials run, succeeded and failed per arbiter, with the failure kinds."""
        rows = []
        for name in self.arbiters:
            block = self.outcomes[self.outcomes["arbiter"] == name] if len(self.outcomes) else None
            if block is None or block.empty:
                continue
            kinds: dict[str, int] = {}
            for text in block["kinds"]:
                for part in filter(None, str(text).split(", ")):
                    kind, count = part.rsplit(" ", 1)
                    kinds[kind] = kinds.get(kind, 0) + int(count)
            run, ok = int(block["run"].sum()), int(block["ok"].sum())
            rows.append(
                {
                    "arbiter": name,
                    "run": run,
                    "ok": ok,
                    "failed": run - ok,
                    "kinds": ", ".join(f"{k} {v}" for k, v in sorted(kinds.items())),
                }
            )
        return pd.DataFrame(rows, columns=["arbiter", "run", "ok", "failed", "kinds"])

    def outcome_rows(self, p_text: Callable[[Any], str] | None = None) -> list[list[Any]]:
        """Per arbiter: run, succeeded, failed, failure kinds, and the paired test of its
        successes against the reference's (``p_text`` formats its Holm p)."""
        p_text = p_text or _p
        success = self.success.set_index("arbiter") if len(self.success) else None
        rows = []
        for r in self.outcome_totals().itertuples():
            test = "—"
            if success is not None and r.arbiter in success.index:
                s = success.loc[r.arbiter]
                test = (
                    f"{int(s.only_arbiter_failed)} vs {int(s.only_reference_failed)}, "
                    f"p (Holm) {p_text(s.p_holm)}"
                )
            rows.append([r.arbiter, r.run, r.ok, r.failed, r.kinds or "—", test])
        return rows

    def failing_cell_rows(self) -> list[list[Any]]:
        """Per arbiter x cell with a failed trial: ring, gamma, run, failed, kinds."""
        if not len(self.outcomes):
            return []
        failing = self.outcomes[self.outcomes["failed"] > 0]
        return [
            [r.arbiter, r.ring, f"{r.gamma:g}", r.run, r.failed, r.kinds]
            for r in failing.itertuples()
        ]

    def measure_rows(
        self,
        num: Callable[..., str] | None = None,
        p_text: Callable[[Any], str] | None = None,
    ) -> list[list[Any]]:
        """Per arbiter and shared-control measure: its mean and, for a compared arbiter, the
        paired difference, its interval, d_z and Holm p (``num(value, digits)`` and ``p_text``
        format the numbers)."""
        num, p_text = num or _f, p_text or _p
        rows = []
        for r in self.measures.itertuples():
            is_ref = r.arbiter == self.reference
            rows.append(
                [
                    r.arbiter,
                    f"{r.measure} [{r.unit}]",
                    num(r.value),
                    "—" if is_ref else num(r.diff),
                    "—" if is_ref else f"[{num(r.ci_low)}, {num(r.ci_high)}]",
                    "—" if is_ref else num(r.effect_size, 2),
                    "—" if is_ref else p_text(r.p_holm),
                ]
            )
        return rows

    def to_text(self, markdown: bool = False) -> str:
        """The verdict as plain-text (or Markdown) tables."""
        table = _md_table if markdown else _text_table
        out = [
            f"Arbiter verdict: {', '.join(self.arbiters)} (reference {self.reference})",
            f"model: {self.model_text()}",
        ]
        if self.fit_attempts:
            out.append("fits tried: " + "; ".join(self.fit_attempts))
        out += self._outcomes_text(table)
        out += self._differences_text(table)
        out += self._mean_mt_text(table)
        out += self._measures_text(table)
        out += self._ranking_text(table)
        out += self._cells_text(table)
        out += ["", "Precision:"] + [f"- {line}" for line in self.precision_lines()]
        out += [f"note: {n}" for n in self.notes]
        return "\n".join(out)

    def _outcomes_text(self, table: _Table) -> list[str]:
        outcome_rows = self.outcome_rows()
        if not outcome_rows:
            return []
        out = ["", "Trials (failures are outcomes; see the notes for how time counts them):"]
        out.append(table(_OUTCOME_HEADER, outcome_rows))
        failing = self.failing_cell_rows()
        if failing:
            out += ["", table(["arbiter", "ring", "gamma", "run", "failed", "kinds"], failing)]
        return out

    def _differences_text(self, table: _Table) -> list[str]:
        rows = [
            [
                r.arbiter,
                f"delta {r.term} [{TERM_UNITS[r.term]}]",
                _f(r.estimate),
                _ci(r.ci_low, r.ci_high),
                _f(r.effect_size, 2),
                _p(r.p),
                _p(r.p_holm),
                _f(r.mdd),
                _tost(r),
            ]
            for r in self.differences.itertuples()
        ]
        return [
            "",
            "Differences from the reference (arbiter - reference), t 95 % CI, d_z effect size, "
            "Holm over every delta and mean-MT difference:",
            table(_DIFFERENCE_HEADER, rows),
        ]

    def _mean_mt_text(self, table: _Table) -> list[str]:
        rows = []
        for r in self.mean_mt.itertuples():
            is_ref = r.arbiter == self.reference
            rows.append(
                [
                    r.arbiter,
                    _f(r.mean_mt_s),
                    _ci(r.ci_low, r.ci_high),
                    "—" if is_ref else _f(r.diff),
                    "—" if is_ref else _ci(r.diff_ci_low, r.diff_ci_high),
                    "—" if is_ref else _f(r.effect_size, 2),
                    "—" if is_ref else _p(r.p_holm),
                    "—" if is_ref else _tost(r),
                ]
            )
        return ["", "Mean MT over the design's ID x gamma cells:", table(_MEAN_HEADER, rows)]

    def _measures_text(self, table: _Table) -> list[str]:
        if not len(self.measures):
            return []
        header = ["arbiter", "measure", "mean", "diff", "diff 95 % CI", "d_z", "p (Holm)"]
        return [
            "",
            "Shared-control measures (succeeded movements; arbiter - reference, paired by "
            "participant over the cells both succeeded in, t 95 % CI, Holm over the table):",
            table(header, self.measure_rows()),
        ]

    def _ranking_text(self, table: _Table) -> list[str]:
        rows = [
            [
                int(r.rank),
                r.arbiter,
                int(r.failed_cells),
                _f(r.mean_mt_s),
                _ci(r.ci_low, r.ci_high),
                f"{r.p_best:.3f}",
                f"{r.mean_rank:.2f}",
                f"{int(r.rank_low)}-{int(r.rank_high)}",
            ]
            for r in self.ranking.itertuples()
        ]
        out = [
            "",
            "Ranking: fewer failed cells first, then lower mean MT (bootstrap of participants):",
            table(RANKING_HEADER, rows),
        ]
        if len(self.gammas) > 1:
            rows = [
                [f"{r.gamma:g}", r.best, f"{r.p_best:.3f}", r.order]
                for r in self.ranking_by_gamma.itertuples()
            ]
            out += ["", table(["gamma", "best", "P(best)", "order (mean MT)"], rows)]
        return out

    def _cells_text(self, table: _Table) -> list[str]:
        rows = [
            [
                r.arbiter,
                r.ring,
                f"{r.gamma:g}",
                int(r.n),
                _f(r.ref_mt_s),
                _f(r.mt_s),
                _f(r.diff),
                _ci(r.ci_low, r.ci_high),
                _f(r.effect_size, 2),
                _p(r.p_holm),
                _tost(r),
            ]
            for r in self.cells.itertuples()
        ]
        return [
            "",
            "Paired contrasts of MT per ring x gamma cell (arbiter - reference, t 95 % CI):",
            table(_CELL_HEADER, rows),
        ]


_Table = Callable[[Sequence[str], Sequence[Sequence[Any]]], str]
_OUTCOME_HEADER = [
    "arbiter",
    "run",
    "ok",
    "failed",
    "failure kinds",
    "failed only here vs only in reference (McNemar exact)",
]
_DIFFERENCE_HEADER = [
    "arbiter",
    "difference",
    "estimate",
    "95 % CI",
    "d_z",
    "p",
    "p (Holm)",
    "MDD 80 %",
    "TOST",
]
_MEAN_HEADER = [
    "arbiter",
    "mean MT [s]",
    "95 % CI",
    "diff [s]",
    "diff 95 % CI",
    "d_z",
    "p (Holm)",
    "TOST",
]
#: The ranking table's columns (the text and the Markdown reports).
RANKING_HEADER = [
    "rank",
    "arbiter",
    "failed cells",
    "mean MT [s]",
    "95 % CI",
    "P(best)",
    "mean rank",
    "rank 95 %",
]
_CELL_HEADER = [
    "arbiter",
    "ring",
    "gamma",
    "n",
    "ref MT",
    "MT",
    "diff [s]",
    "95 % CI",
    "d_z",
    "p (Holm)",
    "TOST",
]


def _label(estimate: float, p: float) -> str:
    if p is None or not math.isfinite(p) or p >= 0.05:
        return "n.s."
    return "higher" if estimate > 0 else "lower"


def _clean(value: Any) -> Any:
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def _records(frame: pd.DataFrame) -> list[dict[str, Any]]:
    return [{k: _clean(v) for k, v in row.items()} for row in frame.to_dict(orient="records")]


def _f(value: Any, digits: int = 3) -> str:
    try:
        v = float(value)
    except (TypeError, ValueError):
        return "—"
    return f"{v:.{digits}f}" if math.isfinite(v) else "—"


def _ci(low: Any, high: Any) -> str:
    return f"[{_f(low)}, {_f(high)}]"


def _p(p: Any) -> str:
    try:
        v = float(p)
    except (TypeError, ValueError):
        return "—"
    if not math.isfinite(v):
        return "—"
    return "<.001" if v < 0.001 else f"{v:.3f}"


def _tost(row: Any) -> str:
    p = getattr(row, "p_tost", None)
    if p is None or not isinstance(p, float | int) or not math.isfinite(p):
        return "—"
    return f"{'equivalent' if p < 0.05 else 'not shown'} (p {_p(p)})"


def _text_table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    cells = [[str(c) for c in header]] + [[str(c) for c in row] for row in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def _md_table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


# --- statistics -----------------------------------------------------------------------------


def tost_p(estimate: float, se: float, margin: float | None, df: float | None = None) -> float:
    """p-value of the two one-sided tests that the difference lies within +- ``margin`` (normal,
    or Student's t with ``df`` degrees of freedom). An exact zero difference with zero SE is
    equivalent (p = 0)."""
    if margin is None or not math.isfinite(estimate) or not math.isfinite(se):
        return float("nan")
    if se == 0.0:
        return 0.0 if abs(estimate) < margin else 1.0
    dist = stats.norm if df is None else stats.t(df)
    p_low = float(dist.sf((estimate + margin) / se))
    p_high = float(dist.cdf((estimate - margin) / se))
    return max(p_low, p_high)


def _two_sided(estimate: float, se: float, df: float | None = None) -> float:
    if not math.isfinite(se) or not math.isfinite(estimate):
        return float("nan")
    if se == 0.0:
        return 1.0 if estimate == 0.0 else 0.0
    z = abs(estimate) / se
    return float(2 * (stats.norm.sf(z) if df is None else stats.t.sf(z, df)))


def _base_terms(vary_id: bool, vary_gamma: bool) -> tuple[list[str], str]:
    if vary_id and vary_gamma:
        return list(TERMS), "adapted"
    if vary_id:
        return ["a", "b1"], "fitts_line"
    if vary_gamma:
        return ["a", "b2"], "gamma_line"
    return ["a"], "mean"


def _term_values(term: str, ids: np.ndarray, gammas: np.ndarray) -> np.ndarray:
    if term == "a":
        return np.ones_like(ids)
    if term == "b1":
        return ids
    if term == "b2":
        return gammas
    return ids * gammas


def _design(
    ids: np.ndarray, gammas: np.ndarray, arbiter_idx: np.ndarray, terms: list[str], k: int
) -> np.ndarray:
    """Columns: the reference's terms, then each other arbiter's delta terms."""
    base = [_term_values(t, ids, gammas) for t in terms]
    cols = list(base)
    for j in range(1, k):
        indicator = (arbiter_idx == j).astype(float)
        cols += [b * indicator for b in base]
    return np.column_stack(cols)


def _prepare(means: pd.DataFrame, arbiters: Sequence[str]) -> tuple[pd.DataFrame, list[str]]:
    """Rows of the compared arbiters, participants present under every arbiter only."""
    required = {"arbiter", "participant", "ring", "gamma", "id_bits", "mt_s"}
    missing = sorted(required - set(means.columns))
    if missing:
        raise DataError(f"the means lack column(s) {missing}")
    data = means[means["arbiter"].isin(arbiters)].dropna(subset=["mt_s"]).copy()
    data["participant"] = data["participant"].astype(str)
    data["gamma"] = data["gamma"].astype(float).round(6)
    data["ring"] = data["ring"].astype(str)
    notes = []
    per = data.groupby("participant")["arbiter"].nunique()
    keep = per[per == len(arbiters)].index
    dropped = sorted(set(data["participant"]) - set(keep))
    if dropped:
        notes.append(
            f"{len(dropped)} participant(s) without data under every arbiter left out: "
            + ", ".join(dropped[:10])
        )
    data = data[data["participant"].isin(keep)]
    order = {a: i for i, a in enumerate(arbiters)}
    data = data.assign(_a=data["arbiter"].map(order))
    data = data.sort_values(["_a", "participant", "ring", "gamma"], kind="stable")
    return data.reset_index(drop=True), notes


def _t_row(est: float, se: float, df: int) -> dict[str, float]:
    """Interval, test and detectable difference of an estimate with a t reference."""
    tq = float(stats.t.ppf(0.975, df))
    return {
        "estimate": est,
        "se": se,
        "df": df,
        "ci_low": est - tq * se,
        "ci_high": est + tq * se,
        "p": _two_sided(est, se, df),
        "mdd": (tq + float(stats.t.ppf(0.8, df))) * se,
    }


def _stat_row(s: TStat) -> dict[str, float]:
    return {
        "estimate": s.estimate,
        "se": s.se,
        "df": s.df,
        "ci_low": s.ci_low,
        "ci_high": s.ci_high,
        "p": s.p,
        "mdd": s.mdd,
    }


def _ordered_names(
    means: pd.DataFrame, arbiters: Sequence[str] | None, reference: str | None
) -> list[str]:
    """The compared arbiters in order, the reference first."""
    names = (
        list(dict.fromkeys(means["arbiter"].astype(str))) if arbiters is None else list(arbiters)
    )
    if reference is not None:
        if reference not in names:
            raise DataError(f"reference arbiter {reference!r} is not among the arbiters {names}")
        names.remove(reference)
        names.insert(0, reference)
    if len(names) < 2:
        raise DataError(f"a verdict needs at least two arbiters, got {names}")
    return names


def _fit_mixed(
    paired: PairedData, terms: list[str], k: int, options: VerdictOptions, notes: list[str]
) -> tuple[Any, str, list[str]]:
    """The mixed model of the paired design, or ``None`` for the paired analysis; the
    structure used and the optimisers' attempts."""
    if options.random_effects == "paired":
        return None, "paired", []
    kk, nn, mm = paired.y.shape
    arbiter_idx = np.repeat(np.arange(kk), nn * mm)
    groups = np.tile(np.repeat(np.array(paired.participants), mm), kk)
    ids = np.tile(paired.ids, kk * nn)
    gammas = np.tile(paired.gammas, kk * nn)
    y = paired.y.reshape(-1)
    cell_labels = np.tile(np.array([f"{r}|{g:g}" for r, g in paired.cells]), kk * nn)
    x = _design(ids, gammas, arbiter_idx, terms, k)
    spread = float(np.std(y, ddof=1)) if len(y) > 1 else 0.0
    mixed, attempts = fit_checked(
        y, x, groups, ids, gammas, arbiter_idx, options.random_effects, cell_labels, spread
    )
    structure = mixed.structure if mixed is not None else "paired"
    if structure != options.random_effects:
        notes.append(
            f"random effects '{options.random_effects}' refused (every optimiser's fit "
            f"failed a check); the verdict uses '{structure}'"
        )
    return mixed, structure, attempts


class _Estimates:
    """Each arbiter's coefficients, its differences from the reference and its mean MT, from
    the mixed model when there is one, else from the participants' own fits (paired)."""

    def __init__(
        self,
        paired: PairedData,
        mixed: Any,
        terms: list[str],
        names: list[str],
        levels: tuple[list[float], list[float]],
        options: VerdictOptions,
    ) -> None:
        self.mixed, self.terms, self.names, self.options = mixed, terms, names, options
        self.df = len(paired.participants) - 1
        self.beta_pp = participant_coefficients(paired, terms)  # (k, n, terms)
        self.mean_pp = paired.y.mean(axis=2)  # (k, n)
        id_levels, gamma_levels = levels
        self.grid_ids = np.repeat(np.array(id_levels), len(gamma_levels))
        self.grid_gammas = np.tile(np.array(gamma_levels), len(id_levels))

    def _row(self, paired: TStat, v: np.ndarray | None) -> dict[str, float]:
        """The paired statistic, or the mixed model's contrast ``v``."""
        if self.mixed is None or v is None:
            return _stat_row(paired)
        est = float(v @ self.mixed.beta)
        se = math.sqrt(max(float(v @ self.mixed.cov @ v), 0.0))
        return _t_row(est, se, self.df)

    def _unit(self, *indices: int) -> np.ndarray | None:
        if self.mixed is None:
            return None
        vec = np.zeros(len(self.mixed.beta))
        for i in indices:
            vec[i] = 1.0
        return vec

    def _mean_vector(self, j: int, minus: int | None = None) -> np.ndarray | None:
        """The contrast of arbiter ``j``'s mean MT over the grid (less arbiter ``minus``'s)."""
        if self.mixed is None:
            return None
        k, n = len(self.names), len(self.grid_ids)
        vec = _design(self.grid_ids, self.grid_gammas, np.full(n, j), self.terms, k).mean(axis=0)
        if minus is not None:
            other = _design(self.grid_ids, self.grid_gammas, np.full(n, minus), self.terms, k)
            vec = vec - other.mean(axis=0)
        return vec

    def coefficient_rows(self) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
        """Each arbiter's own coefficients, and each other arbiter's difference from the
        reference per term (with its equivalence test)."""
        nt, df = len(self.terms), self.df
        coef_rows: list[dict[str, Any]] = []
        diff_rows: list[dict[str, Any]] = []
        for j, name in enumerate(self.names):
            for t_i, term in enumerate(self.terms):
                cols = (t_i,) if j == 0 else (t_i, j * nt + t_i)
                own = self._row(t_summary(self.beta_pp[j, :, t_i]), self._unit(*cols))
                coef_rows.append({"arbiter": name, "term": term, **own})
                if j == 0:
                    continue
                paired_diff = t_summary(self.beta_pp[j, :, t_i] - self.beta_pp[0, :, t_i])
                row = self._row(paired_diff, self._unit(j * nt + t_i))
                margin = (
                    self.options.margin_s if term in ("a", "b2") else self.options.margin_s_per_bit
                )
                diff_rows.append(
                    {
                        "arbiter": name,
                        "term": term,
                        **row,
                        "effect_size": paired_diff.effect_size,
                        "margin": margin if margin is not None else float("nan"),
                        "p_tost": tost_p(row["estimate"], row["se"], margin, df),
                    }
                )
        return coef_rows, diff_rows

    def mean_rows(self) -> list[dict[str, Any]]:
        """Each arbiter's mean MT over the grid of conditions and its difference from the
        reference's."""
        df, nan = self.df, float("nan")
        rows: list[dict[str, Any]] = []
        for j, name in enumerate(self.names):
            own = self._row(t_summary(self.mean_pp[j]), self._mean_vector(j))
            row: dict[str, Any] = {
                "arbiter": name,
                "mean_mt_s": own["estimate"],
                "se": own["se"],
                "ci_low": own["ci_low"],
                "ci_high": own["ci_high"],
            }
            if j == 0:
                row.update(
                    diff=0.0,
                    diff_se=0.0,
                    diff_ci_low=0.0,
                    diff_ci_high=0.0,
                    df=df,
                    p=nan,
                    effect_size=nan,
                    mdd=nan,
                    p_tost=nan,
                )
            else:
                paired_mean = t_summary(self.mean_pp[j] - self.mean_pp[0])
                d = self._row(paired_mean, self._mean_vector(j, minus=0))
                row.update(
                    diff=d["estimate"],
                    diff_se=d["se"],
                    diff_ci_low=d["ci_low"],
                    diff_ci_high=d["ci_high"],
                    df=df,
                    p=d["p"],
                    effect_size=paired_mean.effect_size,
                    mdd=d["mdd"],
                    p_tost=tost_p(d["estimate"], d["se"], self.options.margin_s, df),
                )
            rows.append(row)
        return rows


def _holm_family(diff_rows: list[dict[str, Any]], mean_rows: list[dict[str, Any]]) -> None:
    """Holm over the whole family: every delta of every arbiter and every mean-MT difference."""
    family = np.array([r["p"] for r in diff_rows] + [r["p"] for r in mean_rows[1:]], float)
    adjusted = holm(family)
    for i, row in enumerate(diff_rows):
        row["p_holm"] = float(adjusted[i])
    mean_rows[0]["p_holm"] = float("nan")
    for i, row in enumerate(mean_rows[1:]):
        row["p_holm"] = float(adjusted[len(diff_rows) + i])


def _rankings(
    paired: PairedData, names: list[str], gamma_levels: list[float], options: VerdictOptions
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Fewer failed cells first, then lower mean MT; a bootstrap of the participants, over all
    conditions and per gamma."""
    rng = np.random.default_rng(np.random.SeedSequence([options.seed, 12]))
    failures = paired.failed.sum(axis=2).astype(float)
    ranking = bootstrap_ranking(failures, paired.y.mean(axis=2), names, options.bootstrap, rng)
    by_gamma = []
    for g in gamma_levels:
        mask = paired.gammas == g
        table = bootstrap_ranking(
            paired.failed[:, :, mask].sum(axis=2).astype(float),
            paired.y[:, :, mask].mean(axis=2),
            names,
            options.bootstrap,
            rng,
        )
        by_gamma.append(
            {
                "gamma": g,
                "best": table["arbiter"].iloc[0],
                "p_best": float(table["p_best"].iloc[0]),
                "order": " < ".join(
                    f"{r.arbiter} ({r.mean_mt_s:.3f} s"
                    + (f", {r.failed_cells} failed" if r.failed_cells else "")
                    + ")"
                    for r in table.itertuples()
                ),
            }
        )
    return ranking, pd.DataFrame(by_gamma)


def _precision(
    diff_rows: list[dict[str, Any]], mean_rows: list[dict[str, Any]]
) -> dict[str, dict[str, float]]:
    """Each arbiter's detectable differences: on b3 and on the mean MT."""
    precision: dict[str, dict[str, float]] = {}
    for drow in diff_rows:
        if drow["term"] == "b3":
            precision.setdefault(drow["arbiter"], {})["b3_s_per_bit"] = float(drow["mdd"])
    for mrow in mean_rows[1:]:
        precision.setdefault(mrow["arbiter"], {})["mean_mt_s"] = float(mrow["mdd"])
    return precision


def _paired_means(
    means: pd.DataFrame, names: list[str]
) -> tuple[pd.DataFrame, PairedData, list[str]]:
    """The means of participants with every cell under every arbiter, as rows and as the
    paired array, and the notes on what was left out."""
    data, notes = _prepare(means, names)
    paired, paired_notes = paired_array(data, names)
    notes += paired_notes
    n = len(paired.participants)
    if n < 2:
        raise DataError(
            f"a verdict needs at least two participants with every cell under every arbiter, "
            f"got {n}"
        )
    data = data[data["participant"].isin(paired.participants)].reset_index(drop=True)
    return data, paired, notes


def _outcome_tables(
    outcomes: pd.DataFrame | None, names: list[str], notes: list[str]
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The success counts per cell and their paired test, or empty tables (and a note)."""
    if outcomes is None:
        notes.append("no trials table given: failures were not counted")
        return pd.DataFrame(), pd.DataFrame()
    return outcome_table(outcomes, names), success_tests(outcomes, names)


def fit_verdict(
    means: pd.DataFrame,
    arbiters: Sequence[str] | None = None,
    options: VerdictOptions | None = None,
    outcomes: pd.DataFrame | None = None,
    failure_rule: str = "",
    measures: pd.DataFrame | None = None,
) -> Verdict:
    """The verdict over participant x condition means of several arbiters.

    Args:
        means: One row per arbiter x participant x ring x gamma with ``arbiter``,
            ``participant``, ``ring``, ``gamma``, ``id_bits`` and ``mt_s`` [s]; an optional
            boolean ``failed`` marks cells of failed trials (their MT penalised,
            :mod:`.outcomes`), which rank an arbiter behind those that failed less.
        arbiters: The arbiters to compare, in order (default: as they first appear); the
            reference is ``options.reference`` or the first.
        options: See :class:`VerdictOptions`.
        outcomes: One row per trial (:func:`fittsbench.analysis.outcomes.normalise_outcomes`):
            the success counts and their paired test. ``None``: failures are not assessed,
            which the verdict says.
        failure_rule: The sentence stating how failed trials entered ``means``.
        measures: Condition means of the shared-control measures (:func:`measure_means`):
            each arbiter's difference from the reference, paired by participant.

    Raises:
        DataError: Fewer than two arbiters or two participants, an unknown reference or
            structure.
    """
    options = options or VerdictOptions()
    names = _ordered_names(means, arbiters, options.reference)
    data, paired, notes = _paired_means(means, names)
    n = len(paired.participants)
    id_levels = sorted(set(np.round(paired.ids, 9)))
    gamma_levels = sorted(set(paired.gammas))
    terms, model_name = _base_terms(len(id_levels) > 1, len(gamma_levels) > 1)
    mixed, structure, attempts = _fit_mixed(paired, terms, len(names), options, notes)
    estimates = _Estimates(paired, mixed, terms, names, (id_levels, gamma_levels), options)
    coef_rows, diff_rows = estimates.coefficient_rows()
    mean_rows = estimates.mean_rows()
    _holm_family(diff_rows, mean_rows)
    ranking, ranking_by_gamma = _rankings(paired, names, gamma_levels, options)
    outcome_cells, success = _outcome_tables(outcomes, names, notes)
    if failure_rule:
        notes.insert(0, failure_rule)
    measure_table = (
        _measure_differences(measures, names, paired.participants)
        if measures is not None
        else pd.DataFrame()
    )
    return Verdict(
        reference=names[0],
        arbiters=names,
        random_effects=structure,
        converged=True,
        model=model_name,
        n_participants=n,
        n_observations=int(paired.y.size),
        ids=[float(v) for v in id_levels],
        gammas=[float(g) for g in gamma_levels],
        residual_variance=mixed.scale if mixed is not None else float("nan"),
        coefficients=pd.DataFrame(coef_rows),
        differences=pd.DataFrame(diff_rows, columns=_DIFF_COLUMNS),
        mean_mt=pd.DataFrame(mean_rows, columns=_MEAN_COLUMNS),
        ranking=ranking,
        ranking_by_gamma=ranking_by_gamma,
        cells=_cell_contrasts(data, names, options.margin_s),
        precision=_precision(diff_rows, mean_rows),
        options=options,
        notes=notes,
        outcomes=outcome_cells,
        success=success,
        fit_attempts=attempts,
        optimizer=mixed.optimizer if mixed is not None else "",
        measures=measure_table,
    )


_DIFF_COLUMNS = [
    "arbiter",
    "term",
    "estimate",
    "se",
    "df",
    "ci_low",
    "ci_high",
    "p",
    "p_holm",
    "effect_size",
    "mdd",
    "margin",
    "p_tost",
]
_MEAN_COLUMNS = [
    "arbiter",
    "mean_mt_s",
    "se",
    "ci_low",
    "ci_high",
    "diff",
    "diff_se",
    "diff_ci_low",
    "diff_ci_high",
    "df",
    "p",
    "p_holm",
    "effect_size",
    "mdd",
    "p_tost",
]


def verdict_measures() -> dict[str, str]:
    """Measures of a run's reaches compared beside time (each arbiter's mean over its cells):
    the table's movement and trial measures marked ``verdict`` -> their units."""
    from fittsbench.analysis.measures import MEASURES

    return {m.name: m.unit for m in MEASURES.of_level("movement", "trial") if m.verdict}


def _measure_differences(
    measures: pd.DataFrame, names: Sequence[str], participants: Sequence[str]
) -> pd.DataFrame:
    """Each arbiter's mean of every measure, and its difference from the reference paired by
    participant and cell (over the cells both have: a failed trial's cell has no movements to
    measure)."""
    data = measures.assign(
        participant=measures["participant"].astype(str),
        ring=measures["ring"].astype(str),
        gamma=measures["gamma"].astype(float).round(6),
    )
    data = data[data["participant"].isin(participants)]
    key = ["participant", "ring", "gamma"]
    rows = []
    for measure, unit in verdict_measures().items():
        if measure not in data.columns or data[measure].isna().all():
            continue
        cells = {
            name: data[data["arbiter"] == name].set_index(key)[measure].dropna() for name in names
        }
        ref = cells[names[0]]
        if ref.empty:
            continue
        for name in names:
            own = cells[name]
            if own.empty:
                continue
            row: dict[str, Any] = {
                "arbiter": name,
                "measure": measure,
                "unit": unit,
                "value": float(own.groupby(level=0).mean().mean()),
            }
            nan = float("nan")
            if name == names[0]:
                row.update(diff=nan, se=nan, ci_low=nan, ci_high=nan, p=nan, effect_size=nan)
            else:
                joined = pd.concat([own.rename("a"), ref.rename("r")], axis=1, join="inner")
                per = (joined["a"] - joined["r"]).groupby(level=0).mean().to_numpy(float)
                stat = t_summary(per) if len(per) else None
                row.update(
                    diff=stat.estimate if stat else nan,
                    se=stat.se if stat else nan,
                    ci_low=stat.ci_low if stat else nan,
                    ci_high=stat.ci_high if stat else nan,
                    p=stat.p if stat else nan,
                    effect_size=stat.effect_size if stat else nan,
                )
            rows.append(row)
    table = pd.DataFrame(rows)
    if table.empty:
        return table
    table["p_holm"] = holm(table["p"].to_numpy(float))
    return table


def measure_means(folder: Path, first_movement: str) -> pd.DataFrame | None:
    """Condition means of :func:`verdict_measures` over the succeeded trials of a result
    folder (``None`` without trajectories).

    The trajectories are read from the trials' parts where the folder has them (a run's
    verdict is computed while ``trajectories.parquet`` is still being written), otherwise from
    ``trajectories.parquet``: the same rows either way.
    """
    from fittsbench.analysis.measures import MOVEMENT_COLUMNS, movement_measures
    from fittsbench.runner.results import read_table, read_trajectory_columns

    reaches = read_table(folder, "reaches.parquet")
    trials = read_table(folder, "trials.parquet") if (folder / "trials.parquet").is_file() else None
    trajectories = read_trajectory_columns(folder, trials, ("trial", *MOVEMENT_COLUMNS))
    if trajectories is None:
        return None
    # a trial measure's value is spread over the trial's movements: its cell mean is the trial's
    enriched = movement_measures(reaches, trajectories, trials)
    present = [m for m in verdict_measures() if m in enriched.columns]
    result = condition_means(enriched, present, first_movement=first_movement, trials=trials)
    return result.means.drop(columns=["arbiter"]).rename(columns={"group": "arbiter"})


def _cell_contrasts(data: pd.DataFrame, names: list[str], margin: float | None) -> pd.DataFrame:
    """Paired differences of MT per ring x gamma cell, arbiter minus reference."""
    ref = data[data["arbiter"] == names[0]].set_index(["ring", "gamma", "participant"])["mt_s"]
    rows = []
    for name in names[1:]:
        other = data[data["arbiter"] == name].set_index(["ring", "gamma", "participant"])["mt_s"]
        joined = pd.concat([ref.rename("ref"), other.rename("mt")], axis=1, join="inner")
        id_of = data.drop_duplicates(["ring"]).set_index("ring")["id_bits"]
        for (ring, gamma), block in joined.groupby(level=[0, 1], sort=False):
            diff = (block["mt"] - block["ref"]).to_numpy(float)
            n = len(diff)
            mean = float(diff.mean())
            sd = float(diff.std(ddof=1)) if n > 1 else float("nan")
            se = sd / math.sqrt(n) if n > 1 else float("nan")
            df = n - 1
            tq = float(stats.t.ppf(0.975, df)) if n > 1 else float("nan")
            rows.append(
                {
                    "arbiter": name,
                    "ring": ring,
                    "id_bits": float(id_of.get(ring, float("nan"))),
                    "gamma": float(gamma),
                    "n": n,
                    "ref_mt_s": float(block["ref"].mean()),
                    "mt_s": float(block["mt"].mean()),
                    "diff": mean,
                    "se": se,
                    "ci_low": mean - tq * se,
                    "ci_high": mean + tq * se,
                    "p": _two_sided(mean, se, df) if n > 1 else float("nan"),
                    "effect_size": (mean / sd if sd > 0 else (0.0 if mean == 0 else float("nan")))
                    if n > 1
                    else float("nan"),
                    "mdd": (float(stats.t.ppf(0.975, df)) + float(stats.t.ppf(0.8, df))) * se
                    if n > 1
                    else float("nan"),
                    "p_tost": tost_p(mean, se, margin, df) if n > 1 else float("nan"),
                }
            )
    cells = pd.DataFrame(rows)
    if cells.empty:
        return cells
    cells = cells.sort_values(["arbiter", "id_bits", "ring", "gamma"], kind="stable")
    cells["arbiter"] = pd.Categorical(cells["arbiter"], names[1:], ordered=True)
    cells = cells.sort_values(["arbiter", "id_bits", "ring", "gamma"], kind="stable")
    cells["arbiter"] = cells["arbiter"].astype(str)
    cells.insert(cells.columns.get_loc("p") + 1, "p_holm", holm(cells["p"].to_numpy()))
    return cells.reset_index(drop=True)


# --- inputs: result folders -----------------------------------------------------------------


def run_means(
    folder: Path, first_movement: str | None = None, penalise: bool = True
) -> tuple[pd.DataFrame, str, pd.DataFrame | None, str]:
    """Participant x condition means of a result folder, failed trials penalised.

    Args:
        folder: A result folder of ``fittsbench run``.
        first_movement: The first-movement rule (default: the scenario's).
        penalise: Add the penalised cells of failed trials (``False``: the succeeded trials'
            cells only, as a comparison with people's data needs).

    Returns:
        The means (``arbiter`` holds the analysis group; ``failed`` marks the cells of failed
        trials, whose MT is penalised, :mod:`fittsbench.analysis.outcomes`), the rule applied,
        the trial outcomes (``None`` without a trials table) and the failure rule's sentence.

    Raises:
        ResultsError / DataError: the folder has no readable reaches table.
    """
    from fittsbench.config.scenario import TaskSpec
    from fittsbench.runner.results import read_manifest, read_table

    manifest = read_manifest(folder)
    task = manifest.get("scenario", {}).get("task", {}) or {}
    rule = first_movement or (task.get("first_movement") or "exclude")
    reaches = read_table(folder, "reaches.parquet")
    trials_path = folder / "trials.parquet"
    trials = read_table(folder, "trials.parquet") if trials_path.is_file() else None
    result = condition_means(reaches, [], first_movement=rule, trials=trials, source=str(folder))
    means = result.means.drop(columns=["arbiter"]).rename(columns={"group": "arbiter"})
    outcomes, failure_rule = None, ""
    if trials is not None and len(trials):
        trials = trials.assign(arbiter=_trial_groups(trials))
        outcomes = normalise_outcomes(trials)
        try:
            spec = TaskSpec.model_validate(task)
            moves = len(spec.visiting_order()) - (1 if rule == "exclude" else 0)
            penalty = Penalty(float(spec.trial_timeout_s), max(moves, 1))
        except (ValueError, TypeError) as err:
            raise DataError(f"{folder}: the manifest's task cannot be read ({err})") from None
        if penalise:
            means = penalised_means(reaches, outcomes, trials, means, penalty, rule)
            failure_rule = penalty.describe()
    # The scenario's order of arbiters (its first is the default reference).
    specs = manifest.get("scenario", {}).get("arbiters") or []
    labels = [str(a.get("label") or a.get("name")) for a in specs if isinstance(a, dict)]
    rank = {label: i for i, label in enumerate(labels)}
    key = means["arbiter"].map(lambda a: (rank.get(str(a).split("+")[0], len(rank)), str(a)))
    means = means.iloc[sorted(range(len(means)), key=lambda i: key.iloc[i])]
    return means.reset_index(drop=True), rule, outcomes, failure_rule


def _trial_groups(trials: pd.DataFrame) -> pd.Series:
    """The analysis group of each trial, as :func:`condition_means` labels its reaches."""
    from fittsbench.analysis.scoring.means import group_labels

    if "human_model" not in trials.columns:
        return trials["arbiter"].astype(str)
    return group_labels(trials)


def combine_means(
    tables: Sequence[tuple[str, pd.DataFrame]],
) -> tuple[pd.DataFrame, list[str], list[str]]:
    """Merge the means of several folders: an arbiter label met twice with the same numbers is
    kept once; with other numbers, each is renamed ``label (folder)``.

    Returns:
        The merged means, the arbiter labels in order of appearance, and notes.
    """
    notes: list[str] = []
    seen: dict[str, pd.DataFrame] = {}
    parts: list[tuple[str, pd.DataFrame]] = []
    order: list[str] = []
    owner: dict[str, str] = {}
    for folder_label, means in tables:
        for arbiter in list(dict.fromkeys(means["arbiter"].astype(str))):
            block = means[means["arbiter"] == arbiter]
            key = block.sort_values(["participant", "ring", "gamma"])[
                ["participant", "ring", "gamma", "mt_s"]
            ].reset_index(drop=True)
            if arbiter in seen:
                if seen[arbiter].equals(key):
                    notes.append(
                        f"{arbiter}: identical in {owner[arbiter]} and {folder_label}; used once"
                    )
                    continue
                label = f"{arbiter} ({folder_label})"
                if arbiter in order:  # rename the first one too
                    first = f"{arbiter} ({owner[arbiter]})"
                    order[order.index(arbiter)] = first
                    for i, (p_label, p) in enumerate(parts):
                        if p_label == arbiter:
                            parts[i] = (first, p.assign(arbiter=first))
                notes.append(f"{arbiter}: different results in two folders; labelled by folder")
            else:
                label = arbiter
                seen[arbiter] = key
                owner[arbiter] = folder_label
            order.append(label)
            parts.append((label, block.assign(arbiter=label)))
    merged = pd.concat([p for _, p in parts], ignore_index=True) if parts else pd.DataFrame()
    return merged, order, notes


def summary_rows(verdict: Verdict) -> list[dict[str, Any]]:
    """One row per compared arbiter and value: the compact table of a seed-stability check."""
    labels = verdict.verdict_labels()
    rows = []
    for row in verdict.differences.itertuples():
        rows.append(
            {
                "arbiter": row.arbiter,
                "value": f"delta {row.term}",
                "estimate": float(row.estimate),
                "ci_low": float(row.ci_low),
                "ci_high": float(row.ci_high),
                "p_holm": float(row.p_holm),
                "verdict": labels[row.arbiter][row.term],
            }
        )
    for row in verdict.mean_mt.itertuples():
        if row.arbiter == verdict.reference:
            continue
        rows.append(
            {
                "arbiter": row.arbiter,
                "value": "delta mean MT",
                "estimate": float(row.diff),
                "ci_low": float(row.diff_ci_low),
                "ci_high": float(row.diff_ci_high),
                "p_holm": float(row.p_holm),
                "verdict": labels[row.arbiter]["mean_mt"],
            }
        )
    return rows


def verdict_from_folders(
    folders: Sequence[Path],
    options: VerdictOptions | None = None,
    labels: Mapping[Path, str] | None = None,
) -> tuple[Verdict, pd.DataFrame]:
    """The verdict over every arbiter of ``folders`` (checked by the caller to share a
    scenario apart from the arbiters, and a seed). Returns the verdict and the merged means."""
    tables, outcome_tables, rules, measure_tables = [], [], [], []
    for folder in folders:
        means, first_movement, outcomes, rule = run_means(Path(folder))
        label = (labels or {}).get(folder, Path(folder).name or str(folder))
        tables.append((label, means))
        outcome_tables.append((label, outcomes))
        rules.append(rule)
        measure_tables.append((label, measure_means(Path(folder), first_movement)))
    merged, order, notes = combine_means(tables)
    outcomes = _merge_by_label(outcome_tables, merged, order)
    measures = _merge_by_label(measure_tables, merged, order)
    verdict = fit_verdict(
        merged, order, options, outcomes, rules[0] if rules else "", measures=measures
    )
    verdict.notes[:0] = notes
    return verdict, merged


def _merge_by_label(
    tables: Sequence[tuple[str, pd.DataFrame | None]], merged: pd.DataFrame, order: list[str]
) -> pd.DataFrame | None:
    """The outcome tables of several folders under the labels :func:`combine_means` gave."""
    if any(t is None for _, t in tables):
        return None
    parts: list[pd.DataFrame] = []
    for label, table in tables:
        assert table is not None
        for arbiter in dict.fromkeys(table["arbiter"]):
            name = arbiter if arbiter in order else f"{arbiter} ({label})"
            if name in order and not any((p["arbiter"] == name).any() for p in parts):
                parts.append(table[table["arbiter"] == arbiter].assign(arbiter=name))
    return pd.concat(parts, ignore_index=True) if parts else None
