"""What a trial is made of before its first step: the process's environment of a scenario, a
trial's operator, reference, conditions and arbiter context, its log and its reach records.

The trial loop (:mod:`fittsbench.sim.batch`, which :func:`fittsbench.sim.trial.run_trial` runs
with one slot) makes a :class:`TrialSetup` per trial and steps it.
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from fittsbench.config.scenario import Scenario
from fittsbench.core.schema import ReachRecord, TrialSpec
from fittsbench.plugin import (
    Arbiter,
    ArbiterContext,
    HumanModel,
    InputDevice,
    RingGeometry,
    hand_down_rotation,
)
from fittsbench.sim.ik import DampedLeastSquaresIK, Kinematics, check_reachable
from fittsbench.sim.robot import Robot, cached_robot
from fittsbench.sim.step import TrialStep
from fittsbench.sim.task import build_rings
from fittsbench_arbiters import ARBITERS
from fittsbench_human_models import HUMAN_MODELS

__all__ = [
    "TRAJECTORY_COLUMNS",
    "TrajectoryLog",
    "TrialEnvironment",
    "TrialSetup",
    "make_arbiter",
    "make_human",
    "reach_record",
]

TRAJECTORY_COLUMNS = (
    "t_s",
    "target",
    "uh_y",
    "uh_z",
    "ur_y",
    "ur_z",
    "u_y",
    "u_z",
    "tcp_x",
    "tcp_y",
    "tcp_z",
    "q_err_rad",
    "alpha",
)
#: MuJoCo's warnings that end a trial as unstable.
WARNINGS_CHECKED = (
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
)


def _quiet_mujoco_warning(message: str) -> None:
    """MuJoCo's warnings are read from the simulation's warning counters and recorded as trial
    faults; without this handler MuJoCo would also append them to a MUJOCO_LOG.TXT in the
    working folder."""


class TrialEnvironment:
    """Per-process objects of a scenario: robot, kinematics, IK, rings, start postures.

    Args:
        scenario: the scenario.
        robot: the compiled arm (default: the process's compiled robot of the scenario).
    """

    def __init__(self, scenario: Scenario, robot: Robot | None = None) -> None:
        mujoco.set_mju_user_warning(_quiet_mujoco_warning)
        self.scenario = scenario
        self.robot: Robot = (
            robot
            if robot is not None
            else cached_robot(scenario.robot.model_dump_json(), str(scenario.resolve(".")))
        )
        self.kin = Kinematics(self.robot)
        self.ik = DampedLeastSquaresIK(self.kin, scenario.ik)
        self.rings: list[RingGeometry] = build_rings(
            scenario.task, scenario.ring, scenario.autonomy.duration_s
        )
        self.R_des = hand_down_rotation()
        self._start_q: dict[int, np.ndarray] = {}
        self.data = self.robot.new_data()
        #: The one-slot trial loop :func:`fittsbench.sim.trial.run_trial` reuses (made there).
        self.one_slot: Any = None

    def start_posture(self, ring_index: int) -> np.ndarray:
        """Joint posture with the TCP on the ring's first target (solved once per ring)."""
        if ring_index not in self._start_q:
            ring = self.rings[ring_index]
            pts = np.array([ring.to_world(p) for p in ring.sequence_2d])
            self._start_q[ring_index] = check_reachable(
                self.kin,
                self.scenario.ik,
                pts,
                self.robot.home_q,
                self.R_des,
                f"task.rings[{ring_index}] ({ring.label})",
            )
        return self._start_q[ring_index]


def servo_time_constants(model: mujoco.MjModel) -> np.ndarray:
    """kv / kp of each position actuator [s] (0 for actuators without a position gain)."""
    kp = model.actuator_gainprm[:, 0]
    kv = -model.actuator_biasprm[:, 2]
    return np.where(kp > 0, kv / np.where(kp > 0, kp, 1.0), 0.0)


def make_arbiter(scenario: Scenario, index: int) -> Arbiter:
    """A new instance of the scenario's arbiter number ``index``, with its parameters."""
    spec = scenario.arbiters[index]
    cls = ARBITERS.get(spec.name)
    return cls(**spec.params)


def make_human(scenario: Scenario) -> HumanModel:
    """A new instance of the scenario's operator, with its options."""
    cls = HUMAN_MODELS.get(scenario.human.name)
    return cls(**scenario.human.params)


class TrajectoryLog:
    """Preallocated columns at the log rate."""

    def __init__(self, timeout_s: float, log_hz: float) -> None:
        n = int(math.ceil(timeout_s * log_hz)) + 2
        self.cols = {c: np.zeros(n) for c in TRAJECTORY_COLUMNS}
        self.n = 0

    def arrays(self) -> dict[str, np.ndarray]:
        out = {c: v[: self.n].copy() for c, v in self.cols.items()}
        out["target"] = out["target"].astype(np.int16)
        return out


#: The columns every reach of a trial shares, in :class:`ReachRecord`'s order: scenario,
#: arbiter, human model, participant, trial, order, ring, radius, width, amplitude, ID, gamma.
ReachPrefix = tuple[str, str, str, int, int, int, str, float, float, float, float, float]


def reach_record(
    prefix: ReachPrefix,
    step: TrialStep,
    t_reach: float,
    point_2d: np.ndarray,
    effort: np.ndarray,
    first_excluded: bool,
) -> ReachRecord:
    """The movement just completed: its times, the operator's effort sums over it
    (``effort``: summed speed, peak speed, summed robot lead, step count) and its end point."""
    end = step.endpoint(point_2d)
    n = max(effort[3], 1.0)
    k = step.k
    return ReachRecord(
        *prefix,
        movement=k,
        target=int(step.active),
        t_start_s=step.t_start_s,
        t_reach_s=t_reach,
        mt_s=t_reach - step.t_start_s,
        excluded=bool(first_excluded and k == 1),
        human_mean_speed_mps=effort[0] / n,
        human_peak_speed_mps=float(effort[1]),
        robot_lead_m=effort[2] / n,
        endpoint_along_m=end.along_m,
        endpoint_across_m=end.across_m,
        actual_amplitude_m=end.actual_amplitude_m,
    )


class TrialSetup:
    """One trial's own objects, made at its start: the start posture, the operator's step (the
    operator reset with the trial's generator first, the device, the robot's reference under the
    scenario's conditions), the joint limits, what its arbiter learns once, its reach records
    and its log.

    Args:
        env: the process's environment of the scenario.
        spec: which trial.
        rng: the trial's random generator.
        log: the trial's log (filled by the trial loop).
    """

    step: TrialStep

    def __init__(
        self, env: TrialEnvironment, spec: TrialSpec, rng: np.random.Generator, log: TrajectoryLog
    ) -> None:
        sc = env.scenario
        self.env, self.spec, self.rng, self.log = env, spec, rng, log
        self.ring = ring = env.rings[spec.ring_index]
        self.gamma = sc.autonomy.levels[spec.gamma_index]
        self.q0 = env.start_posture(spec.ring_index)
        self.reaches: list[ReachRecord] = []
        self.checked_steps = 0  # steps at the last stability check
        self.max_ik_error = 0.0
        self.limiter: Any = None  # a conditions.JointLimiter when the scenario's limits bind
        self.first_excluded = sc.task.first_movement == "exclude"
        a = sc.arbiters[spec.arbiter_index]
        # The columns every reach of this trial shares (see ReachRecord).
        self.reach_prefix: ReachPrefix = (
            sc.name,
            a.display,
            sc.human.display,
            spec.participant,
            spec.trial,
            spec.order,
            ring.label,
            ring.radius_m,
            ring.width_m,
            ring.amplitude_m,
            ring.id_bits,
            self.gamma,
        )

    @property
    def steps(self) -> int:
        """Control steps simulated (a fault in the stability check counts its step)."""
        step: TrialStep | None = getattr(self, "step", None)
        return max(step.steps if step is not None else 0, self.checked_steps)

    def make_step(self, human: HumanModel, seen_2d: np.ndarray, uh_2d: np.ndarray) -> TrialStep:
        """The trial's step: ``human`` reset with the trial's generator first, the device, the
        robot's reference (under the scenario's goal knowledge and errors); ``seen_2d`` and
        ``uh_2d`` hold the display and the human's command (the trial loop's rows)."""
        sc = self.env.scenario
        device = InputDevice(sc.human.input_scale, sc.human.workspace_m)
        self.step = TrialStep(
            human,
            dict(self.spec.params),
            device,
            self.ring,
            sc.autonomy.profile,
            1.0 / sc.rates.control_hz,
            sc.task.trial_timeout_s,
            self.rng,
            reference=self._reference(),
            seen_2d=seen_2d,
            uh_2d=uh_2d,
        )
        return self.step

    def _reference(self) -> Any:
        """The robot's reference of a scenario whose goal knowledge or errors are off their
        defaults (:mod:`fittsbench.sim.conditions`; its joint limits are made here too), None
        for the study's; raises ``ValueError`` for limits that leave no range."""
        sc, spec = self.env.scenario, self.spec
        if not sc.conditions_active:
            return None
        from fittsbench.sim.conditions import ConditionedReference, JointLimiter, errors_rng

        if sc.limits.active:
            self.limiter = JointLimiter.of(sc, self.env.robot)
        if sc.autonomy.goal == "oracle" and not sc.autonomy.errors.active:
            return None
        rng = errors_rng(sc, spec.participant, spec.ring_index, spec.gamma_index)
        dt = 1.0 / sc.rates.control_hz
        return lambda step: ConditionedReference(sc, self.ring, step, rng, dt)

    def arbiter_context(self, kin: Kinematics) -> ArbiterContext:
        """What the trial's arbiter learns once, with ``kin`` the trial's kinematics."""
        env, ring, sc, robot = self.env, self.ring, self.env.scenario, self.env.robot
        limiter = self.limiter
        return ArbiterContext(
            gamma=self.gamma,
            ring=ring,
            targets_world=np.array([ring.to_world(p) for p in ring.targets_2d]),
            kinematics=kin,
            dt_s=self.step.dt_s,
            q_lower=robot.q_lower if limiter is None else limiter.lower,
            q_upper=robot.q_upper if limiter is None else limiter.upper,
            v_max=robot.v_max if limiter is None else limiter.v_max,
            rng=self.rng,
            q_start=self.q0.copy(),
            # For arbiters that plan their own reference (policy_blend) or solve IK themselves
            # (qp_arbitration): once per trial, not per step.
            autonomy_profile=sc.autonomy.profile,
            ik=sc.ik.settings(),
            R_des=env.R_des,
        )
