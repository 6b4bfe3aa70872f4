"""The tables the field reads: anova.csv against pingouin and the published Maxwell & Delaney
values, the mixed model's t tests (Satterthwaite), likelihoods and random effects, post-hoc
tests in the report."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pandas as pd
import pingouin as pg
import pytest
from statsmodels.regression.mixed_linear_model import MixedLM

from fittsbench.analysis.scoring.adapted_fitts import fit_adapted_fitts
from fittsbench.analysis.scoring.anova import rm_anova_ring_gamma
from fittsbench.analysis.scoring.satterthwaite import _Model
from fittsbench.pipelines import score_file

#: Our anova.csv column -> pingouin rm_anova's (detailed=True).
PINGOUIN = {
    "SS": "SS",
    "MS": "MS",
    "ddof1": "ddof1",
    "ddof2": "ddof2",
    "F": "F",
    "p_unc": "p_unc",
    "p_GG_corr": "p_GG_corr",
    "ges": "ng2",
    "epsilon": "eps",
    "W_spher": "W_spher",
    "sphericity_p": "p_spher",
    "sphericity": "sphericity",
}


@pytest.fixture(scope="module")
def study_means(study_data) -> pd.DataFrame:
    raw = pd.read_csv(study_data / "all_data.csv")
    return pd.DataFrame(
        {
            "participant": raw["part_id"],
            "ring": raw["ring_id"].astype(str),
            "gamma": raw["auto_num"],
            "mt": raw["average_mt"],
            "tlx": raw["tlx_ave"],
        }
    )


@pytest.mark.parametrize("measure", ["mt", "tlx"])
def test_anova_columns_equal_pingouins_on_the_study(study_means, measure) -> None:
    ours = rm_anova_ring_gamma(study_means, measure, "x").set_index("effect")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        theirs = pg.rm_anova(
            data=study_means.assign(gamma=study_means["gamma"].map(lambda g: f"{g:g}")),
            dv=measure,
            within=["ring", "gamma"],
            subject="participant",
            correction=True,
            effsize="ng2",
            detailed=True,
        ).set_index("Source")
    for effect, source in (("ring", "ring"), ("gamma", "gamma"), ("ring:gamma", "ring * gamma")):
        for column, name in PINGOUIN.items():
            value, expected = ours.loc[effect, column], theirs.loc[source, name]
            if isinstance(expected, (bool, np.bool_)):
                assert bool(value) == bool(expected), (effect, column)
            else:
                assert float(value) == pytest.approx(float(expected), rel=1e-9), (effect, column)


def test_one_way_anova_equals_pingouins(study_means) -> None:
    block = study_means[study_means["gamma"] == 0.0]
    ours = rm_anova_ring_gamma(block, "mt", "x").iloc[0]
    theirs = pg.rm_anova(
        data=block, dv="mt", within="ring", subject="participant", detailed=True, effsize="ng2"
    )
    assert ours["SS"] == pytest.approx(theirs["SS"].iloc[0], rel=1e-9)
    assert ours["SS_error"] == pytest.approx(theirs["SS"].iloc[1], rel=1e-9)
    assert ours["F"] == pytest.approx(theirs["F"].iloc[0], rel=1e-9)
    assert ours["epsilon"] == pytest.approx(theirs["eps"].iloc[0], rel=1e-9)


def test_huynh_feldt_epsilon_follows_from_gg(study_means) -> None:
    table = rm_anova_ring_gamma(study_means, "mt", "x")
    n = 24
    for row in table.itertuples():
        d, gg = row.ddof1, row.epsilon
        expected = min(1.0, (n * d * gg - 2) / (d * (n - 1 - d * gg)))
        assert row.eps_HF == pytest.approx(expected, rel=1e-12)
        assert gg <= row.eps_HF <= 1.0


def test_maxwell_delaney_sums_of_squares_and_mauchly_w(reference_dir) -> None:
    """Published: SS 289920 (angle), 285660 (noise), 105120 (interaction); Mauchly's W .960
    and .894."""
    raw = pd.read_csv(reference_dir / "maxwell_delaney_12_1.csv")
    data = raw.rename(columns={"subject": "participant", "noise": "ring"})
    data["gamma"] = data["angle"].astype(float)
    table = rm_anova_ring_gamma(data, "rt_ms", "md").set_index("effect")
    assert table.loc["gamma", "SS"] == pytest.approx(289920, abs=0.5)
    assert table.loc["ring", "SS"] == pytest.approx(285660, abs=0.5)
    assert table.loc["ring:gamma", "SS"] == pytest.approx(105120, abs=0.5)
    assert table.loc["gamma", "W_spher"] == pytest.approx(0.960, abs=5e-4)
    assert table.loc["ring:gamma", "W_spher"] == pytest.approx(0.894, abs=5e-4)
    assert table.loc["gamma", "MS"] == pytest.approx(289920 / 2, abs=0.5)


def test_satterthwaite_df_of_a_balanced_random_intercept_model_is_exact(study_data) -> None:
    """MT ~ ID + (1 | participant) on the study's gamma = 0 cells (24 x 4, balanced): the slope
    is a within-participant contrast, so its df is N - n - 1 = 71 exactly."""
    raw = pd.read_csv(study_data / "all_data.csv")
    raw = raw[raw["auto_num"] == 0.0]
    data = pd.DataFrame(
        {"participant": raw["part_id"], "gamma": 0.0, "id_bits": raw["fitts_id_num"]}
        | {"mt_s": raw["average_mt"]}
    )
    fit = fit_adapted_fitts(data, structures=("intercept",))
    assert fit.coefficients["b1"].df == pytest.approx(96 - 24 - 1, abs=0.01)
    assert 20 < fit.coefficients["a"].df < 96
    assert fit.df_method == "Satterthwaite"


def test_reml_likelihood_and_information_criteria(study_data) -> None:
    raw = pd.read_csv(study_data / "all_data.csv")
    data = pd.DataFrame(
        {
            "participant": raw["part_id"].astype(str),
            "gamma": raw["auto_num"],
            "id_bits": raw["fitts_id_num"],
            "y": raw["average_mt"],
        }
    )
    model = MixedLM.from_formula(
        "y ~ id_bits * gamma", data, groups=data["participant"], re_formula="~gamma + id_bits"
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = model.fit(reml=True, method="lbfgs")
    z = np.column_stack([np.ones(len(data)), data["gamma"], data["id_bits"]])
    ours = _Model(data["y"].to_numpy(), np.asarray(model.exog), z, data["participant"].to_numpy())
    assert ours.reml_loglik(np.asarray(result.cov_re), result.scale) == pytest.approx(
        result.llf, abs=1e-8
    )
    fit = fit_adapted_fitts(data.rename(columns={"y": "mt_s"}), structures=("intercept",))
    k = 4 + 1 + 1
    assert fit.aic == pytest.approx(-2 * fit.loglik + 2 * k)
    assert fit.bic == pytest.approx(-2 * fit.loglik + k * np.log(288))
    assert np.isfinite(fit.loglik_ml) and fit.loglik_ml != fit.loglik


def test_scored_study_writes_the_mixed_model_tables_and_the_posthoc_table(
    study_data, tmp_path
) -> None:
    score_file(study_data / "all_data.csv", tmp_path)
    entry = json.loads((tmp_path / "coefficients.json").read_text())["arbiters"]["linear_blend"]
    fixed = pd.read_csv(tmp_path / "fixed_effects.csv").set_index("term")
    for key in ("a", "b1", "b2", "b3"):
        assert fixed.loc[key, "estimate"] == pytest.approx(entry[key]["estimate"])
        assert fixed.loc[key, "t"] == pytest.approx(entry[key]["estimate"] / entry[key]["se"])
        assert 20 <= fixed.loc[key, "df"] <= 288
        assert 0 <= fixed.loc[key, "p"] <= 1
    assert set(fixed["df_method"]) == {"Satterthwaite"}
    random = pd.read_csv(tmp_path / "random_effects.csv")
    diagonal = random[random["term"] == random["with"]].set_index("term")
    assert set(diagonal.index) == {"intercept", "gamma", "id", "residual"}
    assert diagonal.loc["residual", "covariance"] == pytest.approx(entry["residual_variance"])
    assert diagonal.loc["id", "sd"] == pytest.approx(
        np.sqrt(entry["random_effects_cov"]["id"]["id"])
    )
    assert random["correlation"].dropna().between(-1, 1).all()
    for key in ("loglik", "aic", "bic", "loglik_ml", "aic_ml", "bic_ml"):
        assert np.isfinite(entry[key])
    report = (tmp_path / "report.md").read_text()
    assert "Random effects per participant" in report and "Satterthwaite" in report
    assert "### Post-hoc tests" in report and "| gamma 0 vs 0.4 | ring R0.06-W0.01 |" in report
    assert "Mauchly W" in report and "ε HF" in report
