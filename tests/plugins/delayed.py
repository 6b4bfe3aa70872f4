"""An arbiter slower than the linear blend by a known constant, for the verdicts' known-answer test.

``DelayedRobot`` blends like ``linear_blend`` but gives the robot's share late: every movement,
the robot's autonomous command is replayed ``delay_s`` behind (held at the command where the
movement started until then), u = gamma u_r(t - delay) + (1 - gamma) u_h(t).

* At gamma = 0 the command is the operator's alone, exactly as the linear blend's: no effect.
* At gamma = 1 the command is the robot's reference alone, which is open loop: it starts where
  the command was when the target lit up and reaches the target after the same time as the
  linear blend's, plus the delay. Every movement then takes exactly ``delay_s`` longer (the
  delay is a whole number of control steps).

So with gamma levels {0, 1} the true differences from the linear blend are known:
delta a = delta b1 = 0, delta b2 = delay_s, delta b3 = 0, and every gamma = 1 cell is slower by
delay_s, every gamma = 0 cell by nothing.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from fittsbench.plugin import Arbiter, ArbiterContext, StepState


class DelayedRobot(Arbiter):
    """Linear blend with the robot's share replayed ``delay_s`` late within each movement."""

    output = "tcp"
    defaults: ClassVar[dict[str, Any]] = {"delay_s": 0.1}

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.delay_s = self.check_range("delay_s", self.params["delay_s"], 0.0, 5.0)

    def reset(self, ctx: ArbiterContext) -> None:
        super().reset(ctx)
        self._gamma = ctx.gamma
        self._n = int(round(self.delay_s / ctx.dt_s))
        self._buffer = np.zeros((self._n + 1, 3))  # u_r of the last n + 1 steps of the movement
        self._k = 0  # steps since the movement started
        self._out = np.zeros(3)

    def command(self, state: StepState) -> np.ndarray:
        if state.activated:
            self._k = 0
        n = self._n
        self._buffer[self._k % (n + 1)] = state.u_r
        if self._k >= n:
            delayed = self._buffer[(self._k - n) % (n + 1)]
        else:
            delayed = state.start_u  # the robot has not started yet
        self._k += 1
        return self.blend(self._gamma, delayed, state.u_h, self._out)
