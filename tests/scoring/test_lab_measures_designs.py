"""Measures added to movement time, and every design a lab runs scored (one gamma, one ring,
unbalanced and missing cells, blocks). Tables are made from the study's own files."""

from __future__ import annotations

import numpy as np
import pandas as pd
from fittsbench.cli import app
from fittsbench.pipelines import score_file
from lab_tables import LAB_COLUMNS, lab_column_options, lab_conditions
from typer.testing import CliRunner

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
