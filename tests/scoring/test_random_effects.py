"""The random-effects covariance is labelled with the terms it belongs to.

Data are simulated with known, very different variances per participant (intercept 0.03^2,
ID slope 0.2^2, gamma slope 0.6^2 [s^2, s^2/bit^2, s^2]), so a swapped label shows as a
variance off by an order of magnitude; every entry is also checked against statsmodels'
``MixedLM`` fitted directly, whose ``cov_re`` and ``vcomp`` are labelled by statsmodels itself.
"""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
import pytest
from statsmodels.regression.mixed_linear_model import MixedLM

from fittsbench.analysis.scoring.adapted_fitts import fit_adapted_fitts

IDS_BITS = (1.9, 2.6, 3.2, 3.9)
SD = {"intercept": 0.03, "id": 0.2, "gamma": 0.6}
#: statsmodels' names of the random-effects terms -> ours.
SM_NAMES = {"Group": "intercept", "id_bits": "id", "gamma": "gamma"}


def simulate(gammas: tuple[float, ...], n_participants: int = 30, seed: int = 0) -> pd.DataFrame:
    """Participant x condition means of the adapted Fitts' law with random intercepts and
    slopes of the known standard deviations :data:`SD`."""
    rng = np.random.default_rng(seed)
    rows = []
    for participant in range(1, n_participants + 1):
        u0, u_id, u_gamma = (rng.normal(0.0, SD[k]) for k in ("intercept", "id", "gamma"))
        for id_bits in IDS_BITS:
            for gamma in gammas:
                mt = 0.2 + 0.5 * id_bits + 0.1 * gamma - 0.2 * gamma * id_bits
                mt += u0 + u_id * id_bits + u_gamma * gamma + rng.normal(0.0, 0.03)
                rows.append(
                    {"participant": participant, "id_bits": id_bits, "gamma": gamma, "mt_s": mt}
                )
    return pd.DataFrame(rows)


def direct_fit(data: pd.DataFrame, formula: str, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = MixedLM.from_formula(formula, data, groups=data["participant"], **kwargs)
        return model.fit(reml=True, method="lbfgs")


def assert_near_truth(cov: dict[str, dict[str, float]]) -> None:
    """Each variance within a factor of two of the simulated one (30 participants)."""
    for term, variance in ((k, cov[k][k]) for k in cov):
        assert 0.5 * SD[term] ** 2 < variance < 2.0 * SD[term] ** 2, (term, variance)


def test_random_id_slope_against_a_known_fit() -> None:
    """Fitts line (gamma = 0 only), random intercept and ID slope."""
    data = simulate(gammas=(0.0,))
    fit = fit_adapted_fitts(data, structures=("intercept+id",))
    assert fit.random_effects == "intercept+id"
    cov = fit.random_effects_cov
    assert set(cov) == {"intercept", "id"}
    assert_near_truth(cov)
    assert cov["id"]["id"] > 10 * cov["intercept"]["intercept"]
    theirs = direct_fit(data, "mt_s ~ id_bits", re_formula="~id_bits").cov_re
    for row in theirs.index:
        for col in theirs.columns:
            ours = cov[SM_NAMES[row]][SM_NAMES[col]]
            assert ours == pytest.approx(theirs.loc[row, col], rel=1e-3, abs=1e-7), (row, col)


def test_correlated_intercept_gamma_id_against_a_known_fit() -> None:
    data = simulate(gammas=(0.0, 0.4, 0.8))
    fit = fit_adapted_fitts(data)
    assert fit.random_effects == "intercept+gamma+id"  # the richest structure is accepted
    cov = fit.random_effects_cov
    assert set(cov) == {"intercept", "gamma", "id"}
    assert_near_truth(cov)
    assert cov["gamma"]["gamma"] > 2 * cov["id"]["id"] > 20 * cov["intercept"]["intercept"]
    theirs = direct_fit(data, "mt_s ~ id_bits * gamma", re_formula="~gamma + id_bits").cov_re
    for row in theirs.index:
        for col in theirs.columns:
            ours = cov[SM_NAMES[row]][SM_NAMES[col]]
            assert ours == pytest.approx(theirs.loc[row, col], rel=1e-2, abs=1e-5), (row, col)


def test_uncorrelated_components_against_a_known_fit() -> None:
    data = simulate(gammas=(0.0, 0.4, 0.8))
    fit = fit_adapted_fitts(data, structures=("intercept+gamma+id (uncorrelated)",))
    assert fit.random_effects == "intercept+gamma+id (uncorrelated)"
    cov = fit.random_effects_cov
    assert_near_truth(cov)
    assert cov["gamma"]["id"] == cov["id"]["gamma"] == 0.0
    theirs = direct_fit(
        data,
        "mt_s ~ id_bits * gamma",
        re_formula="~1",
        vc_formula={"gamma": "0 + gamma", "id_bits": "0 + id_bits"},
    )
    named = dict(zip(theirs.model.exog_vc.names, np.asarray(theirs.vcomp), strict=True))
    for name, variance in named.items():
        assert cov[SM_NAMES[name]][SM_NAMES[name]] == pytest.approx(variance, rel=1e-2)
    assert cov["intercept"]["intercept"] == pytest.approx(
        float(np.asarray(theirs.cov_re)[0, 0]), rel=1e-2, abs=1e-5
    )
