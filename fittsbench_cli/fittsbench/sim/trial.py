"""One trial: every control step the operator acts, the robot plans, the arbiter mixes, IK maps
the command to joint targets and MuJoCo steps; reaching the active target activates the next.

There is one trial loop, the lock step of :mod:`fittsbench.sim.batch`: :func:`run_trial` runs
a trial as a batch of one slot (a run's default batch holds 32), so the step is written once
and a trial's numbers are the same at any batch size.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from fittsbench.core.schema import TrialResult, TrialSpec
from fittsbench.plugin import Arbiter, HumanModel
from fittsbench.sim.batch import BatchRunner, TrialPlugins
from fittsbench.sim.trial_setup import (
    TRAJECTORY_COLUMNS,
    TrialEnvironment,
    make_arbiter,
    make_human,
)

__all__ = [
    "TRAJECTORY_COLUMNS",
    "TrialEnvironment",
    "TrialResult",
    "TrialSpec",
    "make_arbiter",
    "make_human",
    "run_trial",
]


def _raise(spec: TrialSpec, err: Exception) -> TrialResult:
    """A plug-in's unexpected error leaves :func:`run_trial` as it was raised."""
    raise err


def run_trial(
    env: TrialEnvironment,
    spec: TrialSpec,
    rng: np.random.Generator,
    human: HumanModel | None = None,
    arbiter: Arbiter | None = None,
    on_step: Callable[[float, np.ndarray], None] | None = None,
    replayable: bool = False,
) -> TrialResult:
    """Simulate one trial. Faults are caught and returned as a failed result; a plug-in's
    unexpected error is raised.

    A model whose only possible contacts are between the arm's own links runs with contacts
    off under :class:`~fittsbench.sim.robot.ContactGuard`; where the guard cannot rule a
    contact out, the trial is simulated again from its start with contacts on (the generator
    restored), so its result is the one contacts on gives. With an operator passed in that is
    not ``replayable`` (a person) contacts stay on.

    Args:
        env: the process's robot, kinematics, IK and rings for the scenario.
        spec: which trial.
        rng: the trial's random generator.
        human: the operator instance, called per trial (default: the scenario's human model,
            in its batched form where it has one); a live session passes one that returns a
            person's stick position.
        arbiter: the arbiter instance (default: a new instance of the scenario's arbiter
            ``spec.arbiter_index``); it is reset for the trial (and again if the trial is
            simulated again), as a new one would be (:mod:`fittsbench.plugin.checks` passes
            one that records every command).
        on_step: called after every control step's physics with the simulation time [s] and
            the joint positions (a view: copy what is kept), and once before the first step
            (the pictures of a trial, :mod:`fittsbench.report.render`).
        replayable: ``human`` is a model that gives the same commands when the trial is
            simulated again (contacts then stay off under the contact guard, as for the
            scenario's own operator).
    """
    wall0 = time.perf_counter()
    runner = env.one_slot
    if runner is None or runner.busy:  # the environment's own, unless a trial holds it
        runner = BatchRunner(env, 1)
        if env.one_slot is None:
            env.one_slot = runner
    plugins = TrialPlugins(human=human, arbiter=arbiter, on_step=on_step, replayable=replayable)
    (result,) = runner.run([(spec, rng, plugins)], _raise)
    result.wall_s = time.perf_counter() - wall0
    return result
