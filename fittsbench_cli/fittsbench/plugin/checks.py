"""The contract checks for plug-ins: run them on your own arbiter or synthetic operator.

::

    from fittsbench.plugin.checks import check_arbiter, check_human_model

    report = check_arbiter(RampBlend, {"ramp_s": 0.3})   # a class, a registered name or
    print(report)                                         # 'package.module:Class'
    report.raise_for_failures()                           # a PluginError naming what failed

    check_human_model("my_operators.steady:Steady").raise_for_failures()

Every check runs the plug-in in real short trials on the simulated FR3 (MuJoCo, Pinocchio's
IK): one participant, one ring of the study (A 0.06 m, W 0.02 m), eight movements; a few
seconds each. The project's own contract tests run the same checks on every shipped arbiter and
operator (``tests/arbiters/test_contract.py``, ``tests/human_models/test_contract.py``).

What is checked, for an arbiter (:func:`check_arbiter`):

* ``declaration``: a subclass of :class:`fittsbench.plugin.Arbiter`, ``output`` ``"tcp"`` or
  ``"joints"``, ``defaults`` a dict of valid parameters;
* ``unknown parameter``: a misspelt parameter is a ``ValueError`` that names it;
* ``real trial``: at gamma 0.8 the trial completes its eight movements, every command is
  finite and of the output's shape and every weight lies in [0, 1];
* ``gamma 0 is the operator alone``: a TCP arbiter returns the operator's command exactly, a
  joint arbiter puts the TCP on it (1e-5 m, where no joint limit binds);
* ``deterministic``: two new instances give the same commands, bit for bit;
* ``reset starts afresh``: one instance reused for a second trial gives the first's commands;
* ``batched form``: where the class names one (``batched``), it answers each slot exactly what
  ``command`` answered in two real trials fed to it together (bit for bit), so a run's numbers
  do not depend on the batch size.

For a synthetic operator (:func:`check_human_model`): ``declaration`` (a subclass of
:class:`fittsbench.plugin.HumanModel`, its options valid, an unknown option a ``ValueError``),
``population`` (``population_defaults`` as (mean, SD, lower, upper) with lower <= mean <= upper,
and draws within the bounds), ``real trials`` at gamma 0 and 0.8 with the linear blend (eight
movements each, a finite stick position of shape (2,) every step), ``deterministic``, ``reset
starts afresh`` and its ``batched form``, as for an arbiter.

This module runs the simulator: it sits above the simulation and the runner in the layers
(``docs/architecture.md``), and a plug-in's own code imports only :mod:`fittsbench.plugin`.
"""

from __future__ import annotations

import copy
import functools
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from fittsbench.core.errors import PluginError
from fittsbench.plugin.arbiter import Arbiter, ArbiterContext, StepState
from fittsbench.plugin.batch import (
    BatchArbiter,
    BatchHumanModel,
    BatchObservation,
    BatchStepState,
    PerTrialArbiters,
    batch_form,
    human_batch_form,
)
from fittsbench.plugin.human import HumanContext, HumanModel, Observation

__all__ = ["Check", "CheckReport", "check_arbiter", "check_human_model"]

#: The checks' trials: one participant, the study's smallest ring, eight movements.
_SCENARIO: dict[str, Any] = {
    "name": "plugin-check",
    "seed": 3,
    "task": {
        "rings": [{"radius_m": 0.06, "width_m": 0.02, "reference_duration_s": 0.8}],
        "trial_timeout_s": 20,
    },
    "autonomy": {"levels": [0.0, 0.4, 0.8]},
    "arbiters": [{"name": "linear_blend"}],
    "human": {"name": "min_jerk", "participants": 1},
}
_GAMMA = {g: i for i, g in enumerate(_SCENARIO["autonomy"]["levels"])}
#: How close a joint arbiter's TCP must come to the operator's command at gamma 0 [m].
_TCP_TOLERANCE_M = 1e-5


@dataclass(frozen=True)
class Check:
    """One check's outcome: its name, whether it passed, and what was found."""

    name: str
    passed: bool
    detail: str


@dataclass
class CheckReport:
    """The checks of one plug-in, in the order they ran."""

    subject: str
    checks: list[Check] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """Every check passed."""
        return all(c.passed for c in self.checks)

    def failures(self) -> list[Check]:
        """The checks that failed."""
        return [c for c in self.checks if not c.passed]

    def raise_for_failures(self) -> None:
        """Raise :class:`fittsbench.PluginError` naming every failed check, if any."""
        bad = self.failures()
        if bad:
            lines = "; ".join(f"{c.name}: {c.detail}" for c in bad)
            raise PluginError(f"{self.subject} fails {len(bad)} check(s): {lines}")

    def __str__(self) -> str:
        rows = [f"{'PASS' if c.passed else 'FAIL'}  {c.name}: {c.detail}" for c in self.checks]
        verdict = "all checks pass" if self.ok else f"{len(self.failures())} check(s) fail"
        return "\n".join([f"{self.subject}: {verdict}", *rows])

    def run(self, name: str, fn: Callable[[], str]) -> None:
        """Run one check: ``fn`` returns what it found, raises AssertionError (or anything
        else) when the plug-in breaks the contract."""
        try:
            detail = fn()
        except AssertionError as err:
            self.checks.append(Check(name, False, str(err) or "assertion failed"))
        except Exception as err:  # a plug-in's own error is a failed check, not a crash
            self.checks.append(Check(name, False, f"raised {type(err).__name__}: {err}"))
        else:
            self.checks.append(Check(name, True, detail))


# --- the trials ------------------------------------------------------------------------------


@dataclass
class _ArbiterStep:
    state: StepState
    output: np.ndarray
    weight: float


class _RecordingArbiter(Arbiter):
    """Wraps the arbiter under test and keeps a copy of what it saw and answered each step."""

    def __init__(self, inner: Arbiter) -> None:
        self.inner = inner
        self.output = inner.output  # type: ignore[misc]
        self.steps: list[_ArbiterStep] = []
        self.ctx: ArbiterContext | None = None

    def reset(self, ctx: ArbiterContext) -> None:
        self.ctx = ctx
        self.steps.clear()
        self.inner.reset(ctx)

    def command(self, state: StepState) -> np.ndarray:
        out = self.inner.command(state)
        seen = StepState(
            q=np.array(state.q, dtype=float),
            dq=np.array(state.dq, dtype=float),
            q_ref=np.array(state.q_ref, dtype=float),
            tcp=np.array(state.tcp, dtype=float),
        )
        for name in ("u_h", "u_r", "start_u"):
            getattr(seen, name)[:] = getattr(state, name)
        seen.t_s, seen.active, seen.previous = state.t_s, state.active, state.previous
        seen.activated = state.activated
        self.steps.append(_ArbiterStep(seen, np.array(out, dtype=float), self.inner.weight()))
        return out

    def weight(self) -> float:
        return self.inner.weight()


class _RecordingHuman(HumanModel):
    """Wraps the operator under test and keeps its context (as it was given) and every step."""

    def __init__(self, inner: HumanModel) -> None:
        super().__init__()
        self.inner = inner
        self.start: HumanContext | None = None
        self.steps: list[tuple[Observation, np.ndarray]] = []

    def reset(self, ctx: HumanContext) -> None:
        super().reset(ctx)
        self.start = copy.deepcopy(ctx)  # the generator's state before the operator draws
        self.steps.clear()
        self.inner.reset(ctx)

    def step(self, obs: Observation) -> np.ndarray:
        hand = self.inner.step(obs)
        seen = Observation(
            obs.t_s, obs.seen_2d.copy(), obs.target_2d.copy(), obs.active, obs.activated,
            np.array(obs.hand_2d, dtype=float),
        )  # fmt: skip
        self.steps.append((seen, np.array(hand, dtype=float)))
        return hand


class _Trials:
    """The checks' scenario, its environment (built once) and its trials."""

    def __init__(self) -> None:
        from fittsbench.config.scenario import parse_scenario
        from fittsbench.runner.executor import expand_trials, preflight

        self.scenario = parse_scenario(_SCENARIO)
        self.env = preflight(self.scenario)
        self.specs = {s.gamma_index: s for s in expand_trials(self.scenario)}

    def run(
        self,
        gamma: float,
        arbiter: Arbiter | None = None,
        human: HumanModel | None = None,
        params: Mapping[str, float] | None = None,
        seed: int | None = None,
    ) -> Any:
        """Trial 0 of the ring at ``gamma`` with this arbiter and operator instance; the
        operator's participant parameters ``params``; the trial's seed, or ``seed``."""
        from fittsbench.runner.executor import trial_rng
        from fittsbench.sim.trial import run_trial

        spec = self.specs[_GAMMA[gamma]]
        if params is not None:
            spec = replace(spec, params=tuple(sorted(params.items())))
        rng = trial_rng(self.scenario, spec) if seed is None else np.random.default_rng(seed)
        # A model is replayable: contacts stay off under the guard, as in a run.
        return run_trial(self.env, spec, rng, human=human, arbiter=arbiter, replayable=True)


@functools.cache
def _trials() -> _Trials:
    """The checks' trials, their environment built once per process."""
    return _Trials()


def _completed(result: Any, what: str) -> None:
    assert result.status == "ok", f"{what}: the trial failed ({result.reason})"
    assert len(result.reaches) == 8, f"{what}: {len(result.reaches)} of 8 movements"


# --- arbiters --------------------------------------------------------------------------------


def check_arbiter(
    arbiter: type[Arbiter] | str, params: Mapping[str, Any] | None = None
) -> CheckReport:
    """Run the arbiter contract's checks (module docstring) on ``arbiter``: a class, a
    registered name, or ``package.module:Class``; ``params`` its parameters (its defaults
    otherwise). Returns the report; :meth:`CheckReport.raise_for_failures` raises on any
    failure."""
    cls = _arbiter_class(arbiter)
    kw = dict(params or {})
    report = CheckReport(f"arbiter {getattr(cls, '__qualname__', cls)!s}")
    report.run("declaration", lambda: _arbiter_declaration(cls, kw))
    if not report.ok:
        return report
    report.run("unknown parameter", lambda: _rejects_unknown(cls, "no_such_parameter"))
    recs: dict[float, _RecordingArbiter] = {}
    report.run("real trial", lambda: _arbiter_trial(cls, kw, recs))
    report.run("gamma 0 is the operator alone", lambda: _gamma_zero(cls, kw))
    report.run("deterministic", lambda: _arbiter_same_twice(cls, kw, reuse=False))
    report.run("reset starts afresh", lambda: _arbiter_same_twice(cls, kw, reuse=True))
    report.run("batched form", lambda: _arbiter_batched(cls, kw, recs))
    return report


def _arbiter_class(arbiter: type[Arbiter] | str) -> type[Arbiter]:
    if isinstance(arbiter, str):
        from fittsbench_arbiters import ARBITERS

        return ARBITERS.get(arbiter)
    return arbiter


def _arbiter_declaration(cls: type[Arbiter], params: dict[str, Any]) -> str:
    assert isinstance(cls, type) and issubclass(cls, Arbiter), (
        f"{cls!r} is not a subclass of fittsbench.plugin.Arbiter"
    )
    assert cls.output in ("tcp", "joints"), f"output is {cls.output!r}; valid: 'tcp', 'joints'"
    assert isinstance(cls.defaults, dict), f"defaults is a {type(cls.defaults).__name__}"
    cls(**cls.defaults)
    cls(**params)
    return f"output {cls.output!r}, parameters {sorted(cls.defaults) or 'none'}"


def _rejects_unknown(cls: type, name: str) -> str:
    try:
        cls(**{name: 1})
    except ValueError as err:
        assert name in str(err), f"the ValueError does not name {name!r}: {err}"
        return f"ValueError: {err}"
    raise AssertionError(f"{name}=1 was accepted without an error")


def _record_arbiter(make: Callable[[], Arbiter], gamma: float) -> _RecordingArbiter:
    rec = _RecordingArbiter(make())
    result = _trials().run(gamma, arbiter=rec)
    _completed(result, f"gamma {gamma}")
    return rec


def _arbiter_trial(
    cls: type[Arbiter], params: dict[str, Any], recs: dict[float, _RecordingArbiter]
) -> str:
    for gamma in (0.8, 0.4):
        recs[gamma] = _record_arbiter(lambda: cls(**params), gamma)
    rec = recs[0.8]
    assert rec.ctx is not None
    size = 3 if cls.output == "tcp" else rec.ctx.kinematics.nq
    for i, step in enumerate(rec.steps):
        assert step.output.shape == (size,), f"step {i}: a command of shape {step.output.shape}"
        assert np.all(np.isfinite(step.output)), f"step {i}: a non-finite command {step.output}"
        assert 0.0 <= step.weight <= 1.0, f"step {i}: weight {step.weight} outside [0, 1]"
    return f"8 movements in {len(rec.steps)} steps at gamma 0.8; commands finite, weights in [0, 1]"


def _gamma_zero(cls: type[Arbiter], params: dict[str, Any]) -> str:
    rec = _record_arbiter(lambda: cls(**params), 0.0)
    ctx = rec.ctx
    assert ctx is not None
    checked = 0
    for i, step in enumerate(rec.steps):
        assert step.weight == 0.0, f"step {i}: weight {step.weight} at gamma 0"
        if cls.output == "tcp":
            assert np.array_equal(step.output, step.state.u_h), (
                f"step {i}: command {step.output} is not the operator's {step.state.u_h}"
            )
            checked += 1
        elif _inside_limits(step, ctx):
            gap = float(np.linalg.norm(ctx.kinematics.tcp(step.output) - step.state.u_h))
            assert gap < _TCP_TOLERANCE_M, f"step {i}: the TCP is {gap * 1000:.3f} mm off"
            checked += 1
    assert checked, "no step where the check applies"
    return f"{checked} of {len(rec.steps)} steps on the operator's command"


def _inside_limits(step: _ArbiterStep, ctx: ArbiterContext) -> bool:
    """The joint targets bind no position or speed limit (where the IK cannot be exact)."""
    q, prev = step.output, step.state.q_ref
    margin = 1e-6
    inside = np.all(q > ctx.q_lower + margin) and np.all(q < ctx.q_upper - margin)
    slow = np.all(np.abs(q - prev) < ctx.v_max * ctx.dt_s * (1 - 1e-6))
    return bool(inside and slow)


def _same_twice(run: Callable[[], np.ndarray], what: str, how: str) -> str:
    """Two runs of ``run`` (each a trial's answers, a row per step) give the same, bit for bit."""
    a, b = run(), run()
    assert a.shape == b.shape, f"{len(a)} steps, then {len(b)}"
    differ = np.flatnonzero(np.any(a != b, axis=tuple(range(1, a.ndim))))
    assert not len(differ), f"the {what} differ from step {int(differ[0])} on"
    return f"{len(a)} steps, the same {what} bit for bit ({how})"


def _arbiter_same_twice(cls: type[Arbiter], params: dict[str, Any], reuse: bool) -> str:
    shared = cls(**params)

    def run() -> np.ndarray:
        inner = shared if reuse else cls(**params)
        rec = _record_arbiter(lambda: inner, 0.4)
        return np.array([s.output for s in rec.steps])

    how = "one instance, reset for each trial" if reuse else "two new instances"
    return _same_twice(run, "commands", how)


def _arbiter_batched(
    cls: type[Arbiter], params: dict[str, Any], recs: dict[float, _RecordingArbiter]
) -> str:
    assert len(recs) == 2, "no real trials to replay (the real trial check failed)"
    nq = recs[0.8].ctx.kinematics.nq if recs[0.8].ctx is not None else 7
    state = BatchStepState.zeros(3, nq)
    form = batch_form(lambda: cls(**params), state)
    if isinstance(form, PerTrialArbiters):
        return "none declared: the batch calls the arbiter trial by trial"
    by_slot = {2: recs[0.8], 0: recs[0.4]}
    n = _replay_arbiter(form, by_slot)
    return f"{type(form).__name__}: {n} lock steps, every slot's command and weight bit for bit"


def _replay_arbiter(form: BatchArbiter, recs: Mapping[int, _RecordingArbiter]) -> int:
    """Feed each slot its recorded trial, the slots in one call while both run; compare every
    command and weight with the per-trial form's, bit for bit."""
    from fittsbench.sim.ik import Kinematics

    st = form.state
    robot = _trials().env.robot
    for s, rec in recs.items():
        assert rec.ctx is not None
        # Each slot its own kinematics, as in a batch (a form may keep a slot's placements).
        form.reset(s, replace(rec.ctx, kinematics=Kinematics(robot)))
    width = 3 if form.output == "tcp" else st.q.shape[1]
    out = np.full((st.n_slots, width), np.nan)
    n = max(len(rec.steps) for rec in recs.values())
    for i in range(n):
        running = [s for s, rec in recs.items() if i < len(rec.steps)]
        for s in running:
            seen = recs[s].steps[i].state
            st.t_s[s] = seen.t_s
            st.u_h[s], st.u_r[s], st.start_u[s] = seen.u_h, seen.u_r, seen.start_u
            st.q[s], st.dq[s], st.q_ref[s], st.tcp[s] = seen.q, seen.dq, seen.q_ref, seen.tcp
            st.active[s], st.previous[s] = seen.active, seen.previous
            st.activated[s] = seen.activated
        errors = form.command(np.array(running, dtype=np.int64), out)
        assert not errors, f"step {i}: the batched form failed slots {dict(errors or {})}"
        for s in running:
            step = recs[s].steps[i]
            assert out[s].tobytes() == step.output.tobytes(), (
                f"slot {s}, step {i}: {out[s]} where the per-trial form gave {step.output}"
            )
            w = form.weight(s)
            assert w == step.weight, f"slot {s}, step {i}: weight {w}, per trial {step.weight}"
    return n


# --- synthetic operators ---------------------------------------------------------------------


def check_human_model(
    model: type[HumanModel] | str,
    options: Mapping[str, Any] | None = None,
    params: Mapping[str, float] | None = None,
) -> CheckReport:
    """Run the operator contract's checks (module docstring) on ``model``: a class, a
    registered name, or ``package.module:Class``; ``options`` its constructor options;
    ``params`` one participant's parameters (the population's means otherwise)."""
    cls = _human_class(model)
    kw = dict(options or {})
    report = CheckReport(f"operator {getattr(cls, '__qualname__', cls)!s}")
    report.run("declaration", lambda: _human_declaration(cls, kw))
    if not report.ok:
        return report
    report.run("unknown option", lambda: _rejects_unknown(cls, "no_such_option"))
    report.run("population", lambda: _population(cls))
    person = dict(params) if params is not None else _means(cls)
    recs: dict[float, _RecordingHuman] = {}
    report.run("real trials", lambda: _human_trials(cls, kw, person, recs))
    report.run("deterministic", lambda: _human_same_twice(cls, kw, person, reuse=False))
    report.run("reset starts afresh", lambda: _human_same_twice(cls, kw, person, reuse=True))
    report.run("batched form", lambda: _human_batched(cls, recs))
    return report


def _human_class(model: type[HumanModel] | str) -> type[HumanModel]:
    if isinstance(model, str):
        from fittsbench_human_models import HUMAN_MODELS

        return HUMAN_MODELS.get(model)
    return model


def _means(cls: type[HumanModel]) -> dict[str, float]:
    return {k: float(v[0]) for k, v in cls.population_defaults.items()}


def _human_declaration(cls: type[HumanModel], options: dict[str, Any]) -> str:
    assert isinstance(cls, type) and issubclass(cls, HumanModel), (
        f"{cls!r} is not a subclass of fittsbench.plugin.HumanModel"
    )
    cls()
    cls(**options)
    return f"parameters {sorted(cls.population_defaults) or 'none'}"


def _population(cls: type[HumanModel]) -> str:
    spec = cls.population_defaults
    assert isinstance(spec, dict), f"population_defaults is a {type(spec).__name__}"
    for name, row in spec.items():
        assert len(row) == 4, f"{name}: {row!r} is not (mean, sd, lower, upper)"
        mean, sd, lo, hi = (float(x) for x in row)
        assert sd >= 0 and lo <= mean <= hi, (
            f"{name}: mean {mean}, SD {sd}, bounds [{lo}, {hi}]: need SD >= 0 and "
            "lower <= mean <= upper"
        )
    draws = cls.sample_population(20, np.random.default_rng(0))
    for person in draws:
        assert set(person) == set(spec), f"a draw has {sorted(person)}"
        for name, value in person.items():
            assert spec[name][2] <= value <= spec[name][3], f"{name} drawn as {value}"
    return f"{len(spec)} parameter(s); 20 draws within their bounds"


def _record_human(
    make: Callable[[], HumanModel],
    gamma: float,
    params: dict[str, float],
    seed: int | None = None,
) -> _RecordingHuman:
    rec = _RecordingHuman(make())
    result = _trials().run(gamma, human=rec, params=params, seed=seed)
    _completed(result, f"gamma {gamma}")
    return rec


def _human_trials(
    cls: type[HumanModel],
    options: dict[str, Any],
    params: dict[str, float],
    recs: dict[float, _RecordingHuman],
) -> str:
    for gamma in (0.0, 0.8):
        recs[gamma] = rec = _record_human(lambda: cls(**options), gamma, params)
        for i, (_, hand) in enumerate(rec.steps):
            assert hand.shape == (2,), f"gamma {gamma}, step {i}: a hand of shape {hand.shape}"
            assert np.all(np.isfinite(hand)), f"gamma {gamma}, step {i}: hand {hand}"
    steps = ", ".join(f"{len(r.steps)}" for r in recs.values())
    return f"8 movements at gamma 0 and 0.8 ({steps} steps); every stick position finite"


def _human_same_twice(
    cls: type[HumanModel], options: dict[str, Any], params: dict[str, float], reuse: bool
) -> str:
    shared = cls(**options)

    def run() -> np.ndarray:
        inner = shared if reuse else cls(**options)
        rec = _record_human(lambda: inner, 0.4, params, seed=11)
        return np.array([hand for _, hand in rec.steps])

    how = "one instance, reset for each trial" if reuse else "two new instances"
    return _same_twice(run, "stick positions", f"{how}, one seed")


def _human_batched(cls: type[HumanModel], recs: dict[float, _RecordingHuman]) -> str:
    assert len(recs) == 2, "no real trials to replay (the real trials check failed)"
    obs = BatchObservation.zeros(3)
    form = human_batch_form(cls, obs)
    if form is None:
        return "none declared: the batch steps the operator trial by trial"
    n = _replay_human(form, obs, {2: recs[0.8], 0: recs[0.0]})
    return f"{type(form).__name__}: {n} lock steps, every slot's stick position bit for bit"


def _replay_human(
    form: BatchHumanModel, obs: BatchObservation, recs: Mapping[int, _RecordingHuman]
) -> int:
    """Feed each slot what its operator saw in a real trial (from the context it was given,
    the generator as it was then); compare every stick position, bit for bit."""
    for s, rec in recs.items():
        assert rec.start is not None
        form.reset(s, copy.deepcopy(rec.start))
    n = max(len(rec.steps) for rec in recs.values())
    for i in range(n):
        running = [s for s, rec in recs.items() if i < len(rec.steps)]
        for s in running:
            seen = recs[s].steps[i][0]
            obs.t_s[s], obs.active[s], obs.activated[s] = seen.t_s, seen.active, seen.activated
            obs.seen_2d[s], obs.target_2d[s] = seen.seen_2d, seen.target_2d
            # hand_2d's row is the form's own: its reset's start, then its last answer
        errors = form.step(np.array(running, dtype=np.int64), obs.hand_2d)
        assert not errors, f"step {i}: the batched form failed slots {dict(errors or {})}"
        for s in running:
            hand = recs[s].steps[i][1]
            assert obs.hand_2d[s].tobytes() == hand.tobytes(), (
                f"slot {s}, step {i}: {obs.hand_2d[s]} where the per-trial form gave {hand}"
            )
    return n
