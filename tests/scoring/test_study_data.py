"""The reference study's real data: recognised formats and the published analysis.

The data live outside the repository (``../shared/data/autonomyfitts``); every test here is
skipped, with the reason, where they are absent.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from statsmodels.stats.anova import AnovaRM
from synthetic import ANOVA_COLUMNS

from fittsbench.analysis.scoring.study_data import STUDY_ARBITER, load_table
from fittsbench.core.errors import DataError
from fittsbench.pipelines import score_file


def test_all_data_is_recognised(study_data) -> None:
    table, info = load_table(study_data / "all_data.csv")
    assert info.kind == "study_all_data"
    assert info.rows_are == "condition"
    assert info.first_movement == "include"  # average_mt is the mean of all 8 movements
    assert len(table) == 288
    assert table["participant"].nunique() == 24
    assert sorted(table["gamma"].unique()) == [0.0, 0.4, 0.8]
    # Rings are identified by (R, W), not by the file's ring_id.
    rings = table.groupby("ring_id")[["radius_m", "width_m"]].first()
    assert rings.loc[2].tolist() == [0.12, 0.02]
    assert rings.loc[3].tolist() == [0.06, 0.01]
    assert set(table["ring"]) == {"R0.06-W0.02", "R0.12-W0.02", "R0.06-W0.01", "R0.12-W0.01"}
    assert (table["mt_s"] == table["average_mt"]).all()
    assert table["arbiter"].eq(STUDY_ARBITER).all()
    for measure in ("tlx_ave", "mdmt_ave", "per_auto"):
        assert measure in info.measures


def test_all_data_ids_match_ring_geometry(study_data) -> None:
    table, _ = load_table(study_data / "all_data.csv")
    computed = np.log2(table["amplitude_m"] / table["width_m"] + 1)
    np.testing.assert_allclose(table["id_bits"], computed, atol=6e-4)


def test_all_times_folder_and_single_file(study_data) -> None:
    folder, info = load_table(study_data / "all_times")
    assert info.kind == "study_all_times" and info.first_movement == "exclude"
    assert len(folder) == 24 * 12 * 7
    assert folder.groupby(["participant", "ring", "gamma"]).size().eq(7).all()
    assert folder["movement"].between(2, 8).all()
    single, info1 = load_table(study_data / "all_times" / "part1_all_times.csv")
    assert info1.kind == "study_all_times"
    assert len(single) == 84 and single["participant"].eq(1).all()


def test_generic_column_map(study_data, tmp_path) -> None:
    raw = pd.read_csv(study_data / "all_times" / "part1_all_times.csv")
    table, info = load_table(
        study_data / "all_times" / "part1_all_times.csv",
        ["participant=pid", "gamma=auto_num", "id_bits=fitts_id_num", "mt_s=move_time"],
    )
    assert info.kind == "mapped"
    assert len(table) == len(raw)
    assert table["ring"].str.startswith("ID").all()


def test_column_map_naming_a_missing_column(study_data) -> None:
    with pytest.raises(DataError, match="nosuch"):
        load_table(study_data / "all_data.csv", {"mt_s": "nosuch"})


def test_unknown_measure_names_the_valid_ones(study_data, tmp_path) -> None:
    with pytest.raises(DataError, match="valid measures are .*tlx_ave"):
        score_file(study_data / "all_data.csv", tmp_path, measures=["tlx_average"])


@pytest.fixture(scope="module")
def scored_study(tmp_path_factory, study_data):
    out = tmp_path_factory.mktemp("study")
    summary = score_file(
        study_data / "all_data.csv", out, ["average_mt", "tlx_ave", "mdmt_ave", "per_auto"]
    )
    return summary, out


def test_score_all_data_writes_every_file(scored_study) -> None:
    _summary, out = scored_study
    for name in (
        "coefficients.json",
        "fitts.csv",
        "anova.csv",
        "posthoc.csv",
        "normality.csv",
        "report.md",
        "plots/mt_vs_id.png",
        "plots/box_linear_blend_average_mt.png",
    ):
        assert (out / name).is_file(), name
    anova = pd.read_csv(out / "anova.csv")
    assert list(anova.columns) == ANOVA_COLUMNS
    assert set(anova["effect"]) == {"ring", "gamma", "ring:gamma"}
    # measures are added to movement time, never replace it
    assert set(anova["measure"]) == {"mt_s", "average_mt", "tlx_ave", "mdmt_ave", "per_auto"}
    report = (out / "report.md").read_text()
    assert "all movements included" in report
    assert "](plots/mt_vs_id.png)" in report
    assert not list(out.glob(".*tmp*")), "temporary files left behind"


def test_study_adapted_fitts_reproduces_the_published_line(scored_study) -> None:
    """At gamma = 0 the study reports roughly MT = -0.28 + 0.54 ID; autonomy flattens it."""
    _, out = scored_study
    coefficients = json.loads((out / "coefficients.json").read_text())
    assert coefficients["schema_version"] == 1
    assert coefficients["first_movement"] == "include"
    entry = coefficients["arbiters"][STUDY_ARBITER]
    assert entry["a"]["estimate"] == pytest.approx(-0.28, abs=0.01)
    assert entry["b1"]["estimate"] == pytest.approx(0.54, abs=0.01)
    assert entry["b3"]["estimate"] < 0 and entry["b3"]["ci_high"] < 0
    assert entry["n_participants"] == 24 and entry["n_observations"] == 288
    assert entry["random_effects"].startswith("intercept")
    assert 0.0 < entry["r2_marginal"] <= entry["r2_conditional"] < 1.0
    assert entry["throughput_bps"] is None  # the study's reach rule leaves no end-point spread


def test_study_fixed_effects_equal_ols_in_the_balanced_design(scored_study, study_data) -> None:
    """In a complete balanced design the GLS fixed effects equal the OLS ones."""
    import statsmodels.formula.api as smf

    _, out = scored_study
    entry = json.loads((out / "coefficients.json").read_text())["arbiters"][STUDY_ARBITER]
    raw = pd.read_csv(study_data / "all_data.csv")
    ols = smf.ols("average_mt ~ fitts_id_num * auto_num", raw).fit()
    assert entry["a"]["estimate"] == pytest.approx(ols.params["Intercept"], abs=1e-6)
    assert entry["b1"]["estimate"] == pytest.approx(ols.params["fitts_id_num"], abs=1e-6)
    assert entry["b2"]["estimate"] == pytest.approx(ols.params["auto_num"], abs=1e-6)
    assert entry["b3"]["estimate"] == pytest.approx(ols.params["fitts_id_num:auto_num"], abs=1e-6)
    assert entry["r2_ols"] == pytest.approx(ols.rsquared, abs=1e-9)


@pytest.mark.parametrize("measure", ["average_mt", "tlx_ave", "mdmt_ave", "per_auto"])
def test_study_anova_f_matches_statsmodels_anovarm(scored_study, study_data, measure) -> None:
    """F of every effect against an independent implementation (statsmodels AnovaRM)."""
    _, out = scored_study
    anova = pd.read_csv(out / "anova.csv")
    ours = anova[anova["measure"] == measure].set_index("effect")
    raw = pd.read_csv(study_data / "all_data.csv")
    theirs = AnovaRM(raw, measure, "part_id", within=["ring_id", "auto_num"]).fit().anova_table
    assert ours.loc["ring", "F"] == pytest.approx(theirs.loc["ring_id", "F Value"], rel=1e-9)
    assert ours.loc["gamma", "F"] == pytest.approx(theirs.loc["auto_num", "F Value"], rel=1e-9)
    assert ours.loc["ring:gamma", "F"] == pytest.approx(
        theirs.loc["ring_id:auto_num", "F Value"], rel=1e-9
    )


def test_study_gg_correction_applied_where_mauchly_rejects(scored_study) -> None:
    _, out = scored_study
    anova = pd.read_csv(out / "anova.csv")
    rejected = anova["sphericity_p"] < 0.05
    assert (anova.loc[rejected, "corrected"]).all()
    assert not (anova.loc[~rejected, "corrected"]).any()
    row = anova[(anova["measure"] == "average_mt") & (anova["effect"] == "gamma")].iloc[0]
    assert bool(row["corrected"])  # autonomy's effect on MT violates sphericity (p ~ .035)
    assert row["df_num"] == pytest.approx(2 * row["epsilon"])
    assert row["df_den"] == pytest.approx(46 * row["epsilon"])


def test_study_posthoc_holm_within_levels(scored_study) -> None:
    _, out = scored_study
    posthoc = pd.read_csv(out / "posthoc.csv")
    mt = posthoc[posthoc["measure"] == "average_mt"]
    # gamma pairs within each of 4 rings (3 each) + ring pairs within each of 3 gammas (6 each)
    assert len(mt) == 4 * 3 + 3 * 6
    assert (mt["p_holm"] >= mt["p_unc"] - 1e-15).all()
    normality = pd.read_csv(out / "normality.csv")
    assert len(normality) == 5 * 12  # mt_s and the four measures asked for
    assert normality["n"].eq(24).all()
