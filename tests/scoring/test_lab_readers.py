"""Readers: CSV of any delimiter and decimal mark (detected and stated), Excel, parquet, and
the file's sha256 in the report; every table made from the study's own all_data.csv."""

from __future__ import annotations

import hashlib
import json

import pandas as pd
import pytest
from lab_tables import LAB_COLUMNS, PUBLISHED, lab_conditions, write_european_csv
from typer.testing import CliRunner

from fittsbench.analysis.scoring.readers import sniff_csv
from fittsbench.analysis.scoring.study_data import load_table
from fittsbench.cli import app
from fittsbench.core.errors import DataError
from fittsbench.pipelines import score_file

runner = CliRunner()


@pytest.fixture(scope="module")
def lab(study_data) -> pd.DataFrame:
    return lab_conditions(study_data)


def _b1(out) -> float:
    return json.loads((out / "coefficients.json").read_text())["arbiters"]["data"]["b1"]["estimate"]


@pytest.mark.parametrize(
    ("name", "write", "expected"),
    [
        (
            "comma.csv",
            lambda t, p: t.to_csv(p, index=False),
            "delimiter comma (','), decimal mark '.'",
        ),
        ("semicolon.csv", write_european_csv, "delimiter semicolon (';'), decimal mark ','"),
        # Each format scores the study's table (5-7 s): the rarer ones in `.ci/run`'s -m slow.
        pytest.param(
            "tab.tsv",
            lambda t, p: t.to_csv(p, sep="\t", index=False),
            "delimiter tab",
            marks=pytest.mark.slow,
        ),
        pytest.param(
            "bar.txt",
            lambda t, p: t.to_csv(p, sep="|", decimal=",", index=False),
            "decimal mark ','",
            marks=pytest.mark.slow,
        ),
        ("book.xlsx", lambda t, p: t.to_excel(p, index=False, sheet_name="Daten"), "sheet 'Daten'"),
        pytest.param(
            "table.parquet", lambda t, p: t.to_parquet(p), "parquet", marks=pytest.mark.slow
        ),
    ],
)
def test_every_format_reads_the_same_numbers_and_says_how(lab, tmp_path, name, write, expected):
    path = tmp_path / name
    write(lab, path)
    table, info = load_table(path, dict(LAB_COLUMNS))
    assert len(table) == 288
    assert table["mt_s"].sum() == pytest.approx(lab["Bewegungszeit"].sum(), rel=1e-12)
    assert expected in info.read_as
    assert info.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()
    summary = score_file(path, tmp_path / "out", column_map=dict(LAB_COLUMNS))
    assert summary.coefficients["arbiters"]["data"]["b1"]["estimate"] == pytest.approx(
        PUBLISHED["b1"], abs=5e-4
    )
    report = (tmp_path / "out" / "report.md").read_text()
    assert f"sha256 `{info.sha256}`" in report
    assert f"Read as: {info.read_as}" in report
    data = summary.coefficients["data"]
    assert data["sha256"] == info.sha256 and data["read_as"] == info.read_as


def test_a_latin1_file_with_accented_column_names_is_read(lab, tmp_path) -> None:
    renamed = lab.rename(columns={"Breite": "Größe"})
    path = tmp_path / "latin1.csv"
    renamed.to_csv(path, sep=";", decimal=",", index=False, encoding="latin-1")
    mapping = {**LAB_COLUMNS, "width_m": "Größe"}
    table, info = load_table(path, mapping)
    assert "encoding latin-1" in info.read_as
    assert table["width_m"].max() == pytest.approx(0.02)


def test_the_study_folder_states_its_files_and_hash(study_data) -> None:
    _, info = load_table(study_data / "all_times")
    assert info.read_as.startswith("24 files, each CSV, delimiter comma")
    assert len(info.sha256) == 64


def test_sniffing_finds_the_delimiter_and_decimal_mark() -> None:
    assert sniff_csv("a;b;c\n1,5;2,25;3\n4,0;5,5;6\n") == (";", ",")
    assert sniff_csv("a,b\n1.5,2\n") == (",", ".")
    assert sniff_csv("a;b\n1.5;2\n") == (";", ".")


def test_old_excel_and_damaged_files_exit_2(lab, tmp_path) -> None:
    old = tmp_path / "old.xls"
    old.write_bytes(b"\xd0\xcf\x11\xe0 not really")
    result = runner.invoke(app, ["score", str(old), "--out", str(tmp_path / "o")])
    assert result.exit_code == 2 and "save the sheet as .xlsx or CSV" in result.output
    broken = tmp_path / "broken.xlsx"
    broken.write_bytes(b"PK\x03\x04 truncated")
    with pytest.raises(DataError, match="cannot read as an Excel workbook"):
        load_table(broken, dict(LAB_COLUMNS))
