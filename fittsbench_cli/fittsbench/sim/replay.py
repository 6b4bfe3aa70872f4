"""The arm-free replay of trials: the linear blend on the ring plane, in lock step.

With the linear blend, a reach rule and a view on the *command* (the study's set-up) the arm
does not influence a movement time, so calibration and validation replay trials without MuJoCo
or IK: the same operator, device and autonomous reference as the simulator, in the order of
one trial step (:mod:`fittsbench.sim.step`).

Calibration and validation replay thousands of trials, so :func:`replay_many` runs them
together: every control step, the operator's batched form (:class:`fittsbench.plugin.
BatchHumanModel`, or the per-trial operators one by one when it has none) moves the sticks of
all live trials, then :func:`_blend_step` does the rest of the step for them (device,
autonomous reference, linear blend, display, reach rule, next target). One trial alone
(:func:`kinematic_trial`, :func:`kinematic_log`) is a replay of one, so there is one replay
loop; its results do not depend on the batch (``tests/sim/test_replay_batch.py``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numba import njit

from fittsbench.config.scenario import Scenario
from fittsbench.core import interrupt
from fittsbench.plugin import (
    BatchHumanModel,
    BatchObservation,
    HumanContext,
    HumanModel,
    InputDevice,
    Observation,
    RingGeometry,
)
from fittsbench.plugin.batch import human_batch_form


@dataclass(frozen=True)
class KinematicSetup:
    """What a kinematic replay of a trial needs from a scenario.

    Attributes:
        input_scale: stick-to-command scaling [-].
        workspace_m: stick workspace half-width [m].
        dt_s: control period [s].
        timeout_s: a trial longer than this stops early [s].
        profile: the autonomous reference's profile (``cosine`` or ``linear``).
    """

    input_scale: float = 3.0
    workspace_m: float = 0.05
    dt_s: float = 0.002
    timeout_s: float = 60.0
    profile: str = "cosine"

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> KinematicSetup:
        """The setup of ``scenario`` (its human device, control rate, time-out, reference)."""
        return cls(
            input_scale=scenario.human.input_scale,
            workspace_m=scenario.human.workspace_m,
            dt_s=1.0 / scenario.rates.control_hz,
            timeout_s=scenario.task.trial_timeout_s,
            profile=scenario.autonomy.profile,
        )


#: Built-in conditions that act on the arm alone (the replay has no arm, so they do not matter).
_ARM_ONLY = frozenset({"limits"})
#: What each built-in condition the replay does not model must be, and why.
_NOT_REPLAYED = {
    "teleoperation.view_delay_s": ("0", "delays are not replayed"),
    "teleoperation.command_delay_s": ("0", "delays are not replayed"),
    "autonomy.goal": ("'oracle'", "goal inference is not replayed"),
    "autonomy.errors": ("off", "wrong goals, bias and noise are not replayed"),
}


def kinematic_supported(scenario: Scenario) -> str:
    """Why ``scenario`` cannot be replayed kinematically ("" when it can).

    The replay is exact when the movement time depends on the commands only: a linear blend,
    reaches on the command and an operator who sees the command, with none of the conditions
    that change what the operator sees or sends or what the robot aims at (delays, an inferred
    or erring goal, condition plug-ins), which it does not model. The joint limits act on the
    arm alone, so they do not matter here.
    """
    if any(a.name != "linear_blend" for a in scenario.arbiters):
        return "only the linear_blend arbiter is replayed kinematically"
    if scenario.task.reach_rule != "command":
        return "task.reach_rule must be 'command' (the arm's dynamics matter otherwise)"
    if (scenario.human.observes or scenario.task.reach_rule) != "command":
        return "human.observes must be 'command' (the arm's dynamics matter otherwise)"
    for key, got in scenario.active_conditions().items():
        if key not in _ARM_ONLY:
            valid, why = _NOT_REPLAYED.get(key, ("off", "it is not replayed"))
            shown = "" if valid == "off" else f" (got {got!r})"
            return f"{key} must be {valid}{shown}: {why}"
    if scenario.conditions:
        names = ", ".join(sorted(scenario.conditions))
        return f"conditions must be empty (got {names}): condition plug-ins are not replayed"
    return ""


class ReplayResult(NamedTuple):
    """A replayed trial.

    Attributes:
        times_s: movement times of the movements reached, the first one included [s].
        completed: whether every movement was reached before the time-out.
    """

    times_s: list[float]
    completed: bool


#: The study replica's device, rates and reference (the default of :func:`replay_many`).
DEFAULT_SETUP = KinematicSetup()


@dataclass(frozen=True)
class ReplayTrial:
    """One trial to replay: a participant's parameters, the ring, gamma and the trial's
    generator (drawn from in the per-trial replay's order)."""

    params: Mapping[str, float]
    ring: RingGeometry
    gamma: float
    rng: np.random.Generator


class _PerTrialForm(BatchHumanModel):
    """An operator without a batched form, stepped trial by trial (each slot its own instance)."""

    def __init__(self, make: Callable[[], HumanModel], obs: BatchObservation) -> None:
        super().__init__(make(), obs)
        self.make = make
        self.humans: list[HumanModel | None] = [None] * self.n_slots
        self.views = [Observation() for _ in range(self.n_slots)]

    def reset(self, slot: int, ctx: HumanContext) -> None:
        human = self.make()
        human.reset(ctx)
        self.humans[slot] = human
        self.obs.hand_2d[slot] = ctx.hand_start_2d

    def step(self, slots: np.ndarray, out: np.ndarray) -> Mapping[int, Exception] | None:
        o = self.obs
        for s in slots.tolist():
            human, view = self.humans[s], self.views[s]
            assert human is not None
            view.t_s = float(o.t_s[s])
            view.seen_2d = o.seen_2d[s]
            view.target_2d = o.target_2d[s]
            view.active = int(o.active[s])
            view.activated = bool(o.activated[s])
            view.hand_2d = o.hand_2d[s]
            hand = human.step(view)
            out[s, 0], out[s, 1] = hand[0], hand[1]
        return None


@njit(cache=True, fastmath=False)
def _blend_step(
    ids: np.ndarray,
    t: float,
    hand: np.ndarray,
    dev: np.ndarray,
    gamma: np.ndarray,
    ref: np.ndarray,
    cosine: bool,
    seen: np.ndarray,
    uh: np.ndarray,
    goal: np.ndarray,
    targets: np.ndarray,
    order: np.ndarray,
    k: np.ndarray,
    active: np.ndarray,
    activated: np.ndarray,
    t_start: np.ndarray,
    times: np.ndarray,
    half_w2: np.ndarray,
    linear_start: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """Steps 1 (the device) to 4 of :mod:`fittsbench.sim.step` for the slots ``ids``
    at time ``t``: the stick clipped and scaled (``dev``: workspace, scale), the reference
    (``ref``: t0, start x, y, delta x, y, duration), the blend into the display, the reach rule
    and the next target. ``k`` is the movement under way; it becomes -1 once the last target
    is reached. Returns how many slots finished."""
    finished = 0
    for j in range(ids.shape[0]):
        s = ids[j]
        w, sc = dev[0], dev[1]
        x, y = hand[s, 0], hand[s, 1]
        uh[s, 0] = sc * (w if x > w else -w if x < -w else x)
        uh[s, 1] = sc * (w if y > w else -w if y < -w else y)
        r = ref[s]
        mu = (t - r[0]) / r[5]
        if mu >= 1.0:
            f = 1.0
        elif mu <= 0.0:
            f = 0.0
        elif cosine:
            f = 0.5 * (1.0 - np.cos(np.pi * mu))
        else:
            f = mu
        urx = r[1] + f * r[3]
        ury = r[2] + f * r[4]
        g = gamma[s]
        gh = 1.0 - g
        ux = g * urx + gh * uh[s, 0]
        uy = g * ury + gh * uh[s, 1]
        seen[s, 0], seen[s, 1] = ux, uy
        activated[s] = False
        ex = ux - goal[s, 0]
        ey = uy - goal[s, 1]
        if ex * ex + ey * ey < half_w2[s]:
            m = k[s]
            times[s, m - 1] = t - t_start[s]
            if m == order.shape[1] - 1:
                k[s] = -1
                finished += 1
                continue
            k[s] = m + 1
            previous = active[s]
            nxt = order[s, m + 1]
            active[s] = nxt
            goal[s, 0], goal[s, 1] = targets[s, nxt, 0], targets[s, nxt, 1]
            t_start[s] = t
            if linear_start[0]:
                sx, sy = targets[s, previous, 0], targets[s, previous, 1]
            else:
                sx, sy = ux, uy
            r[0] = t
            r[1], r[2] = sx, sy
            r[3] = goal[s, 0] - sx
            r[4] = goal[s, 1] - sy
            activated[s] = True
    return finished


def replay_many(
    model: type[HumanModel] | Callable[[], HumanModel],
    trials: Sequence[ReplayTrial],
    setup: KinematicSetup = DEFAULT_SETUP,
    log_hz: float | None = None,
    batch_size: int = 1024,
) -> list[tuple[ReplayResult, np.ndarray | None]]:
    """Replay ``trials`` without the arm, ``batch_size`` at a time in lock step.

    Each result is :func:`kinematic_log`'s for the same trial (with ``log_hz``) or
    :func:`kinematic_trial`'s and None (without).

    Args:
        model: the operator class, or a callable that makes an operator.
        trials: the trials.
        setup: device, rate, time-out and reference profile.
        log_hz: log the human command at this rate (as a run logs it); None: no log.
        batch_size: trials stepped together.
    """
    out: list[tuple[ReplayResult, np.ndarray | None]] = []
    for lo in range(0, len(trials), max(int(batch_size), 1)):
        out += _replay_batch(model, trials[lo : lo + max(int(batch_size), 1)], setup, log_hz)
    return out


class _ReplayRows:
    """The batch's per-slot state of the arm-free replay (one row per trial)."""

    def __init__(self, trials: Sequence[ReplayTrial], setup: KinematicSetup) -> None:
        B = len(trials)
        self.n_order = n_order = len(trials[0].ring.order)
        n_targets = max(len(tr.ring.targets_2d) for tr in trials)
        self.targets = np.zeros((B, n_targets, 2))
        self.order = np.zeros((B, n_order), dtype=np.int64)
        self.ref = np.zeros((B, 6))
        self.gamma = np.zeros(B)
        self.half_w2 = np.zeros(B)
        self.goal = np.zeros((B, 2))
        self.t_start = np.zeros(B)
        self.times = np.full((B, n_order - 1), np.nan)
        self.k = np.ones(B, dtype=np.int64)
        self.uh = np.zeros((B, 2))

    def start(
        self, s: int, tr: ReplayTrial, setup: KinematicSetup, form: Any, obs: BatchObservation
    ) -> None:
        """Slot ``s`` at the start of trial ``tr``: its operator reset, its first movement."""
        ring = tr.ring
        if len(ring.order) != self.n_order:
            raise ValueError("replay_many: every trial's ring must have the same sequence length")
        device = InputDevice(setup.input_scale, setup.workspace_m)
        self.targets[s, : len(ring.targets_2d)] = ring.targets_2d
        self.order[s] = ring.order
        start = ring.targets_2d[ring.order[0]].copy()
        form.reset(
            s,
            HumanContext(
                params=dict(tr.params),
                targets_2d=ring.targets_2d,
                order=ring.order,
                width_m=ring.width_m,
                device=device,
                dt_s=setup.dt_s,
                rng=tr.rng,
                hand_start_2d=start / device.scale,
            ),
        )
        self.gamma[s] = tr.gamma
        self.half_w2[s] = (0.5 * ring.width_m) ** 2
        nxt = ring.targets_2d[ring.order[1]]
        first = start if setup.profile == "cosine" else ring.targets_2d[ring.order[0]]
        self.ref[s] = (0.0, first[0], first[1], *(nxt - first), ring.reference_duration_s)
        self.goal[s] = nxt
        obs.seen_2d[s] = start
        obs.target_2d[s] = nxt
        obs.active[s] = ring.order[1]


def _replay_batch(
    model: type[HumanModel] | Callable[[], HumanModel],
    trials: Sequence[ReplayTrial],
    setup: KinematicSetup,
    log_hz: float | None,
    per_trial: bool = False,
) -> list[tuple[ReplayResult, np.ndarray | None]]:
    B = len(trials)
    if B == 0:
        return []
    if setup.profile not in ("cosine", "linear"):
        raise ValueError(f"profile must be 'cosine' or 'linear', got {setup.profile!r}")
    obs = BatchObservation.zeros(B)
    form = (None if per_trial else human_batch_form(model, obs)) or _PerTrialForm(model, obs)
    device = InputDevice(setup.input_scale, setup.workspace_m)
    rows = _ReplayRows(trials, setup)
    for s, tr in enumerate(trials):
        rows.start(s, tr, setup, form, obs)
    obs.activated[:] = True
    dev = np.array([device.workspace_m, device.scale])
    linear_start = np.array([setup.profile == "linear"])
    cosine = setup.profile == "cosine"
    live = np.arange(B, dtype=np.int64)
    completed = np.zeros(B, dtype=bool)
    logs: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = []
    log_every = 1.0 / (log_hz * setup.dt_s) if log_hz is not None else 0.0
    next_log = 0.0
    stop = interrupt.FLAG
    dt, timeout = setup.dt_s, setup.timeout_s
    r = rows
    i = 0
    while live.size:
        t = i * dt
        if t > timeout:
            break
        if stop.signum:
            raise interrupt.Interrupt(stop.signum)
        obs.t_s[live] = t
        errors = form.step(live, obs.hand_2d)
        if errors:
            raise next(iter(errors.values()))
        # The log row is the step's own (the human command of this step): taken after the
        # blend below, from ``uh``; the active target is the one of this step.
        logged = log_hz is not None and i >= next_log
        pending = (live.copy(), obs.active[live].copy()) if logged else None
        n_done = _blend_step(
            live, t, obs.hand_2d, dev, r.gamma, r.ref, cosine, obs.seen_2d, r.uh, r.goal,
            r.targets, r.order, r.k, obs.active, obs.activated, r.t_start, r.times, r.half_w2,
            linear_start,
        )  # fmt: skip
        if pending is not None:
            ids, act = pending
            logs.append((t, ids, act, r.uh[ids].copy()))
            next_log += log_every
        obs.target_2d[live] = r.goal[live]
        i += 1
        if n_done:
            done = live[r.k[live] < 0]
            completed[done] = True
            live = live[r.k[live] >= 0]
    return _results(r.times, completed, logs if log_hz is not None else None)


def _results(
    times: np.ndarray,
    completed: np.ndarray,
    logs: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] | None,
) -> list[tuple[ReplayResult, np.ndarray | None]]:
    """Each slot's replay: its movement times, whether it completed, and its log rows (from
    the batch's rows ``logs``: time, slots, active targets, human commands; None: no log)."""
    B = len(times)
    per_slot: list[list[tuple[float, int, float, float]]] = [[] for _ in range(B)]
    for t, ids, act, u in logs or []:
        for j, s in enumerate(ids.tolist()):
            per_slot[s].append((t, int(act[j]), float(u[j, 0]), float(u[j, 1])))
    results: list[tuple[ReplayResult, np.ndarray | None]] = []
    for s in range(B):
        n_reached = int(np.sum(np.isfinite(times[s])))
        res = ReplayResult([float(v) for v in times[s, :n_reached]], bool(completed[s]))
        log = np.array(per_slot[s], dtype=float) if logs is not None else None
        results.append((res, log))
    return results


def kinematic_trial(
    model: type[HumanModel] | HumanModel,
    params: dict[str, float],
    ring: RingGeometry,
    gamma: float,
    rng: np.random.Generator,
    setup: KinematicSetup = KinematicSetup(),
) -> ReplayResult:
    """Replay one trial without the arm: linear blend, reaches and view on the command.

    Makes the simulator's steps in its order (:mod:`fittsbench.sim.step`: the operator sees
    the previous step's command; the reach is checked on this step's command at time
    ``i * dt``), so with the trial's generator it reproduces the simulator's movement times: a
    :func:`replay_many` of one trial.

    Args:
        model: the operator class (its batched form where it has one), or an instance (reset
            for the trial and called through its per-trial form; an instance may be reused).
        params: the participant's parameters.
        ring: the ring geometry.
        gamma: the autonomy level [-].
        rng: the trial's generator.
        setup: device, rate, time-out and reference profile.

    Returns:
        The movement times and whether the trial completed.
    """
    return _one(model, params, ring, gamma, rng, setup, None)[0]


def kinematic_log(
    model: type[HumanModel] | HumanModel,
    params: dict[str, float],
    ring: RingGeometry,
    gamma: float,
    rng: np.random.Generator,
    setup: KinematicSetup = KinematicSetup(),
    log_hz: float = 40.0,
) -> tuple[ReplayResult, np.ndarray]:
    """:func:`kinematic_trial` with the human command logged at ``log_hz`` (as a run's
    ``trajectories.parquet`` logs it), for :mod:`fittsbench.analysis.kinematics`.

    Returns:
        The replay and its log, (samples, 4): ``t_s``, active target, ``u_h`` in the ring
        plane (two coordinates) [m].
    """
    res, log = _one(model, params, ring, gamma, rng, setup, log_hz)
    assert log is not None
    return res, log


def _one(
    model: type[HumanModel] | HumanModel,
    params: dict[str, float],
    ring: RingGeometry,
    gamma: float,
    rng: np.random.Generator,
    setup: KinematicSetup,
    log_hz: float | None,
) -> tuple[ReplayResult, np.ndarray | None]:
    """One trial, a replay of one (an instance through its per-trial form)."""
    trial = [ReplayTrial(params, ring, gamma, rng)]
    if isinstance(model, type):
        return replay_many(model, trial, setup, log_hz)[0]
    return _replay_batch(lambda: model, trial, setup, log_hz, per_trial=True)[0]
