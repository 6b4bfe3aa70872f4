"""The condition plug-in: a scenario condition that changes what every trial's operator sees or
sends, whichever arbiter the trial runs (a scenario's ``conditions:`` mapping, name ->
parameters).

A condition is one class, a :class:`Condition` subclass: its ``Params`` (a pydantic model of
its parameters, checked when the scenario is loaded), a per-trial :meth:`Condition.start` that
is given the trial's identity and a generator of its own (:class:`ConditionContext`), and
batched hooks that the trial loop calls once per lock step for all the active slots of the
batch, on the batch's arrays (a row per slot, :class:`ConditionState`):

* :meth:`Condition.observe`: what the operator is shown (``state.seen_2d``), before the
  operator acts on it (after the scenario's view delay);
* :meth:`Condition.command`: the operator's command on its way to the arbiter and the goal
  inference (``state.u_h_2d``), after the device and the scenario's command delay.

A hook a class does not override is not called. The loop calls nothing of a condition in a
scenario that names none.

The contract: a trial's numbers do not depend on the batch. Keep a trial's state in rows of
arrays of ``n_slots`` rows (reset in :meth:`Condition.start`), work on the rows ``slots`` of a
call only, and draw random numbers only from the trial's ``ctx.rng`` (its draws are keyed by
the scenario's seed, the participant, the ring and the autonomy level, and the condition's
name, never by the arbiter: every arbiter meets the same draws, common random numbers, and a
condition's draws do not change when another condition is added). Drawing a block of numbers
at once gives the same numbers as drawing them one at a time (NumPy's generators), so a
condition may draw ahead per slot. ``tests/conditions/`` runs each shipped condition alone and
in batches of 16 and 32, bit for bit.

All positions are ring-plane offsets from the ring origin [m] (horizontal, vertical).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict

from fittsbench.plugin.geometry import RingGeometry

__all__ = ["Condition", "ConditionContext", "ConditionParams", "ConditionState"]


class ConditionParams(BaseModel):
    """The base of a condition's parameters: unknown keys, infinities and NaN are refused, and
    the parameters are read-only. Declare each parameter as a pydantic field with its range
    (``Field(0.1, ge=0.0, le=1.0, description=...)``): the loader reports a bad value with the
    field's path, the value and the range."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


@dataclass
class ConditionState:
    """The batch's rows a condition's hooks read and write (a row per slot; read and write the
    rows of the slots a call is given only, and keep no reference to a row across steps).

    Attributes:
        t_s: (B,) trial time of this step [s].
        seen_2d: (B, 2) what the operator is shown this step (the arm's point, or the blended
            command, as the scenario's ``human.observes`` says): :meth:`Condition.observe`
            may write it.
        u_h_2d: (B, 2) the operator's command this step, as it reaches the arbiter:
            :meth:`Condition.command` may write it.
        target_2d: (B, 2) the active target's centre.
        active: (B,) the active target's index.
        activated: (B,) True in the first step of a movement.
    """

    t_s: np.ndarray
    seen_2d: np.ndarray
    u_h_2d: np.ndarray
    target_2d: np.ndarray
    active: np.ndarray
    activated: np.ndarray

    @property
    def n_slots(self) -> int:
        """How many slots the batch has."""
        return int(self.t_s.shape[0])


@dataclass(frozen=True)
class ConditionContext:
    """What a condition learns of a trial at its start.

    Attributes:
        participant: the participant (1, 2, ...).
        ring_index, gamma_index: the trial's ring and autonomy level (indices into the
            scenario's ``task.rings`` and ``autonomy.levels``).
        gamma: the autonomy level.
        ring: the ring's geometry.
        start_2d: where the trial starts (the first target's centre) [m].
        dt_s: the control period [s].
        rng: the trial's generator for this condition (see the module docstring).
    """

    participant: int
    ring_index: int
    gamma_index: int
    gamma: float
    ring: RingGeometry
    start_2d: np.ndarray
    dt_s: float
    rng: np.random.Generator


class Condition:
    """A scenario condition (see the module docstring).

    Args:
        name: the name the scenario gives it (a key of its ``conditions:``).
        params: its parameters, validated (an instance of ``Params``).
        state: the batch's rows; ``state.n_slots`` slots.
        dt_s: the control period [s].

    A subclass allocates its rows in ``__init__`` (after ``super().__init__``), resets a slot's
    rows in :meth:`start` and overrides the hooks it needs. A hook returns the slots whose trial
    it ends, with the error (for example a :class:`fittsbench.plugin.TrialFault`), or None; an
    exception raised in a hook ends every trial of the call with it.
    """

    #: The parameters' model (a :class:`ConditionParams` subclass); the default takes none.
    Params: ClassVar[type[ConditionParams]] = ConditionParams

    def __init__(
        self, name: str, params: ConditionParams, state: ConditionState, dt_s: float
    ) -> None:
        self.name = name
        self.params = params
        self.state = state
        self.n_slots = state.n_slots
        self.dt_s = dt_s

    def start(self, slot: int, ctx: ConditionContext) -> None:
        """A trial starts in ``slot``: reset the slot's rows (and draw what the trial needs
        once from ``ctx.rng``)."""

    def observe(self, slots: np.ndarray) -> dict[int, Exception] | None:
        """What the operator sees this step, for the trials in ``slots`` (int64 slot indices):
        change their rows of ``self.state.seen_2d`` in place."""
        return None

    def command(self, slots: np.ndarray) -> dict[int, Exception] | None:
        """The operator's command on its way to the arbiter this step, for the trials in
        ``slots``: change their rows of ``self.state.u_h_2d`` in place."""
        return None

    @classmethod
    def hooks(cls) -> tuple[bool, bool]:
        """Whether the class overrides :meth:`observe` and :meth:`command`."""
        return cls.observe is not Condition.observe, cls.command is not Condition.command
