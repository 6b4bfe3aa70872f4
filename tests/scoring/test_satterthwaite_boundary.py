"""A fit whose random-slope variance sits at zero gets no Satterthwaite df, on every machine:
whether the finite-difference information there comes out positive definite depended on the
BLAS kernels (the study's first six participants were scored with an uncorrelated slope model
on one CPU and a random intercept on another). Synthetic data, so the numbers are known."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from fittsbench.analysis.scoring.adapted_fitts import fit_adapted_fitts
from fittsbench.analysis.scoring.satterthwaite import _Model, on_boundary, satterthwaite_df


def design(slope_sd: float, seed: int = 3) -> pd.DataFrame:
    """Eight participants x 4 IDs x 3 gammas; a random intercept and a random gamma slope of
    ``slope_sd`` per participant."""
    rng = np.random.default_rng(seed)
    rows = []
    for person in range(8):
        offset, slope = rng.normal(0, 0.2), rng.normal(0, slope_sd)
        for id_bits in (2.0, 3.0, 4.0, 5.0):
            for gamma in (0.0, 0.4, 0.8):
                mt = 0.3 + 0.2 * id_bits - 0.3 * gamma + offset + slope * gamma
                rows.append((str(person), gamma, id_bits, mt + rng.normal(0, 0.05)))
    return pd.DataFrame(rows, columns=["participant", "gamma", "id_bits", "y"])


def parts(data: pd.DataFrame, gamma_variance: float):
    """The model and a diagonal (intercept, gamma) covariance with the gamma slope's variance
    set by hand, at the residual variance 0.05**2."""
    x = np.column_stack([np.ones(len(data)), data["id_bits"], data["gamma"]])
    z = np.column_stack([np.ones(len(data)), data["gamma"]])
    model = _Model(data["y"].to_numpy(), x, z, data["participant"].to_numpy())
    return model, x, z, np.diag([0.04, gamma_variance]), 0.05**2


def test_a_slope_variance_at_zero_is_on_the_boundary_and_gets_no_df() -> None:
    data = design(slope_sd=0.0)
    model, x, z, cov, sigma2 = parts(data, gamma_variance=1e-6 * 0.05**2)
    assert on_boundary(model, cov, sigma2, model.reml_loglik(cov, sigma2))
    dfs = satterthwaite_df(data["y"], x, z, data["participant"], cov, sigma2, correlated=False)
    assert np.isnan(dfs).all()


def test_a_supported_slope_variance_keeps_its_df() -> None:
    data = design(slope_sd=0.3)
    model, x, z, cov, sigma2 = parts(data, gamma_variance=0.09)
    assert not on_boundary(model, cov, sigma2, model.reml_loglik(cov, sigma2))
    dfs = satterthwaite_df(data["y"], x, z, data["participant"], cov, sigma2, correlated=False)
    assert np.isfinite(dfs).all()


@pytest.mark.parametrize("slope_sd, expected", [(0.0, "intercept"), (0.3, "intercept+gamma")])
def test_auto_passes_over_a_boundary_slope(slope_sd: float, expected: str) -> None:
    """``auto`` on data without (with) a gamma slope ends at the random intercept (keeps the
    slope); with its t tests either way."""
    data = design(slope_sd).rename(columns={"y": "mt_s"})
    data["id_bits"] = data["id_bits"] * 0 + 3.0  # one ID: the gamma-line model, two structures
    fit = fit_adapted_fitts(data, random_effects="auto")
    assert fit.random_effects == expected
    assert np.isfinite(fit.coefficients["b2"].df)
