"""The batched forms of an arbiter and an operator: one call for all the trials of a lock-step
batch.

A lock-step batch (``fittsbench run --batch-size B``, :mod:`fittsbench.sim.batch`) runs B
trials together, one control step for all of them at a time. Each trial sits in a *slot*
(0 .. B - 1); what the trials see is held in rows of shared arrays (:class:`BatchStepState`).

An arbiter class may give a batched form: a :class:`BatchArbiter` subclass named by its class
attribute ``batched``. Every lock step, the batch makes one call of it for all the slots that
hold its trials (a compiled loop over the slots instead of B Python calls; see
``fittsbench_arbiters.linear_blend`` and ``fittsbench_arbiters.policy_blend``). An arbiter that
gives only the per-trial form (``Arbiter.command``) needs nothing more: it is wrapped
(:class:`PerTrialArbiters`, one instance per trial, called in turn), and that is what a batch
does for it automatically (:func:`batch_form`).

An operator class (:class:`fittsbench.plugin.HumanModel`) may likewise name a
:class:`BatchHumanModel` subclass in ``batched``: the batch then calls it once a step for all
its slots with a :class:`BatchObservation` (behind the batch's delay lines where the scenario
delays the operator's view or command). An operator without one is called trial by trial.

A batched form stands for the per-trial methods its class had when the class was made: a
subclass that overrides ``command`` (or ``step``, ``reset``, ``weight``) without declaring a
form of its own, or a method replaced later, is called per trial (:func:`_declared_form`).

The contract: a batched form computes, per slot, exactly what its per-trial form computes, bit
for bit (the same floating-point operations in the same order), so that a run's results do not
depend on the batch size. ``tests/sim/test_batch.py`` checks it for every shipped arbiter against
the one-trial-at-a-time loop; a plug-in author runs the ``batched form`` check of
:mod:`fittsbench.plugin.checks` (``fittsbench check NAME``), which replays two real trials
through the form, slot by slot, bit for bit.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np

from fittsbench.plugin.arbiter import Arbiter, ArbiterContext, StepState
from fittsbench.plugin.human import HumanContext, HumanModel

__all__ = [
    "BatchArbiter",
    "BatchHumanModel",
    "BatchObservation",
    "BatchStepState",
    "PerTrialArbiters",
    "batch_form",
    "human_batch_form",
]


@dataclass
class BatchStepState:
    """What a batched arbiter sees every lock step: :class:`StepState`'s fields, a row per slot.

    Filled in place by the batch: read the rows of the slots a call is given (the other rows
    belong to other arbiters' trials or to none), and never keep references across steps.

    Attributes:
        t_s: (B,) trial time [s].
        u_h, u_r: (B, 3) the human's command and the robot's autonomous command, base frame [m].
        q, dq: (B, nq) measured joint positions [rad] and velocities [rad/s].
        q_ref: (B, nq) last joint reference sent to the servos [rad].
        tcp: (B, 3) measured TCP position, base frame [m].
        active, previous: (B,) the active target and the target reached last (indices into
            the trial's ``targets_world``); goal-inferring arbiters must not read ``active``.
        start_u: (B, 3) the blended command when the active target activated, base frame [m].
        activated: (B,) True in the first step after a target activated.
    """

    t_s: np.ndarray
    u_h: np.ndarray
    u_r: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    q_ref: np.ndarray
    tcp: np.ndarray
    active: np.ndarray
    previous: np.ndarray
    start_u: np.ndarray
    activated: np.ndarray

    @classmethod
    def zeros(cls, n_slots: int, nq: int = 7) -> BatchStepState:
        """A batch's step rows for an arm of ``nq`` joints, all zero."""
        return cls(
            t_s=np.zeros(n_slots),
            u_h=np.zeros((n_slots, 3)),
            u_r=np.zeros((n_slots, 3)),
            q=np.zeros((n_slots, nq)),
            dq=np.zeros((n_slots, nq)),
            q_ref=np.zeros((n_slots, nq)),
            tcp=np.zeros((n_slots, 3)),
            active=np.zeros(n_slots, dtype=np.int64),
            previous=np.zeros(n_slots, dtype=np.int64),
            start_u=np.zeros((n_slots, 3)),
            activated=np.zeros(n_slots, dtype=np.bool_),
        )

    @property
    def n_slots(self) -> int:
        """How many slots the batch has."""
        return int(self.t_s.shape[0])

    def row(self, s: int) -> StepState:
        """A per-trial :class:`StepState` whose arrays are slot ``s``'s rows (views: they follow
        the batch); its scalars (time, targets, activation) are the caller's to copy in."""
        return StepState(
            u_h=self.u_h[s],
            u_r=self.u_r[s],
            q=self.q[s],
            dq=self.dq[s],
            q_ref=self.q_ref[s],
            tcp=self.tcp[s],
            start_u=self.start_u[s],
        )


class BatchArbiter(ABC):
    """An arbiter's batched form (see the module docstring).

    Args:
        prototype: an instance of the per-trial class, made with the scenario's parameters
            (validated there): the batched form reads its parameters from it.
        state: the batch's state; its rows are the slots.
    """

    #: ``"tcp"``: ``command`` writes TCP references, base frame [m], rows of a (B, 3) array;
    #: ``"joints"``: joint targets [rad], rows of a (B, nq) array. Set to the per-trial class's.
    output: ClassVar[Literal["tcp", "joints"]] = "tcp"

    #: With ``"joints"`` output, optionally a (B, 3) array whose rows ``command`` sets to the
    #: TCP position [m] of the targets it wrote, computed as the trial's kinematics computes
    #: it (``Kinematics.tcp``, bit for bit): the batch then takes them from here instead of
    #: computing them. ``None``: the batch computes them.
    target_tcp: np.ndarray | None = None

    def __init__(self, prototype: Arbiter, state: BatchStepState) -> None:
        self.prototype = prototype
        self.state = state
        self.n_slots = state.n_slots

    @abstractmethod
    def reset(self, slot: int, ctx: ArbiterContext) -> None:
        """Start a trial in ``slot`` (as the per-trial ``Arbiter.reset``)."""

    @abstractmethod
    def command(self, slots: np.ndarray, out: np.ndarray) -> Mapping[int, Exception] | None:
        """This step's commands of the trials in ``slots`` (int64 slot indices) into their rows
        of ``out``. Returns the slots whose command failed, with the error (their trials end
        with it; the others go on), or None. An exception raised here ends every trial of the
        call with it."""

    @abstractmethod
    def weight(self, slot: int) -> float:
        """The robot's share of the command in ``slot``'s last step (``Arbiter.weight``)."""


class PerTrialArbiters(BatchArbiter):
    """The batched form of an arbiter that has only the per-trial one: a new instance per
    trial, called slot by slot with its :class:`StepState`.

    Args:
        make: makes a new per-trial instance with the scenario's parameters.
        prototype: one made by ``make`` (the first trial's instance is a new one).
        state: the batch's state.
    """

    def __init__(
        self, make: Callable[[], Arbiter], prototype: Arbiter, state: BatchStepState
    ) -> None:
        super().__init__(prototype, state)
        self.make = make
        self.output = prototype.output  # type: ignore[misc]
        self.arbiters: list[Arbiter | None] = [None] * self.n_slots
        self.states = [state.row(s) for s in range(self.n_slots)]
        self._commands: list[Callable[[StepState], np.ndarray] | None] = [None] * self.n_slots

    def reset(self, slot: int, ctx: ArbiterContext) -> None:
        arbiter = self.make()
        arbiter.reset(ctx)
        self.arbiters[slot] = arbiter
        self._commands[slot] = arbiter.command

    def command(self, slots: np.ndarray, out: np.ndarray) -> Mapping[int, Exception] | None:
        st, states, commands = self.state, self.states, self._commands
        t_s, active, previous, activated = st.t_s, st.active, st.previous, st.activated
        errors: dict[int, Exception] | None = None
        for s in slots.tolist():
            state = states[s]
            state.t_s = float(t_s[s])
            if activated[s]:  # the sequence fields change only when a target activates
                state.active, state.previous, state.activated = (
                    int(active[s]),
                    int(previous[s]),
                    True,
                )
            elif state.activated:
                state.activated = False
            try:
                out[s] = commands[s](state)  # type: ignore[misc]
            except Exception as err:
                if errors is None:
                    errors = {}
                errors[s] = err
        return errors

    def weight(self, slot: int) -> float:
        arbiter = self.arbiters[slot]
        assert arbiter is not None
        return arbiter.weight()


#: The per-trial methods a batched form stands in for (a class that declares one keeps them
#: as it made them: ``Arbiter.__init_subclass__``, ``HumanModel.__init_subclass__``).
_ARBITER_METHODS = ("reset", "command", "weight")
_HUMAN_METHODS = ("reset", "step")


def _declared_form(cls: type, names: tuple[str, ...]) -> type | None:
    """``cls``'s batched form, when it still stands for ``cls``'s per-trial methods: the form
    declared by the nearest class of its MRO that declares one, provided ``cls`` resolves the
    same ``names`` as that class did when it was made. A subclass that overrides ``command``
    (or ``step``) without declaring its own form, or a method replaced since, gets None: it is
    called per trial, which is always right."""
    for owner in cls.__mro__:
        if "batched" in owner.__dict__:
            form = owner.__dict__["batched"]
            if form is None:
                return None
            kept = owner.__dict__.get("_batched_methods")
            if kept is None:  # declared after the class was made: trusted as it is
                return form  # type: ignore[no-any-return]
            if all(getattr(cls, n) is kept[n] for n in names):
                return form  # type: ignore[no-any-return]
            return None
    return None


def batch_form(make: Callable[[], Arbiter], state: BatchStepState) -> BatchArbiter:
    """The batched form of the arbiter ``make`` makes: its class's own (``batched``, see
    :func:`_declared_form`) or the per-trial instances wrapped (:class:`PerTrialArbiters`)."""
    prototype = make()
    cls: type[BatchArbiter] | None = _declared_form(type(prototype), _ARBITER_METHODS)
    if cls is None:
        return PerTrialArbiters(make, prototype, state)
    form = cls(prototype, state)
    if form.output != prototype.output:
        raise TypeError(
            f"{cls.__name__}.output is {form.output!r} but "
            f"{type(prototype).__name__}.output is {prototype.output!r}"
        )
    return form


@dataclass
class BatchObservation:
    """What a batched operator perceives every lock step: :class:`Observation`'s fields, a row
    per slot (ring-plane offsets [m]). Filled in place by the batch: read the rows of the slots
    a call is given, never keep references across steps.

    Attributes:
        t_s: (B,) trial time [s].
        seen_2d: (B, 2) the arm's point on the display.
        target_2d: (B, 2) the active target's centre.
        active: (B,) index of the active target; activated: (B,) it became active this step.
        hand_2d: (B, 2) the operator's stick position of the last step (proprioception) [m].
    """

    t_s: np.ndarray
    seen_2d: np.ndarray
    target_2d: np.ndarray
    active: np.ndarray
    activated: np.ndarray
    hand_2d: np.ndarray

    @classmethod
    def zeros(cls, n_slots: int) -> BatchObservation:
        """A batch's observation rows, all zero."""
        return cls(
            t_s=np.zeros(n_slots),
            seen_2d=np.zeros((n_slots, 2)),
            target_2d=np.zeros((n_slots, 2)),
            active=np.zeros(n_slots, dtype=np.int64),
            activated=np.zeros(n_slots, dtype=np.bool_),
            hand_2d=np.zeros((n_slots, 2)),
        )

    @property
    def n_slots(self) -> int:
        """How many slots the batch has."""
        return int(self.t_s.shape[0])


class BatchHumanModel(ABC):
    """An operator's batched form (see the module docstring): the same contract as
    :class:`BatchArbiter`, bit for bit the per-trial form's stick positions.

    Args:
        prototype: an instance of the per-trial class, made with the scenario's options.
        obs: the batch's observation rows.
    """

    def __init__(self, prototype: HumanModel, obs: BatchObservation) -> None:
        self.prototype = prototype
        self.obs = obs
        self.n_slots = obs.n_slots

    @abstractmethod
    def reset(self, slot: int, ctx: HumanContext) -> None:
        """Start a trial in ``slot`` (as the per-trial ``HumanModel.reset``; ``ctx.rng`` is the
        trial's generator, to be drawn from in the per-trial form's order)."""

    @abstractmethod
    def step(self, slots: np.ndarray, out: np.ndarray) -> Mapping[int, Exception] | None:
        """The stick positions [m] of the trials in ``slots`` for this step into their rows of
        ``out`` (B, 2). Returns the slots whose step failed, with the error, or None; an
        exception raised here ends every trial of the call."""


def human_batch_form(
    make: Callable[[], HumanModel], obs: BatchObservation
) -> BatchHumanModel | None:
    """The batched form of the operator ``make`` makes (its class's ``batched``), or None when
    it has only the per-trial form."""
    prototype = make()
    cls: type[BatchHumanModel] | None = _declared_form(type(prototype), _HUMAN_METHODS)
    return None if cls is None else cls(prototype, obs)
