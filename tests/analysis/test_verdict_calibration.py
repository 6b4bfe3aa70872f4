"""The verdict's calibration check, small: null comparisons from a real run (the full check,
200 comparisons, is ``bench/verdict_calibration.py``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fittsbench.analysis.verdict_calibration import calibration_scenario, null_comparisons
from fittsbench.analysis.verdicts import run_means
from fittsbench.config.scenario import parse_scenario
from fittsbench.runner.executor import ExecutorOptions
from fittsbench.runner.session import run_scenario

from ..conftest import small_scenario_dict

#: Participants per comparison and comparisons: 40 participants, 320 trials.
N, COMPARISONS = 4, 10


@pytest.fixture(scope="module")
def null_means(tmp_path_factory):
    base = small_scenario_dict(
        task={
            "rings": [
                {"radius_m": 0.06, "width_m": 0.02, "reference_duration_s": 0.8},
                {"radius_m": 0.12, "width_m": 0.01, "reference_duration_s": 1.3},
            ]
        },
        human={"population": "min_jerk"},
    )
    scenario = parse_scenario(calibration_scenario(base, N * COMPARISONS, seed=5))
    out: Path = tmp_path_factory.mktemp("calibration") / "null"
    run_scenario(scenario, out, ExecutorOptions(jobs=2), progress=False)  # tables, no report
    return run_means(out)[0]


@pytest.mark.slow  # long end-to-end: `.ci/run` runs it (`-m slow`)
def test_the_replicate_meets_the_same_participants_with_other_noise(null_means) -> None:
    ref = null_means[null_means["arbiter"] == "linear_blend"].set_index(
        ["participant", "ring", "gamma"]
    )["mt_s"]
    rep = null_means[null_means["arbiter"] == "replicate"].set_index(
        ["participant", "ring", "gamma"]
    )["mt_s"]
    diff = (rep - ref.reindex(rep.index)).to_numpy()
    assert np.all(np.isfinite(diff)) and np.mean(diff != 0.0) > 0.9  # not common noise
    assert abs(np.mean(diff)) < 3 * np.std(diff) / np.sqrt(len(diff))  # and no true effect


@pytest.mark.slow  # long end-to-end: `.ci/run` runs it (`-m slow`)
def test_null_comparisons_cover_zero_and_rarely_call_a_difference(null_means) -> None:
    result = null_comparisons(null_means, "linear_blend", "replicate", N)
    table = result.table.set_index("value")
    assert (table["comparisons"] == COMPARISONS).all()
    # at a true 95 % coverage, 7 or fewer of 10 happens with probability 0.012 per value
    assert (table["coverage"] >= 0.8).all(), result.to_text()
    assert table["false_label"].mean() <= 0.1, result.to_text()
    assert result.identical_equivalent == 1.0
    assert "coverage" in result.to_text() and "bars" in result.to_text()
