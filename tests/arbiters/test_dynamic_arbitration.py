"""`dynamic_arbitration` against Dragan & Srinivasa's (2013) qualitative findings, in real
closed-loop trials: aggressive arbitration is faster than timid with a correct prediction and
slower with a wrong one."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from fittsbench.config.scenario import parse_scenario
from fittsbench.runner.executor import _error_result, expand_trials, preflight, trial_rng
from fittsbench.sim.batch import run_batched
from fittsbench_arbiters.dynamic_arbitration import PRESETS

from ..conftest import small_scenario_dict
from .helpers import make

PRESET_ARBITERS = [
    {"name": "dynamic_arbitration", "label": preset, "params": {"preset": preset}}
    for preset in ("aggressive", "timid")
]


def _mean_mts(autonomy: dict[str, Any], seed: int) -> dict[str, float]:
    """Mean movement time per preset at gamma 0.8 (4 participants, the study's small ring)."""
    sc = parse_scenario(
        small_scenario_dict(
            seed=seed,
            autonomy={"levels": [0.8], **autonomy},
            arbiters=PRESET_ARBITERS,
            human={"participants": 4},
        )
    )
    env = preflight(sc)
    trials = [(spec, trial_rng(sc, spec)) for spec in expand_trials(sc)]
    mts: dict[str, list[float]] = {"aggressive": [], "timid": []}
    for r in run_batched(env, trials, 16, _error_result):
        assert r.status.value == "ok", r.reason
        label = sc.arbiters[r.spec.arbiter_index].display
        mts[label] += [m.mt_s for m in r.reaches if not m.excluded]
    return {k: float(np.mean(v)) for k, v in mts.items()}


@pytest.mark.parametrize("seed", [3, 4])
def test_aggressive_arbitration_is_faster_with_a_correct_prediction(seed: int) -> None:
    """The robot heads for the active target: the arbitration that trusts it sooner wins."""
    mean = _mean_mts({}, seed)
    assert mean["aggressive"] < 0.9 * mean["timid"], mean


@pytest.mark.parametrize("seed", [3, 4])
def test_aggressive_arbitration_is_slower_with_a_wrong_prediction(seed: int) -> None:
    """The robot heads for a wrong target for the first 0.8 s of every movement: the
    arbitration that trusts it sooner is led astray further."""
    errors = {"wrong_goal_probability": 1.0, "wrong_goal_duration_s": 0.8}
    mean = _mean_mts({"errors": errors}, seed)
    assert mean["aggressive"] > 1.1 * mean["timid"], mean


def test_the_presets_are_the_documented_ramps() -> None:
    for preset, (low, high) in PRESETS.items():
        arbiter = make("dynamic_arbitration", preset=preset)
        assert (arbiter.low, arbiter.high) == (low, high)  # type: ignore[attr-defined]
    assert PRESETS["aggressive"][1] < PRESETS["timid"][0]  # aggressive is full before timid starts
