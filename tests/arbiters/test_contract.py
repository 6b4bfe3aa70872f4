"""The arbiter contract, through the checks shipped for plug-in authors
(:mod:`fittsbench.plugin.checks`): every registered arbiter passes them, and each check fails
on an arbiter that breaks the rule it guards (and only that check)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from fittsbench.core.errors import PluginError
from fittsbench.plugin import Arbiter, ArbiterContext, StepState
from fittsbench.plugin.checks import check_arbiter
from fittsbench_arbiters import ARBITERS
from fittsbench_arbiters.linear_blend import LinearBlend, LinearBlendBatch

NAMES = ARBITERS.names()
CHECKS = [
    "declaration",
    "unknown parameter",
    "real trial",
    "gamma 0 is the operator alone",
    "deterministic",
    "reset starts afresh",
    "batched form",
]


def test_the_shipped_arbiters_are_registered() -> None:
    assert {"linear_blend", "policy_blend", "qp_arbitration"} <= set(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_every_registered_arbiter_passes_the_checks(name: str) -> None:
    report = check_arbiter(name)
    assert [c.name for c in report.checks] == CHECKS
    assert report.ok, str(report)
    report.raise_for_failures()  # nothing to raise


def test_the_shipped_batched_forms_are_replayed_not_skipped() -> None:
    detail = {c.name: c.detail for c in check_arbiter("policy_blend").checks}["batched form"]
    assert detail.startswith("PolicyBlendBatch:")


def test_parameters_are_checked_as_given() -> None:
    report = check_arbiter("qp_arbitration", {"shortcut": True})
    assert report.ok, str(report)
    bad = check_arbiter("linear_blend", {"no_such": 1})
    assert [c.name for c in bad.checks] == ["declaration"]
    assert "no_such" in bad.checks[0].detail


# --- arbiters that break one rule each ----------------------------------------------------------


class _Half(Arbiter):
    """Half the robot's command: a correct arbiter the broken ones below start from."""

    def reset(self, ctx: ArbiterContext) -> None:
        super().reset(ctx)
        self._alpha = 0.5 * ctx.gamma
        self._out = np.zeros(3)

    def command(self, state: StepState) -> np.ndarray:
        return self.blend(self._alpha, state.u_r, state.u_h, self._out)

    def weight(self) -> float:
        return self._alpha


class _Lax(_Half):
    def __init__(self, **params: Any) -> None:  # accepts anything
        super().__init__()
        self.params = params


class _Unseeded(_Half):
    def reset(self, ctx: ArbiterContext) -> None:
        super().reset(ctx)
        self._jitter = np.random.default_rng()  # not the trial's generator

    def command(self, state: StepState) -> np.ndarray:
        out = super().command(state)
        out += self._alpha * 1e-7 * self._jitter.standard_normal(3)
        return out


class _Leaky(_Half):
    calls = 0

    def command(self, state: StepState) -> np.ndarray:
        self.calls += 1  # never reset: a second trial starts where the first ended
        out = super().command(state)
        out[2] += self._alpha * 1e-9 * self.calls
        return out


class _Meddling(_Half):
    def reset(self, ctx: ArbiterContext) -> None:
        super().reset(ctx)
        self._alpha = 0.5 * ctx.gamma + 0.05  # assists at gamma 0

    def weight(self) -> float:
        return self._alpha


class _Flat(_Half):
    def command(self, state: StepState) -> np.ndarray:
        return super().command(state)[:2]  # a 2-vector


class _OffByOne(LinearBlendBatch):
    def command(self, slots: np.ndarray, out: np.ndarray) -> None:
        super().command(slots, out)
        out[slots, 0] += 1e-12


class _BadBatch(LinearBlend):
    batched = _OffByOne


@pytest.mark.parametrize(
    ("cls", "failing"),
    [
        (_Lax, {"unknown parameter"}),
        (_Unseeded, {"deterministic", "reset starts afresh"}),  # each run draws anew
        (_Leaky, {"reset starts afresh"}),
        (_Meddling, {"gamma 0 is the operator alone"}),
        (_Flat, set(CHECKS[2:])),  # no trial completes: nothing to compare or replay
        (_BadBatch, {"batched form"}),
    ],
)
def test_each_check_fails_on_the_arbiter_that_breaks_its_rule(
    cls: type[Arbiter], failing: set[str]
) -> None:
    report = check_arbiter(cls)
    assert {c.name for c in report.failures()} == failing, str(report)
    with pytest.raises(PluginError, match=sorted(failing)[0]):
        report.raise_for_failures()


def test_a_class_that_is_not_an_arbiter_fails_its_declaration() -> None:
    report = check_arbiter(dict)  # type: ignore[arg-type]
    assert [(c.name, c.passed) for c in report.checks] == [("declaration", False)]
    assert "not a subclass" in report.checks[0].detail
