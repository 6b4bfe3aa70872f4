"""Two-way repeated-measures ANOVA ring x gamma, normality checks and post-hoc tests.

As the study ran them: a two-way within-subject ANOVA (pingouin ``rm_anova``) on the
participant x condition means; Mauchly's test per effect, and where it rejects sphericity
(p < 0.05) the Greenhouse-Geisser correction, i.e. degrees of freedom multiplied by epsilon and
the p-value taken from the corrected F distribution; generalized eta squared (Bakeman 2005).
``df_num``/``df_den`` in the table are the degrees of freedom actually used for ``p``.
Post-hoc: paired t-tests between every pair of levels of one factor **within each level of the
other**, Holm-corrected within that level (the family of one ``group_by`` in the study).
Shapiro-Wilk per ring x gamma cell.

When an effect has more contrasts than subjects minus one, Mauchly's test is undefined (its
``sphericity_p`` is empty) and the GG correction is applied, the conservative choice.
"""

from __future__ import annotations

import itertools
import warnings

import numpy as np
import pandas as pd
import pingouin as pg
from scipy import stats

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
]

NORMALITY_COLUMNS = ["arbiter", "measure", "ring", "gamma", "n", "W", "p", "normal"]

_EFFECT_NAMES = {"ring": "ring", "gamma": "gamma", "ring * gamma": "ring:gamma"}


def complete_cases(block: pd.DataFrame, measure: str, factors: list[str]) -> pd.DataFrame:
    """Keep participants with a finite value in every cell of ``factors`` (listwise deletion)."""
    block = block[np.isfinite(block[measure].astype(float))]
    n_cells = int(np.prod([block[f].nunique() for f in factors])) if len(block) else 0
    counts = block.groupby("participant")[measure].size()
    keep = counts[counts == n_cells].index
    return block[block["participant"].isin(keep)]


def rm_anova_ring_gamma(block: pd.DataFrame, measure: str, group: str) -> pd.DataFrame:
    """RM-ANOVA of one measure for one group; a one-way ANOVA when a factor has one level.

    Args:
        block: The group's condition means (``participant, ring, gamma, measure``).
        measure: Column to analyse.
        group: Label written in the ``arbiter`` column.

    Returns:
        Rows with :data:`ANOVA_COLUMNS` (empty when neither factor varies or fewer than two
        complete participants remain).
    """
    factors = [f for f in ("ring", "gamma") if block[f].nunique() > 1]
    data = block[["participant", "ring", "gamma", measure]].copy()
    data["gamma"] = data["gamma"].map(lambda g: f"{g:g}")
    data = complete_cases(data, measure, factors) if factors else data.iloc[0:0]
    if not factors or data["participant"].nunique() < 2:
        return pd.DataFrame(columns=ANOVA_COLUMNS)
    if float(data[measure].var()) == 0.0:
        return pd.DataFrame(columns=ANOVA_COLUMNS)
    within = factors if len(factors) == 2 else factors[0]
    with warnings.catch_warnings():
        # pingouin's own pandas deprecations are not the user's business
        warnings.filterwarnings("ignore", module="pingouin")
        table = pg.rm_anova(
            data=data,
            dv=measure,
            within=within,
            subject="participant",
            correction=True,
            effsize="ng2",
            detailed=True,
        )
    n_subjects = int(data["participant"].nunique())
    rows = []
    for _, row in table.iterrows():
        source = str(row["Source"])
        if source == "Error":
            continue
        effect = _EFFECT_NAMES.get(source, source if len(factors) == 2 else factors[0])
        if len(factors) == 1:
            df_num = float(row["DF"])
            df_den = float(table.loc[table["Source"] == "Error", "DF"].iloc[0])
        else:
            df_num, df_den = float(row["ddof1"]), float(row["ddof2"])
        eps = float(row.get("eps", np.nan))
        sph_p = float(row["p_spher"]) if "p_spher" in row and pd.notna(row["p_spher"]) else np.nan
        untestable = False
        if df_num <= 1:
            eps, sph_p = 1.0, np.nan  # sphericity holds trivially with two levels
        elif n_subjects - 1 < df_num:
            # Mauchly's W needs a full-rank contrast covariance: with fewer subjects than
            # contrasts + 1 it is 0 up to rounding, so the test is undefined. Apply the
            # (conservative) GG correction rather than assume sphericity.
            sph_p, untestable = np.nan, True
        corrected = bool(untestable or (np.isfinite(sph_p) and sph_p < SPHERICITY_ALPHA))
        p = float(row["p_unc"])
        if corrected:
            df_num, df_den = max(df_num * eps, 1.0), max(df_den * eps, 1.0)
            p = float(row["p_GG_corr"])
        rows.append(
            {
                "arbiter": group,
                "measure": measure,
                "effect": effect,
                "df_num": df_num,
                "df_den": df_den,
                "F": float(row["F"]),
                "p": p,
                "ges": float(row["ng2"]),
                "epsilon": eps,
                "sphericity_p": sph_p,
                "corrected": corrected,
            }
        )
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
                if n < 2 or np.std(diff, ddof=1) == 0:
                    t_stat, p_unc = np.nan, np.nan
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
        if len(values) >= 3 and np.ptp(values) > 0:
            w_stat, p = stats.shapiro(values)
        else:
            w_stat, p = np.nan, np.nan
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
            }
        )
    return pd.DataFrame(rows, columns=NORMALITY_COLUMNS)
