"""Measures added to movement time, and every design a lab runs scored (one gamma, one ring,
unbalanced and missing cells, blocks). Tables are made from the study's own files."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from lab_tables import LAB_COLUMNS, lab_column_options, lab_conditions
from typer.testing import CliRunner

from fittsbench.cli import app
from fittsbench.pipelines import score_file

runner = CliRunner()


# --- 3. measures are added, never replace movement time --------------------------------------


def test_a_measure_is_added_to_movement_time(study_data, tmp_path) -> None:
    path = tmp_path / "lab.csv"
    lab_conditions(study_data).to_csv(path, index=False)
    summary = score_file(path, tmp_path / "out", ["TLX"], column_map=dict(LAB_COLUMNS))
    assert list(dict.fromkeys(summary.anova["measure"])) == ["mt_s", "TLX"]
    anova = pd.read_csv(tmp_path / "out" / "anova.csv")
    assert set(anova["measure"]) == {"mt_s", "TLX"}
    assert summary.coefficients["measures"] == ["mt_s", "TLX"]
    assert (tmp_path / "out" / "plots" / "box_data_mt_s.png").is_file()
    assert (tmp_path / "out" / "plots" / "box_data_TLX.png").is_file()


@pytest.mark.slow  # long end-to-end check: `.ci/run` runs -m slow
def test_constant_and_missing_measures_are_reported_with_a_warning(study_data, tmp_path) -> None:
    table = lab_conditions(study_data).assign(Puls=np.nan)
    path = tmp_path / "lab.csv"
    table.to_csv(path, index=False)
    out = tmp_path / "out"
    result = runner.invoke(
        app,
        ["score", str(path), "--out", str(out), *lab_column_options()]
        + ["--measure", "Sitzung", "--measure", "Puls"],
    )
    assert result.exit_code == 0, result.output
    assert "warning: data, Sitzung: the measure is constant (every value is 1)" in result.output
    assert "warning: data, Puls: every value is missing" in result.output
    report = (out / "report.md").read_text()
    assert "Not analysed:" in report and "the measure is constant" in report
    anova = pd.read_csv(out / "anova.csv")
    assert set(anova["measure"]) == {"mt_s"}  # movement time still analysed
    assert not (out / "plots" / "box_data_Sitzung.png").exists()


# --- 4. any design a lab runs ------------------------------------------------------------------


def _conditions_csv(study_data, tmp_path, keep=None, name="lab.csv"):
    table = lab_conditions(study_data)
    if keep is not None:
        table = table[keep(table)]
    path = tmp_path / name
    table.to_csv(path, index=False)
    return path


def test_one_gamma_level_is_scored(study_data, tmp_path) -> None:
    path = _conditions_csv(study_data, tmp_path, lambda t: t["Assistenz"] == 0.0)
    summary = score_file(path, tmp_path / "out", column_map=dict(LAB_COLUMNS))
    entry = summary.coefficients["arbiters"]["data"]
    assert entry["model"] == "fitts_line" and entry["b2"] is None and entry["b3"] is None
    assert entry["b1"]["estimate"] == pytest.approx(0.54, abs=0.03)
    assert list(summary.anova["effect"]) == ["ring"]
    assert "not identifiable" in (tmp_path / "out" / "report.md").read_text()


def test_one_gamma_level_with_mauchly_undefined_is_scored(study_data, tmp_path) -> None:
    """The design that raised a ZeroDivisionError / KeyError 'p_GG_corr' before: one gamma
    level, three rings, two participants."""
    path = _conditions_csv(
        study_data,
        tmp_path,
        lambda t: (
            (t["Assistenz"] == 0.8) & t["Proband"].isin([1, 2]) & (t["Radius"] < 0.1)
            | (t["Assistenz"] == 0.8) & t["Proband"].isin([1, 2]) & (t["Breite"] > 0.015)
        ),
    )
    summary = score_file(path, tmp_path / "out", column_map=dict(LAB_COLUMNS))
    row = summary.anova.iloc[0]
    assert row["effect"] == "ring" and bool(row["corrected"])
    assert "Mauchly's test undefined" in row["note"]


def test_a_run_with_one_gamma_level_is_scored(write_scenario, tmp_path) -> None:
    path = write_scenario(
        {
            "name": "single-gamma",
            "seed": 3,
            "task": {
                "rings": [
                    {"radius_m": 0.06, "width_m": 0.02, "reference_duration_s": 0.8},
                    {"radius_m": 0.12, "width_m": 0.02, "reference_duration_s": 1.3},
                    {"radius_m": 0.06, "width_m": 0.01, "reference_duration_s": 0.8},
                ],
                "trial_timeout_s": 20,
            },
            "autonomy": {"levels": [0.8]},
            "human": {"participants": 2},
        }
    )
    out = tmp_path / "run"
    result = runner.invoke(app, ["run", str(path), "--out", str(out), "-j", "1", "-q"])
    assert result.exit_code == 0, result.output
    anova = pd.read_csv(out / "anova.csv")
    assert list(anova["effect"]) == ["ring"]
    assert "KeyError" not in (out / "report.md").read_text()


def test_one_ring_is_scored(study_data, tmp_path) -> None:
    path = _conditions_csv(
        study_data, tmp_path, lambda t: (t["Radius"] == 0.06) & (t["Breite"] == 0.02)
    )
    summary = score_file(path, tmp_path / "out", column_map=dict(LAB_COLUMNS))
    entry = summary.coefficients["arbiters"]["data"]
    assert entry["model"] == "gamma_line" and entry["b1"] is None
    assert list(summary.anova["effect"]) == ["gamma"]


@pytest.mark.slow  # long end-to-end check: `.ci/run` runs -m slow
def test_unbalanced_cells_are_averaged_and_stated(study_data, tmp_path) -> None:
    from lab_tables import lab_movements

    table = lab_movements(study_data)
    rng = np.random.default_rng(4)
    table = table.drop(index=rng.choice(table.index, size=500, replace=False))
    path = tmp_path / "moves.csv"
    table.to_csv(path, index=False)
    summary = score_file(path, tmp_path / "out")
    report = (tmp_path / "out" / "report.md").read_text()
    means = pd.read_csv(tmp_path / "out" / "means.csv")
    low, high = int(means["n_rows"].min()), int(means["n_rows"].max())
    assert low < high == 7
    assert f"Rows per participant x condition: {low} to {high}" in report
    assert summary.coefficients["arbiters"]["data"]["n_observations"] == len(means)


@pytest.mark.slow  # long end-to-end: `.ci/run` runs it (`-m slow`)
def test_missing_cells_leave_the_anova_with_the_reason(study_data, tmp_path) -> None:
    def drop(t):
        return ~(t["Proband"].isin([3, 7, 11]) & (t["Assistenz"] == 0.4) & (t["Radius"] == 0.12))

    path = _conditions_csv(study_data, tmp_path, drop)
    summary = score_file(path, tmp_path / "out", column_map=dict(LAB_COLUMNS))
    assert any("3 participant(s) without every ring x gamma cell" in w for w in summary.warnings)
    entry = summary.coefficients["arbiters"]["data"]
    assert entry["n_observations"] == 288 - 6 and entry["n_participants"] == 24
    row = summary.anova.set_index("effect").loc["ring"]
    assert row["ddof2"] == 3 * (21 - 1)  # 21 complete participants

    # Only one participant complete: the reason is stated, nothing crashes.
    def only(t):
        return t["Proband"].eq(1) | (t["Assistenz"] == 0.0)

    path = _conditions_csv(study_data, tmp_path, only, name="sparse.csv")
    sparse = score_file(path, tmp_path / "sparse", column_map=dict(LAB_COLUMNS))
    report = (tmp_path / "sparse" / "report.md").read_text()
    assert "Not analysed:" in report
    assert sparse.coefficients["not_computed"]


@pytest.mark.slow  # long end-to-end: `.ci/run` runs it (`-m slow`)
def test_blocks_give_a_learning_effect(study_data, tmp_path) -> None:
    raw = pd.read_csv(study_data / "all_data.csv")
    table = lab_conditions(study_data).assign(Sitzung=np.where(raw["trial_number"] <= 6, 1, 2))
    mapping = {**LAB_COLUMNS, "block": "Sitzung"}
    path = tmp_path / "lab.csv"
    table.to_csv(path, index=False)
    summary = score_file(path, tmp_path / "out", column_map=mapping)
    learning = pd.read_csv(tmp_path / "out" / "learning.csv")
    assert list(learning["block"].astype(str)) == ["1", "2"]
    assert learning["n_participants"].eq(24).all()
    trend = summary.coefficients["arbiters"]["data"]["learning"]
    assert trend["n_participants"] == 24 and trend["df"] == 23
    assert "## Learning across blocks" in (tmp_path / "out" / "report.md").read_text()
    # A known practice effect added to the second block is recovered.
    shifted = table.copy()
    shifted.loc[shifted["Sitzung"] == 2, "Bewegungszeit"] -= 0.2
    shifted.to_csv(tmp_path / "shifted.csv", index=False)
    again = score_file(tmp_path / "shifted.csv", tmp_path / "out2", column_map=mapping)
    slope = again.coefficients["arbiters"]["data"]["learning"]["slope_s_per_block"]
    assert slope - trend["slope_s_per_block"] == pytest.approx(-0.2, abs=0.03)
