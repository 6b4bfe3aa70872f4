"""Measures as a declared table (fittsbench.analysis.measures): the table's rules, the shipped
movement measures on paths with known answers, and one measure added by registration alone
reaching scoring, the report, the verdict's list and ``compare`` with no other change.
(``test_measure_path_deviation.py``: the shipped example, a measure in one file.)"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from fittsbench.analysis import compare
from fittsbench.analysis.measures import LEVELS, MEASURES, Measure, Movement, movement_measures
from fittsbench.analysis.measures.shared_control import path_efficiency
from fittsbench.analysis.verdicts import verdict_measures

from ..conftest import small_scenario_dict


def _movement(tcp: np.ndarray, alpha: float = 0.0) -> Movement:
    n = len(tcp)
    zeros = np.zeros(n)
    return Movement(
        {}, np.arange(n) * 0.025, zeros, zeros, zeros, zeros,
        tcp[:, 0], tcp[:, 1], tcp[:, 2], np.full(n, alpha),
    )  # fmt: skip


def test_the_table_declares_every_measure_once_with_a_unit_label_and_level() -> None:
    names = MEASURES.names()
    assert len(names) == len(set(names))
    for m in MEASURES:
        assert m.level in LEVELS and m.unit and m.label and m.description.endswith(".")
    assert {"mean_mt_s", "throughput_bps", "path_efficiency", "limit_clipped_steps"} <= set(names)


def test_compare_and_the_gate_read_the_table() -> None:
    tolerances = compare.default_tolerances()
    for m in MEASURES:
        assert (m.name in tolerances) == (m.tolerance is not None), m.name
        assert (m.name in compare.scalar_names()) == (m.compare or m.tolerance is not None)
    assert tolerances["mean_mt_s"] == compare.Tolerance(0.02, 0.05)
    assert compare.SE_KEYS == {"mean_mt_s": "mean_mt_se_s"}
    assert set(verdict_measures()) == {m.name for m in MEASURES if m.verdict}


def test_a_bad_level_or_a_trial_measure_without_compute_is_refused() -> None:
    with pytest.raises(ValueError, match="level"):
        Measure("x", "-", "x", "cell", "x.")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="needs compute"):
        Measure("x", "-", "x", "trial", "x.")
    with pytest.raises(ValueError, match="registered twice"):
        MEASURES.register(Measure("mean_mt_s", "s", "MT", "movement", "Another."))


def test_path_efficiency_on_known_paths() -> None:
    line = np.column_stack([np.linspace(0, 0.1, 11), np.zeros(11), np.zeros(11)])
    assert path_efficiency(_movement(line)) == pytest.approx(1.0)
    x = np.linspace(0, 0.1, 5)
    tent = np.column_stack([x, np.zeros(5), [0.0, 0.01, 0.02, 0.01, 0.0]])
    assert path_efficiency(_movement(tent)) == pytest.approx(0.1 / (2 * np.hypot(0.05, 0.02)))


def test_movements_are_cut_from_the_log_between_activation_and_reach() -> None:
    t = np.arange(0, 1.0001, 0.025)
    log = pd.DataFrame(
        {"trial": 0, "t_s": t, "uh_y": t, "uh_z": 0.0, "ur_y": 0.0, "ur_z": 0.0,
         "tcp_x": t, "tcp_y": 0.0, "tcp_z": np.where(t > 0.5, 0.01, 0.0), "alpha": t}
    )  # fmt: skip
    reaches = pd.DataFrame(
        {"trial": [0, 0, 1], "t_start_s": [0.0, 0.5, 0.0], "t_reach_s": [0.5, 1.0, 1.0]}
    )
    out = movement_measures(reaches, log)
    # The first half is straight, the second has one sample at 0.5 s off the line.
    assert out["path_efficiency"].iloc[0] == pytest.approx(1.0)
    assert out["path_efficiency"].iloc[1] < 1.0
    assert out["robot_share"].iloc[0] == pytest.approx(np.mean(t[t <= 0.5]))
    assert np.isnan(out["path_efficiency"].iloc[2])  # trial 1 has no log


def _peak_alpha(m: Movement) -> float:
    return float(np.max(m.alpha))


PEAK_ALPHA = Measure(
    "peak_alpha",
    "-",
    "peak robot share",
    "movement",
    "The robot's largest share of the blend in the movement.",
    compute=_peak_alpha,
    compare=True,
    verdict=True,
)


@pytest.fixture(scope="module")
def run_with_a_new_measure(tmp_path_factory: pytest.TempPathFactory) -> Path:
    import fittsbench

    out = tmp_path_factory.mktemp("measure") / "run"
    spec = small_scenario_dict(human={"participants": 2})
    with MEASURES.temporarily(PEAK_ALPHA):
        fittsbench.run(spec, out=out, jobs=1)
    return out


def test_a_measure_registered_alone_is_scored_reported_and_compared(
    run_with_a_new_measure: Path,
) -> None:
    out = run_with_a_new_measure
    entry = json.loads((out / "coefficients.json").read_text())["arbiters"]["linear_blend"]
    per_gamma = entry["effort"]["peak_alpha"]
    assert per_gamma["0.0"] == 0.0 and per_gamma["0.8"] == pytest.approx(0.8)
    assert entry["peak_alpha"] == pytest.approx(0.4)  # the mean of its condition means
    report = (out / "report.md").read_text()
    assert "- `peak_alpha` [-]: The robot's largest share of the blend in the movement." in report
    with MEASURES.temporarily(PEAK_ALPHA):
        rows = compare.comparison_rows([compare.load_result(out)])
        assert rows[0]["peak_alpha"] == pytest.approx(0.4)
        assert "peak robot share" in compare.format_rows(rows, "md")
        assert "peak_alpha" in verdict_measures()
    assert "peak_alpha" not in MEASURES  # registered for the block only
    assert "peak robot share" not in compare.format_rows(rows, "md")
