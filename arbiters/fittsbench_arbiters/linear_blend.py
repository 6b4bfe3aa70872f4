"""The reference arbiter: u = gamma * u_r + (1 - gamma) * u_h."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from numba import njit

from fittsbench.plugin import Arbiter, ArbiterContext, BatchArbiter, BatchStepState, StepState


@njit(cache=True, fastmath=False)
def blend_rows(
    slots: np.ndarray, alpha: np.ndarray, u_r: np.ndarray, u_h: np.ndarray, out: np.ndarray
) -> None:  # pragma: no cover - compiled
    """``out[s] = alpha[s] * u_r[s] + (1 - alpha[s]) * u_h[s]`` for the rows ``slots``, with
    :meth:`Arbiter.blend`'s arithmetic."""
    for k in range(slots.shape[0]):
        s = slots[k]
        a = alpha[s]
        b = 1.0 - a
        for c in range(3):
            out[s, c] = a * u_r[s, c] + b * u_h[s, c]


class LinearBlendBatch(BatchArbiter):
    """:class:`LinearBlend` for a lock-step batch: one compiled blend of all its slots."""

    output = "tcp"

    def __init__(self, prototype: Arbiter, state: BatchStepState) -> None:
        super().__init__(prototype, state)
        self.gamma = np.zeros(self.n_slots)

    def reset(self, slot: int, ctx: ArbiterContext) -> None:
        self.gamma[slot] = ctx.gamma

    def command(self, slots: np.ndarray, out: np.ndarray) -> Mapping[int, Exception] | None:
        blend_rows(slots, self.gamma, self.state.u_r, self.state.u_h, out)
        return None

    def weight(self, slot: int) -> float:
        return float(self.gamma[slot])


class LinearBlend(Arbiter):
    """Linear blend of the robot's and the human's TCP commands with the condition's gamma.

    gamma = 0 gives the human's command exactly, gamma = 1 the robot's. No parameters.
    """

    output = "tcp"
    defaults: ClassVar[dict[str, Any]] = {}
    batched = LinearBlendBatch

    def reset(self, ctx: ArbiterContext) -> None:
        super().reset(ctx)
        self._gamma = ctx.gamma
        self._out = np.zeros(3)

    def command(self, state: StepState) -> np.ndarray:
        return self.blend(self._gamma, state.u_r, state.u_h, self._out)


#: This module's arbiter (registered as the module's name: fittsbench_arbiters).
ARBITER = LinearBlend
