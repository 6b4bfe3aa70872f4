"""The arm-free replay of a trial: the shared step sequence with the linear blend as the mix.

With the linear blend, a reach rule and a view on the *command* (the study's set-up) the arm
does not influence a movement time, so calibration and validation replay trials with
:func:`kinematic_trial`: the same operator, device and autonomous reference as the simulator,
through the same :func:`fittsbench.sim.step.run_steps`, without MuJoCo or IK.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from fittsbench.config.scenario import Scenario
from fittsbench.plugin import HumanModel, InputDevice, RingGeometry
from fittsbench.sim.step import TrialStep, run_steps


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


def kinematic_supported(scenario: Scenario) -> str:
    """Why ``scenario`` cannot be replayed kinematically ("" when it can).

    The replay is exact when the movement time depends on the commands only: a linear blend,
    reaches on the command and an operator who sees the command.
    """
    if any(a.name != "linear_blend" for a in scenario.arbiters):
        return "only the linear_blend arbiter is replayed kinematically"
    if scenario.task.reach_rule != "command":
        return "task.reach_rule must be 'command' (the arm's dynamics matter otherwise)"
    if (scenario.human.observes or scenario.task.reach_rule) != "command":
        return "human.observes must be 'command' (the arm's dynamics matter otherwise)"
    return ""


class ReplayResult(NamedTuple):
    """A replayed trial.

    Attributes:
        times_s: movement times of the movements reached, the first one included [s].
        completed: whether every movement was reached before the time-out.
    """

    times_s: list[float]
    completed: bool


class _BlendMix:
    """The linear blend on the ring plane; the operator sees, and the reach rule checks, the
    blended command."""

    def __init__(self, step: TrialStep, gamma: float) -> None:
        self.step = step
        self.gamma = gamma
        self.human_share = 1.0 - gamma
        self.blended_2d = step.start_2d.copy()
        self.times: list[float] = []
        self.log: list[tuple[float, int, float, float]] | None = None
        self.log_every = 1.0
        self.next_log = 0.0

    def mix(self, i: int, t: float, uh2: np.ndarray, ur2: np.ndarray) -> np.ndarray:
        u2, gamma, g_h = self.blended_2d, self.gamma, self.human_share
        u2[0] = gamma * ur2[0] + g_h * uh2[0]
        u2[1] = gamma * ur2[1] + g_h * uh2[1]
        seen2 = self.step.seen_2d
        seen2[0], seen2[1] = u2[0], u2[1]
        if self.log is not None and i >= self.next_log:
            self.log.append((t, self.step.active, float(uh2[0]), float(uh2[1])))
            self.next_log += self.log_every
        return u2

    def on_reach(self, i: int, t: float, point_2d: np.ndarray) -> float:
        self.times.append(t - self.step.t_start_s)
        return t


def kinematic_trial(
    model: type[HumanModel] | HumanModel,
    params: dict[str, float],
    ring: RingGeometry,
    gamma: float,
    rng: np.random.Generator,
    setup: KinematicSetup = KinematicSetup(),
) -> ReplayResult:
    """Replay one trial without the arm: linear blend, reaches and view on the command.

    Runs the simulator's own step sequence (:func:`fittsbench.sim.step.run_steps`: the
    operator sees the previous step's command; the reach is checked on this step's command at
    time ``i * dt``), so with the trial's generator it reproduces the simulator's movement
    times.

    Args:
        model: the operator class (or an instance, reused).
        params: the participant's parameters.
        ring: the ring geometry.
        gamma: the autonomy level [-].
        rng: the trial's generator.
        setup: device, rate, time-out and reference profile.

    Returns:
        The movement times and whether the trial completed.
    """
    return _replay(model, params, ring, gamma, rng, setup, None)[0]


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
    res, log = _replay(model, params, ring, gamma, rng, setup, log_hz)
    assert log is not None
    return res, log


def _replay(
    model: type[HumanModel] | HumanModel,
    params: dict[str, float],
    ring: RingGeometry,
    gamma: float,
    rng: np.random.Generator,
    setup: KinematicSetup,
    log_hz: float | None,
) -> tuple[ReplayResult, np.ndarray | None]:
    human = model() if isinstance(model, type) else model
    device = InputDevice(setup.input_scale, setup.workspace_m)
    step = TrialStep(human, params, device, ring, setup.profile, setup.dt_s, setup.timeout_s, rng)
    blend = _BlendMix(step, gamma)
    if log_hz is not None:
        blend.log = []
        blend.log_every = 1.0 / (log_hz * setup.dt_s)  # steps per log row, as the trial loop
    completed = run_steps(step, blend)
    log = np.array(blend.log, dtype=float) if blend.log is not None else None
    return ReplayResult(blend.times, completed), log
