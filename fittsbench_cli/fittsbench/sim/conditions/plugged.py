"""The scenario's own conditions (``conditions:``, :mod:`fittsbench.plugin.condition`) in the
trial loop: one instance of each for the batch, its hooks called once per lock step for the
batch's slots (:class:`PluggedConditions`), a trial's start handed to each with the trial's
generator for it (:func:`condition_rng`).

The trial loop (:mod:`fittsbench.sim.batch`) makes one only for a scenario that names a
condition; otherwise nothing here runs.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from fittsbench.config.scenario import Scenario
from fittsbench.plugin import Condition, ConditionContext, ConditionState, RingGeometry

__all__ = ["PluggedConditions", "condition_rng", "make_conditions", "zero_state"]


def condition_rng(
    scenario: Scenario, name: str, participant: int, ring_index: int, gamma_index: int
) -> np.random.Generator:
    """The generator of condition ``name`` in a trial: keyed like the autonomy errors' (seed,
    participant, ring, gamma; never the arbiter), on a stream of its own per condition name."""
    tag = int.from_bytes(hashlib.sha256(name.encode()).digest()[:8], "little")
    return np.random.default_rng(
        np.random.SeedSequence([scenario.seed, 4, participant, ring_index, gamma_index, tag])
    )


def make_conditions(scenario: Scenario, state: ConditionState, dt_s: float) -> list[Condition]:
    """An instance of each of the scenario's conditions for a batch of ``state.n_slots``
    slots, in the order of their names (the scenario's validated parameters)."""
    from fittsbench.conditions import CONDITIONS

    out = []
    for name, params in scenario.conditions.items():
        cls = CONDITIONS.get(name)
        out.append(cls(name, cls.Params.model_validate(params), state, dt_s))
    return out


def zero_state(n_slots: int) -> ConditionState:
    """Rows of ``n_slots`` slots, all zero (a batch's own are views of its arrays)."""
    return ConditionState(
        t_s=np.zeros(n_slots),
        seen_2d=np.zeros((n_slots, 2)),
        u_h_2d=np.zeros((n_slots, 2)),
        target_2d=np.zeros((n_slots, 2)),
        active=np.zeros(n_slots, dtype=np.int64),
        activated=np.zeros(n_slots, dtype=np.bool_),
    )


Ended = Callable[[int, Exception], None]


class PluggedConditions:
    """The scenario's conditions for a batch: the hooks of those that have them.

    Args:
        scenario: the scenario (``conditions`` not empty).
        state: the batch's rows the hooks see.
        dt_s: the control period [s].
    """

    def __init__(self, scenario: Scenario, state: ConditionState, dt_s: float) -> None:
        self.scenario = scenario
        self.state = state
        self.dt_s = dt_s
        self.conditions = make_conditions(scenario, state, dt_s)
        self.observers = [c.observe for c in self.conditions if type(c).hooks()[0]]
        self.commanders = [c.command for c in self.conditions if type(c).hooks()[1]]

    def start(
        self, slot: int, spec: Any, gamma: float, ring: RingGeometry, start_2d: np.ndarray
    ) -> None:
        """A trial (``spec``, a :class:`~fittsbench.core.schema.TrialSpec`) starts in ``slot``:
        every condition's :meth:`~fittsbench.plugin.Condition.start`."""
        sc = self.scenario
        for c in self.conditions:
            rng = condition_rng(sc, c.name, spec.participant, spec.ring_index, spec.gamma_index)
            c.start(
                slot,
                ConditionContext(
                    participant=spec.participant,
                    ring_index=spec.ring_index,
                    gamma_index=spec.gamma_index,
                    gamma=gamma,
                    ring=ring,
                    start_2d=start_2d.copy(),
                    dt_s=self.dt_s,
                    rng=rng,
                ),
            )

    @staticmethod
    def _call(
        hooks: Sequence[Callable[[np.ndarray], Any]], live: list[int], ids: np.ndarray, end: Ended
    ) -> tuple[list[int], np.ndarray]:
        """Each of ``hooks`` for the slots ``live`` (``ids``); a slot whose hook fails ends
        with the error (``end``) and leaves the call's slots. Returns the slots that go on."""
        for hook in hooks:
            try:
                errors = hook(ids)
            except Exception as err:
                for s in live:
                    end(s, err)
                return [], ids[:0]
            if errors:
                for s in sorted(errors):
                    end(s, errors[s])
                live = [s for s in live if s not in errors]
                ids = np.array(live, dtype=np.int64)
                if not live:
                    break
        return live, ids

    def observe(self, live: list[int], ids: np.ndarray, end: Ended) -> tuple[list[int], np.ndarray]:
        """What the operators of ``live`` see this step (the observers' hooks, in turn)."""
        return self._call(self.observers, live, ids, end)

    def command(self, live: list[int], ids: np.ndarray, end: Ended) -> tuple[list[int], np.ndarray]:
        """The commands of the operators of ``live`` on their way to the arbiters."""
        return self._call(self.commanders, live, ids, end)
