"""The reference arbiter: u = gamma * u_r + (1 - gamma) * u_h."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from fittsbench.plugin import Arbiter, ArbiterContext, StepState


class LinearBlend(Arbiter):
    """Linear blend of the robot's and the human's TCP commands with the condition's gamma.

    gamma = 0 gives the human's command exactly, gamma = 1 the robot's. No parameters.
    """

    output = "tcp"
    defaults: ClassVar[dict[str, Any]] = {}

    def reset(self, ctx: ArbiterContext) -> None:
        super().reset(ctx)
        self._gamma = ctx.gamma
        self._out = np.zeros(3)

    def command(self, state: StepState) -> np.ndarray:
        return self.blend(self._gamma, state.u_r, state.u_h, self._out)
