"""Teleoperation delays (``teleoperation``): the operator's view of the arm's point, and the
operator's command on its way to the robot, replayed a whole number of control steps late.

:class:`DelayLine` is the per-trial form; :func:`delay_rows` the batched one (a ring buffer per
slot), which the trial loop runs for the view; the command's line is the same ring buffer,
fused into the batch's device kernel (:func:`fittsbench.sim.batch._drive`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["DelayLine", "delay_rows"]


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


@njit(cache=True, fastmath=False)
def delay_rows(
    slots: np.ndarray, value: np.ndarray, buffer: np.ndarray, at: np.ndarray, out: np.ndarray
) -> None:  # pragma: no cover - compiled
    """:meth:`DelayLine.push` for the rows ``slots``: each slot's ``value`` row stored in its
    ring ``buffer`` (B, steps + 1, 2) at its count ``at``, and the value of ``steps`` steps
    ago into its row of ``out``."""
    n = buffer.shape[1]
    for k in range(slots.shape[0]):
        s = slots[k]
        i = at[s]
        row = buffer[s, i % n]
        row[0], row[1] = value[s, 0], value[s, 1]
        old = buffer[s, (i + 1) % n]
        out[s, 0], out[s, 1] = old[0], old[1]
        at[s] = i + 1
