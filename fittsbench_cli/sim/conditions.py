"""Conditions where arbiters can differ: what the robot knows of the goal, autonomy that errs,
teleoperation delays and joint limits that bind.

Each is a scenario key (``autonomy.goal``, ``autonomy.errors``, ``teleoperation``, ``limits``);
with every key at its default none of this runs and a trial is exactly the study's.

* **Goal knowledge** (``autonomy.goal``): ``oracle`` gives the robot's reference the active
  target; ``inferred`` gives it the target most likely under the operator's motion so far,
  with the inference of ``policy_blend`` (:class:`fittsbench.arbiters.goal_inference.
  GoalInference`: the same posterior, the same reference toward the predicted goal), computed
  once by the trial and handed to every arbiter as ``u_r``.
* **Imperfect autonomy** (``autonomy.errors``): with a given probability per movement the
  reference first heads for a wrong target for a while, then starts afresh toward its goal
  from where it is; a constant bias and smooth (first-order low-pass) noise can be added. The
  draws come from their own generator keyed by (seed, participant, ring, gamma), not by
  arbiter, so every arbiter meets the same errors (common random numbers). Arbiters that plan
  their own robot command (``policy_blend`` without ``goal_known``) do not use ``u_r`` and so do
  not meet these errors.
* **Delays** (``teleoperation``): the operator's view of the arm's point, and the operator's
  command on its way to the robot, are replayed a whole number of control steps late
  (:class:`DelayLine`; wired in :class:`fittsbench.sim.step.TrialStep`).
* **Limits** (``limits``): :class:`JointLimiter` clips every arbiter's joint targets to the
  scaled speed limits and the shrunk ranges (used by :mod:`fittsbench.sim.trial`).

All positions are ring-plane offsets from the ring origin [m].
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from fittsbench.arbiters.goal_inference import GoalInference
from fittsbench.config.scenario import Scenario
from fittsbench.plugin import AutonomousReference, RingGeometry, StepState

if TYPE_CHECKING:
    from fittsbench.sim.step import TrialStep


def errors_rng(scenario: Scenario, participant: int, ring_index: int, gamma_index: int):
    """The generator of a trial's autonomy errors: keyed like the trial's own generator (by
    seed, participant and condition, never by arbiter), on a stream of its own."""
    return np.random.default_rng(
        np.random.SeedSequence([scenario.seed, 3, participant, ring_index, gamma_index])
    )


class DelayLine:
    """A 2-D signal replayed ``steps`` control steps late (the start value before that)."""

    def __init__(self, steps: int, start: np.ndarray) -> None:
        self.steps = steps
        self.buffer = np.tile(np.asarray(start, dtype=float), (steps + 1, 1))
        self.i = 0

    def push(self, value: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Store this step's ``value`` and write the value of ``steps`` steps ago into ``out``."""
        n = self.steps + 1
        self.buffer[self.i % n] = value
        old = self.buffer[(self.i + 1) % n]
        out[0], out[1] = old[0], old[1]
        self.i += 1
        return out


class ConditionedReference:
    """The robot's autonomous command under the scenario's goal knowledge and errors; it has
    the interface of :class:`fittsbench.plugin.AutonomousReference` (``activate``,
    ``command``), so :class:`fittsbench.sim.step.TrialStep` uses it in its place.

    Args:
        scenario: the scenario (``autonomy.*``).
        ring: the ring's geometry.
        step: the trial's step (the operator's command ``uh_2d``, the sequence).
        rng: the errors' generator (:func:`errors_rng`).
        dt_s: control period [s].
    """

    def __init__(
        self,
        scenario: Scenario,
        ring: RingGeometry,
        step: TrialStep,
        rng: np.random.Generator,
        dt_s: float,
    ) -> None:
        autonomy = scenario.autonomy
        errors = autonomy.errors
        self.step = step
        self.targets_2d = ring.targets_2d
        self.profile = autonomy.profile
        self.duration_s = ring.reference_duration_s
        self.base = AutonomousReference(autonomy.profile, ring.reference_duration_s)
        self.astray = AutonomousReference(autonomy.profile, ring.reference_duration_s)
        self.inferred = autonomy.goal == "inferred"
        if self.inferred:
            self.inference = GoalInference(autonomy.rationality)
            targets3 = np.column_stack([ring.targets_2d, np.zeros(len(ring.targets_2d))])
            self.inference.reset_targets(
                targets3, ring.amplitude_m, autonomy.profile, ring.reference_duration_s
            )
            self.state = StepState()
            self._pending = False
        # Per movement k (1..n): a wrong target or -1; drawn once, whatever the arbiter.
        n_moves = len(ring.order) - 1
        self.wrong: list[int] = [-1] * (n_moves + 1)
        if errors.wrong_goal_probability > 0.0:
            draws = rng.random(n_moves)
            picks = rng.random(n_moves)
            order = ring.order
            for k in range(1, n_moves + 1):
                if draws[k - 1] < errors.wrong_goal_probability:
                    others = [
                        t for t in range(len(ring.targets_2d)) if t not in (order[k - 1], order[k])
                    ]
                    self.wrong[k] = others[min(int(picks[k - 1] * len(others)), len(others) - 1)]
        self.wrong_duration_s = errors.wrong_goal_duration_s
        self.bias = np.array(errors.bias_m, dtype=float)
        self.noise_sd = errors.noise_m
        self.noise = np.zeros(2)
        self.noise_a = math.exp(-dt_s / errors.noise_time_constant_s)
        self.noise_b = errors.noise_m * math.sqrt(1.0 - self.noise_a**2)
        self.rng = rng
        if self.noise_sd > 0.0:  # start in the stationary distribution
            self.noise = rng.normal(0.0, self.noise_sd, 2)
        self.episode_end = -1.0  # end of a wrong-goal episode [s]; < 0: none
        self.goal_2d = np.zeros(2)
        self.previous_2d = np.zeros(2)
        self.raw = np.zeros(2)  # the reference before bias and noise
        self.out = np.zeros(2)

    def activate(
        self,
        t_s: float,
        blended_2d: np.ndarray,
        previous_target_2d: np.ndarray,
        target_2d: np.ndarray,
    ) -> None:
        """A new target becomes active at ``t_s`` (movement ``step.k``)."""
        self.goal_2d[:] = target_2d
        self.previous_2d[:] = previous_target_2d
        wrong = self.wrong[self.step.k]
        if wrong >= 0:
            self.astray.activate(t_s, blended_2d, previous_target_2d, self.targets_2d[wrong])
            self.episode_end = t_s + self.wrong_duration_s
        else:
            self.episode_end = -1.0
        if self.inferred:
            self._pending = True
            self._start = np.asarray(blended_2d, dtype=float).copy()
        else:
            self.base.activate(t_s, blended_2d, previous_target_2d, target_2d)

    def command(self, t_s: float) -> np.ndarray:
        """The reference at ``t_s`` (a view reused between calls)."""
        raw = self.raw
        if self.inferred:
            p = self._infer(t_s)
        if self.episode_end >= 0.0:
            if t_s < self.episode_end:
                raw[:] = self.astray.command(t_s)
                return self._perturb(raw)
            # The episode ends: start afresh toward the goal from where the robot is.
            here = self.astray.command(t_s).copy()
            self.episode_end = -1.0
            if self.inferred:
                self.inference.restart(t_s, np.array([here[0], here[1], 0.0]))
                p = self.inference.robot_command(t_s)
            else:
                self.base.activate(t_s, here, here, self.goal_2d)
        if self.inferred:
            raw[0], raw[1] = p[0], p[1]
        else:
            raw[:] = self.base.command(t_s)
        return self._perturb(raw)

    def _infer(self, t_s: float) -> np.ndarray:
        """Fold in this step's operator command; the robot's command toward the predicted goal."""
        state, uh = self.state, self.step.uh_2d
        state.t_s = t_s
        state.u_h[0], state.u_h[1] = uh[0], uh[1]
        if self._pending:
            state.activated = True
            state.previous = int(self.step.previous)
            state.start_u[0], state.start_u[1] = self._start[0], self._start[1]
            self._pending = False
        else:
            state.activated = False
        self.inference.update(state)
        return self.inference.robot_command(t_s)

    def _perturb(self, raw: np.ndarray) -> np.ndarray:
        out = self.out
        if self.noise_sd > 0.0:
            self.noise *= self.noise_a
            self.noise += self.noise_b * self.rng.standard_normal(2)
        out[0] = raw[0] + self.bias[0] + self.noise[0]
        out[1] = raw[1] + self.bias[1] + self.noise[1]
        return out


class JointLimiter:
    """Every arbiter's joint targets clipped to the scenario's limits: the step from the last
    targets to the speed limit, then the position to the range.

    Attributes:
        lower, upper: the position range [rad] (the arm's, shrunk by the margin).
        v_max: the speed limits [rad/s] (the arm's, scaled).
        clipped_steps: control steps in which a target was clipped.
    """

    def __init__(
        self,
        q_lower: np.ndarray,
        q_upper: np.ndarray,
        v_max: np.ndarray,
        speed_scale: float,
        margin_rad: float,
        dt_s: float,
    ) -> None:
        self.lower = np.asarray(q_lower, dtype=float) + margin_rad
        self.upper = np.asarray(q_upper, dtype=float) - margin_rad
        if np.any(self.lower >= self.upper):
            raise ValueError(
                f"limits.joint_margin_rad {margin_rad} leaves an empty joint range; valid: below "
                f"half the smallest range ({float(np.min(q_upper - q_lower)) / 2:.3g} rad)"
            )
        self.v_max = np.asarray(v_max, dtype=float) * speed_scale
        self.step_max = self.v_max * dt_s
        self.clipped_steps = 0

    @classmethod
    def of(cls, scenario: Scenario, robot: Any) -> JointLimiter:
        """The scenario's limits (``limits``) on the robot's joints (``q_lower``, ``q_upper``,
        ``v_max``), at its control period; raises ``ValueError`` for an empty range."""
        return cls(
            robot.q_lower,
            robot.q_upper,
            robot.v_max,
            scenario.limits.joint_speed_scale,
            scenario.limits.joint_margin_rad,
            1.0 / scenario.rates.control_hz,
        )

    def clip(self, q_ref: np.ndarray, q_prev: np.ndarray) -> np.ndarray | None:
        """The clipped targets (a new array), or None when ``q_ref`` is within the limits."""
        q = np.clip(q_ref, q_prev - self.step_max, q_prev + self.step_max)
        # The range holds motion outward; a joint already outside it is not pulled in faster
        # than its speed limit.
        np.clip(q, np.minimum(self.lower, q_prev), np.maximum(self.upper, q_prev), out=q)
        if np.array_equal(q, q_ref):
            return None
        self.clipped_steps += 1
        return q
