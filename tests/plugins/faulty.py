"""Arbiters that misbehave on purpose, to check that faults are recorded, not fatal."""

from __future__ import annotations

import numpy as np

from fittsbench.plugin import Arbiter, StepState


class FarAway(Arbiter):
    """Commands a point 1 m beyond the ring after ``after_s``: the IK cannot follow."""

    defaults = {"after_s": 0.3}

    def command(self, state: StepState) -> np.ndarray:
        if state.t_s < self.params["after_s"]:
            return state.u_h
        return state.u_h + np.array([1.0, 0.0, 0.0])


class NotANumber(Arbiter):
    """Commands a non-finite point after ``after_s``."""

    defaults = {"after_s": 0.3}

    def command(self, state: StepState) -> np.ndarray:
        if state.t_s < self.params["after_s"]:
            return state.u_h
        return np.full(3, np.nan)
