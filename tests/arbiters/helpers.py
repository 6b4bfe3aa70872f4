"""Helpers for the arbiter tests: real short trials with every command recorded."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from fittsbench.config.scenario import Scenario, parse_scenario
from fittsbench.runner.executor import expand_trials, preflight, trial_rng
from fittsbench.sim.trial import TrialEnvironment, TrialResult, run_trial
from fittsbench_arbiters import ARBITERS, Arbiter, ArbiterContext, StepState

from ..conftest import small_scenario_dict


@dataclass
class Step:
    """A copy of what an arbiter saw in one step and what it answered."""

    t_s: float
    u_h: np.ndarray
    u_r: np.ndarray
    q_ref: np.ndarray
    active: int
    previous: int
    activated: bool
    start_u: np.ndarray
    output: np.ndarray
    weight: float
    limit_active: bool | None


class Recorder:
    """Wraps an arbiter instance and keeps a copy of every step (tests only: it allocates)."""

    def __init__(self, inner: Arbiter) -> None:
        self.inner = inner
        self.output = inner.output
        self.steps: list[Step] = []
        self.ctx: ArbiterContext | None = None

    def reset(self, ctx: ArbiterContext) -> None:
        self.ctx = ctx
        self.steps.clear()
        self.inner.reset(ctx)

    def command(self, state: StepState) -> np.ndarray:
        out = self.inner.command(state)
        self.steps.append(
            Step(
                state.t_s,
                state.u_h.copy(),
                state.u_r.copy(),
                np.array(state.q_ref, dtype=float),
                state.active,
                state.previous,
                state.activated,
                state.start_u.copy(),
                np.array(out, dtype=float),
                self.inner.weight(),
                getattr(self.inner, "last_active", None),
            )
        )
        return out

    def weight(self) -> float:
        return self.inner.weight()


def scenario(gamma: float = 0.8, **overrides: Any) -> Scenario:
    """One participant, one ring of the study (R 0.06 m, W 0.02 m), one gamma."""
    return parse_scenario(small_scenario_dict(autonomy={"levels": [gamma]}, **overrides))


_ENVS: dict[str, TrialEnvironment] = {}


def environment(sc: Scenario) -> TrialEnvironment:
    """The scenario's environment (robot, IK, start postures), built once per scenario."""
    key = sc.model_dump_json()
    if key not in _ENVS:
        _ENVS[key] = preflight(sc)
    return _ENVS[key]


def recorded_trial(sc: Scenario, arbiter: Arbiter, trial: int = 0) -> tuple[TrialResult, Recorder]:
    """Run trial ``trial`` of ``sc`` with ``arbiter`` in the real closed loop, recording it."""
    rec = Recorder(arbiter)
    env = environment(sc)
    spec = expand_trials(sc)[trial]
    result = run_trial(env, spec, trial_rng(sc, spec), arbiter=rec)  # type: ignore[arg-type]
    return result, rec


def make(name: str, **params: Any) -> Arbiter:
    """A registered arbiter by name."""
    return ARBITERS.get(name)(**params)
