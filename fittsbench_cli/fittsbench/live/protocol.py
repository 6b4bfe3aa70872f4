"""A participant's protocol: the scenario's conditions in their counterbalanced order, practice
trials before each condition's measured trial, and the questionnaire after it.

The conditions and their order come from the simulated run's trial expansion
(:func:`fittsbench.runner.executor.expand_trials`): participant ``p`` gets row ``p`` of the
scenario's balanced Latin square (Williams design), arbiter by arbiter, exactly as synthetic
participant ``p`` of a simulated run would. Trial numbers are unique in a study folder:
participant ``p``'s measured trials are ``(p - 1) * n + k`` (``n`` conditions per participant,
``k`` the position in the sequence); practice trial ``j`` of trial ``t`` is numbered
``PRACTICE_SLOTS * t + j`` and kept apart (``practice/``).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, replace

from fittsbench.config.scenario import Scenario
from fittsbench.core.schema import TrialSpec
from fittsbench.runner.executor import expand_trials

#: Practice trial numbers per measured trial (so ``--practice`` is at most this minus one).
PRACTICE_SLOTS = 100


@dataclass(frozen=True)
class Condition:
    """One condition of the participant's sequence and its measured trial."""

    position: int  # 0-based position in the participant's sequence
    spec: TrialSpec
    arbiter: str
    ring: str
    gamma: float


@dataclass(frozen=True)
class Step:
    """One thing the participant does: a practice trial, the measured trial, the questionnaire."""

    kind: str  # "practice" | "trial" | "questionnaire"
    condition: Condition
    practice: int = 0  # 1-based practice number (kind "practice")

    @property
    def spec(self) -> TrialSpec:
        """The trial to run (a practice trial's own number for practice)."""
        spec = self.condition.spec
        if self.kind == "practice":
            return replace(spec, trial=PRACTICE_SLOTS * spec.trial + self.practice)
        return spec


def conditions(scenario: Scenario, participant: int, ring_labels: list[str]) -> list[Condition]:
    """Participant ``participant``'s conditions in the order they run.

    Args:
        scenario: the study's scenario.
        participant: 1-based participant number.
        ring_labels: label of each of the scenario's rings.
    """
    grown = scenario
    if participant > scenario.human.participants:
        human = scenario.human.model_copy(update={"participants": participant})
        grown = scenario.model_copy(update={"human": human})
    specs = [s for s in expand_trials(grown) if s.participant == participant]
    n = len(specs)
    out = []
    for k, s in enumerate(specs):
        spec = replace(s, trial=(participant - 1) * n + k, params=())
        out.append(
            Condition(
                position=k,
                spec=spec,
                arbiter=scenario.arbiters[s.arbiter_index].display,
                ring=ring_labels[s.ring_index],
                gamma=scenario.autonomy.levels[s.gamma_index],
            )
        )
    return out


def steps(conds: list[Condition], practice: int) -> list[Step]:
    """Every step of the protocol, in order."""
    out: list[Step] = []
    for c in conds:
        out += [Step("practice", c, j) for j in range(1, practice + 1)]
        out += [Step("trial", c), Step("questionnaire", c)]
    return out


def remaining(
    all_steps: list[Step],
    trials_done: Iterable[int],
    practice_done: Iterable[int],
    answered: Iterable[int],
) -> list[Step]:
    """The steps still to do, for ``--resume``: a condition whose measured trial is done skips
    its practice; finished practice trials are not repeated.

    Args:
        all_steps: the protocol (:func:`steps`).
        trials_done: measured trials with a complete part.
        practice_done: practice trials with a complete part (their own numbers).
        answered: measured trials whose questionnaire is stored.
    """
    trials, practice, answers = set(trials_done), set(practice_done), set(answered)
    out = []
    for s in all_steps:
        trial = s.condition.spec.trial
        if s.kind == "questionnaire":
            if trial not in answers:
                out.append(s)
        elif s.kind == "trial":
            if trial not in trials:
                out.append(s)
        elif trial not in trials and s.spec.trial not in practice:
            out.append(s)
    return out
