"""One trial: every control step the operator acts, the robot plans, the arbiter mixes, IK maps
the command to joint targets and MuJoCo steps; reaching the active target activates the next.
"""

from __future__ import annotations

import math
import time
from typing import Any

import mujoco
import numpy as np
from fittsbench.arbiters import ARBITERS
from fittsbench.config.scenario import Scenario
from fittsbench.core.errors import TrialFault
from fittsbench.core.schema import ReachRecord, TrialResult, TrialSpec, TrialStatus
from fittsbench.human_models import HUMAN_MODELS
from fittsbench.plugin import (
    Arbiter,
    ArbiterContext,
    HumanModel,
    InputDevice,
    RingGeometry,
    StepState,
    hand_down_rotation,
)
from fittsbench.sim.ik import DampedLeastSquaresIK, Kinematics, check_reachable
from fittsbench.sim.kernels import accumulate_effort, feedforward, feedforward_guarded
from fittsbench.sim.robot import Robot, cached_robot
from fittsbench.sim.step import TrialStep, run_steps
from fittsbench.sim.task import build_rings

__all__ = [
    "TRAJECTORY_COLUMNS",
    "TrialEnvironment",
    "TrialResult",
    "TrialSpec",
    "make_arbiter",
    "make_human",
    "run_trial",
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
_WARNINGS_CHECKED = (
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
)


def _quiet_mujoco_warning(message: str) -> None:
    """MuJoCo's warnings are read from ``MjData.warning`` and recorded as trial faults; without
    this handler MuJoCo would also append them to a MUJOCO_LOG.TXT in the working folder."""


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


def _servo_time_constants(model: mujoco.MjModel) -> np.ndarray:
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


class _ContactPossible(Exception):
    """The contact guard found two of the arm's links too close to prove that no contact
    occurred with contacts off (the trial is simulated again with contacts on)."""


def run_trial(
    env: TrialEnvironment,
    spec: TrialSpec,
    rng: np.random.Generator,
    human: HumanModel | None = None,
    arbiter: Arbiter | None = None,
) -> TrialResult:
    """Simulate one trial. Faults are caught and returned as a failed result.

    A model whose only possible contacts are between the arm's own links runs with contacts
    off under :class:`~fittsbench.sim.robot.ContactGuard`; where the guard cannot rule a
    contact out, the trial is simulated again from its start with contacts on (the generator
    restored), so its result is the one contacts on gives. With an operator passed in (a
    person, who cannot be replayed) contacts stay on.

    Args:
        env: the process's robot, kinematics, IK and rings for the scenario.
        spec: which trial.
        rng: the trial's random generator.
        human: the operator (default: a new instance of the scenario's human model); a live
            session passes one that returns a person's stick position.
        arbiter: the arbiter instance (default: a new instance of the scenario's arbiter
            ``spec.arbiter_index``); it is reset for the trial (and again if the trial is
            simulated again), as a new one would be (:mod:`fittsbench.plugin.checks` passes
            one that records every command).
    """
    sc = env.scenario
    ring = env.rings[spec.ring_index]
    gamma = sc.autonomy.levels[spec.gamma_index]
    wall0 = time.perf_counter()
    robot = env.robot
    guarded = robot.guard is not None and human is None
    rng_state = rng.bit_generator.state  # to simulate the trial again from its start
    if robot.contacts != "on" and human is not None:
        robot.set_contacts(True)
    info: dict[str, Any] = {"ring": ring.label, "gamma": gamma}
    try:
        log, arm, status, reason = _simulate(env, spec, ring, gamma, rng, human, guarded, arbiter)
    except _ContactPossible as near:
        info["contacts"] = f"simulated again with contacts on ({near})"
        rng.bit_generator.state = rng_state
        robot.set_contacts(True)
        try:
            log, arm, status, reason = _simulate(env, spec, ring, gamma, rng, human, False, arbiter)
        finally:
            robot.set_contacts(False)
    finally:
        if human is not None:
            robot.set_contacts(False)
    return TrialResult(
        spec=spec,
        status=status,
        reason=reason,
        reaches=arm.reaches,
        trajectory=log.arrays(),
        wall_s=time.perf_counter() - wall0,
        steps=arm.steps,
        max_ik_error_m=arm.max_ik_error,
        info=info,
        limit_clipped_steps=arm.limiter.clipped_steps if arm.limiter is not None else 0,
    )


def _simulate(
    env: TrialEnvironment,
    spec: TrialSpec,
    ring: RingGeometry,
    gamma: float,
    rng: np.random.Generator,
    human: HumanModel | None,
    guarded: bool,
    arbiter: Arbiter | None = None,
) -> tuple[_TrajectoryLog, _ArmMix, TrialStatus, str]:
    log = _TrajectoryLog(env.scenario.task.trial_timeout_s, env.scenario.rates.log_hz)
    arm = _ArmMix(env, spec, ring, gamma, rng, log, human, guarded, arbiter)
    status, reason = TrialStatus.OK, ""
    try:
        arm.run()
    except TrialFault as fault:
        status, reason = TrialStatus.FAILED, str(fault)
    except (FloatingPointError, np.linalg.LinAlgError) as err:
        status, reason = TrialStatus.FAILED, f"numerical: {err}"
    return log, arm, status, reason


class _TrajectoryLog:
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


class _ArmMix:
    """The mix of a simulated trial: arbiter, IK and MuJoCo physics, the view and the reach
    rule's point (the command or the TCP), the effort measures and the log.

    :meth:`run` sets the arm at the start posture, makes the operator and the arbiter, and runs
    the shared step sequence (:func:`fittsbench.sim.step.run_steps`) with :meth:`mix` and
    :meth:`on_reach`. State is kept on the instance and arrays are preallocated: this runs
    every control step.
    """

    step: TrialStep

    def __init__(
        self,
        env: TrialEnvironment,
        spec: TrialSpec,
        ring: RingGeometry,
        gamma: float,
        rng: np.random.Generator,
        log: _TrajectoryLog,
        human: HumanModel | None = None,
        guarded: bool = False,
        arbiter: Arbiter | None = None,
    ) -> None:
        self.env, self.spec, self.ring, self.gamma, self.rng = env, spec, ring, gamma, rng
        self.log = log
        self.guard = env.robot.guard if guarded else None
        self.human = human
        self.given_arbiter = arbiter
        self.reaches: list[ReachRecord] = []
        self.checked_steps = 0  # steps at the last stability check
        self.max_ik_error = 0.0
        self.limiter: Any = None  # a conditions.JointLimiter when the scenario's limits bind

    @property
    def steps(self) -> int:
        """Control steps simulated (a fault in the stability check counts its step)."""
        step: TrialStep | None = getattr(self, "step", None)
        return max(step.steps if step is not None else 0, self.checked_steps)

    def run(self) -> None:
        """Simulate the trial (raises :class:`TrialFault` on a fault or the time-out)."""
        sc = self.env.scenario
        self._reset_arm()
        self.step = self._make_step()
        self._reset_arbiter()
        self._prepare_step_buffers()
        self._bind_step()
        step = self.step
        if not run_steps(step, self):
            timeout = sc.task.trial_timeout_s
            raise TrialFault(
                "timeout",
                f"trial exceeded {timeout:g} s after {step.k - 1} of {step.n_moves} movements",
            )

    # --- set-up ------------------------------------------------------------------------------

    def _reset_arm(self) -> None:
        """The arm at rest with the TCP on the ring's first target; IK warm-started there."""
        env = self.env
        model, data = env.robot.model, env.data
        self.q0 = q0 = env.start_posture(self.spec.ring_index)
        mujoco.mj_resetData(model, data)
        data.qpos[:] = q0
        data.ctrl[:] = q0
        mujoco.mj_forward(model, data)
        env.ik.reset(q0, env.R_des)

    def _make_step(self) -> TrialStep:
        """The operator (reset with the trial's generator first), device and reference."""
        sc = self.env.scenario
        device = InputDevice(sc.human.input_scale, sc.human.workspace_m)
        return TrialStep(
            self.human if self.human is not None else make_human(sc),
            dict(self.spec.params),
            device,
            self.ring,
            sc.autonomy.profile,
            1.0 / sc.rates.control_hz,
            sc.task.trial_timeout_s,
            self.rng,
            **self._condition_options(),
        )

    def _condition_options(self) -> dict:
        """The robot's reference, the delays and the limits of a scenario whose conditions are
        off their defaults (:mod:`fittsbench.sim.conditions`); nothing otherwise."""
        sc, spec = self.env.scenario, self.spec
        self.limiter = None
        if not sc.conditions_active:
            return {}
        from fittsbench.sim.conditions import ConditionedReference, JointLimiter, errors_rng

        dt = 1.0 / sc.rates.control_hz
        if sc.limits.active:
            self.limiter = JointLimiter.of(sc, self.env.robot)
        options: dict = {
            "view_delay_steps": int(round(sc.teleoperation.view_delay_s / dt)),
            "command_delay_steps": int(round(sc.teleoperation.command_delay_s / dt)),
        }
        if sc.autonomy.goal != "oracle" or sc.autonomy.errors.active:
            rng = errors_rng(sc, spec.participant, spec.ring_index, spec.gamma_index)
            options["reference"] = lambda step: ConditionedReference(sc, self.ring, step, rng, dt)
        return options

    def arbiter_context(self) -> ArbiterContext:
        """What the trial's arbiter learns once (a lock-step batch gives it to the arbiter's
        batched form)."""
        env, ring, sc, robot = self.env, self.ring, self.env.scenario, self.env.robot
        self.targets_world = np.array([ring.to_world(p) for p in ring.targets_2d])
        return ArbiterContext(
            gamma=self.gamma,
            ring=ring,
            targets_world=self.targets_world,
            kinematics=env.kin,
            dt_s=self.step.dt_s,
            q_lower=robot.q_lower if self.limiter is None else self.limiter.lower,
            q_upper=robot.q_upper if self.limiter is None else self.limiter.upper,
            v_max=robot.v_max if self.limiter is None else self.limiter.v_max,
            rng=self.rng,
            q_start=self.q0.copy(),
            # For arbiters that plan their own reference (policy_blend) or solve IK themselves
            # (qp_arbitration): once per trial, not per step.
            autonomy_profile=sc.autonomy.profile,
            ik=sc.ik.settings(),
            R_des=env.R_des,
        )

    def _reset_arbiter(self) -> None:
        arbiter = self.given_arbiter
        if arbiter is None:
            arbiter = make_arbiter(self.env.scenario, self.spec.arbiter_index)
        arbiter.reset(self.arbiter_context())
        self.arbiter = arbiter
        self.joints_out = arbiter.output == "joints"

    def _prepare_step_buffers(self) -> None:
        env, ring, sc = self.env, self.ring, self.env.scenario
        model, data = env.robot.model, env.data
        control_dt = self.step.dt_s
        self.substeps = max(1, int(round(control_dt / sc.robot.timestep_s)))
        self.origin = ring.origin
        # Base-frame axes of the ring plane's horizontal and vertical directions.
        self.h_axis = int(np.argmax(ring.basis[:, 0]))
        self.v_axis = int(np.argmax(ring.basis[:, 1]))
        self.reach_on_command = sc.task.reach_rule == "command"
        self.observe_command = (sc.human.observes or sc.task.reach_rule) == "command"
        self.fail_err = sc.ik.fail_error_m
        # Velocity feed-forward through the position servos: with ctrl = q_ref + (kv/kp) dq_ref
        # the servo force is kp (q_ref - q) + kv (dq_ref - dq), a PD tracker without the
        # kv/kp (~0.1 s) lag a bare position servo has on a moving reference.
        self.tau_ff = _servo_time_constants(model) / control_dt  # per step of q_ref
        # q, dq and tcp are live views of the simulation state: MuJoCo updates them in place.
        self.tcp = env.robot.mujoco_tcp(data)
        start2 = self.step.start_2d
        state = StepState(q=data.qpos, dq=data.qvel, q_ref=self.q0.copy(), tcp=self.tcp)
        u_world = ring.to_world(start2)
        state.u_h[:] = u_world
        state.u_r[:] = u_world
        state.start_u[:] = u_world
        self.state = state
        self.u_world = u_world
        self.blended_2d = start2.copy()  # blended command, ring plane
        self.tcp_2d = (
            start2.copy()
        )  # the TCP in the ring plane (when the view or the reach needs it)
        self.need_tcp_2d = not (self.reach_on_command and self.observe_command)
        # Per-reach effort accumulators: speed sum, peak speed, lead sum, steps.
        self.effort = np.zeros(4)
        self.inv_dt = 1.0 / control_dt
        self.uh_prev = start2.copy()
        self.log_every = sc.rates.control_hz / sc.rates.log_hz
        self.n_log_max = len(self.log.cols["t_s"])
        self.first_excluded = sc.task.first_movement == "exclude"
        a = sc.arbiters[self.spec.arbiter_index]
        spec = self.spec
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

    # --- one step ----------------------------------------------------------------------------

    def _bind_step(self) -> None:
        """Make :meth:`mix` and :meth:`on_reach`: closures over this trial's objects and buffers
        (cell loads instead of attribute loads: this runs every control step)."""
        env, step, arbiter, log = self.env, self.step, self.arbiter, self.log
        model, data, kin, ik = env.robot.model, env.data, env.kin, env.ik
        state, tcp, tcp2, u2 = self.state, self.tcp, self.tcp_2d, self.blended_2d
        seen2, effort, uh_prev, tau_ff = step.seen_2d, self.effort, self.uh_prev, self.tau_ff
        origin, h, v = self.origin, self.h_axis, self.v_axis
        substeps, inv_dt, fail_err = self.substeps, self.inv_dt, self.fail_err
        joints_out, need_tcp2 = self.joints_out, self.need_tcp_2d
        limiter = self.limiter
        reach_on_command = self.reach_on_command
        seen_src = u2 if self.observe_command else tcp2
        reach_pt = u2 if reach_on_command else tcp2
        ctrl, qpos = data.ctrl, data.qpos
        cols, n_log_max, log_every = log.cols, self.n_log_max, self.log_every
        log_t, log_target, log_alpha, log_q_err = (
            cols["t_s"],
            cols["target"],
            cols["alpha"],
            cols["q_err_rad"],
        )
        log_uh = (cols["uh_y"], cols["uh_z"])
        log_ur = (cols["ur_y"], cols["ur_z"])
        log_u = (cols["u_y"], cols["u_z"])
        log_tcp = (cols["tcp_x"], cols["tcp_y"], cols["tcp_z"])
        reaches, prefix, first_excluded = self.reaches, self.reach_prefix, self.first_excluded
        dt = step.dt_s
        q_ref_prev = self.q0.copy()
        u_world = self.u_world
        next_log = 0.0
        max_ik_error = 0.0
        # Contacts off: the posture of every step proved clear of contact, in the feed-forward's
        # compiled call (see fittsbench.sim.robot.ContactGuard).
        guard = self.guard
        if guard is not None:
            guard.reset()
            g_qc, g_w, g_slack, recenter = guard.q_c, guard.weights, guard.slack, guard.recenter

            def near(t: float) -> _ContactPossible:
                gap = guard.min_distance_m * 1000  # type: ignore[union-attr]
                return _ContactPossible(f"two links {gap:.2f} mm apart at t = {t:.3f} s")

        def mix(i: int, t: float, uh2: np.ndarray, ur2: np.ndarray) -> np.ndarray:
            """Arbiter and IK, the physics, the view, the effort and the log; returns the point
            the reach rule checks."""
            nonlocal q_ref_prev, next_log, u_world, max_ik_error
            # The arbiter's command as joint targets (through the IK for TCP commands).
            state.t_s = t
            state.u_h[h] = origin[h] + uh2[0]
            state.u_h[v] = origin[v] + uh2[1]
            state.u_r[h] = origin[h] + ur2[0]
            state.u_r[v] = origin[v] + ur2[1]
            if step.activated:  # the sequence fields change only when a target activates
                state.active, state.previous, state.activated = step.active, step.previous, True
            elif state.activated:
                state.activated = False
            cmd = arbiter.command(state)
            if joints_out:
                q_ref = cmd.copy()  # the arbiter may reuse its buffer
                u_world = kin.tcp(q_ref)
                ik.q = q_ref
            else:
                u_world = cmd
                q_ref = ik.solve(cmd).q
                residual = ik.last_residual_m  # of the previous step's solution
                if residual > max_ik_error:
                    self.max_ik_error = max_ik_error = residual
                    if residual > fail_err:
                        raise TrialFault(
                            "ik",
                            f"IK error {residual * 1000:.2f} mm at t = {t:.3f} s exceeds {fail_err * 1000:.2f} mm",
                        )
                elif (
                    residual != residual and i > 0
                ):  # nan: diverged (no residual at the first step)
                    raise TrialFault("ik", f"IK diverged (non-finite solution) at t = {t:.3f} s")
            if limiter is not None:  # limits that bind: the targets clipped, the point their TCP
                clipped = limiter.clip(q_ref, q_ref_prev)
                if clipped is not None:
                    q_ref = clipped
                    u_world = kin.tcp(q_ref)
                    if joints_out:
                        ik.q = q_ref
            u2[0] = u_world[h] - origin[h]
            u2[1] = u_world[v] - origin[v]
            # The physics: servo targets with velocity feed-forward, one mj_step call.
            if guard is None:
                feedforward(q_ref, q_ref_prev, tau_ff, ctrl)
                mujoco.mj_step(model, data, substeps)
            else:
                if not feedforward_guarded(
                    q_ref, q_ref_prev, tau_ff, ctrl, qpos, g_qc, g_w, g_slack
                ) and not recenter(qpos):
                    raise near(t)
                if substeps == 1:
                    mujoco.mj_step(model, data)
                else:  # MuJoCo looks for contacts at each substep's posture
                    mujoco.mj_step(model, data)
                    for _ in range(substeps - 1):
                        if not guard.clear(qpos):
                            raise near(t)
                        mujoco.mj_step(model, data)
            q_ref_prev = q_ref  # a fresh array every step (IK or the arbiter's copy)
            n = i + 1
            if n % 25 == 0:
                self.checked_steps = n
                _check_simulation(data, t)
            state.q_ref = q_ref
            if need_tcp2:
                tcp2[0] = tcp[h] - origin[h]
                tcp2[1] = tcp[v] - origin[v]
            seen2[0], seen2[1] = seen_src[0], seen_src[1]
            accumulate_effort(uh2, uh_prev, ur2, step.goal_2d, inv_dt, effort)
            if n >= next_log and log.n < n_log_max:  # a row of the log-rate trajectory
                j = log.n
                log_t[j] = t
                log_target[j] = step.active
                log_uh[0][j], log_uh[1][j] = uh2[0], uh2[1]
                log_ur[0][j], log_ur[1][j] = ur2[0], ur2[1]
                log_u[0][j], log_u[1][j] = u2[0], u2[1]
                log_tcp[0][j], log_tcp[1][j], log_tcp[2][j] = tcp[0], tcp[1], tcp[2]
                log_q_err[j] = float(np.max(np.abs(qpos - q_ref)))
                log_alpha[j] = arbiter.weight()
                log.n += 1
                next_log += log_every
            return reach_pt

        def on_reach(i: int, t: float, point_2d: np.ndarray) -> float:
            """Record the movement just completed; the next target's reference starts at this
            step's command."""
            t_reach = t if reach_on_command else i * dt
            reaches.append(reach_record(prefix, step, t_reach, point_2d, effort, first_excluded))
            state.start_u[:] = u_world
            effort[:] = 0.0
            return t_reach

        self.mix = mix  # type: ignore[method-assign]
        self.on_reach = on_reach  # type: ignore[method-assign]

    def mix(self, i: int, t: float, uh2: np.ndarray, ur2: np.ndarray) -> np.ndarray:
        """Step ``i``: arbiter, IK and physics; returns the point the reach rule checks [m]
        (replaced per trial by the closure :meth:`_bind_step` makes)."""
        raise RuntimeError("call run()")

    def on_reach(self, i: int, t: float, point_2d: np.ndarray) -> float:
        """Record the movement reached at step ``i``; returns its reach time [s] (replaced per
        trial by the closure :meth:`_bind_step` makes)."""
        raise RuntimeError("call run()")


def _check_simulation(data: mujoco.MjData, t: float) -> None:
    """Raise a :class:`TrialFault` for a non-finite state or a MuJoCo warning."""
    if not np.isfinite(data.qpos).all() or not np.isfinite(data.qvel).all():
        raise TrialFault("unstable", f"non-finite simulation state at t = {t:.3f} s")
    for w in _WARNINGS_CHECKED:
        if data.warning[w].number:
            raise TrialFault(
                "unstable", f"MuJoCo warning {mujoco.mjtWarning(w).name} at t = {t:.3f} s"
            )
