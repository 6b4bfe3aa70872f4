"""score_tables on synthetic reaches tables: files, rules and degenerate designs."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from synthetic import ANOVA_COLUMNS, make_reaches

from fittsbench.core.errors import DataError, ResultsError
from fittsbench.pipelines import ScoreOptions, ScoreSummary, score_file, score_tables
from fittsbench.report.markdown import append_section


def _coefficients(out) -> dict:
    return json.loads((out / "coefficients.json").read_text())


def test_writes_every_output(reaches, tmp_path) -> None:
    summary = score_tables(
        reaches, tmp_path, ScoreOptions(preamble="## Run\n\n- seed: 7", title="synthetic")
    )
    assert isinstance(summary, ScoreSummary)
    for name in (
        "coefficients.json",
        "fitts.csv",
        "means.csv",
        "anova.csv",
        "posthoc.csv",
        "normality.csv",
        "report.md",
        "plots/mt_vs_id.png",
        "plots/box_linear_blend_mt_s.png",
    ):
        assert (tmp_path / name).is_file(), name
    assert set(summary.files) >= {"coefficients.json", "anova.csv", "report.md"}
    anova = pd.read_csv(tmp_path / "anova.csv")
    assert list(anova.columns) == ANOVA_COLUMNS
    assert list(anova["effect"]) == ["ring", "gamma", "ring:gamma"]
    report = (tmp_path / "report.md").read_text()
    assert report.startswith("# synthetic\n\n## Run\n\n- seed: 7")
    assert "excluded" in report
    assert "linear_blend" in summary.text
    assert not [p for p in tmp_path.rglob("*") if p.name.startswith(".")]


def test_coefficients_layout_and_recovery(reaches, tmp_path) -> None:
    score_tables(reaches, tmp_path)
    coefficients = _coefficients(tmp_path)
    assert coefficients["schema_version"] == 1
    assert coefficients["first_movement"] == "exclude"
    entry = coefficients["arbiters"]["linear_blend"]
    for key in ("a", "b1", "b2", "b3"):
        assert set(entry[key]) == {"estimate", "se", "ci_low", "ci_high", "p", "t", "df", "p_t"}
        assert entry[key]["ci_low"] < entry[key]["estimate"] < entry[key]["ci_high"]
    truth = {"a": -0.28, "b1": 0.54, "b2": 0.10, "b3": -0.18}
    for key, value in truth.items():
        assert entry[key]["ci_low"] - 0.05 < value < entry[key]["ci_high"] + 0.05
    assert set(entry["fitts_by_gamma"]) == {"0.0", "0.4", "0.8"}
    assert set(entry["fitts_by_gamma"]["0.0"]) == {"a", "b", "r2"}
    assert entry["n_participants"] == 6 and entry["n_observations"] == 6 * 12
    assert isinstance(entry["converged"], bool)
    assert entry["throughput_bps"] is None  # reach_rule "command"
    assert set(entry["effective_id_bits"]) == {"0.0", "0.4", "0.8"}
    assert set(entry["effort"]) == {"human_mean_speed_mps", "human_peak_speed_mps", "robot_lead_m"}


@pytest.mark.slow  # long end-to-end check: `.ci/run` runs -m slow
def test_first_movement_rule_is_applied_and_recorded(reaches, tmp_path) -> None:
    excl = score_tables(reaches, tmp_path / "excl", ScoreOptions(first_movement="exclude"))
    incl = score_tables(reaches, tmp_path / "incl", ScoreOptions(first_movement="include"))
    mt_excl = excl.coefficients["arbiters"]["linear_blend"]["mean_mt_s"]
    mt_incl = incl.coefficients["arbiters"]["linear_blend"]["mean_mt_s"]
    # The synthetic first movement is 1 s slower: 1/8 s on the mean of 8 movements.
    assert mt_incl - mt_excl == pytest.approx(1 / 8, abs=0.02)
    assert _coefficients(tmp_path / "incl")["first_movement"] == "include"
    assert "all movements included" in (tmp_path / "incl" / "report.md").read_text()
    with pytest.raises(DataError, match="exclude"):
        score_tables(reaches, tmp_path / "bad", ScoreOptions(first_movement="drop"))


def test_failed_trials_are_dropped(reaches, tmp_path) -> None:
    trials = reaches.groupby("trial").first().reset_index()[["trial"]]
    trials["status"] = "ok"
    trials.loc[trials.index[:3], "status"] = "failed"
    summary = score_tables(reaches, tmp_path, trials=trials)
    assert "failed trials dropped: 3" in (tmp_path / "report.md").read_text()
    means = pd.read_csv(tmp_path / "means.csv")
    assert len(means) == 6 * 12 - 3
    assert summary.warnings  # the participant with missing cells leaves the ANOVA


@pytest.mark.slow  # long end-to-end check: `.ci/run` runs -m slow
def test_command_rule_has_no_throughput_but_end_effector_does(tmp_path) -> None:
    table = make_reaches(endpoint_sd_m=0.003)
    cmd = score_tables(table, tmp_path / "cmd", ScoreOptions(reach_rule="command"))
    ee = score_tables(table, tmp_path / "ee", ScoreOptions(reach_rule="end_effector"))
    assert cmd.coefficients["arbiters"]["linear_blend"]["throughput_bps"] is None
    assert "no end-point spread" in (tmp_path / "cmd" / "report.md").read_text()
    tp = ee.coefficients["arbiters"]["linear_blend"]["throughput_bps"]
    assert tp is not None and 0.5 < tp < 20
    assert "TPe =" in (tmp_path / "ee" / "report.md").read_text()


def test_single_gamma_fits_the_plain_fitts_line(tmp_path) -> None:
    table = make_reaches(gammas=(0.0,))
    summary = score_tables(table, tmp_path)
    entry = summary.coefficients["arbiters"]["linear_blend"]
    assert entry["model"] == "fitts_line"
    assert entry["b2"] is None and entry["b3"] is None
    assert entry["b1"]["estimate"] == pytest.approx(0.54, abs=0.05)
    assert "not identifiable" in entry["model_note"]
    assert list(summary.anova["effect"]) == ["ring"]


def test_single_id_fits_the_gamma_line(tmp_path) -> None:
    table = make_reaches(rings=((0.06, 0.02),))
    summary = score_tables(table, tmp_path)
    entry = summary.coefficients["arbiters"]["linear_blend"]
    assert entry["model"] == "gamma_line"
    assert entry["b1"] is None and entry["b3"] is None and entry["b2"] is not None
    assert list(summary.anova["effect"]) == ["gamma"]


def test_single_participant_falls_back_to_ols(tmp_path) -> None:
    table = make_reaches(n_participants=1)
    entry = score_tables(table, tmp_path).coefficients["arbiters"]["linear_blend"]
    assert entry["random_effects"] == "none"
    assert entry["n_participants"] == 1


def test_several_arbiters_are_scored_separately(tmp_path) -> None:
    table = pd.concat(
        [
            make_reaches(arbiter="linear_blend", seed=1),
            make_reaches(arbiter="policy", b3=-0.3, seed=2),
        ]
    )
    summary = score_tables(table, tmp_path)
    assert summary.arbiters == ("linear_blend", "policy")
    assert set(summary.anova["arbiter"]) == {"linear_blend", "policy"}
    assert (tmp_path / "plots" / "box_policy_mt_s.png").is_file()


def test_missing_column_is_named(reaches, tmp_path) -> None:
    with pytest.raises(DataError, match="id_bits"):
        score_tables(reaches.drop(columns="id_bits"), tmp_path)


def test_score_file_on_a_reaches_csv_and_a_result_folder(reaches, tmp_path) -> None:
    folder = tmp_path / "run"
    folder.mkdir()
    reaches.to_parquet(folder / "reaches.parquet")
    trials = reaches.groupby("trial").first().reset_index()[["trial"]].assign(status="ok")
    trials.to_parquet(folder / "trials.parquet")
    summary = score_file(folder, tmp_path / "out", measures=["mt_s", "robot_lead_m"])
    assert summary.first_movement == "exclude"
    assert set(summary.anova["measure"]) == {"mt_s", "robot_lead_m"}
    reaches.to_csv(tmp_path / "reaches.csv", index=False)
    again = score_file(tmp_path / "reaches.csv", tmp_path / "out2")
    assert again.coefficients["arbiters"]["linear_blend"]["b1"]["estimate"] == pytest.approx(
        summary.coefficients["arbiters"]["linear_blend"]["b1"]["estimate"], abs=1e-9
    )


def test_score_file_errors_name_the_file(tmp_path) -> None:
    with pytest.raises(DataError, match="nope.csv"):
        score_file(tmp_path / "nope.csv", tmp_path / "out")
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y\n1,2\n")
    with pytest.raises(DataError, match=r"bad\.csv: missing column"):
        score_file(bad, tmp_path / "out")


def test_append_section(reaches, tmp_path) -> None:
    score_tables(reaches, tmp_path)
    append_section(tmp_path, "## Extra\n\nmore text")
    assert (tmp_path / "report.md").read_text().rstrip().endswith("more text")
    with pytest.raises(ResultsError, match="report.md"):
        append_section(tmp_path / "empty", "x")


def test_effort_from_trajectories(tmp_path) -> None:
    from fittsbench.analysis.scoring.effort import effort_from_trajectories, target_offset_m

    ty, tz = target_offset_m(np.array([5]), np.array([0.06]))
    t = np.linspace(0.0, 1.0, 41)
    traj = pd.DataFrame(
        {
            "trial": 1,
            "t_s": t,
            "uh_y": 0.05 * t,
            "uh_z": 0.0 * t,  # 0.05 m/s along y
            "ur_y": ty[0] * np.ones_like(t),
            "ur_z": tz[0] * np.ones_like(t),  # on the target
        }
    )
    reach = pd.DataFrame(
        {"trial": [1], "target": [5], "t_start_s": [0.0], "t_reach_s": [1.0], "radius_m": [0.06]}
    )
    out = effort_from_trajectories(reach, traj)
    assert out["human_mean_speed_mps"].iloc[0] == pytest.approx(0.05)
    assert out["human_peak_speed_mps"].iloc[0] == pytest.approx(0.05)
    expected_lead = np.mean(np.hypot(0.05 * t - ty[0], tz[0]))
    assert out["robot_lead_m"].iloc[0] == pytest.approx(expected_lead)
