"""A lab's table read safely: declared units, plausibility, one column mapping for every
command. Every table is made from the study's own files (see ``lab_tables.py``)."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
import yaml
from lab_tables import LAB_COLUMNS, PUBLISHED, lab_column_options, lab_conditions, lab_movements
from synthetic import make_reaches
from typer.testing import CliRunner

from fittsbench.analysis.calibration import load_gamma0_cells
from fittsbench.analysis.scoring.study_data import load_table, read_mapping_file
from fittsbench.analysis.scoring.units import parse_units
from fittsbench.cli import app
from fittsbench.core.errors import DataError
from fittsbench.pipelines import score_file, score_tables

runner = CliRunner()


def _score(args: list[str]):
    return runner.invoke(app, ["score", *args])


# --- 1. units and plausibility ---------------------------------------------------------------


def test_milliseconds_without_units_exit_2_saying_how_to_declare(study_data, tmp_path) -> None:
    path = tmp_path / "lab.csv"
    lab_conditions(study_data, mt="ms").to_csv(path, index=False)
    out = tmp_path / "out"
    result = _score([str(path), "--out", str(out), *lab_column_options()])
    assert result.exit_code == 2, result.output
    assert "looks like milliseconds: declare --units mt=ms" in result.output
    assert not out.exists()


def test_centimetres_without_units_exit_2_naming_the_length_unit(study_data, tmp_path) -> None:
    path = tmp_path / "lab.csv"
    lab_conditions(study_data, length="cm").to_csv(path, index=False)
    result = _score([str(path), "--out", str(tmp_path / "o"), *lab_column_options()])
    assert result.exit_code == 2, result.output
    assert "looks like centimetres: declare --units length=cm" in result.output


def test_millimetre_widths_alone_name_the_width(study_data, tmp_path) -> None:
    table = lab_conditions(study_data)
    table["Breite"] = table["Breite"] * 1000
    path = tmp_path / "lab.csv"
    table.to_csv(path, index=False)
    with pytest.raises(DataError, match="looks like millimetres: declare --units width=mm"):
        load_table(path, dict(LAB_COLUMNS))


def test_gamma_in_percent_is_caught(study_data, tmp_path) -> None:
    path = tmp_path / "lab.csv"
    lab_conditions(study_data, gamma="percent").to_csv(path, index=False)
    with pytest.raises(DataError, match="looks like percent: declare --units gamma=percent"):
        load_table(path, dict(LAB_COLUMNS))


@pytest.mark.slow  # long end-to-end check: `.ci/run` runs -m slow
def test_declared_units_give_the_study_coefficients_and_the_report_states_them(
    study_data, tmp_path
) -> None:
    path = tmp_path / "lab.csv"
    lab_conditions(study_data, mt="ms", length="cm", gamma="percent").to_csv(path, index=False)
    out = tmp_path / "out"
    result = _score(
        [str(path), "--out", str(out), *lab_column_options(), "--units", "mt=ms,length=cm"]
        + ["--units", "gamma=percent"]
    )
    assert result.exit_code == 0, result.output
    entry = json.loads((out / "coefficients.json").read_text())
    for key, value in PUBLISHED.items():
        assert entry["arbiters"]["data"][key]["estimate"] == pytest.approx(value, abs=5e-4)
    assert entry["data"]["units_declared"] == {
        "mt": "ms",
        "radius": "cm",
        "width": "cm",
        "amplitude": "cm",
        "endpoint": "cm",
        "gamma": "percent",
    }
    report = (out / "report.md").read_text()
    assert "Units: movement time ms (declared, converted to s); radius cm" in report
    assert "gamma percent (declared, converted to fraction)" in report


def test_a_fittsbench_table_states_its_own_units(tmp_path) -> None:
    score_tables(make_reaches(), tmp_path)
    assert "- Units: movement time s; radius m; width m" in (tmp_path / "report.md").read_text()


def test_one_implausible_movement_time_is_named_with_its_row(study_data, tmp_path) -> None:
    table = lab_movements(study_data)
    table.loc[5, "mt_s"] = 45.0
    path = tmp_path / "moves.csv"
    table.to_csv(path, index=False)
    with pytest.raises(DataError, match=r"'mt_s' = 45 s \(row 6\) is outside the plausible range"):
        load_table(path)


def test_id_outside_the_fitts_range_is_refused(study_data, tmp_path) -> None:
    table = lab_conditions(study_data)
    table["ID"] = table["ID"] * 10  # 28-46 "bits"
    path = tmp_path / "lab.csv"
    table.to_csv(path, index=False)
    with pytest.raises(DataError, match=r"'id_bits' has a median of .* outside .* 0.5-12"):
        load_table(path, dict(LAB_COLUMNS))


def test_units_declarations_are_checked() -> None:
    assert parse_units("mt=ms, length=cm") == {
        "mt": "ms",
        "radius": "cm",
        "width": "cm",
        "amplitude": "cm",
        "endpoint": "cm",
    }
    assert parse_units(["gamma=%", "radius=mm"]) == {"gamma": "percent", "radius": "mm"}
    with pytest.raises(DataError, match="did you mean 'gamma'"):
        parse_units("gama=percent")
    with pytest.raises(DataError, match="mt='cm' is not a unit of time; valid: s, ms, min"):
        parse_units("mt=cm")
    with pytest.raises(DataError, match="QUANTITY=UNIT"):
        parse_units("ms")


def test_study_files_take_only_a_movement_time_unit(study_data, tmp_path) -> None:
    raw = pd.read_csv(study_data / "all_data.csv")
    raw["average_mt"] = raw["average_mt"] * 1000
    raw.to_csv(tmp_path / "all_data.csv", index=False)
    with pytest.raises(DataError, match="declare --units mt=ms"):
        load_table(tmp_path / "all_data.csv")
    table, info = load_table(tmp_path / "all_data.csv", units="mt=ms")
    assert info.kind == "study_all_data"
    assert table["mt_s"].median() == pytest.approx(raw["average_mt"].median() / 1000)
    with pytest.raises(DataError, match="do not apply"):
        load_table(tmp_path / "all_data.csv", units="radius=cm")


def test_calibrate_and_validate_read_units_too(study_data, tmp_path) -> None:
    path = tmp_path / "moves.csv"
    lab_movements(study_data, mt="ms").to_csv(path, index=False)
    result = runner.invoke(
        app, ["calibrate", str(path), "--model", "intermittent", "--out", str(tmp_path / "p.yaml")]
    )
    assert result.exit_code == 2 and "declare --units mt=ms" in result.output, result.output
    result = runner.invoke(app, ["validate", "--data", str(path), "--engine", "kinematic"])
    assert result.exit_code == 2 and "declare --units mt=ms" in result.output, result.output
    cells, note = load_gamma0_cells(path, units="mt=ms")
    reference, _ = load_gamma0_cells(study_data / "all_times")
    merged = cells.merge(reference, on=["participant", "ring"], suffixes=("", "_study"))
    assert len(merged) == 96
    assert (merged["mt_s"] - merged["mt_s_study"]).abs().max() < 1e-9


# --- 2. one column mapping for every command ------------------------------------------------


def test_a_table_without_arbiter_or_ring_is_one_condition_with_rings_from_r_and_w(
    study_data, tmp_path
) -> None:
    path = tmp_path / "moves.csv"
    lab_movements(study_data).to_csv(path, index=False)
    table, info = load_table(path)
    assert info.kind == "table"
    assert set(table["arbiter"]) == {"data"}
    assert set(table["ring"]) == {"R0.06-W0.02", "R0.12-W0.02", "R0.06-W0.01", "R0.12-W0.01"}
    summary = score_file(path, tmp_path / "out")
    assert summary.arbiters == ("data",)
    # calibrate reads the same table with the same columns
    cells, _ = load_gamma0_cells(path)
    assert cells["participant"].nunique() == 24 and cells["ring"].nunique() == 4


def test_the_same_required_columns_for_score_calibrate_and_validate(study_data, tmp_path) -> None:
    path = tmp_path / "moves.csv"
    lab_movements(study_data).drop(columns=["width_m"]).to_csv(path, index=False)
    expected = "missing column(s) ['id_bits (or radius_m and width_m)']"
    for args in (
        ["score", str(path), "--out", str(tmp_path / "s")],
        ["calibrate", str(path), "--model", "intermittent", "--out", str(tmp_path / "p.yaml")],
        ["validate", "--data", str(path), "--engine", "kinematic"],
    ):
        result = runner.invoke(app, args)
        assert result.exit_code == 2, result.output
        assert expected in result.output and "Traceback" not in result.output, args


def test_calibrate_and_validate_take_the_column_mapping(study_data, tmp_path) -> None:
    path = tmp_path / "lab.csv"
    table = lab_movements(study_data).rename(columns={"participant": "subj", "mt_s": "time"})
    table.to_csv(path, index=False)
    cells, note = load_gamma0_cells(path, column_map=["participant=subj", "mt_s=time"])
    assert len(cells) == 96 and "columns mapped" in note
    result = runner.invoke(
        app,
        ["validate", "--data", str(path), "-c", "participant=subj", "-c", "mt_s=time"]
        + ["--engine", "kinematic", "--participants", "1"],
    )
    assert result.exit_code == 0, result.output
    assert "held out" in result.output


def test_a_reversed_mapping_gets_a_hint_to_swap(study_data, tmp_path) -> None:
    path = tmp_path / "lab.csv"
    lab_conditions(study_data).to_csv(path, index=False)
    options = lab_column_options()
    options[options.index("mt_s=Bewegungszeit")] = "Bewegungszeit=mt_s"
    result = _score([str(path), "--out", str(tmp_path / "o"), *options])
    assert result.exit_code == 2, result.output
    assert "looks reversed" in result.output
    assert "swap it to --column mt_s=Bewegungszeit" in result.output


def test_a_misspelt_column_gets_did_you_mean(study_data, tmp_path) -> None:
    path = tmp_path / "lab.csv"
    lab_conditions(study_data).to_csv(path, index=False)
    mapping = {**LAB_COLUMNS, "mt_s": "Bewegungszet"}
    with pytest.raises(DataError, match="did you mean mt_s=Bewegungszeit"):
        load_table(path, mapping)
    mapping = {k: v for k, v in LAB_COLUMNS.items() if k != "mt_s"} | {"mt": "Bewegungszeit"}
    with pytest.raises(DataError, match="did you mean mt_s=Bewegungszeit"):
        load_table(path, mapping)


def test_a_misspelt_measure_gets_did_you_mean(study_data, tmp_path) -> None:
    path = tmp_path / "lab.csv"
    lab_conditions(study_data).to_csv(path, index=False)
    result = _score(
        [str(path), "--out", str(tmp_path / "o"), *lab_column_options(), "--measure", "TXL"]
    )
    assert result.exit_code == 2, result.output
    assert "did you mean 'TLX'" in result.output


@pytest.mark.slow  # long end-to-end check: `.ci/run` runs -m slow
def test_a_mapping_file_declares_columns_and_units_once(study_data, tmp_path) -> None:
    path = tmp_path / "lab.csv"
    lab_conditions(study_data, mt="ms", length="mm").to_csv(path, index=False)
    mapping = tmp_path / "lab-mapping.yaml"
    mapping.write_text(
        yaml.safe_dump({"columns": dict(LAB_COLUMNS), "units": {"mt": "ms", "length": "mm"}})
    )
    columns, units = read_mapping_file(mapping)
    assert columns == LAB_COLUMNS and units["width"] == "mm"
    result = _score([str(path), "--out", str(tmp_path / "o"), "--mapping", str(mapping)])
    assert result.exit_code == 0, result.output
    entry = json.loads((tmp_path / "o" / "coefficients.json").read_text())["arbiters"]["data"]
    assert entry["b1"]["estimate"] == pytest.approx(PUBLISHED["b1"], abs=5e-4)
    cells, _ = load_gamma0_cells(path, column_map=columns, units=units)
    assert len(cells) == 96
    bad = tmp_path / "bad.yaml"
    bad.write_text("colums: {}\n")
    result = _score([str(path), "--out", str(tmp_path / "o2"), "--mapping", str(bad)])
    assert result.exit_code == 2 and "unknown key(s) ['colums']" in result.output


def test_mapping_errors_are_exit_2_with_the_form(study_data, tmp_path: Path) -> None:
    path = tmp_path / "lab.csv"
    lab_conditions(study_data).to_csv(path, index=False)
    result = _score([str(path), "--out", str(tmp_path / "o"), "--column", "participant"])
    assert result.exit_code == 2 and "OUR_COLUMN=THEIR_COLUMN" in result.output
