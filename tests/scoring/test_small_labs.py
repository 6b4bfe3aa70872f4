"""Small labs (6-12 participants) get t tests: ``--random-effects auto`` passes over the
structures whose fit or Satterthwaite df the data cannot support, down to the study's random
intercept, and says so; a structure asked by name is used as asked, with the reason its t tests
are missing. On the study's first participants."""

from __future__ import annotations

import json

import pandas as pd
import pytest
from typer.testing import CliRunner

from fittsbench.cli import app

runner = CliRunner()


def first_participants(study_data, tmp_path, n: int):
    """The study's all_data.csv with its first ``n`` participants only, as a file."""
    raw = pd.read_csv(study_data / "all_data.csv")
    keep = sorted(raw["part_id"].unique())[:n]
    path = tmp_path / f"first{n}.csv"
    raw[raw["part_id"].isin(keep)].to_csv(path, index=False)
    return path


def score(path, out, *options):
    result = runner.invoke(app, ["score", str(path), "--out", str(out), *options])
    assert result.exit_code == 0, result.output
    return json.loads((out / "coefficients.json").read_text())["arbiters"]["linear_blend"]


@pytest.mark.parametrize("n", [6, pytest.param(12, marks=pytest.mark.slow)])
def test_auto_gives_a_small_lab_df_and_p(study_data, tmp_path, n) -> None:
    path = first_participants(study_data, tmp_path, n)
    entry = score(path, tmp_path / "out")
    assert entry["random_effects_asked"] == "auto"
    assert entry["random_effects"] == "intercept"
    # balanced random-intercept model: each within-participant term has N - n - 3 df exactly
    for key in ("b1", "b2", "b3"):
        assert entry[key]["df"] == pytest.approx(12 * n - n - 3, rel=1e-4), key
        assert 0 <= entry[key]["p_t"] <= 1
    assert entry["b1"]["p_t"] < 1e-6  # the Fitts slope is there in 6 people
    rejected = {t["structure"]: t["problem"] for t in entry["random_effects_tried"]}
    assert "Satterthwaite df not formed" in rejected["intercept+id"]
    report = (tmp_path / "out" / "report.md").read_text()
    assert "intercept (chosen automatically)" in report
    assert "random effects simplified to 'intercept' (chosen automatically" in report
    fixed = pd.read_csv(tmp_path / "out" / "fixed_effects.csv")
    assert fixed["df"].notna().all() and fixed["p"].notna().all()


def test_a_structure_asked_by_name_is_used_and_its_missing_tests_explained(
    study_data, tmp_path
) -> None:
    path = first_participants(study_data, tmp_path, 6)
    entry = score(path, tmp_path / "out", "--random-effects", "intercept+id")
    assert entry["random_effects"] == "intercept+id"
    assert entry["b1"]["df"] is None and entry["b1"]["estimate"] == pytest.approx(0.534, abs=5e-3)
    report = (tmp_path / "out" / "report.md").read_text()
    assert "no t test (df, p) for some terms: Satterthwaite df not formed" in report
    assert "intercept+id (asked: intercept+id)" in report


@pytest.mark.slow  # two scorings of the whole study
def test_the_studys_random_intercept_model_on_all_participants(study_data, tmp_path) -> None:
    entry = score(study_data / "all_data.csv", tmp_path / "out", "--random-effects", "intercept")
    assert entry["random_effects"] == "intercept"
    assert entry["b1"]["df"] == pytest.approx(12 * 24 - 24 - 3, rel=1e-4)
    full = score(study_data / "all_data.csv", tmp_path / "full")
    assert full["random_effects"] == "intercept+gamma+id"  # 24 people support the full model


def test_an_unknown_structure_is_a_user_error_before_anything_is_written(
    study_data, tmp_path
) -> None:
    out = tmp_path / "out"
    result = runner.invoke(
        app,
        ["score", str(study_data / "all_data.csv"), "--out", str(out)]
        + ["--random-effects", "slopes"],
    )
    assert result.exit_code == 2
    assert "--random-effects: 'slopes' is not valid; valid: auto, intercept+gamma+id" in " ".join(
        result.output.split()
    )
    assert not out.exists()
