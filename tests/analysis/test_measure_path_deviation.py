"""The example measure added in one file (fittsbench_cli/fittsbench/analysis/measures/path_deviation.py):
its values on paths with known answers, and its place in a real run's outputs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fittsbench.analysis import compare
from fittsbench.analysis.measures import MEASURES
from fittsbench.analysis.measures.path_deviation import path_deviation
from fittsbench.analysis.verdicts import verdict_measures

from .test_measures import _movement, run_with_a_new_measure  # noqa: F401 - the shared run


def test_path_deviation_on_known_paths() -> None:
    line = np.column_stack([np.linspace(0, 0.1, 11), np.zeros(11), np.zeros(11)])
    assert path_deviation(_movement(line)) == 0.0
    # Out 0.02 m across and back over a 0.1 m chord: samples 0, 0.01, 0.02, 0.01, 0 m from the
    # line (mean 0.008 m).
    x = np.linspace(0, 0.1, 5)
    tent = np.column_stack([x, np.zeros(5), [0.0, 0.01, 0.02, 0.01, 0.0]])
    assert path_deviation(_movement(tent)) == pytest.approx(0.008, abs=1e-12)
    # The same shape rotated and moved in space: the same deviation.
    rot = np.array([[0.0, -1.0, 0.0], [0.6, 0.0, 0.8], [-0.8, 0.0, 0.6]])
    moved = tent @ rot.T + np.array([0.4, -0.2, 0.5])
    assert path_deviation(_movement(moved)) == pytest.approx(0.008, abs=1e-12)
    # A movement that ends where it started: the mean distance from the start.
    loop = np.array([[0.0, 0, 0], [0.03, 0, 0], [0.0, 0.04, 0], [0.0, 0, 0]])
    assert path_deviation(_movement(loop)) == pytest.approx((0.03 + 0.04) / 4)


def test_it_is_in_the_table_and_every_output_that_reads_it(
    run_with_a_new_measure: Path,  # noqa: F811
) -> None:
    assert MEASURES.get("path_deviation_m").level == "movement"
    assert "path_deviation_m" in compare.scalar_names()
    assert "path_deviation_m" in verdict_measures()
    out = run_with_a_new_measure
    entry = json.loads((out / "coefficients.json").read_text())["arbiters"]["linear_blend"]
    assert 0.0 < entry["path_deviation_m"] < 0.01
    assert set(entry["effort"]["path_deviation_m"]) == {"0.0", "0.8"}
    assert "- `path_deviation_m` [m]: Mean distance" in (out / "report.md").read_text()
    rows = compare.comparison_rows([compare.load_result(out)])
    assert rows[0]["path_deviation_m"] == entry["path_deviation_m"]
    assert "path deviation [m]" in compare.format_rows(rows, "md")
