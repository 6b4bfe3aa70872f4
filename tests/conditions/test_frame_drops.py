"""The ``frame_drops`` condition: each trial the same alone and in batches of 16 and 32, the
operator shown its last frame again at the stated rate, movements slower the more frames
drop, and a bad probability refused by ``fittsbench run``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from fittsbench.cli import app
from fittsbench.config.scenario import parse_scenario
from fittsbench.plugin import HumanContext, HumanModel, Observation
from fittsbench.runner.executor import _error_result, expand_trials, preflight, trial_rng
from fittsbench.sim.batch import run_batched
from fittsbench.sim.trial import make_human, run_trial

from ..conftest import small_scenario_dict
from ..sim.test_batch import assert_same, one_by_one


def _scenario(probability: float | None, **overrides: Any) -> Any:
    extra = {} if probability is None else {"frame_drops": {"probability": probability}}
    return parse_scenario(small_scenario_dict(conditions=extra, **overrides))


#: Three arbiters, three participants, two rings, two gammas: 36 trials, more than a batch of
#: 32 holds, some timing out at 6 s.
BATCHED: dict[str, Any] = {
    "task": {
        "trial_timeout_s": 6,
        "rings": [
            {"radius_m": 0.06, "width_m": 0.02, "reference_duration_s": 0.8},
            {"radius_m": 0.12, "width_m": 0.01, "reference_duration_s": 1.3},
        ],
    },
    "human": {"participants": 3},
    "arbiters": [
        {"name": "linear_blend"},
        {"name": "policy_blend"},
        {"name": "qp_arbitration", "params": {"shortcut": True}},
    ],
}


def test_each_trial_is_the_same_alone_and_in_batches_of_16_and_32() -> None:
    sc = _scenario(0.3, **BATCHED)
    env = preflight(sc)
    specs = expand_trials(sc)
    assert len(specs) > 32
    alone = [one_by_one(env, spec) for spec in specs]  # a batch of one, per-trial plug-ins
    assert {"ok", "failed"} <= {r.status for r in alone}
    for size in (16, 32):
        trials = [(spec, trial_rng(sc, spec)) for spec in specs]
        batched = sorted(run_batched(env, trials, size, _error_result), key=lambda r: r.spec.trial)
        for a, b in zip(alone, batched, strict=True):
            assert_same(a, b)


class Recorder(HumanModel):
    """The scenario's operator, recording the point it is shown each step."""

    def __init__(self, inner: HumanModel) -> None:
        super().__init__()
        self.inner = inner
        self.seen: list[tuple[float, float]] = []

    def reset(self, ctx: HumanContext) -> None:
        super().reset(ctx)
        self.inner.reset(ctx)

    def step(self, obs: Observation) -> np.ndarray:
        self.seen.append((float(obs.seen_2d[0]), float(obs.seen_2d[1])))
        return self.inner.step(obs)


def _views(monkeypatch: pytest.MonkeyPatch, probability: float) -> tuple[np.ndarray, ...]:
    """The first trial with the operator recorded: per step, the display the condition was
    given, what it left in its place, and what the operator saw."""
    from fittsbench.conditions.frame_drops import FrameDrops

    given: list[np.ndarray] = []
    shown: list[np.ndarray] = []
    observe = FrameDrops.observe

    def spied(self: FrameDrops, slots: np.ndarray) -> Any:
        given.append(self.state.seen_2d[slots[0]].copy())
        errors = observe(self, slots)
        shown.append(self.state.seen_2d[slots[0]].copy())
        return errors

    monkeypatch.setattr(FrameDrops, "observe", spied)
    sc = _scenario(probability)
    env = preflight(sc)
    spec = expand_trials(sc)[0]
    rec = Recorder(make_human(sc))
    result = run_trial(env, spec, trial_rng(sc, spec), human=rec, replayable=True)
    assert result.status == "ok"
    return np.array(given), np.array(shown), np.array(rec.seen)


@pytest.mark.parametrize("p", [0.0, 0.25, 0.6])
def test_the_operator_sees_its_last_frame_again_at_the_stated_rate(
    monkeypatch: pytest.MonkeyPatch, p: float
) -> None:
    """Every step the operator sees either this step's display or the frame it saw last,
    never anything else; the last frame comes back in the stated share of the steps where
    the two differ."""
    given, shown, seen = _views(monkeypatch, p)
    assert len(seen) > 1000
    assert np.array_equal(seen, shown)  # the operator acts on what the condition left
    fresh = np.all(shown == given, axis=1)
    again = np.zeros(len(shown), dtype=bool)
    again[1:] = np.all(shown[1:] == shown[:-1], axis=1)
    assert np.all(fresh | again)
    differ = np.ones(len(shown), dtype=bool)
    differ[1:] = np.any(given[1:] != shown[:-1], axis=1)
    dropped = ~fresh[differ]
    assert len(dropped) > 1000
    assert abs(dropped.mean() - p) < 0.04


def _mean_mt(probability: float) -> float:
    sc = _scenario(probability, human={"participants": 3, "name": "speed_accuracy"})
    env = preflight(sc)
    trials = [(s, trial_rng(sc, s)) for s in expand_trials(sc)]
    results = list(run_batched(env, trials, 6, _error_result))
    assert all(r.status == "ok" for r in results)
    return float(np.mean([m.mt_s for r in results for m in r.reaches if not m.excluded]))


def test_movements_are_slower_the_more_frames_drop() -> None:
    """The study replica's operator corrects on what it sees: a staler view costs time."""
    none, some, many = (_mean_mt(p) for p in (0.0, 0.3, 0.6))
    assert none < some < many
    assert many > 1.1 * none


@pytest.mark.parametrize(
    ("value", "words"),
    [
        (1.5, "conditions.frame_drops.probability: Input should be less than 1 (got 1.5)"),
        (-0.1, "conditions.frame_drops.probability: Input should be greater than or equal to 0"),
        ("often", "conditions.frame_drops.probability: Input should be a valid number"),
    ],
)
def test_a_bad_probability_is_exit_2_from_the_command_line(
    tmp_path: Path, value: Any, words: str
) -> None:
    path = tmp_path / "s.yaml"
    data = small_scenario_dict(conditions={"frame_drops": {"probability": value}})
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "o"
    result = CliRunner().invoke(app, ["run", str(path), "--out", str(out), "-q"])
    assert result.exit_code == 2, result.output
    assert words in result.output and "Traceback" not in result.output
    assert not out.exists()
