"""Cost limits, checked before anything is allocated: a scenario that would take days or more
memory than a machine has is refused with the limit and the scenario's own figure.

The limits are far above every shipped scenario (the sweep: 60 conditions, 9,000 trials, 30,000
control steps per trial) and far below what breaks a machine.
"""

from __future__ import annotations

import math

from fittsbench.config.scenario import Scenario
from fittsbench.core.counts import MAX_SCORED_PARTICIPANTS
from fittsbench.core.errors import ScenarioError

#: Conditions (rings x autonomy levels) of one run: each participant's order is a row of a
#: Williams square of the conditions.
MAX_CONDITIONS = 400
#: Trials of one run (arbiters x participants x conditions).
MAX_TRIALS = 500_000
#: Control steps of one trial (trial_timeout_s x control_hz).
MAX_CONTROL_STEPS = 2_000_000
#: MuJoCo steps of one trial (control steps x physics steps per control step).
MAX_PHYSICS_STEPS = 20_000_000
#: Memory a run may need before its first trial, and per trial for the trajectory log [bytes].
MAX_MEMORY = 4 * 1024**3
#: Bytes per logged sample (13 float64 columns).
_LOG_SAMPLE_BYTES = 13 * 8
#: Bytes per expanded trial (its spec, its row of the square, its participant's parameters).
_SPEC_BYTES = 600


def _gib(n: float) -> str:
    return f"{n / 1024**3:.3g} GiB"


def run_costs(scenario: Scenario) -> dict[str, float]:
    """The figures the limits apply to."""
    rings = len(scenario.task.rings)
    levels = len(scenario.autonomy.levels)
    conditions = rings * levels
    trials = len(scenario.arbiters) * scenario.human.participants * conditions
    control_dt = 1.0 / scenario.rates.control_hz
    steps = math.ceil(scenario.task.trial_timeout_s * scenario.rates.control_hz)
    substeps = max(1, round(control_dt / scenario.robot.timestep_s))
    log_samples = math.ceil(scenario.task.trial_timeout_s * scenario.rates.log_hz) + 2
    memory = (
        trials * _SPEC_BYTES
        + conditions * conditions * 2 * 8
        + log_samples * _LOG_SAMPLE_BYTES
        + scenario.human.participants * 2_000
    )
    return {
        "rings": rings,
        "levels": levels,
        "conditions": conditions,
        "trials": trials,
        "control_steps": steps,
        "physics_steps": steps * substeps,
        "substeps": substeps,
        "log_bytes": log_samples * _LOG_SAMPLE_BYTES,
        "memory": memory,
    }


def check_costs(scenario: Scenario) -> dict[str, float]:
    """Refuse a scenario past a cost limit (before any allocation) and return its figures.

    Raises:
        ScenarioError: naming the limit and the scenario's figure.
    """
    c = run_costs(scenario)
    if c["conditions"] > MAX_CONDITIONS:
        raise ScenarioError(
            f"task.rings x autonomy.levels: {c['conditions']:,} conditions ({c['rings']:,} rings x "
            f"{c['levels']:,} levels); the limit is {MAX_CONDITIONS:,} conditions per run (each "
            "participant's order is a row of a Williams square of the conditions): split the "
            "scenario into several runs"
        )
    if c["trials"] > MAX_TRIALS:
        raise ScenarioError(
            f"arbiters x human.participants x conditions: {c['trials']:,} trials; the limit is "
            f"{MAX_TRIALS:,} trials per run: split the scenario into several runs"
        )
    if scenario.human.participants > MAX_SCORED_PARTICIPANTS:
        raise ScenarioError(
            f"human.participants: {scenario.human.participants:,}; the limit is "
            f"{MAX_SCORED_PARTICIPANTS:,} per run, what scoring's mixed model fits in bounded "
            "time (about 100 s per arbiter at 1,000): split the participants into several runs"
        )
    if c["control_steps"] > MAX_CONTROL_STEPS:
        raise ScenarioError(
            f"task.trial_timeout_s x rates.control_hz: {c['control_steps']:,} control steps per "
            f"trial; the limit is {MAX_CONTROL_STEPS:,}"
        )
    if c["physics_steps"] > MAX_PHYSICS_STEPS:
        raise ScenarioError(
            f"robot.timestep_s: {c['physics_steps']:,} MuJoCo steps per trial "
            f"({c['control_steps']:,} control steps x {c['substeps']:,}); the limit is "
            f"{MAX_PHYSICS_STEPS:,}"
        )
    if c["log_bytes"] > MAX_MEMORY / 16:
        raise ScenarioError(
            f"task.trial_timeout_s x rates.log_hz: a trajectory log of {_gib(c['log_bytes'])} per "
            f"trial; the limit is {_gib(MAX_MEMORY / 16)}"
        )
    if c["memory"] > MAX_MEMORY:
        raise ScenarioError(
            f"the run needs an estimated {_gib(c['memory'])} before its first trial "
            f"({c['trials']:,} trials); the limit is {_gib(MAX_MEMORY)}"
        )
    return c
