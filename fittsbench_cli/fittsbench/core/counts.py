"""Upper bounds of every count a user gives (worker processes, batch sizes, participants,
seeds, design sizes): one huge value is refused with the limit instead of running for ever or
until the kernel kills the process.

The limits are far above every documented use (the study: 24 participants; calibration: 48
simulated participants per evaluation; validation: 16 seeds) and far below what breaks a
machine. ``docs/limits.md`` lists them.
"""

from __future__ import annotations

import operator
from typing import Any

from fittsbench.core.errors import FittsbenchError, ScenarioError, shorten

#: Worker processes (``--jobs``, ``jobs=``).
MAX_JOBS = 1024
#: Trials run in lock step by one worker (``--batch-size``): each holds a MuJoCo model's data.
MAX_BATCH_SIZE = 1024
#: Simulated participants per population evaluation (``calibrate --design``, ``validate
#: --design``).
MAX_DESIGN = 10_000
#: Simulated trials per participant and ring (``calibrate --trials``).
MAX_CALIBRATION_TRIALS = 100
#: Seeds of one ``validate --seeds`` and random halves of ``validate --splits``.
MAX_SEEDS = 1_000
#: Participants of a ``power`` candidate or pool, and of ``validate --participants``.
MAX_PARTICIPANTS = 100_000
#: Participants of one arbiter that scoring fits a mixed model to (statsmodels' MixedLM loops
#: over participants: about 100 s per arbiter at 1,000 on one core, 290 s at 3,000); a run or a
#: table with more is refused before it starts instead of scoring for hours.
MAX_SCORED_PARTICIPANTS = 1_000
#: Subsets of participants per ``power`` candidate.
MAX_DRAWS = 100_000


def check_count(
    option: str, value: Any, low: int, high: int, kind: type[FittsbenchError] = ScenarioError
) -> int:
    """``value`` as an int in ``[low, high]``.

    Raises:
        ScenarioError: (or ``kind``) naming ``option``, the value and the valid range (a
            bool, a float or a string is not a count).
    """
    valid = f"valid: an integer from {low:,} to {high:,}"
    try:
        if isinstance(value, bool):
            raise TypeError
        value = operator.index(value)  # int and NumPy integers, never a float or a string
    except TypeError:
        raise kind(f"{option}: {shorten(repr(value))} is not an integer; {valid}") from None
    if not low <= value <= high:
        raise kind(f"{option}: {shorten(value)} is out of range; {valid}")
    return value
