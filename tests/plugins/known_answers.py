"""Arbiters whose verdict against the linear blend is known by construction.

* ``MoreAssisted``: the linear blend at a higher weight, ``gamma' = gamma + extra (1 - gamma)``;
  at gamma = 0 the robot's reference carries part of the command, so movements are faster; at
  gamma = 1 it is the linear blend itself.
* ``GivesUp``: the linear blend, but it stops the trial (raises) whenever a movement has lasted
  longer than ``limit_s``; its completed movements are all shorter than ``limit_s``, so an
  analysis that dropped its failed trials would find it fast.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from fittsbench.plugin import Arbiter, ArbiterContext, StepState


class MoreAssisted(Arbiter):
    """The linear blend with more of the robot's command."""

    output = "tcp"
    defaults: ClassVar[dict[str, Any]] = {"extra": 0.5}

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.extra = self.check_range("extra", self.params["extra"], 0.0, 1.0)

    def reset(self, ctx: ArbiterContext) -> None:
        super().reset(ctx)
        self._gamma = ctx.gamma + self.extra * (1.0 - ctx.gamma)
        self._out = np.zeros(3)

    def command(self, state: StepState) -> np.ndarray:
        return self.blend(self._gamma, state.u_r, state.u_h, self._out)

    def weight(self) -> float:
        return self._gamma


class GivesUp(Arbiter):
    """The linear blend that gives up on any movement longer than ``limit_s``."""

    output = "tcp"
    defaults: ClassVar[dict[str, Any]] = {"limit_s": 1.0}

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        self.limit_s = self.check_range("limit_s", self.params["limit_s"], 0.01, 60.0)

    def reset(self, ctx: ArbiterContext) -> None:
        super().reset(ctx)
        self._gamma = ctx.gamma
        self._start = 0.0
        self._out = np.zeros(3)

    def command(self, state: StepState) -> np.ndarray:
        if state.activated:
            self._start = state.t_s
        if state.t_s - self._start > self.limit_s:
            raise RuntimeError(f"gave up: movement longer than {self.limit_s:g} s")
        return self.blend(self._gamma, state.u_r, state.u_h, self._out)
