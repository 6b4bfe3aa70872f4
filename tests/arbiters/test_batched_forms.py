"""Batched arbiter forms (fittsbench.plugin.batch): what a lock-step batch calls instead of the
per-trial ``command``, and the wrapper for arbiters that give only the per-trial form.

Each batched form is fed the steps a real closed-loop trial showed the per-trial form (two
trials at once, in slots 2 and 0 of a batch of 3) and must answer exactly what it answered.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import pytest

from fittsbench.config.scenario import parse_scenario
from fittsbench.plugin import (
    Arbiter,
    ArbiterContext,
    BatchArbiter,
    BatchStepState,
    Observation,
    PerTrialArbiters,
    StepState,
    batch_form,
)
from fittsbench_arbiters.linear_blend import LinearBlend, LinearBlendBatch
from fittsbench_arbiters.policy_blend import PolicyBlend, PolicyBlendBatch

from ..conftest import small_scenario_dict
from .helpers import Recorder, make, recorded_trial


def _state(n_slots: int, nq: int = 7) -> BatchStepState:
    return BatchStepState.zeros(n_slots, nq)


def _replay(form: BatchArbiter, recs: Mapping[int, Recorder]) -> None:
    """Feed each slot its recorded trial step by step (the slots in one call while both run)
    and compare every command and weight with the per-trial form's, bit for bit."""
    st = form.state
    for s, rec in recs.items():
        assert rec.ctx is not None
        form.reset(s, rec.ctx)
    out = np.full((st.n_slots, 3), np.nan)
    n = max(len(rec.steps) for rec in recs.values())
    for i in range(n):
        running = [s for s, rec in recs.items() if i < len(rec.steps)]
        for s in running:
            step = recs[s].steps[i]
            st.t_s[s] = step.t_s
            st.u_h[s], st.u_r[s], st.start_u[s] = step.u_h, step.u_r, step.start_u
            st.active[s], st.previous[s] = step.active, step.previous
            st.activated[s] = step.activated
        assert form.command(np.array(running, dtype=np.int64), out) is None
        for s in running:
            step = recs[s].steps[i]
            assert out[s].tobytes() == step.output.tobytes(), (s, i)
            assert form.weight(s) == step.weight, (s, i)


def _record(name: str, params: dict[str, Any], profile: str) -> dict[int, Recorder]:
    recs = {}
    for slot, gamma in ((2, 0.8), (0, 0.4)):
        sc = parse_scenario(small_scenario_dict(autonomy={"levels": [gamma], "profile": profile}))
        result, rec = recorded_trial(sc, make(name, **params))
        assert result.status == "ok", result.reason
        recs[slot] = rec
    return recs


@pytest.mark.parametrize("profile", ["cosine", "linear"])
@pytest.mark.parametrize(
    "params",
    [
        {},
        {"weight": "constant"},
        {"goal_known": True},
        {"goal_known": True, "weight": "constant"},
        {"rationality": 3.0, "confidence_low": 0.3, "weight_rate_per_s": 50.0},
    ],
)
def test_policy_blends_batched_form_answers_what_the_per_trial_form_does(
    params: dict[str, Any], profile: str
) -> None:
    recs = _record("policy_blend", params, profile)
    form = batch_form(lambda: PolicyBlend(**params), _state(3))
    assert isinstance(form, PolicyBlendBatch)
    _replay(form, recs)
    # The posterior, too (the per-trial form's, at the trial's end).
    for s, rec in recs.items():
        inner = rec.inner
        assert isinstance(inner, PolicyBlend)
        np.testing.assert_array_equal(form.probabilities(s), inner.inference.probabilities)


def test_linear_blends_batched_form_answers_what_the_per_trial_form_does() -> None:
    recs = _record("linear_blend", {}, "cosine")
    form = batch_form(LinearBlend, _state(3))
    assert isinstance(form, LinearBlendBatch)
    _replay(form, recs)


class _Plain(Arbiter):
    """A plug-in with the per-trial form only: half of the robot's command; fails on demand."""

    defaults = {"fail_at_s": -1.0}
    made = 0

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        type(self).made += 1

    def reset(self, ctx: ArbiterContext) -> None:
        super().reset(ctx)
        self._out = np.zeros(3)

    def command(self, state: StepState) -> np.ndarray:
        if state.t_s == self.params["fail_at_s"] and self.ctx is not None and self.ctx.gamma:
            raise RuntimeError("plug-in bug")
        return self.blend(0.5, state.u_r, state.u_h, self._out)

    def weight(self) -> float:
        return 0.5


def test_a_per_trial_plugin_is_wrapped_one_new_instance_per_trial_and_fails_alone() -> None:
    recs = _record("linear_blend", {}, "cosine")
    st = _state(3)
    _Plain.made = 0
    form = batch_form(lambda: _Plain(fail_at_s=0.5), st)
    assert isinstance(form, PerTrialArbiters)
    assert form.output == "tcp"
    for s, rec in recs.items():
        assert rec.ctx is not None
        form.reset(s, rec.ctx)
    assert _Plain.made == 3  # the prototype, then a new instance per trial
    out = np.zeros((3, 3))
    slots = np.array([0, 2], dtype=np.int64)
    st.u_r[:] = 1.0
    st.t_s[:] = 0.25
    assert form.command(slots, out) is None
    np.testing.assert_array_equal(out[[0, 2]], 0.5)
    np.testing.assert_array_equal(out[1], 0.0)  # a slot not in the call is left alone
    # Its StepState's arrays are the batch's rows; the scalars are copied in per call.
    st.t_s[:] = 0.5  # both trials' gamma is > 0: both fail, each with its own error
    st.activated[2], st.active[2], st.previous[2] = True, 4, 3
    errors = form.command(slots, out)
    assert errors is not None and sorted(errors) == [0, 2]
    assert all(isinstance(e, RuntimeError) for e in errors.values())
    inner = form.arbiters[2]
    assert inner is not None and form.states[2].active == 4 and form.states[2].previous == 3
    assert form.states[2].activated and not form.states[0].activated
    assert form.weight(0) == 0.5


def test_a_batched_form_whose_output_differs_from_its_arbiters_is_refused() -> None:
    class Joints(LinearBlendBatch):
        output = "joints"

    class Odd(LinearBlend):
        batched = Joints

    with pytest.raises(TypeError, match="output"):
        batch_form(Odd, _state(2))


class _HalfBlendBatch(BatchArbiter):
    """The batched form of docs/arbiters.md's example, as written there (NumPy on the rows)."""

    output = "tcp"

    def __init__(self, prototype: Arbiter, state: BatchStepState) -> None:
        super().__init__(prototype, state)
        self.alpha = np.zeros(self.n_slots)

    def reset(self, slot: int, ctx: ArbiterContext) -> None:
        self.alpha[slot] = 0.5 * ctx.gamma

    def command(self, slots: np.ndarray, out: np.ndarray) -> Mapping[int, Exception] | None:
        st = self.state
        a = self.alpha[slots, None]
        out[slots] = a * st.u_r[slots] + (1.0 - a) * st.u_h[slots]
        return None

    def weight(self, slot: int) -> float:
        return float(self.alpha[slot])


class _HalfBlend(Arbiter):
    batched = _HalfBlendBatch

    def reset(self, ctx: ArbiterContext) -> None:
        super().reset(ctx)
        self._alpha = 0.5 * ctx.gamma
        self._out = np.zeros(3)

    def command(self, state: StepState) -> np.ndarray:
        return self.blend(self._alpha, state.u_r, state.u_h, self._out)

    def weight(self) -> float:
        return self._alpha


def test_the_documented_example_of_a_batched_form_holds_its_contract() -> None:
    recs = {}
    for slot, gamma in ((1, 0.8), (0, 0.4)):
        sc = parse_scenario(small_scenario_dict(autonomy={"levels": [gamma]}))
        result, rec = recorded_trial(sc, _HalfBlend())
        assert result.status == "ok", result.reason
        recs[slot] = rec
    form = batch_form(_HalfBlend, _state(2))
    assert isinstance(form, _HalfBlendBatch)
    _replay(form, recs)


def test_a_subclass_that_changes_the_per_trial_form_is_called_per_trial(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The batched form stands for the methods its class had: a subclass that overrides
    ``command`` (without a form of its own), or a ``command`` replaced later, is wrapped; a
    subclass that changes nothing keeps the form."""

    class Louder(LinearBlend):
        def command(self, state: StepState) -> np.ndarray:
            return 2.0 * super().command(state)

    class Same(LinearBlend):
        pass

    assert isinstance(batch_form(Louder, _state(2)), PerTrialArbiters)
    assert isinstance(batch_form(Same, _state(2)), LinearBlendBatch)
    assert isinstance(batch_form(LinearBlend, _state(2)), LinearBlendBatch)
    monkeypatch.setattr(LinearBlend, "command", lambda self, state: state.u_h)
    assert isinstance(batch_form(LinearBlend, _state(2)), PerTrialArbiters)


def test_an_operator_subclass_that_changes_step_is_stepped_per_trial(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from fittsbench.plugin import BatchObservation, human_batch_form
    from fittsbench_human_models.min_jerk import MinJerk, MinJerkBatch

    class Shaky(MinJerk):
        def step(self, obs: Observation) -> np.ndarray:
            return super().step(obs) + 0.001

    obs = BatchObservation.zeros(2)
    assert human_batch_form(Shaky, obs) is None
    assert isinstance(human_batch_form(MinJerk, obs), MinJerkBatch)
    monkeypatch.setattr(MinJerk, "reset", lambda self, ctx: None)
    assert human_batch_form(MinJerk, obs) is None
