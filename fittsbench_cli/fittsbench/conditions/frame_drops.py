"""``frame_drops``: a view that drops frames. At every control step, with a given probability,
the operator's display is not refreshed: the operator sees the last frame it was shown again
(the arm's point where it was then), so a run of drops freezes the view. The arm, the command
and the reach rule go on as before; only what the operator acts on is stale.

The draws are the trial's own (``ConditionContext.rng``: the same for every arbiter), one
uniform number a step, drawn 512 at a time per slot (the same numbers as one at a time).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from pydantic import Field

from fittsbench.plugin import Condition, ConditionContext, ConditionParams, ConditionState

__all__ = ["FrameDrops", "FrameDropsParams"]

#: Draws made at once per slot.
BLOCK = 512


class FrameDropsParams(ConditionParams):
    """The parameters of ``frame_drops``."""

    probability: float = Field(
        0.1,
        ge=0.0,
        lt=1.0,
        description="Probability, per control step, that the operator's display is not "
        "refreshed (the last frame shown again).",
    )


@njit(cache=True, fastmath=False)
def _drop(
    slots: np.ndarray,
    seen: np.ndarray,
    last: np.ndarray,
    draws: np.ndarray,
    at: np.ndarray,
    p: float,
) -> int:  # pragma: no cover - compiled
    """For each slot of ``slots``: its next draw below ``p`` puts its ``last`` frame back into
    its row of ``seen``; otherwise ``seen`` is the new ``last``. Returns how many slots used up
    their block of draws."""
    n = draws.shape[1]
    empty = 0
    for k in range(slots.shape[0]):
        s = slots[k]
        i = at[s]
        if draws[s, i] < p:
            seen[s, 0], seen[s, 1] = last[s, 0], last[s, 1]
        else:
            last[s, 0], last[s, 1] = seen[s, 0], seen[s, 1]
        at[s] = i + 1
        if i + 1 == n:
            empty += 1
    return empty


class FrameDrops(Condition):
    """The operator's display refreshed with probability ``1 - probability`` a step."""

    Params = FrameDropsParams

    def __init__(
        self, name: str, params: ConditionParams, state: ConditionState, dt_s: float
    ) -> None:
        super().__init__(name, params, state, dt_s)
        assert isinstance(params, FrameDropsParams)
        n = self.n_slots
        self.p = float(params.probability)
        self.last = np.zeros((n, 2))  # the frame each slot's operator saw last [m]
        self.draws = np.zeros((n, BLOCK))
        self.at = np.zeros(n, dtype=np.int64)
        self.rngs: list[np.random.Generator | None] = [None] * n

    def start(self, slot: int, ctx: ConditionContext) -> None:
        self.rngs[slot] = ctx.rng
        self.last[slot] = ctx.start_2d
        ctx.rng.random(out=self.draws[slot])
        self.at[slot] = 0

    def observe(self, slots: np.ndarray) -> dict[int, Exception] | None:
        if _drop(slots, self.state.seen_2d, self.last, self.draws, self.at, self.p):
            for s in slots[self.at[slots] == BLOCK].tolist():
                rng = self.rngs[s]
                assert rng is not None
                rng.random(out=self.draws[s])
                self.at[s] = 0
        return None


CONDITION = FrameDrops
