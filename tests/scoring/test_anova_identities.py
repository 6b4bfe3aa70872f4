"""The ANOVA table's p-values are the F distribution's, with the degrees of freedom it reports.

``anova.csv`` states that ``df_num``/``df_den`` are the degrees of freedom actually used for
``p``: on every row ``p == f.sf(F, df_num, df_den)``, so a Greenhouse-Geisser row must carry the
corrected p with the corrected degrees of freedom (``df x epsilon``).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from fittsbench.analysis.scoring.anova import rm_anova_ring_gamma


def _reaction_means(
    n_participants: int,
    seed: int,
    n_rings: int = 2,
    gamma_spread: tuple[float, float, float] = (0.05, 0.05, 1.0),
) -> pd.DataFrame:
    """Participant x condition means; a per-participant slope that only the last gamma level
    carries makes the gamma contrasts' variances unequal, so Mauchly's test rejects sphericity
    (``gamma_spread`` equal: sphericity holds)."""
    rng = np.random.default_rng(seed)
    rows = []
    for participant in range(1, n_participants + 1):
        offset, slope = rng.normal(0.0, 0.3), rng.normal(0.0, 1.0)
        for ring in range(n_rings):
            for spread, gamma in zip(gamma_spread, (0.0, 0.4, 0.8), strict=True):
                y = 1.0 + 0.3 * ring + 0.5 * gamma + offset + slope * spread
                rows.append(
                    {
                        "participant": participant,
                        "ring": f"R{ring}",
                        "gamma": gamma,
                        "y": y + rng.normal(0.0, 0.05),
                    }
                )
    return pd.DataFrame(rows)


CASES = {
    # Mauchly rejects sphericity for gamma (p ~ 1e-10): GG-corrected; ring and ring:gamma not.
    "two-way-sphericity-rejected": _reaction_means(12, 0),
    # 5 participants, ring:gamma has 6 contrasts: Mauchly undefined, GG applied.
    "two-way-mauchly-undefined": _reaction_means(5, 0, n_rings=4),
    # One ring: the one-way path (degrees of freedom from the error row).
    "one-way-sphericity-rejected": _reaction_means(12, 0, n_rings=1),
    # Sphericity holds everywhere: no row corrected.
    "two-way-sphericity-holds": _reaction_means(8, 3, gamma_spread=(0.3, 0.3, 0.3)),
}


@pytest.mark.parametrize("case", list(CASES))
def test_every_p_is_the_f_tail_at_the_reported_degrees_of_freedom(case: str) -> None:
    table = rm_anova_ring_gamma(CASES[case], "y", "x")
    assert len(table)
    for row in table.itertuples():
        expected = stats.f.sf(row.F, row.df_num, row.df_den)
        assert row.p == pytest.approx(expected, rel=1e-9, abs=1e-300), row.effect


@pytest.mark.parametrize("case", [c for c in CASES if "holds" not in c])
def test_corrected_rows_use_the_corrected_degrees_of_freedom(case: str) -> None:
    """GG rows: df x epsilon, and a p that differs from the uncorrected one (so the identity
    above could not hold with the uncorrected p)."""
    table = rm_anova_ring_gamma(CASES[case], "y", "x")
    corrected = table[table["corrected"].astype(bool)]
    assert len(corrected), "the case must exercise the GG correction"
    n = CASES[case]["participant"].nunique()
    levels = {"ring": CASES[case]["ring"].nunique(), "gamma": 3}
    for row in corrected.itertuples():
        df_num = (
            (levels["ring"] - 1) * (levels["gamma"] - 1)
            if row.effect == "ring:gamma"
            else levels[row.effect] - 1
        )
        assert 1.0 / df_num <= row.epsilon < 0.9
        assert row.df_num == pytest.approx(df_num * row.epsilon, rel=1e-12)
        assert row.df_den == pytest.approx(df_num * (n - 1) * row.epsilon, rel=1e-12)
        uncorrected = stats.f.sf(row.F, df_num, df_num * (n - 1))
        assert row.p > uncorrected * 1.1  # the correction is conservative


def test_uncorrected_rows_keep_the_integer_degrees_of_freedom() -> None:
    table = rm_anova_ring_gamma(CASES["two-way-sphericity-holds"], "y", "x").set_index("effect")
    assert not table["corrected"].astype(bool).any()
    n = 8
    assert (table.loc["ring", "df_num"], table.loc["ring", "df_den"]) == (1, n - 1)
    assert (table.loc["gamma", "df_num"], table.loc["gamma", "df_den"]) == (2, 2 * (n - 1))
    assert (table.loc["ring:gamma", "df_num"], table.loc["ring:gamma", "df_den"]) == (
        2,
        2 * (n - 1),
    )
