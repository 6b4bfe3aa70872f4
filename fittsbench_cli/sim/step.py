"""One trial step, stated once: operator -> autonomous reference -> mix -> reach rule.

Both the MuJoCo trial loop (:mod:`fittsbench.sim.trial`, where the mix is the arbiter, the IK
and the physics) and the arm-free replay (:mod:`fittsbench.sim.replay`, where the mix is the
linear blend on the ring plane) run :func:`run_steps` with their own :class:`Mix`; so the
order of operations that makes the replay reproduce the simulator's movement times exists in
one place:

1. the operator looks at ``seen_2d`` (what the last step left on the display) and moves the
   stick; the device turns the stick into the human's command ``u_h``;
2. the robot's autonomous reference gives its command ``u_r`` toward the active target;
3. the mix turns them into the blended command (and, with the arm, moves the arm), updates
   the display and returns the point the reach rule checks;
4. when that point is inside the active target (distance in the ring plane below W/2), the
   mix records the movement and the next target activates, its reference starting from the
   blended command.

All positions here are ring-plane offsets from the ring origin [m].
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple, Protocol

import numpy as np
from fittsbench.core import interrupt
from fittsbench.plugin import (
    AutonomousReference,
    HumanContext,
    HumanModel,
    InputDevice,
    Observation,
    RingGeometry,
)


class Endpoint(NamedTuple):
    """Where a reach ended [m]: along and across the movement axis from the target centre,
    and its distance from the previous reach's end point."""

    along_m: float
    across_m: float
    actual_amplitude_m: float


class Mix(Protocol):
    """The part of a step between the two commands and the reach rule."""

    #: The blended command of the last step, ring plane [m] (the next reference starts there).
    blended_2d: np.ndarray

    def mix(self, i: int, t_s: float, uh_2d: np.ndarray, ur_2d: np.ndarray) -> np.ndarray:
        """Step ``i`` at time ``t_s``: combine the commands, update the display
        (``TrialStep.seen_2d``) and return the point the reach rule checks [m]."""
        ...

    def on_reach(self, i: int, t_s: float, point_2d: np.ndarray) -> float:
        """The active target was reached at step ``i`` (time ``t_s``) by ``point_2d``: record
        the movement and return its reach time [s]."""
        ...


class TrialStep:
    """The operator, the robot's reference and the target sequence of one trial.

    Args:
        human: the operator (reset here, with the trial's generator).
        params: the participant's parameters.
        device: the input device.
        ring: the ring's geometry.
        profile: the autonomous reference's profile (``cosine`` or ``linear``).
        dt_s: control period [s].
        timeout_s: the trial stops after this time [s].
        rng: the trial's random generator.
        reference: makes the robot's reference from this step (default: the study's
            :class:`AutonomousReference` toward the active target; see
            :mod:`fittsbench.sim.conditions`).
        view_delay_steps: the operator sees the display this many control steps late.
        command_delay_steps: the operator's command reaches the robot this many steps late.
        seen_2d, uh_2d: arrays (2,) to hold the display and the human's command, written in
            place (a lock-step batch passes rows of its own arrays, :mod:`fittsbench.sim.batch`);
            default: new arrays.
    """

    def __init__(
        self,
        human: HumanModel,
        params: dict[str, float],
        device: InputDevice,
        ring: RingGeometry,
        profile: str,
        dt_s: float,
        timeout_s: float,
        rng: np.random.Generator,
        reference: Callable[[TrialStep], Any] | None = None,
        view_delay_steps: int = 0,
        command_delay_steps: int = 0,
        seen_2d: np.ndarray | None = None,
        uh_2d: np.ndarray | None = None,
    ) -> None:
        self.human = human
        self.device = device
        self.ring = ring
        self.dt_s = dt_s
        self.timeout_s = timeout_s
        self.targets_2d = ring.targets_2d
        self.order = ring.order
        self.n_moves = len(self.order) - 1
        self.half_width2 = (0.5 * ring.width_m) ** 2
        self.start_2d = self.targets_2d[self.order[0]].copy()
        human.reset(
            HumanContext(
                params=dict(params),
                targets_2d=self.targets_2d,
                order=self.order,
                width_m=ring.width_m,
                device=device,
                dt_s=dt_s,
                rng=rng,
                hand_start_2d=self.start_2d / device.scale,
            )
        )
        self.reference = (
            AutonomousReference(profile, ring.reference_duration_s)
            if reference is None
            else reference(self)
        )
        self.obs = Observation()
        self.uh_2d = np.zeros(2) if uh_2d is None else uh_2d  # the human's command [m]
        self.uh_2d[:] = 0.0
        # What the operator sees [m].
        self.seen_2d = self.start_2d.copy() if seen_2d is None else seen_2d
        self.seen_2d[:] = self.start_2d
        self.obs.seen_2d = self.seen_2d  # updated in place every step
        # Sequence bookkeeping: movement k heads from order[k - 1] to order[k].
        self.k = 1
        self.previous = self.order[0]
        self.active = self.order[1]
        self.goal_2d = self.targets_2d[self.active]
        self.t_start_s = 0.0
        self.activated = True
        self.last_reach_2d = self.start_2d.copy()
        self.steps = 0  # control steps completed (set when run_steps returns or raises)
        self.reference.activate(0.0, self.start_2d, self.targets_2d[self.previous], self.goal_2d)
        self._see_target()
        self._human_step: Callable[[Observation], np.ndarray] = human.step
        self._device_command: Callable[[np.ndarray, np.ndarray], np.ndarray] = device.command
        self._reference_command = self.reference.command
        if view_delay_steps > 0 or command_delay_steps > 0:
            self._delay(view_delay_steps, command_delay_steps)

    def _delay(self, view_steps: int, command_steps: int) -> None:
        """Replay the display to the operator, and the operator's command to the robot, late:
        the loop's operator and device calls are wrapped (the default path has no wrapper)."""
        from fittsbench.sim.conditions import DelayLine

        if view_steps > 0:
            live = self.seen_2d  # the mix writes the display here every step
            seen = DelayLine(view_steps, self.start_2d)
            self.obs.seen_2d = delayed = self.start_2d.copy()
            step_human = self._human_step

            def human_step(obs: Observation) -> np.ndarray:
                seen.push(live, delayed)
                return step_human(obs)

            self._human_step = human_step
        if command_steps > 0:
            device = self.device
            first = device.command(self.start_2d / device.scale, np.zeros(2))
            line = DelayLine(command_steps, first)
            fresh = np.zeros(2)

            def device_command(hand: np.ndarray, out: np.ndarray) -> np.ndarray:
                device.command(hand, fresh)
                return line.push(fresh, out)

            self._device_command = device_command

    def _see_target(self) -> None:
        """The operator sees the active target (set at activation: it holds until the next)."""
        self.obs.target_2d = self.goal_2d
        self.obs.active = self.active

    def operate(self, t_s: float) -> np.ndarray:
        """Steps 1 and 2 (as :func:`run_steps` does them inline): the operator acts
        (``uh_2d``) and the robot's reference is returned (a view reused between calls)."""
        obs = self.obs
        obs.t_s = t_s
        obs.activated = self.activated
        hand = self._human_step(obs)
        obs.hand_2d = hand
        self._device_command(hand, self.uh_2d)
        return self._reference_command(t_s)

    def endpoint(self, point_2d: np.ndarray) -> Endpoint:
        """End point of a reach along and across the movement axis, from the target centre,
        and the distance from the previous end point [m]."""
        g = self.goal_2d
        ex = point_2d[0] - g[0]
        ey = point_2d[1] - g[1]
        axis = g - self.targets_2d[self.previous]
        axis /= math.hypot(axis[0], axis[1])
        along = ex * axis[0] + ey * axis[1]
        across = -ex * axis[1] + ey * axis[0]
        last = self.last_reach_2d
        actual = math.hypot(point_2d[0] - last[0], point_2d[1] - last[1])
        return Endpoint(along, across, actual)

    def advance(self, t_reach_s: float, point_2d: np.ndarray, blended_2d: np.ndarray) -> bool:
        """The active target was reached at ``t_reach_s``: activate the next one, its
        reference starting from ``blended_2d``. False when that was the last movement."""
        self.last_reach_2d[0], self.last_reach_2d[1] = point_2d[0], point_2d[1]
        if self.k == self.n_moves:
            return False
        self.k += 1
        self.previous, self.active = self.active, self.order[self.k]
        self.goal_2d = self.targets_2d[self.active]
        self.t_start_s = t_reach_s
        self.reference.activate(t_reach_s, blended_2d, self.targets_2d[self.previous], self.goal_2d)
        self._see_target()
        self.activated = True
        return True


def run_steps(step: TrialStep, mix: Mix) -> bool:
    """Run the trial's steps until the last movement is reached (True) or the time-out (False).

    Args:
        step: the operator, reference and target sequence.
        mix: what combines the commands (and moves the arm).
    """
    dt, timeout, half_w2 = step.dt_s, step.timeout_s, step.half_width2
    mix_step, blended, uh2, obs = mix.mix, mix.blended_2d, step.uh_2d, step.obs
    human_step, device_command = step._human_step, step._device_command
    reference_command = step._reference_command
    goal = step.goal_2d
    stop = interrupt.FLAG  # set by Ctrl-C / SIGTERM during a run: checked between steps
    i = 0
    try:
        while True:
            t = i * dt
            if t > timeout:
                return False
            if stop.signum:
                raise interrupt.Interrupt(stop.signum)
            # 1. The operator sees the display and moves the stick (TrialStep.operate, inline).
            obs.t_s = t
            obs.activated = step.activated
            hand = human_step(obs)
            obs.hand_2d = hand
            device_command(hand, uh2)
            # 2. The robot's autonomous reference.
            ur2 = reference_command(t)
            # 3. The mix (and, with the arm, the physics).
            point = mix_step(i, t, uh2, ur2)
            step.activated = False
            i += 1
            ex = point[0] - goal[0]
            ey = point[1] - goal[1]
            if ex * ex + ey * ey < half_w2:  # 4. the reach rule
                t_reach = mix.on_reach(i, t, point)
                if not step.advance(t_reach, point, blended):
                    return True
                goal = step.goal_2d
    finally:
        step.steps = i
