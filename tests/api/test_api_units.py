"""The API reads a DataFrame as the command line reads a file: units declared with ``units``,
the same plausibility checks, and messages that name the API's arguments."""

from __future__ import annotations

import json

import pytest

import fittsbench
from fittsbench.core.errors import DataError
from tests.scoring.lab_tables import LAB_COLUMNS, PUBLISHED, lab_conditions


def test_a_table_in_milliseconds_does_not_score_silently(study_data, tmp_path) -> None:
    table = lab_conditions(study_data, mt="ms", length="cm")
    with pytest.raises(DataError) as err:
        fittsbench.score(table, tmp_path / "out", column_map=dict(LAB_COLUMNS))
    message = str(err.value)
    assert "milliseconds" in message and "units={'mt': 'ms'}" in message, message
    assert "--units" not in message and "--column" not in message
    assert not (tmp_path / "out" / "coefficients.json").exists()


def test_declared_units_reproduce_the_study(study_data, tmp_path) -> None:
    table = lab_conditions(study_data, mt="ms", length="cm", gamma="percent")
    summary = fittsbench.score(
        table,
        tmp_path / "out",
        column_map=dict(LAB_COLUMNS),
        units={"mt": "ms", "length": "cm", "gamma": "percent"},
        first_movement="include",
    )
    entry = summary.coefficients["arbiters"]["data"]
    for key, value in PUBLISHED.items():
        assert entry[key]["estimate"] == pytest.approx(value, abs=0.0015), key
    data = json.loads((tmp_path / "out" / "coefficients.json").read_text())["data"]
    assert data["units_declared"] == {
        "mt": "ms",
        "gamma": "percent",
        "radius": "cm",
        "width": "cm",
        "amplitude": "cm",
        "endpoint": "cm",
    }
    assert data["file"] == "DataFrame" and len(data["sha256"]) == 64
    report = (tmp_path / "out" / "report.md").read_text()
    assert "movement time ms (declared, converted to s)" in report


def test_api_messages_speak_the_apis_language(study_data, tmp_path) -> None:
    table = lab_conditions(study_data)
    with pytest.raises(DataError) as err:
        fittsbench.score(table, tmp_path / "a", units="mt=fortnights")
    assert str(err.value).startswith("units: mt='fortnights'"), str(err.value)
    with pytest.raises(DataError) as err:
        fittsbench.score(table, tmp_path / "b")  # the lab's own names, no mapping
    assert "column_map={'OURS': 'THEIRS'}" in str(err.value), str(err.value)
    with pytest.raises(DataError) as err:
        fittsbench.score(
            table, tmp_path / "c", column_map={**LAB_COLUMNS, "mt_s": "Bewegungszeiten"}
        )
    assert "column_map={'mt_s': 'Bewegungszeiten'}" in str(err.value)
    assert "did you mean {'mt_s': 'Bewegungszeit'}" in str(err.value), str(err.value)
    with pytest.raises(DataError) as err:
        fittsbench.score(
            table, tmp_path / "d", column_map=dict(LAB_COLUMNS), random_effects="slopes"
        )
    assert str(err.value).startswith("random_effects: 'slopes' is not valid"), str(err.value)


def test_the_command_line_keeps_its_own_words(study_data, tmp_path) -> None:
    from fittsbench.analysis.scoring.study_data import load_table

    path = tmp_path / "lab.csv"
    lab_conditions(study_data, mt="ms").to_csv(path, index=False)
    with pytest.raises(DataError) as err:
        load_table(path, dict(LAB_COLUMNS))
    assert "declare --units mt=ms" in str(err.value)
