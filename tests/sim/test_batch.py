"""Lock-step batches (fittsbench.sim.batch) against trials run one by one: bit for bit.

Each scenario runs one trial after another (sim.trial.run_trial: the trial loop with one slot,
the operator and the arbiter called through their per-trial forms) and in lock-step batches
of several sizes smaller than the number of trials (the plug-ins' batched forms), so slots are
refilled after trials that ended on reaching all targets, on a time-out or on a fault. Every
field a trial records must be identical (wall time aside); a slot that kept anything of its
previous trial (a generator, the arm's state, the IK's warm start, an accumulator, a log row),
trials that shared a generator, or a batched form that differs from its per-trial form would
change the numbers.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import pytest

from fittsbench.config.scenario import parse_scenario
from fittsbench.core.errors import TrialFault
from fittsbench.core.schema import TrialResult
from fittsbench.plugin import (
    BatchHumanModel,
    BatchObservation,
    HumanContext,
    HumanModel,
    Observation,
)
from fittsbench.runner.executor import (
    ExecutorOptions,
    _error_result,
    expand_trials,
    preflight,
    run_trials,
    trial_rng,
)
from fittsbench.sim import batch as batch_module
from fittsbench.sim.batch import BatchRunner, run_batched
from fittsbench.sim.robot import build_robot
from fittsbench.sim.trial import TrialEnvironment, run_trial

from ..conftest import small_scenario_dict, stiff_fr3_model
from .test_contacts import _obstacle_scenario

#: Three arbiters (TCP commands through the IK, a goal-inferring blend, joint targets from a QP),
#: three participants, two gammas: 18 trials, some of which time out at 6 s.
BASE: dict[str, Any] = {
    "task": {"trial_timeout_s": 6},
    "human": {"participants": 3},
    "arbiters": [
        {"name": "linear_blend"},
        {"name": "policy_blend"},
        {"name": "qp_arbitration", "params": {"shortcut": True}},
    ],
}
#: The benchmark's conditions: inferred and erring autonomy, delays, binding joint limits, and
#: the TCP as the reached point.
CONDITIONS: dict[str, Any] = {
    **BASE,
    "autonomy": {
        "levels": [0.0, 0.8],
        "goal": "inferred",
        "errors": {"wrong_goal_probability": 0.3, "wrong_goal_duration_s": 0.3, "noise_m": 0.002},
    },
    "teleoperation": {"view_delay_s": 0.025, "command_delay_s": 0.025},
    "limits": {"joint_speed_scale": 0.5},
    "task": {"trial_timeout_s": 8, "reach_rule": "end_effector"},
    "human": {"participants": 2},
}


def assert_same(a: TrialResult, b: TrialResult) -> None:
    """Everything a trial records, wall time aside, identical (arrays bit for bit)."""
    where = f"trial {a.spec.trial}"
    assert a.spec == b.spec, where
    assert (a.status, a.reason) == (b.status, b.reason), where
    assert a.steps == b.steps, where
    assert a.max_ik_error_m == b.max_ik_error_m, where
    assert a.limit_clipped_steps == b.limit_clipped_steps, where
    assert a.info == b.info, where
    assert a.reaches == b.reaches, where  # dataclass equality: every field, exact floats
    assert list(a.trajectory) == list(b.trajectory), where
    for col, x in a.trajectory.items():
        y = b.trajectory[col]
        assert x.dtype == y.dtype and x.shape == y.shape, f"{where}, {col}"
        assert x.tobytes() == y.tobytes(), f"{where}, {col}"


def one_by_one(env: Any, spec: Any) -> TrialResult:
    """The trial alone, its operator and arbiter called through their per-trial forms
    (instances of the scenario's, as a run makes them)."""
    sc = env.scenario
    return run_trial(
        env,
        spec,
        trial_rng(sc, spec),
        human=batch_module.make_human(sc),
        arbiter=batch_module.make_arbiter(sc, spec.arbiter_index),
        replayable=True,
    )


def serial_and_batched(
    overrides: dict[str, Any], sizes: tuple[int, ...]
) -> tuple[list[TrialResult], dict[int, list[TrialResult]]]:
    sc = parse_scenario(small_scenario_dict(**overrides))
    env = preflight(sc)
    specs = expand_trials(sc)
    serial = [one_by_one(env, spec) for spec in specs]
    batched = {}
    for size in sizes:
        trials = [(spec, trial_rng(sc, spec)) for spec in specs]
        results = list(run_batched(env, trials, size, _error_result))
        batched[size] = sorted(results, key=lambda r: r.spec.trial)
    return serial, batched


#: The base with the speed-accuracy operator (the intermittent operator's batched form with its
#: own decisions: delay buffers, overlapping strokes, the learnt gain, cancelled corrections, the
#: display's drift) on the study's smaller rings, where it makes several corrections.
INTERMITTENT: dict[str, Any] = {
    **BASE,
    "human": {"participants": 3, "name": "speed_accuracy"},
    "task": {
        "trial_timeout_s": 9,
        "rings": [{"radius_m": 0.06, "width_m": 0.01, "reference_duration_s": 0.8}],
    },
}


#: The QP arbiter's batched form (DAQP through its own API: the default, and two QPs a step
#: without the plane), against speed limits that bind.
QP: dict[str, Any] = {
    **BASE,
    "arbiters": [
        {"name": "qp_arbitration"},
        {"name": "qp_arbitration", "label": "qp2", "params": {"iterations": 2, "plane": False}},
    ],
    "autonomy": {"levels": [0.0, 0.8]},
    "limits": {"joint_speed_scale": 0.3},
    "human": {"participants": 2},
}


@pytest.mark.parametrize(
    "overrides",
    [
        BASE,
        # the two longest: in `.ci/run`'s `-m slow` pass (the conditions' batched kernels are
        # also checked bit for bit in the default suite by the tests below, on shorter runs)
        pytest.param(CONDITIONS, marks=pytest.mark.slow),
        pytest.param(INTERMITTENT, marks=pytest.mark.slow),
        # the QP's batched form is checked in the default suite by
        # test_the_qp_arbiter_is_computed_for_the_batch, on shorter runs
        pytest.param(QP, marks=pytest.mark.slow),
    ],
    ids=["base", "conditions", "speed_accuracy", "qp"],
)
def test_batches_reproduce_the_serial_loop_bit_for_bit(overrides: dict[str, Any]) -> None:
    serial, batched = serial_and_batched(overrides, (1, 5, 16, 32))
    statuses = {r.status for r in serial}
    assert {"ok", "failed"} <= statuses  # reached and timed-out trials both refill slots
    assert any(r.reaches for r in serial if r.status == "failed")
    for size, results in batched.items():
        assert [r.spec.trial for r in results] == [r.spec.trial for r in serial], size
        for a, b in zip(serial, results, strict=True):
            assert_same(a, b)
        # The trials' wall times share the batch's time out among them.
        assert all(r.wall_s > 0 for r in results)


def test_a_slot_keeps_nothing_of_its_previous_trial() -> None:
    """The same trial run first, then after other trials in the same slot: the same result.
    (A leak of the generator, the arm's state, the IK, the effort or the log between trials of
    a slot would make the second copy differ.)"""
    sc = parse_scenario(small_scenario_dict(**BASE))
    env = preflight(sc)
    specs = expand_trials(sc)
    first = specs[0]
    queue = [first, specs[7], specs[13], first, specs[3], first]
    runner = BatchRunner(env, 1)
    results = list(runner.run([(s, trial_rng(sc, s)) for s in queue], _error_result))
    copies = [r for r in results if r.spec == first]
    assert len(copies) == 3
    for other in copies[1:]:
        assert_same(copies[0], other)


def test_one_generator_per_trial() -> None:
    """Trials handed one shared generator (as a leak between slots would) give other numbers:
    the comparison above sees the generators."""
    sc = parse_scenario(small_scenario_dict(**BASE))
    env = preflight(sc)
    specs = expand_trials(sc)[:4]
    own = list(run_batched(env, [(s, trial_rng(sc, s)) for s in specs], 2, _error_result))
    shared_rng = trial_rng(sc, specs[0])
    shared = list(run_batched(env, [(s, shared_rng) for s in specs], 2, _error_result))
    own.sort(key=lambda r: r.spec.trial)
    shared.sort(key=lambda r: r.spec.trial)
    assert any(a.reaches != b.reaches for a, b in zip(own, shared, strict=True))


def test_a_plugin_error_fails_its_trial_only() -> None:
    """A trial whose plug-in raises gets the runner's failed result; the other slots go on."""
    sc = parse_scenario(small_scenario_dict(**BASE))
    env = preflight(sc)
    specs = expand_trials(sc)[:4]

    trials: list[Any] = [(s, trial_rng(sc, s)) for s in specs]
    trials[1] = (specs[1], "not a generator")  # the operator's reset fails on it
    results = {r.spec.trial: r for r in run_batched(env, trials, 3, _error_result)}
    assert results[specs[1].trial].reason.startswith("error: ")
    for k in (0, 2, 3):
        assert_same(one_by_one(env, specs[k]), results[specs[k].trial])


@pytest.mark.parametrize(
    ("jobs", "overrides"), [(1, BASE), (2, BASE), (2, CONDITIONS)], ids=["1", "2", "2-conditions"]
)
def test_the_runner_batches(jobs: int, overrides: dict[str, Any]) -> None:
    """``ExecutorOptions.batch_size`` through the runner (in this process and in workers)."""
    sc = parse_scenario(
        small_scenario_dict(**{**overrides, "arbiters": [{"name": "linear_blend"}]})
    )
    specs = expand_trials(sc)
    serial: list[TrialResult] = []
    run_trials(sc, specs, ExecutorOptions(jobs=1, batch_size=1), serial.append)
    batched: list[TrialResult] = []
    run_trials(sc, specs, ExecutorOptions(jobs=jobs, batch_size=2), batched.append)
    batched.sort(key=lambda r: r.spec.trial)
    assert len(batched) == len(serial)
    for a, b in zip(serial, batched, strict=True):
        assert_same(a, b)


def test_contacts_guard_and_the_rerun_with_contacts_on(tmp_path: Path) -> None:
    """Contacts off under the guard, on the model with an obstacle the hand brushes: the trials
    the guard cannot clear are simulated again with contacts on in their slot (the others go
    on with contacts off), as the serial loop does them."""
    sc = _obstacle_scenario(tmp_path)
    robot = build_robot(sc.robot, tmp_path)
    robot.disable_contacts()
    assert robot.guard is not None
    env = TrialEnvironment(sc, robot=robot)
    specs = expand_trials(sc)
    serial = [one_by_one(env, spec) for spec in specs]
    assert any("contacts" in r.info for r in serial)
    for size in (1, 2):
        trials = [(spec, trial_rng(sc, spec)) for spec in specs]
        results = sorted(run_batched(env, trials, size, _error_result), key=lambda r: r.spec.trial)
        for a, b in zip(serial, results, strict=True):
            assert_same(a, b)


def _only_the_batched_form(
    monkeypatch: pytest.MonkeyPatch,
    cls: type,
    form_cls: type,
    after: Callable[[Any, Any], None] | None = None,
) -> list[int]:
    """Make ``cls``'s per-trial command fail if called (its batched form still standing for
    it) and count the slots of each call of ``form_cls.command`` (``after(form, slots)`` runs
    after each). Returns the list of the calls' sizes."""
    sizes: list[int] = []
    form_command = form_cls.command

    def counted(self: Any, slots: Any, out: Any) -> Any:
        sizes.append(len(slots))
        errors = form_command(self, slots, out)
        if after is not None:
            after(self, slots)
        return errors

    def never(self: Any, state: Any) -> Any:
        raise AssertionError("the per-trial command was called")

    monkeypatch.setattr(form_cls, "command", counted)
    monkeypatch.setattr(cls, "_batched_methods", {**cls._batched_methods})
    monkeypatch.setattr(cls, "command", never)
    cls._batched_methods["command"] = never  # the form still stands for it
    return sizes


def test_the_linear_blend_is_computed_for_the_batch(monkeypatch: pytest.MonkeyPatch) -> None:
    """The plain linear blend goes through its batched form, one call a lock step for both
    slots (its per-trial command is not called), with the serial loop's numbers."""
    from fittsbench_arbiters.linear_blend import LinearBlend, LinearBlendBatch

    sc = parse_scenario(small_scenario_dict(**{**BASE, "arbiters": [{"name": "linear_blend"}]}))
    env = preflight(sc)
    specs = expand_trials(sc)[:3]
    serial = [one_by_one(env, spec) for spec in specs]
    sizes = _only_the_batched_form(monkeypatch, LinearBlend, LinearBlendBatch)
    trials = [(spec, trial_rng(sc, spec)) for spec in specs]
    results = sorted(run_batched(env, trials, 2, _error_result), key=lambda r: r.spec.trial)
    assert sizes and max(sizes) == 2
    for a, b in zip(serial, results, strict=True):
        assert_same(a, b)


@pytest.mark.parametrize("call", ["compiled", "python"])
def test_the_qp_arbiter_is_computed_for_the_batch(
    monkeypatch: pytest.MonkeyPatch, call: str
) -> None:
    """The QP arbiter with DAQP through its own API goes through its batched form (its
    per-trial command is not called), with the serial loop's numbers, bounds binding, whether
    the form calls DAQP's C function (``compiled``) or ``daqp.solve`` (``python``, where the C
    function cannot be called); the closed-form shortcut goes through the compiled form too
    (the bit-for-bit runs with it: ``BASE``), and is called per trial where the C function
    cannot be called."""
    from fittsbench.plugin import PerTrialArbiters
    from fittsbench_arbiters import daqp_native
    from fittsbench_arbiters.qp_arbitration import QPArbitration, QPArbitrationBatch

    if call == "python":
        monkeypatch.setattr(daqp_native, "entry", lambda: None)
    one = {**QP, "arbiters": QP["arbiters"][:1], "human": {"participants": 1}}
    sc = parse_scenario(small_scenario_dict(**one))
    env = preflight(sc)
    specs = expand_trials(sc)
    serial = [one_by_one(env, spec) for spec in specs]
    binding: list[bool] = []
    sizes = _only_the_batched_form(
        monkeypatch,
        QPArbitration,
        QPArbitrationBatch,
        lambda form, slots: binding.append(
            bool(form.last_active[slots].any()) and (form.native is None) == (call == "python")
        ),
    )
    trials = [(spec, trial_rng(sc, spec)) for spec in specs]
    results = sorted(run_batched(env, trials, 2, _error_result), key=lambda r: r.spec.trial)
    assert sizes and max(sizes) == 2
    assert any(binding)  # the speed limits bind: DAQP's bounds do work
    for a, b in zip(serial, results, strict=True):
        assert_same(a, b)
    state = BatchRunner(env, 2).arb_state
    shortcut = QPArbitrationBatch(QPArbitration(shortcut=True), state)
    assert isinstance(shortcut.inner, PerTrialArbiters) == (call == "python")


@pytest.mark.parametrize(
    ("failure", "call"),
    [("no solution", "python"), ("raises", "python"), ("no solution", "compiled")],
)
def test_a_failing_qp_fails_its_trial_as_in_the_serial_loop(
    monkeypatch: pytest.MonkeyPatch, failure: str, call: str
) -> None:
    """DAQP finding no solution, or raising, ends the trial with the per-trial arbiter's fault
    and reason in the batched form too: through ``daqp.solve`` (``python``) and through the
    compiled call of DAQP's C function (``compiled``, which cannot raise)."""
    import daqp

    from fittsbench_arbiters import daqp_native

    if call == "python":
        solve = daqp.solve

        def failing(*args: Any, **kwargs: Any) -> Any:
            x, f, _, info = solve(*args, **kwargs)
            if failure == "raises":
                raise RuntimeError("solver broke")
            return x, f, -1, info

        monkeypatch.setattr(daqp_native, "entry", lambda: None)
        monkeypatch.setattr(daqp, "solve", failing)
    one = {**QP, "arbiters": QP["arbiters"][:1], "human": {"participants": 1}}
    if call == "python":
        serial, batched = serial_and_batched(one, (2,))
    else:  # DAQP's own failure, no iteration allowed: iter_limit 0 in its settings, for the
        # serial loop's daqp.solve and for the batch's C calls
        assert daqp_native.entry() is not None
        monkeypatch.setattr(daqp, "solve", functools.partial(daqp.solve, iter_limit=0))
        words = daqp_native._SETTINGS_BUF.view(np.int32)
        limit = int(words[daqp_native._ITER_LIMIT])
        assert limit == 10000  # DAQP's default: the layout is the one checked
        words[daqp_native._ITER_LIMIT] = 0
        try:
            serial, batched = serial_and_batched(one, (2,))
        finally:
            words[daqp_native._ITER_LIMIT] = limit
    reasons = {r.reason for r in serial}
    expected = "daqp failed: solver broke" if failure == "raises" else "daqp found no joint"
    assert all(r.status == "failed" for r in serial) and all(expected in x for x in reasons)
    for a, b in zip(serial, batched[2], strict=True):
        assert_same(a, b)


class _Stepper(HumanModel):
    """A test operator: at each activation it draws an aim offset from the trial's generator,
    then moves the stick a fixed fraction of the seen error a step."""

    def reset(self, ctx: HumanContext) -> None:
        super().reset(ctx)
        self.hand = ctx.hand_start_2d.copy()
        self.aim = np.zeros(2)
        self.scale = ctx.device.scale

    def step(self, obs: Observation) -> np.ndarray:
        assert self.ctx is not None
        if obs.activated:
            self.aim = 0.002 * self.ctx.rng.standard_normal(2)
        for c in range(2):
            self.hand[c] += 0.02 * (obs.target_2d[c] + self.aim[c] - obs.seen_2d[c]) / self.scale
        return self.hand


class _StepperBatch(BatchHumanModel):
    """_Stepper's batched form (the same arithmetic), counting the slots of each call."""

    calls: ClassVar[list[int]] = []

    def __init__(self, prototype: HumanModel, obs: BatchObservation) -> None:
        super().__init__(prototype, obs)
        self.rngs: list[Any] = [None] * self.n_slots
        self.aim = np.zeros((self.n_slots, 2))
        self.scale = np.zeros(self.n_slots)

    def reset(self, slot: int, ctx: HumanContext) -> None:
        self.rngs[slot] = ctx.rng
        self.obs.hand_2d[slot] = ctx.hand_start_2d
        self.aim[slot] = 0.0
        self.scale[slot] = ctx.device.scale

    def step(self, slots: np.ndarray, out: np.ndarray) -> dict[int, Exception] | None:
        type(self).calls.append(len(slots))
        o = self.obs
        for s in slots.tolist():
            if o.activated[s]:
                self.aim[s] = 0.002 * self.rngs[s].standard_normal(2)
            for c in range(2):
                out[s, c] += (
                    0.02 * (o.target_2d[s, c] + self.aim[s, c] - o.seen_2d[s, c]) / (self.scale[s])
                )
        return None


_Stepper.batched = _StepperBatch


@pytest.mark.parametrize("overrides", [BASE, CONDITIONS], ids=["base", "conditions"])
def test_an_operators_batched_form_gives_its_per_trial_forms_results(
    monkeypatch: pytest.MonkeyPatch, overrides: dict[str, Any]
) -> None:
    """An operator with a batched form is stepped in one call for the batch (behind the
    batch's delay lines in ``conditions``), with the per-trial form's results exactly."""
    monkeypatch.setattr(batch_module, "make_human", lambda _sc: _Stepper())
    _StepperBatch.calls.clear()
    serial, batched = serial_and_batched(overrides, (5,))
    assert len(serial) > 5 and all(r.reaches for r in serial)  # slots refilled, trials moved
    for a, b in zip(serial, batched[5], strict=True):
        assert_same(a, b)
    assert max(_StepperBatch.calls) == 5  # the batch's slots in one call


class _Tripping(_Stepper):
    """_Stepper that fails, 1 s into the trial, in the trials where a draw at reset says so."""

    def reset(self, ctx: HumanContext) -> None:
        super().reset(ctx)
        self.trips = ctx.rng.random() < 0.5

    def step(self, obs: Observation) -> np.ndarray:
        if self.trips and obs.t_s >= 1.0:
            raise TrialFault("operator", f"tripped at t = {obs.t_s:.3f} s")
        return super().step(obs)


class _TrippingBatch(_StepperBatch):
    """_Tripping's batched form: the failing slots reported, the others stepped."""

    def reset(self, slot: int, ctx: HumanContext) -> None:
        super().reset(slot, ctx)
        if not hasattr(self, "trips"):
            self.trips = np.zeros(self.n_slots, dtype=bool)
        self.trips[slot] = ctx.rng.random() < 0.5

    def step(self, slots: np.ndarray, out: np.ndarray) -> dict[int, Exception] | None:
        t = self.obs.t_s
        errors: dict[int, Exception] = {
            s: TrialFault("operator", f"tripped at t = {t[s]:.3f} s")
            for s in slots.tolist()
            if self.trips[s] and t[s] >= 1.0
        }
        going = np.array([s for s in slots.tolist() if s not in errors], dtype=np.int64)
        super().step(going, out)
        return errors or None


_Tripping.batched = _TrippingBatch


def test_an_operator_failing_in_its_batched_form_fails_its_trials_only(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Slots whose batched operator reports a fault fail as the serial loop fails them (same
    reason, same step); the batch's other slots go on, bit for bit."""
    monkeypatch.setattr(batch_module, "make_human", lambda _sc: _Tripping())
    serial, batched = serial_and_batched(BASE, (5,))
    failed = [r for r in serial if r.status != "ok"]
    assert failed and len(failed) < len(serial)
    assert all("tripped at t = 1.000 s" in r.reason for r in failed)
    for a, b in zip(serial, batched[5], strict=True):
        assert_same(a, b)


def test_an_unstable_simulation_fails_the_same_way_in_a_batch(tmp_path: Path) -> None:
    """A real MuJoCo blow-up (servos a million times too stiff for the 2 ms step): the
    batch's compiled stability check finds it at the serial loop's step, with its reason."""
    mjcf = stiff_fr3_model(tmp_path)
    serial, batched = serial_and_batched({"robot": {"model": str(mjcf)}}, (2,))
    assert all(r.reason.startswith("unstable") for r in serial), [r.reason for r in serial]
    for a, b in zip(serial, batched[2], strict=True):
        assert_same(a, b)


def test_the_conditions_are_computed_for_the_batch(monkeypatch: pytest.MonkeyPatch) -> None:
    """Under the benchmark's conditions the batch computes the delay lines, the conditioned
    reference (inferred goal, wrong-goal episodes, noise) and the joint limits in its compiled
    kernels: their per-trial methods, the serial loop's, are not called in the lock step (the
    reference's ``activate`` still is: the batch reads its rows from it), and every operator
    call is one call for the batch. The numbers are the serial loop's."""
    from fittsbench.sim import conditions

    sc = parse_scenario(small_scenario_dict(**CONDITIONS))
    env = preflight(sc)
    specs = expand_trials(sc)[:6]
    serial = [one_by_one(env, spec) for spec in specs]
    assert any(r.limit_clipped_steps for r in serial)  # the limits bind

    def never(*_args: Any, **_kwargs: Any) -> Any:
        raise AssertionError("a per-trial condition was called in the lock step")

    for cls, name in [
        (conditions.ConditionedReference, "command"),
        (conditions.DelayLine, "push"),
        (conditions.JointLimiter, "clip"),
    ]:
        monkeypatch.setattr(cls, name, never)
    trials = [(spec, trial_rng(sc, spec)) for spec in specs]
    results = sorted(run_batched(env, trials, 4, _error_result), key=lambda r: r.spec.trial)
    for a, b in zip(serial, results, strict=True):
        assert_same(a, b)


def test_placements_copied_where_they_are_not_views(monkeypatch: pytest.MonkeyPatch) -> None:
    """Where Pinocchio's placements are not views of its memory, the IK's and the QP's compiled
    calls read copies of them (fittsbench.plugin.placement), with the same numbers."""
    from fittsbench.plugin import placement

    overrides = {**CONDITIONS, "human": {"participants": 1}}
    sc = parse_scenario(small_scenario_dict(**overrides))
    env = preflight(sc)
    specs = expand_trials(sc)
    serial = [one_by_one(env, spec) for spec in specs]
    monkeypatch.setattr(placement, "placement_addresses", lambda _M: None)
    runner = BatchRunner(env, 3)
    assert runner.ik._placements.copies
    trials = [(spec, trial_rng(sc, spec)) for spec in specs]
    results = sorted(runner.run(trials, _error_result), key=lambda r: r.spec.trial)
    assert any(g.places.copies for g in runner.groups.values() if hasattr(g, "places"))
    for a, b in zip(serial, results, strict=True):
        assert_same(a, b)
