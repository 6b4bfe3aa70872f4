"""The issue's "done when": a lab's table in milliseconds and centimetres, with semicolons and
decimal commas and its own column names, declared once, reproduces the study's published
coefficients through `score` and calibrates a population through `calibrate`."""

from __future__ import annotations

import json

import pytest
import yaml
from lab_tables import LAB_COLUMNS, PUBLISHED, lab_conditions, write_european_csv
from typer.testing import CliRunner

from fittsbench.cli import app

runner = CliRunner()


@pytest.fixture(scope="module")
def lab_files(study_data, tmp_path_factory):
    folder = tmp_path_factory.mktemp("lab")
    table = write_european_csv(
        lab_conditions(study_data, mt="ms", length="cm"), folder / "messungen.csv"
    )
    text = table.read_text()
    assert ";" in text.splitlines()[0] and "," in text.splitlines()[1]  # as a lab saves it
    mapping = folder / "labor.yaml"
    mapping.write_text(
        yaml.safe_dump({"columns": dict(LAB_COLUMNS), "units": {"mt": "ms", "length": "cm"}})
    )
    return table, mapping


def test_a_lab_table_declared_once_reproduces_the_published_coefficients(
    lab_files, tmp_path
) -> None:
    table, mapping = lab_files
    out = tmp_path / "scored"
    result = runner.invoke(app, ["score", str(table), "--out", str(out), "--mapping", str(mapping)])
    assert result.exit_code == 0, result.output
    coefficients = json.loads((out / "coefficients.json").read_text())
    entry = coefficients["arbiters"]["data"]
    for key, value in PUBLISHED.items():
        assert round(entry[key]["estimate"], 3) == value, key
    assert coefficients["first_movement"] == "include"  # condition means, as published
    report = (out / "report.md").read_text()
    assert "delimiter semicolon (';'), decimal mark ','" in report
    assert "movement time ms (declared, converted to s)" in report
    assert "radius cm (declared, converted to m)" in report


def test_the_same_declaration_calibrates_a_population(lab_files, tmp_path) -> None:
    table, mapping = lab_files
    out = tmp_path / "population.yaml"
    result = runner.invoke(
        app,
        ["calibrate", str(table), "--model", "intermittent", "--out", str(out)]
        + ["--mapping", str(mapping), "--design", "8", "--iterations", "1"],
    )
    assert result.exit_code == 0, result.output
    population = yaml.safe_load(out.read_text())
    recorded = population["calibration"]
    assert recorded["options"]["design"] == 8 and recorded["options"]["iterations"] == 1
    assert recorded["participants"] == 24 and len(recorded["rings"]) == 4
    assert "columns mapped" in recorded["source"] and "'mt': 'ms'" in recorded["source"]


def test_without_the_declaration_the_lab_table_is_refused(lab_files, tmp_path) -> None:
    table, _ = lab_files
    columns = [a for ours, theirs in LAB_COLUMNS.items() for a in ("-c", f"{ours}={theirs}")]
    result = runner.invoke(app, ["score", str(table), "--out", str(tmp_path / "o"), *columns])
    assert result.exit_code == 2
    assert "declare --units" in result.output
