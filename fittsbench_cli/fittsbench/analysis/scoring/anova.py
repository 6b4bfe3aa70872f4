"""Two-way repeated-measures ANOVA ring x gamma, normality checks and post-hoc tests.

As the study ran them: a two-way within-subject ANOVA on the participant x condition means;
Mauchly's test per effect, and where it rejects sphericity (p < 0.05) the Greenhouse-Geisser
correction, i.e. degrees of freedom multiplied by epsilon and the p-value taken from the
corrected F distribution; generalized eta squared (Bakeman 2005). ``df_num``/``df_den`` in the
table are the degrees of freedom actually used for ``p``. Post-hoc: paired t-tests between every
pair of levels of one factor **within each level of the other**, Holm-corrected within that
level (the family of one ``group_by`` in the study). Shapiro-Wilk per ring x gamma cell.

The ANOVA is computed from orthonormal contrasts of each participant's cell means (the
multivariate form of the univariate test): for an effect with ``d`` contrasts, ``T = Y C``
(participants x d), ``SS = n |mean(T)|^2``, ``SS_error`` the sum of squared deviations of ``T``
from its mean, ``F = (SS/d) / (SS_error/(d(n-1)))``; with ``S`` the covariance of ``T``, the
Greenhouse-Geisser epsilon is ``tr(S)^2 / (d tr(S^2))``, Huynh-Feldt's
``(n d eps_GG - 2) / (d (n - 1 - d eps_GG))`` (at most 1, as R's car and afex give it), and
Mauchly's ``W = det(S) / (tr(S)/d)^d``. The same numbers as pingouin's ``rm_anova`` (and R's
``afex``/``rstatix``), but defined for every design a lab runs: one factor (a single gamma level
or a single ring), two levels, fewer participants than contrasts (Mauchly's test undefined: the
GG correction is applied, the conservative choice; the row's ``note`` says so).

Columns of ``anova.csv`` (pingouin's names where pingouin has the quantity, see
``docs/scoring.md`` for rstatix's): ``SS``, ``SS_error``, ``MS``, ``MS_error``, ``ddof1``,
``ddof2`` (uncorrected df), ``F``, ``p_unc``, ``p_GG_corr``, ``p_HF_corr``, ``W_spher``,
``sphericity`` (Mauchly not rejected), ``eps_HF``; and fittsbench's ``epsilon`` (GG, pingouin's
``eps``), ``sphericity_p`` (pingouin's ``p_spher``), ``ges`` (pingouin's ``ng2``), ``corrected``,
``df_num``, ``df_den`` and ``p`` (what was used), ``note``.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
import pandas as pd
import pingouin as pg
from scipy import linalg, stats

#: Mauchly p-value below which sphericity is rejected and the GG correction applied.
SPHERICITY_ALPHA = 0.05

ANOVA_COLUMNS = [
    "arbiter",
    "measure",
    "effect",
    "df_num",
    "df_den",
    "F",
    "p",
    "ges",
    "epsilon",
    "sphericity_p",
    "corrected",
    "SS",
    "SS_error",
    "MS",
    "MS_error",
    "ddof1",
    "ddof2",
    "p_unc",
    "p_GG_corr",
    "p_HF_corr",
    "eps_HF",
    "W_spher",
    "sphericity",
    "note",
]

POSTHOC_COLUMNS = [
    "arbiter",
    "measure",
    "factor",
    "within",
    "level",
    "a",
    "b",
    "n",
    "mean_a",
    "mean_b",
    "mean_diff",
    "t",
    "df",
    "p_unc",
    "p_holm",
    "cohen_dz",
    "note",
]

NORMALITY_COLUMNS = ["arbiter", "measure", "ring", "gamma", "n", "W", "p", "normal", "note"]


def complete_cases(block: pd.DataFrame, measure: str, factors: list[str]) -> pd.DataFrame:
    """Keep participants with a finite value in every cell of ``factors`` (listwise deletion)."""
    block = block[np.isfinite(block[measure].astype(float))]
    n_cells = int(np.prod([block[f].nunique() for f in factors])) if len(block) else 0
    counts = block.groupby("participant")[measure].size()
    keep = counts[counts == n_cells].index
    return block[block["participant"].isin(keep)]


def _contrasts(k: int) -> np.ndarray:
    """``k x (k-1)`` orthonormal contrasts (columns orthogonal to the constant)."""
    return linalg.helmert(k).T


def _effect_contrasts(levels: list[int]) -> dict[str, np.ndarray]:
    """Contrast matrices of every effect over the cells (first factor slowest)."""
    if len(levels) == 1:
        return {"main": _contrasts(levels[0])}
    a, b = levels
    mean_a, mean_b = np.ones((a, 1)) / np.sqrt(a), np.ones((b, 1)) / np.sqrt(b)
    return {
        "ring": np.kron(_contrasts(a), mean_b),
        "gamma": np.kron(mean_a, _contrasts(b)),
        "ring:gamma": np.kron(_contrasts(a), _contrasts(b)),
    }


def _sphericity(resid: np.ndarray, n: int, n_cells: int) -> tuple[float, float, float, float]:
    """``(eps_GG, eps_HF, W, p)`` of Mauchly's test on one effect's contrast scores.

    ``n_cells``: the design's number of cells, which R's ``mauchly.test`` (and afex, pingouin)
    put in the second-order term of the chi-squared approximation, for main effects too.
    """
    d = resid.shape[1]
    if d == 1:
        return 1.0, 1.0, 1.0, float("nan")
    cov = resid.T @ resid / (n - 1)
    trace = float(np.trace(cov))
    trace_sq = float(np.trace(cov @ cov))
    gg = trace**2 / (d * trace_sq) if trace_sq > 0 else float("nan")
    denominator = d * (n - 1 - d * gg)
    hf = (n * d * gg - 2.0) / denominator if denominator > 0 else float("nan")
    hf = min(hf, 1.0) if np.isfinite(hf) else float("nan")
    if n - 1 < d or trace <= 0:
        return gg, hf, float("nan"), float("nan")
    w = float(np.linalg.det(cov) / (trace / d) ** d)
    if not np.isfinite(w) or w <= 0:
        return gg, hf, max(w, 0.0) if np.isfinite(w) else float("nan"), float("nan")
    w = min(w, 1.0)
    # R's mauchly.test: Box's chi-squared approximation with its second-order term
    r = n - 1
    rho = 1.0 - (2.0 * d**2 + d + 2.0) / (6.0 * d * r)
    w2 = (
        (d + 2)
        * (d - 1)
        * (d - 2)
        * (2 * d**3 + 6 * d**2 + 3 * n_cells + 2)
        / (288 * (r * d * rho) ** 2)
    )
    z = -r * rho * np.log(w)
    dof = d * (d + 1) / 2 - 1
    p1, p2 = stats.chi2.sf(z, dof), stats.chi2.sf(z, dof + 4)
    p = float(min(max(p1 + w2 * (p2 - p1), 0.0), 1.0))
    return gg, hf, w, p


def _effect_row(
    t: np.ndarray, n: int, n_cells: int, ss_subjects: float, ss_error_all: float
) -> dict[str, Any]:
    """One effect's F test from its contrast scores ``t`` (participants x contrasts), with
    Mauchly's test and the Greenhouse-Geisser correction when sphericity fails or cannot be
    tested; ``ss_subjects`` and ``ss_error_all``: the subjects' and every error's sums of
    squares (for eta2G)."""
    d = t.shape[1]
    mean = t.mean(axis=0)
    resid = t - mean
    ss = n * float(mean @ mean)
    ss_err = float(np.sum(resid**2))
    df_num, df_den = float(d), float(d * (n - 1))
    notes = []
    if ss_err <= 1e-12 * (ss + ss_err):
        f_value = float("nan")
        notes.append("no error variance (every participant shows the same effect): F undefined")
    else:
        f_value = (ss / df_num) / (ss_err / df_den)
    eps, eps_hf, w_spher, sph_p = _sphericity(resid, n, n_cells)
    untestable = False
    if d <= 1:
        eps, sph_p = 1.0, np.nan  # sphericity holds trivially with two levels
    elif n - 1 < d:
        # Mauchly's W needs a full-rank contrast covariance: with fewer subjects than
        # contrasts + 1 it is 0 up to rounding, so the test is undefined. Apply the
        # (conservative) GG correction rather than assume sphericity.
        sph_p, w_spher, untestable = np.nan, np.nan, True
        notes.append(
            f"Mauchly's test undefined ({n} participants for {d} contrasts); "
            "Greenhouse-Geisser correction applied"
        )
    row = {
        "p_unc": float(stats.f.sf(f_value, df_num, df_den)),
        "p_GG_corr": float(stats.f.sf(f_value, df_num * eps, df_den * eps)),
        "p_HF_corr": (
            float(stats.f.sf(f_value, df_num * eps_hf, df_den * eps_hf))
            if np.isfinite(eps_hf)
            else float("nan")
        ),
    }
    corrected = bool(untestable or (np.isfinite(sph_p) and sph_p < SPHERICITY_ALPHA))
    p = float(row["p_unc"])
    if corrected:
        df_num, df_den = max(df_num * eps, 1.0), max(df_den * eps, 1.0)
        p = float(row["p_GG_corr"])
    sphericity = True if d <= 1 else bool(sph_p >= SPHERICITY_ALPHA) if np.isfinite(sph_p) else None
    return {
        "df_num": df_num,
        "df_den": df_den,
        "F": f_value,
        "p": p,
        "ges": ss / (ss + ss_subjects + ss_error_all),
        "epsilon": eps,
        "sphericity_p": sph_p,
        "corrected": corrected,
        "SS": ss,
        "SS_error": ss_err,
        "MS": ss / d,
        "MS_error": ss_err / (d * (n - 1)),
        "ddof1": d,
        "ddof2": d * (n - 1),
        **row,
        "eps_HF": eps_hf,
        "W_spher": w_spher,
        "sphericity": sphericity,
        "note": "; ".join(notes),
    }


def rm_anova_ring_gamma(
    block: pd.DataFrame, measure: str, group: str, reasons: list[str] | None = None
) -> pd.DataFrame:
    """RM-ANOVA of one measure for one group; a one-way ANOVA when a factor has one level.

    Args:
        block: The group's condition means (``participant, ring, gamma, measure``).
        measure: Column to analyse.
        group: Label written in the ``arbiter`` column.
        reasons: When given, a sentence is appended for every statistic not computed.

    Returns:
        Rows with :data:`ANOVA_COLUMNS` (empty when neither factor varies, fewer than two
        complete participants remain, or the measure does not vary).
    """

    def nothing(why: str) -> pd.DataFrame:
        if reasons is not None:
            reasons.append(f"{group}, {measure}: no ANOVA: {why}")
        return pd.DataFrame(columns=ANOVA_COLUMNS)

    factors = [f for f in ("ring", "gamma") if block[f].nunique() > 1]
    if not factors:
        return nothing("ring and gamma each have a single level")
    data = block[["participant", "ring", "gamma", measure]].copy()
    data[measure] = pd.to_numeric(data[measure], errors="coerce").astype(float)
    data["gamma"] = data["gamma"].astype(float).round(6)
    levels = {f: sorted(block[f].unique()) for f in factors}
    cells = pd.MultiIndex.from_product([levels[f] for f in factors]) if len(factors) == 2 else None
    wide = data.pivot_table(index="participant", columns=factors, values=measure, aggfunc="mean")
    wide = wide.reindex(columns=cells if cells is not None else levels[factors[0]])
    wide = wide[np.isfinite(wide.to_numpy(float)).all(axis=1)]
    n = len(wide)
    if n < 2:
        return nothing(
            f"fewer than two participants with a value in every {' x '.join(factors)} cell "
            f"(n = {n})"
        )
    y = wide.to_numpy(float)
    if float(np.var(y)) == 0.0:
        return nothing("the measure does not vary")
    n_cells = y.shape[1]
    subject_means = y.mean(axis=1)
    ss_subjects = n_cells * float(np.sum((subject_means - subject_means.mean()) ** 2))
    contrasts = _effect_contrasts([len(levels[f]) for f in factors])
    scores = {name: y @ c for name, c in contrasts.items()}
    ss_error_all = sum(float(np.sum((t - t.mean(axis=0)) ** 2)) for t in scores.values())
    rows = []
    for name, t in scores.items():
        effect = factors[0] if name == "main" else name
        row = _effect_row(t, n, n_cells, ss_subjects, ss_error_all)
        rows.append({"arbiter": group, "measure": measure, "effect": effect, **row})
    return pd.DataFrame(rows, columns=ANOVA_COLUMNS)


def posthoc_tests(block: pd.DataFrame, measure: str, group: str) -> pd.DataFrame:
    """Holm-corrected paired t-tests of each factor within each level of the other."""
    rows: list[dict] = []
    for factor, other in (("gamma", "ring"), ("ring", "gamma")):
        if block[factor].nunique() < 2:
            continue
        for level, sub in block.groupby(other, sort=True):
            wide = sub.pivot_table(
                index="participant", columns=factor, values=measure, aggfunc="mean"
            ).dropna()
            levels = list(wide.columns)
            family = []
            for lev_a, lev_b in itertools.combinations(levels, 2):
                x, y = wide[lev_a].to_numpy(float), wide[lev_b].to_numpy(float)
                diff = x - y
                n = len(diff)
                note = ""
                if n < 2:
                    t_stat, p_unc = np.nan, np.nan
                    note = f"fewer than two participants with both levels (n = {n})"
                elif np.std(diff, ddof=1) == 0:
                    t_stat, p_unc = np.nan, np.nan
                    note = "every participant shows the same difference: t undefined"
                else:
                    t_stat, p_unc = stats.ttest_rel(x, y)
                sd = np.std(diff, ddof=1) if n > 1 else np.nan
                family.append(
                    {
                        "arbiter": group,
                        "measure": measure,
                        "factor": factor,
                        "within": other,
                        "level": f"{level:g}" if isinstance(level, float) else str(level),
                        "a": f"{lev_a:g}" if isinstance(lev_a, float) else str(lev_a),
                        "b": f"{lev_b:g}" if isinstance(lev_b, float) else str(lev_b),
                        "n": n,
                        "mean_a": float(np.mean(x)) if n else np.nan,
                        "mean_b": float(np.mean(y)) if n else np.nan,
                        "mean_diff": float(np.mean(diff)) if n else np.nan,
                        "t": float(t_stat),
                        "df": n - 1,
                        "p_unc": float(p_unc),
                        "cohen_dz": float(np.mean(diff) / sd) if sd and np.isfinite(sd) else np.nan,
                        "note": note,
                    }
                )
            p_values = np.array([r["p_unc"] for r in family], dtype=float)
            finite = np.isfinite(p_values)
            adjusted = np.full_like(p_values, np.nan)
            if finite.any():
                adjusted[finite] = pg.multicomp(p_values[finite], method="holm")[1]
            for r, p_holm in zip(family, adjusted, strict=True):
                r["p_holm"] = float(p_holm)
            rows.extend(family)
    return pd.DataFrame(rows, columns=POSTHOC_COLUMNS)


def normality(block: pd.DataFrame, measure: str, group: str) -> pd.DataFrame:
    """Shapiro-Wilk test of one measure in every ring x gamma cell (NaN with n < 3)."""
    rows = []
    for (ring, gamma), sub in block.groupby(["ring", "gamma"], sort=True):
        values = sub[measure].astype(float).dropna().to_numpy()
        note = ""
        if len(values) >= 3 and np.ptp(values) > 0:
            w_stat, p = stats.shapiro(values)
        else:
            w_stat, p = np.nan, np.nan
            note = f"{len(values)} value(s), fewer than 3" if len(values) < 3 else "no spread"
        rows.append(
            {
                "arbiter": group,
                "measure": measure,
                "ring": ring,
                "gamma": float(gamma),
                "n": len(values),
                "W": float(w_stat),
                "p": float(p),
                "normal": bool(p > 0.05) if np.isfinite(p) else None,
                "note": note,
            }
        )
    return pd.DataFrame(rows, columns=NORMALITY_COLUMNS)
