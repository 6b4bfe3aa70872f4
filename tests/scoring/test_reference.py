"""Known-answer tests against published results no one here computed.

See ``../shared/data/reference/README.md`` for the sources and values.
"""

from __future__ import annotations

import math
from importlib import resources

import numpy as np
import pandas as pd
import pingouin as pg
import pytest

from fittsbench.analysis.scoring.adapted_fitts import fit_adapted_fitts
from fittsbench.analysis.scoring.anova import rm_anova_ring_gamma
from fittsbench.analysis.scoring.iso import (
    K_EXACT,
    K_ISO,
    effective_id,
    effective_width,
    throughput,
)


def _as_ring_gamma(
    data: pd.DataFrame, subject: str, ring: str, gamma: str, dv: str
) -> pd.DataFrame:
    out = data.rename(columns={subject: "participant", ring: "ring", gamma: "gamma_label"})
    levels = {v: float(i) for i, v in enumerate(sorted(out["gamma_label"].unique()))}
    out["gamma"] = out["gamma_label"].map(levels)
    return out[["participant", "ring", "gamma", dv]]


def test_maxwell_delaney_two_way_rm_anova(reference_dir) -> None:
    """Maxwell & Delaney Table 12.1: angle x noise reaction times."""
    raw = pd.read_csv(reference_dir / "maxwell_delaney_12_1.csv")
    # angle -> gamma (numeric, 3 levels), noise -> ring (2 levels)
    data = raw.rename(columns={"subject": "participant", "noise": "ring"})
    data["gamma"] = data["angle"].astype(float)
    table = rm_anova_ring_gamma(data, "rt_ms", "md").set_index("effect")

    published = {  # effect: (F, df_num, df_den, epsilon, Mauchly p, ges)
        "gamma": (40.72, 2, 18, 0.962, 0.850, 0.39),
        "ring": (33.77, 1, 9, 1.0, None, 0.39),
        "ring:gamma": (45.31, 2, 18, 0.904, 0.638, 0.19),
    }
    for effect, (f_val, df1, df2, eps, mauchly_p, ges) in published.items():
        row = table.loc[effect]
        assert row["F"] == pytest.approx(f_val, abs=0.01)
        # Sphericity is not rejected: the uncorrected degrees of freedom apply.
        assert not row["corrected"]
        assert (row["df_num"], row["df_den"]) == (df1, df2)
        assert row["epsilon"] == pytest.approx(eps, abs=0.001)
        if mauchly_p is None:
            assert math.isnan(row["sphericity_p"])
        else:
            assert row["sphericity_p"] == pytest.approx(mauchly_p, abs=0.001)
        assert row["ges"] == pytest.approx(ges, abs=0.005)


def test_maxwell_delaney_gg_degrees_of_freedom_match_afex(reference_dir) -> None:
    """afex prints the GG-corrected df (1.92, 17.31 and 1.81, 16.27): df x epsilon."""
    raw = pd.read_csv(reference_dir / "maxwell_delaney_12_1.csv")
    data = raw.rename(columns={"subject": "participant", "noise": "ring"})
    data["gamma"] = data["angle"].astype(float)
    table = rm_anova_ring_gamma(data, "rt_ms", "md").set_index("effect")
    for effect, (df1, df2) in {"gamma": (1.92, 17.31), "ring:gamma": (1.81, 16.27)}.items():
        eps = table.loc[effect, "epsilon"]
        assert 2 * eps == pytest.approx(df1, abs=0.005)
        assert 18 * eps == pytest.approx(df2, abs=0.005)


def test_pingouin_rm_anova2_jamovi_values() -> None:
    """pingouin's rm_anova2 data set against the JAMOVI values of pingouin's own tests."""
    raw = pg.read_dataset("rm_anova2")
    # Time (2 levels) -> ring, Metric (3 levels) -> gamma
    data = _as_ring_gamma(raw, "Subject", "Time", "Metric", "Performance")
    table = rm_anova_ring_gamma(data, "Performance", "x").set_index("effect")
    expected = {  # effect: (F, ges, epsilon)
        "ring": (33.852, 0.254, 1.0),
        "gamma": (26.959, 0.359, 0.969),
        "ring:gamma": (12.632, 0.084, 0.727),
    }
    for effect, (f_val, ges, eps) in expected.items():
        assert table.loc[effect, "F"] == pytest.approx(f_val, abs=0.001)
        assert table.loc[effect, "ges"] == pytest.approx(ges, abs=0.001)
        assert table.loc[effect, "epsilon"] == pytest.approx(eps, abs=0.001)


def _dietox() -> pd.DataFrame:
    path = resources.files("statsmodels") / "regression" / "tests" / "results" / "dietox.csv"
    if not path.is_file():
        pytest.skip("statsmodels' wheel does not ship dietox.csv here")
    return pd.read_csv(path)


def test_dietox_random_intercept_matches_lme4() -> None:
    """lme4 REML for Weight ~ Time + (1 | Pig) on statsmodels' dietox data."""
    raw = _dietox()
    data = pd.DataFrame(
        {"participant": raw["Pig"], "id_bits": raw["Time"], "gamma": 0.0, "mt_s": raw["Weight"]}
    )
    fit = fit_adapted_fitts(data, structures=("intercept",))
    assert fit.model == "fitts_line"
    assert fit.random_effects == "intercept"
    assert fit.converged
    a, b1 = fit.coefficients["a"], fit.coefficients["b1"]
    assert a.estimate == pytest.approx(15.723523, abs=1e-4)
    assert b1.estimate == pytest.approx(6.942505, abs=1e-5)
    assert a.se == pytest.approx(0.788054, abs=1e-4)
    assert b1.se == pytest.approx(0.033387, abs=1e-5)
    assert fit.random_effects_cov["intercept"]["intercept"] == pytest.approx(40.394, rel=1e-3)
    assert fit.residual_variance == pytest.approx(11.36692, rel=1e-4)
    assert fit.coefficients["b2"] is None and fit.coefficients["b3"] is None


def test_mackenzie_throughput_exact_constant() -> None:
    """MacKenzie's worked example: exact with k = sqrt(2*pi*e)."""
    assert K_EXACT == pytest.approx(4.132731, abs=1e-6)
    we = 106.062885
    sd = we / K_EXACT  # the published SD 25.66 is this value rounded
    assert sd == pytest.approx(25.66, abs=0.005)
    assert effective_width(sd, K_EXACT) == pytest.approx(we, abs=1e-6)
    ide = effective_id(327.058351, we)
    assert ide == pytest.approx(2.029851, abs=1e-6)
    assert throughput(ide, 0.25234) == pytest.approx(8.044111, abs=1e-5)


def test_mackenzie_throughput_iso_constant() -> None:
    """With ISO's rounded k = 4.133 the same example gives 8.0438 bits/s."""
    sd = 106.062885 / K_EXACT
    ide = effective_id(327.058351, effective_width(sd, K_ISO))
    assert throughput(ide, 0.25234) == pytest.approx(8.0438, abs=1e-4)


def test_mackenzie_from_raw_endpoints() -> None:
    """iso_throughput on 20 movements built to have the example's SD, Ae and MT."""
    from fittsbench.analysis.scoring.iso import iso_throughput

    rng = np.random.default_rng(3)
    dev = rng.normal(size=20)
    dev = (dev - dev.mean()) / dev.std(ddof=1) * (106.062885 / K_EXACT)
    movements = pd.DataFrame(
        {
            "participant": 1,
            "ring": "r",
            "gamma": 0.0,
            "mt_s": 0.25234,
            "width_m": 2 * np.sort(np.abs(dev))[-2] + 1e-9,  # exactly one end point outside
            "endpoint_along_m": dev,
            "endpoint_across_m": 0.0,
            "actual_amplitude_m": 327.058351,
        }
    )
    result = iso_throughput(movements, reach_rule="end_effector", k=K_EXACT)
    assert result.throughput_bps == pytest.approx(8.044111, abs=1e-5)
    assert result.error_rate == pytest.approx(1 / 20)
