"""One trial step, stated once: operator -> autonomous reference -> mix -> reach rule.

The trial loop (:mod:`fittsbench.sim.batch`, which runs one trial as a batch of one slot) makes
each step in this order with a trial's :class:`TrialStep` (its operator, reference and target
sequence), and the arm-free replay (:mod:`fittsbench.sim.replay`, where the mix is the linear
blend on the ring plane) in the same order in its own compiled loop:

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
from typing import Any, NamedTuple

import numpy as np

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
        self.steps = 0  # control steps completed (set by the trial loop when the trial ends)
        self.reference.activate(0.0, self.start_2d, self.targets_2d[self.previous], self.goal_2d)
        self._see_target()

    def _see_target(self) -> None:
        """The operator sees the active target (set at activation: it holds until the next)."""
        self.obs.target_2d = self.goal_2d
        self.obs.active = self.active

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
