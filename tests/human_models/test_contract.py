"""The synthetic-operator contract, through the checks shipped for plug-in authors
(:mod:`fittsbench.plugin.checks`): every registered operator passes them, and each check fails
on an operator that breaks the rule it guards."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import pytest

from fittsbench.core.errors import PluginError
from fittsbench.plugin import HumanContext, HumanModel, Observation
from fittsbench.plugin.checks import check_human_model
from fittsbench_human_models import HUMAN_MODELS
from fittsbench_human_models.min_jerk import MinJerk, MinJerkBatch

NAMES = HUMAN_MODELS.names()
CHECKS = [
    "declaration",
    "unknown option",
    "population",
    "real trials",
    "deterministic",
    "reset starts afresh",
    "batched form",
]


@pytest.mark.parametrize("name", NAMES)
def test_every_registered_operator_passes_the_checks(name: str) -> None:
    report = check_human_model(name)
    assert [c.name for c in report.checks] == CHECKS
    assert report.ok, str(report)


def test_a_batched_operator_is_replayed_not_skipped() -> None:
    detail = {c.name: c.detail for c in check_human_model("min_jerk").checks}["batched form"]
    assert detail.startswith("MinJerkBatch:")


# --- operators that break one rule each ---------------------------------------------------------


class _Unseeded(MinJerk):
    def reset(self, ctx: HumanContext) -> None:
        super().reset(ctx)
        self._own = np.random.default_rng()  # not the trial's generator

    def step(self, obs: Observation) -> np.ndarray:
        return super().step(obs) + 1e-7 * self._own.standard_normal(2)


class _Leaky(MinJerk):
    steps = 0

    def step(self, obs: Observation) -> np.ndarray:
        self.steps += 1  # never reset: the second trial starts where the first ended
        return super().step(obs) + 1e-9 * self.steps


class _Lax(MinJerk):
    def __init__(self, **options: Any) -> None:  # accepts anything
        super().__init__()


class _BadPopulation(MinJerk):
    population_defaults: ClassVar[dict[str, tuple[float, float, float, float]]] = {
        **MinJerk.population_defaults,
        "reaction_s": (0.5, 0.05, 0.6, 0.3),  # lower bound above the upper
    }


class _Drifting(MinJerkBatch):
    def step(self, slots: np.ndarray, out: np.ndarray) -> None:
        super().step(slots, out)
        out[slots, 1] += 1e-12


class _BadBatch(MinJerk):
    batched = _Drifting


@pytest.mark.parametrize(
    ("cls", "failing"),
    [
        (_Lax, {"unknown option"}),
        # (a subclass that overrides step is stepped trial by trial: no batched form)
        (_Unseeded, {"deterministic", "reset starts afresh"}),
        (_Leaky, {"reset starts afresh"}),
        (_BadPopulation, {"population"}),
        (_BadBatch, {"batched form"}),
    ],
)
def test_each_check_fails_on_the_operator_that_breaks_its_rule(
    cls: type[HumanModel], failing: set[str]
) -> None:
    report = check_human_model(cls)
    assert {c.name for c in report.failures()} == failing, str(report)
    with pytest.raises(PluginError, match=sorted(failing)[0]):
        report.raise_for_failures()
