"""Arbiter verdicts: one mixed model over several arbiters, their differences, a ranking.

The arbiters of a comparison were run on the same synthetic participants with common random
numbers (one result folder holding several arbiters, or folders run on the same scenario and
seed with other arbiters), so the comparison is a within-subject design. One model is fitted
to the participant x condition means of every arbiter at once,

    MT ~ (ID * gamma) * arbiter    + participant random effects,

with treatment coding against a reference arbiter: the reference's own a, b1, b2, b3 and, for
every other arbiter k, delta a_k, delta b1_k, delta b2_k, delta b3_k (its coefficient minus
the reference's). One random-effects structure is used for every arbiter
(:data:`RANDOM_EFFECTS`; ``intercept``, the default, is the study's model), and it is recorded
with the fit; it is never changed silently (a non-converged fit is flagged).

What a :class:`Verdict` holds:

* ``differences``: each delta with its Wald standard error, 95 % interval, p-value,
  Holm-adjusted p-value (the family: every delta of the table), the smallest difference the
  run could detect at 80 % power, ``(z_.975 + z_.8) * SE``, and, with a margin, the two
  one-sided tests of equivalence (TOST);
* ``mean_mt``: each arbiter's predicted MT averaged over the design's ID x gamma cells, and
  its difference from the reference (same columns as ``differences``);
* ``ranking``: arbiters by predicted mean MT (lower is better) with the uncertainty of a
  parametric bootstrap from the fixed effects' covariance (probability of being best, mean
  rank, 95 % intervals), overall and per gamma level;
* ``cells``: paired contrasts of MT per ring x gamma cell (arbiter minus reference, paired by
  participant), with t intervals, paired t-tests, Holm-adjusted p-values (the family: every
  cell of the table) and, with a margin, TOST.

Everything is deterministic: the rows are sorted before fitting and the bootstrap draws come
from a generator seeded by ``VerdictOptions.seed``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from fittsbench.analysis.scoring.adapted_fitts import best_reml_fit
from fittsbench.analysis.scoring.means import condition_means
from fittsbench.core.errors import DataError
from scipy import stats
from statsmodels.regression.mixed_linear_model import MixedLM, VCSpec

#: Random-effects structures of the verdict model (per participant).
RANDOM_EFFECTS: dict[str, str] = {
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
        bootstrap: Parametric bootstrap draws for the ranking.
        seed: Seed of the bootstrap.
    """

    reference: str | None = None
    random_effects: str = "intercept"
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
        random_effects: The structure used.
        converged: Whether the fit converged.
        model: ``adapted`` (all four terms), ``fitts_line`` (one gamma level), ``gamma_line``
            (one ID level) or ``mean`` (one cell).
        n_participants: Participants (common to every arbiter).
        n_observations: Participant x condition x arbiter means fitted.
        ids: ID levels of the design [bits]; gammas: its gamma levels.
        coefficients: Per arbiter, its own a, b1, b2, b3 (reference + delta) with intervals.
        differences, mean_mt, ranking, ranking_by_gamma, cells: The tables.
        precision: Per compared arbiter, the smallest detectable delta b3 [s/bit] and
            difference in mean MT [s] at 80 % power.
        notes: Things the reader must know (non-convergence, dropped participants, ...).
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

    # --- output ----------------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (NaN as ``None``)."""
        return {
            "reference": self.reference,
            "arbiters": list(self.arbiters),
            "model": "MT ~ (ID * gamma) * arbiter, participant random effects (REML)",
            "terms": self.model,
            "random_effects": self.random_effects,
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
                "holm_family": "every row of a table (differences; cells)",
            },
            "precision": self.precision,
            "coefficients": _records(self.coefficients),
            "differences": _records(self.differences),
            "mean_mt": _records(self.mean_mt),
            "ranking": _records(self.ranking),
            "ranking_by_gamma": _records(self.ranking_by_gamma),
            "cells": _records(self.cells),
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
                out.setdefault(row.arbiter, {})["mean_mt"] = _label(row.diff, row.p)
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
                f"{b3_text}{p['mean_mt_s']:.3f} s in mean MT ((z.975 + z.8) x SE)."
            )
        return lines

    def to_text(self, markdown: bool = False) -> str:
        """The verdict as plain-text (or Markdown) tables."""
        table = _md_table if markdown else _text_table
        out = [
            f"Arbiter verdict: {', '.join(self.arbiters)} (reference {self.reference})",
            (
                f"model: MT ~ (ID * gamma) * arbiter ({self.model}), random effects "
                f"'{self.random_effects}' ({RANDOM_EFFECTS[self.random_effects]}), REML; "
                f"{self.n_participants} participants paired across arbiters, "
                f"{self.n_observations} condition means; converged: "
                f"{'yes' if self.converged else 'NO'}"
            ),
            "",
            "Differences from the reference (arbiter - reference), Wald 95 % CI, Holm over the table:",
        ]
        rows = []
        for r in self.differences.itertuples():
            rows.append(
                [
                    r.arbiter,
                    f"delta {r.term} [{TERM_UNITS[r.term]}]",
                    _f(r.estimate),
                    _ci(r.ci_low, r.ci_high),
                    _p(r.p),
                    _p(r.p_holm),
                    _f(r.mdd),
                    _tost(r),
                ]
            )
        out.append(
            table(
                [
                    "arbiter",
                    "difference",
                    "estimate",
                    "95 % CI",
                    "p",
                    "p (Holm)",
                    "MDD 80 %",
                    "TOST",
                ],
                rows,
            )
        )
        out += ["", "Predicted mean MT over the design's ID x gamma cells:"]
        rows = []
        for r in self.mean_mt.itertuples():
            rows.append(
                [
                    r.arbiter,
                    _f(r.mean_mt_s),
                    _ci(r.ci_low, r.ci_high),
                    "—" if r.arbiter == self.reference else _f(r.diff),
                    "—" if r.arbiter == self.reference else _ci(r.diff_ci_low, r.diff_ci_high),
                    "—" if r.arbiter == self.reference else _p(r.p),
                    "—" if r.arbiter == self.reference else _tost(r),
                ]
            )
        out.append(
            table(
                ["arbiter", "mean MT [s]", "95 % CI", "diff [s]", "diff 95 % CI", "p", "TOST"],
                rows,
            )
        )
        out += ["", "Ranking by predicted mean MT (parametric bootstrap of the fixed effects):"]
        rows = [
            [
                int(r.rank),
                r.arbiter,
                _f(r.mean_mt_s),
                _ci(r.ci_low, r.ci_high),
                f"{r.p_best:.3f}",
                f"{r.mean_rank:.2f}",
                f"{int(r.rank_low)}-{int(r.rank_high)}",
            ]
            for r in self.ranking.itertuples()
        ]
        out.append(
            table(
                ["rank", "arbiter", "mean MT [s]", "95 % CI", "P(best)", "mean rank", "rank 95 %"],
                rows,
            )
        )
        if len(self.gammas) > 1:
            rows = [
                [f"{r.gamma:g}", r.best, f"{r.p_best:.3f}", r.order]
                for r in self.ranking_by_gamma.itertuples()
            ]
            out += ["", table(["gamma", "best", "P(best)", "order (predicted MT)"], rows)]
        out += [
            "",
            "Paired contrasts of MT per ring x gamma cell (arbiter - reference, t 95 % CI):",
        ]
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
                _p(r.p_holm),
                _tost(r),
            ]
            for r in self.cells.itertuples()
        ]
        out.append(
            table(
                [
                    "arbiter",
                    "ring",
                    "gamma",
                    "n",
                    "ref MT",
                    "MT",
                    "diff [s]",
                    "95 % CI",
                    "p (Holm)",
                    "TOST",
                ],
                rows,
            )
        )
        out += ["", "Precision:"] + [f"- {line}" for line in self.precision_lines()]
        out += [f"note: {n}" for n in self.notes]
        return "\n".join(out)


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


def holm(pvalues: Sequence[float]) -> np.ndarray:
    """Holm-Bonferroni adjusted p-values (NaN entries stay NaN and do not count)."""
    p = np.asarray(pvalues, dtype=float)
    out = np.full_like(p, np.nan)
    valid = np.flatnonzero(np.isfinite(p))
    m = len(valid)
    if m == 0:
        return out
    order = valid[np.argsort(p[valid], kind="stable")]
    running = 0.0
    for rank, idx in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p[idx]))
        out[idx] = running
    return out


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


def _fit_mixed(
    y: np.ndarray,
    x: np.ndarray,
    groups: np.ndarray,
    ids: np.ndarray,
    gammas: np.ndarray,
    arbiter_idx: np.ndarray,
    structure: str,
    cells: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, float, bool, str]:
    """Fixed effects, their covariance, the residual variance, convergence and a problem note."""
    ones = np.ones_like(y)
    vc = None
    if structure == "intercept":
        z = ones[:, None]
    elif structure == "intercept+id":
        z = np.column_stack([ones, ids])
    elif structure == "intercept+gamma":
        z = np.column_stack([ones, gammas])
    elif structure == "intercept+gamma+id":
        z = np.column_stack([ones, gammas, ids])
    else:  # participant x arbiter, or participant x cell, intercepts as a variance component
        z = ones[:, None]
        level = arbiter_idx if structure == "intercept+arbiter" else cells
        names = np.unique(level)
        mats, colnames = [], []
        for g in np.unique(groups):  # MixedLM's group order: sorted labels
            rows = groups == g
            mats.append(np.column_stack([(level[rows] == v).astype(float) for v in names]))
            colnames.append([f"v{i}" for i in range(len(names))])
        vc = VCSpec([structure.split("+")[1]], [colnames], [mats])
    model = MixedLM(y, x, groups, exog_re=z, exog_vc=vc)
    best, best_messages = best_reml_fit(model)
    if best is None:
        raise DataError(f"the verdict model with random effects '{structure}' could not be fitted")
    k_fe = x.shape[1]
    beta = np.asarray(best.fe_params, dtype=float)
    cov = np.asarray(best.cov_params(), dtype=float)[:k_fe, :k_fe]
    problem = ""
    if not best.converged:
        problem = "did not converge"
    elif any("not positive definite" in m for m in best_messages) or not np.all(
        np.isfinite(np.diag(cov))
    ):
        problem = "Hessian not positive definite (standard errors unreliable)"
    return beta, cov, float(best.scale), bool(best.converged), problem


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


def fit_verdict(
    means: pd.DataFrame,
    arbiters: Sequence[str] | None = None,
    options: VerdictOptions | None = None,
) -> Verdict:
    """Fit the verdict model to participant x condition means of several arbiters.

    Args:
        means: One row per arbiter x participant x ring x gamma with ``arbiter``,
            ``participant``, ``ring``, ``gamma``, ``id_bits`` and ``mt_s`` [s].
        arbiters: The arbiters to compare, in order (default: as they first appear); the
            reference is ``options.reference`` or the first.
        options: See :class:`VerdictOptions`.

    Raises:
        DataError: Fewer than two arbiters or two participants, an unknown reference or
            structure, or a model that cannot be fitted.
    """
    options = options or VerdictOptions()
    names = (
        list(dict.fromkeys(means["arbiter"].astype(str))) if arbiters is None else list(arbiters)
    )
    if options.reference is not None:
        if options.reference not in names:
            raise DataError(
                f"reference arbiter {options.reference!r} is not among the arbiters {names}"
            )
        names.remove(options.reference)
        names.insert(0, options.reference)
    if len(names) < 2:
        raise DataError(f"a verdict needs at least two arbiters, got {names}")
    data, notes = _prepare(means, names)
    n_participants = int(data["participant"].nunique())
    if n_participants < 2:
        raise DataError(
            f"a verdict needs at least two participants with data under every arbiter, got "
            f"{n_participants}"
        )
    k = len(names)
    reference = names[0]
    ids = data["id_bits"].to_numpy(float)
    gammas = data["gamma"].to_numpy(float)
    arbiter_idx = data["_a"].to_numpy(int)
    groups = data["participant"].to_numpy(str)
    y = data["mt_s"].to_numpy(float)
    id_levels = sorted(set(np.round(ids, 9)))
    gamma_levels = sorted(set(gammas))
    terms, model_name = _base_terms(len(id_levels) > 1, len(gamma_levels) > 1)
    x = _design(ids, gammas, arbiter_idx, terms, k)
    cells = (data["ring"] + "|" + data["gamma"].map(lambda g: f"{g:g}")).to_numpy(str)
    beta, cov, scale, converged, problem = _fit_mixed(
        y, x, groups, ids, gammas, arbiter_idx, options.random_effects, cells
    )
    if problem:
        notes.append(
            f"random effects '{options.random_effects}': {problem}; the structure was kept "
            "(choose another with --random-effects)"
        )
    nt = len(terms)

    def contrast(vec: np.ndarray) -> tuple[float, float]:
        est = float(vec @ beta)
        var = float(vec @ cov @ vec)
        return est, math.sqrt(max(var, 0.0))

    # Each arbiter's own coefficients, and the deltas.
    coef_rows, diff_rows = [], []
    for j, name in enumerate(names):
        for t_i, term in enumerate(terms):
            vec = np.zeros(len(beta))
            vec[t_i] = 1.0
            if j > 0:
                vec[j * nt + t_i] = 1.0
            est, se = contrast(vec)
            coef_rows.append(
                {
                    "arbiter": name,
                    "term": term,
                    "estimate": est,
                    "se": se,
                    "ci_low": est - Z_975 * se,
                    "ci_high": est + Z_975 * se,
                }
            )
            if j == 0:
                continue
            dvec = np.zeros(len(beta))
            dvec[j * nt + t_i] = 1.0
            d, dse = contrast(dvec)
            margin = options.margin_s if term in ("a", "b2") else options.margin_s_per_bit
            diff_rows.append(
                {
                    "arbiter": name,
                    "term": term,
                    "estimate": d,
                    "se": dse,
                    "ci_low": d - Z_975 * dse,
                    "ci_high": d + Z_975 * dse,
                    "p": _two_sided(d, dse),
                    "mdd": MDD_FACTOR * dse,
                    "margin": margin if margin is not None else float("nan"),
                    "p_tost": tost_p(d, dse, margin),
                }
            )
    differences = pd.DataFrame(diff_rows)
    differences.insert(7, "p_holm", holm(differences["p"].to_numpy()))
    coefficients = pd.DataFrame(coef_rows)

    # Predicted MT averaged over the design's cells (every ID x gamma level).
    grid_ids = np.repeat(np.array(id_levels), len(gamma_levels))
    grid_gammas = np.tile(np.array(gamma_levels), len(id_levels))

    def mean_vector(j: int, cell_ids: np.ndarray, cell_gammas: np.ndarray) -> np.ndarray:
        rows = _design(cell_ids, cell_gammas, np.full(len(cell_ids), j), terms, k)
        return rows.mean(axis=0)

    vectors = [mean_vector(j, grid_ids, grid_gammas) for j in range(k)]
    mean_rows = []
    for j, name in enumerate(names):
        est, se = contrast(vectors[j])
        row: dict[str, Any] = {
            "arbiter": name,
            "mean_mt_s": est,
            "se": se,
            "ci_low": est - Z_975 * se,
            "ci_high": est + Z_975 * se,
        }
        if j == 0:
            row.update(
                diff=0.0,
                diff_se=0.0,
                diff_ci_low=0.0,
                diff_ci_high=0.0,
                p=float("nan"),
                mdd=float("nan"),
                p_tost=float("nan"),
            )
        else:
            d, dse = contrast(vectors[j] - vectors[0])
            row.update(
                diff=d,
                diff_se=dse,
                diff_ci_low=d - Z_975 * dse,
                diff_ci_high=d + Z_975 * dse,
                p=_two_sided(d, dse),
                mdd=MDD_FACTOR * dse,
                p_tost=tost_p(d, dse, options.margin_s),
            )
        mean_rows.append(row)
    mean_mt = pd.DataFrame(mean_rows)

    # Ranking: parametric bootstrap of the fixed effects.
    rng = np.random.default_rng(np.random.SeedSequence([options.seed, 12]))
    draws = _mvn_draws(rng, beta, cov, options.bootstrap)
    pred = draws @ np.array(vectors).T  # (B, k)
    ranks = _ranks(pred)
    ranking = pd.DataFrame(
        {
            "arbiter": names,
            "mean_mt_s": [float(v @ beta) for v in vectors],
            "ci_low": np.percentile(pred, 2.5, axis=0),
            "ci_high": np.percentile(pred, 97.5, axis=0),
            "p_best": (ranks == 1).mean(axis=0),
            "mean_rank": ranks.mean(axis=0),
            "rank_low": np.percentile(ranks, 2.5, axis=0, method="lower"),
            "rank_high": np.percentile(ranks, 97.5, axis=0, method="higher"),
        }
    )
    ranking = ranking.sort_values(["mean_mt_s", "arbiter"], kind="stable").reset_index(drop=True)
    ranking.insert(0, "rank", np.arange(1, k + 1))
    by_gamma = []
    for g in gamma_levels:
        cell_ids = np.array(id_levels)
        vecs = [mean_vector(j, cell_ids, np.full(len(cell_ids), g)) for j in range(k)]
        pg = draws @ np.array(vecs).T
        point = np.array([float(v @ beta) for v in vecs])
        best = int(np.argmin(point))
        order = sorted(range(k), key=lambda j: (point[j], names[j]))
        by_gamma.append(
            {
                "gamma": g,
                "best": names[best],
                "p_best": float((_ranks(pg)[:, best] == 1).mean()),
                "order": " < ".join(f"{names[j]} ({point[j]:.3f} s)" for j in order),
            }
        )
    ranking_by_gamma = pd.DataFrame(by_gamma)

    cells = _cell_contrasts(data, names, options.margin_s)
    precision: dict[str, dict[str, float]] = {}
    for row in diff_rows:
        if row["term"] == "b3":
            precision.setdefault(row["arbiter"], {})["b3_s_per_bit"] = row["mdd"]
    for row in mean_rows[1:]:
        precision.setdefault(row["arbiter"], {})["mean_mt_s"] = row["mdd"]
    return Verdict(
        reference=reference,
        arbiters=names,
        random_effects=options.random_effects,
        converged=converged,
        model=model_name,
        n_participants=n_participants,
        n_observations=len(data),
        ids=[float(v) for v in id_levels],
        gammas=[float(g) for g in gamma_levels],
        residual_variance=scale,
        coefficients=coefficients,
        differences=differences,
        mean_mt=mean_mt,
        ranking=ranking,
        ranking_by_gamma=ranking_by_gamma,
        cells=cells,
        precision={a: {k2: float(v) for k2, v in p.items()} for a, p in precision.items()},
        options=options,
        notes=notes,
    )


def _mvn_draws(rng: np.random.Generator, mean: np.ndarray, cov: np.ndarray, n: int) -> np.ndarray:
    """Multivariate normal draws through the eigen-decomposition (tolerates a singular cov)."""
    sym = 0.5 * (cov + cov.T)
    values, vectors = np.linalg.eigh(sym)
    root = vectors * np.sqrt(np.clip(values, 0.0, None))
    return mean + rng.standard_normal((n, len(mean))) @ root.T


def _ranks(pred: np.ndarray) -> np.ndarray:
    """Rank (1 = lowest MT) of each column in every row; ties share the lower rank."""
    return (pred[:, None, :] < pred[:, :, None]).sum(axis=2) + 1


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


def run_means(folder: Path, first_movement: str | None = None) -> tuple[pd.DataFrame, str]:
    """Participant x condition means of a result folder's reaches (failed trials dropped).

    Args:
        folder: A result folder of ``fittsbench run``.
        first_movement: The first-movement rule (default: the scenario's).

    Returns:
        The means (``arbiter`` holds the analysis group) and the rule applied.

    Raises:
        ResultsError / DataError: the folder has no readable reaches table.
    """
    from fittsbench.runner.results import read_manifest, read_table

    manifest = read_manifest(folder)
    rule = first_movement or (
        manifest.get("scenario", {}).get("task", {}).get("first_movement") or "exclude"
    )
    reaches = read_table(folder, "reaches.parquet")
    trials_path = folder / "trials.parquet"
    trials = read_table(folder, "trials.parquet") if trials_path.is_file() else None
    result = condition_means(reaches, [], first_movement=rule, trials=trials, source=str(folder))
    means = result.means.drop(columns=["arbiter"]).rename(columns={"group": "arbiter"})
    # The scenario's order of arbiters (its first is the default reference).
    specs = manifest.get("scenario", {}).get("arbiters") or []
    labels = [str(a.get("label") or a.get("name")) for a in specs if isinstance(a, dict)]
    rank = {label: i for i, label in enumerate(labels)}
    key = means["arbiter"].map(lambda a: (rank.get(str(a).split("+")[0], len(rank)), str(a)))
    means = means.iloc[sorted(range(len(means)), key=lambda i: key.iloc[i])]
    return means.reset_index(drop=True), rule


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
                "p_holm": float(row.p),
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
    tables = []
    for folder in folders:
        means, _ = run_means(Path(folder))
        tables.append(((labels or {}).get(folder, Path(folder).name or str(folder)), means))
    merged, order, notes = combine_means(tables)
    verdict = fit_verdict(merged, order, options)
    verdict.notes[:0] = notes
    return verdict, merged
