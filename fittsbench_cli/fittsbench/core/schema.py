"""The result schema stated once: versions, the reach record, the trial records and status.

:class:`ReachRecord`'s fields are the reach table's columns, in order, with their types; the
trial loop fills one record per movement and the result tables are built from them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, NamedTuple, get_type_hints

import numpy as np

#: Version of a result folder's ``manifest.json`` layout; bump on incompatible changes.
MANIFEST_SCHEMA_VERSION = 1
#: Version of the ``coefficients.json`` layout; bump on incompatible changes.
COEFFICIENTS_SCHEMA_VERSION = 1


class TrialStatus(str, Enum):
    """How a trial ended (written as its value, ``ok`` or ``failed``)."""

    OK = "ok"
    FAILED = "failed"

    def __str__(self) -> str:
        return self.value


class ReachRecord(NamedTuple):
    """One movement: a row of the reaches table (``reaches.parquet`` / ``reaches.csv``).

    Attributes:
        scenario: scenario name.
        arbiter: the arbiter's display name.
        human_model: the operator's display name.
        participant: 1-based participant number.
        trial: trial number within the run.
        order: 1-based position of the condition in the participant's sequence.
        ring: ring label (:func:`fittsbench.core.fitts.ring_label`).
        radius_m: ring radius [m].
        width_m: target width [m].
        amplitude_m: nominal movement amplitude [m].
        id_bits: Shannon index of difficulty [bits].
        gamma: autonomy level [-].
        movement: 1-based movement number in the trial.
        target: index of the target reached.
        t_start_s: time the target activated [s].
        t_reach_s: time it was reached [s].
        mt_s: movement time [s].
        excluded: the first-movement rule excludes this movement.
        human_mean_speed_mps: mean speed of the human's command [m/s].
        human_peak_speed_mps: peak speed of the human's command [m/s].
        robot_lead_m: mean of how much closer the robot's command is to the goal [m].
        endpoint_along_m: end point along the movement axis, from the target centre [m].
        endpoint_across_m: end point across the movement axis [m].
        actual_amplitude_m: distance from the previous end point [m].
    """

    scenario: str
    arbiter: str
    human_model: str
    participant: int
    trial: int
    order: int
    ring: str
    radius_m: float
    width_m: float
    amplitude_m: float
    id_bits: float
    gamma: float
    movement: int
    target: int
    t_start_s: float
    t_reach_s: float
    mt_s: float
    excluded: bool
    human_mean_speed_mps: float
    human_peak_speed_mps: float
    robot_lead_m: float
    endpoint_along_m: float
    endpoint_across_m: float
    actual_amplitude_m: float


#: The reaches table's columns, in order (the fields of :class:`ReachRecord`).
REACH_COLUMNS: tuple[str, ...] = ReachRecord._fields
#: Column -> Python type of the reaches table (``int``, ``float``, ``bool`` or ``str``).
REACH_TYPES: dict[str, type] = get_type_hints(ReachRecord)


def reach_columns_problem(columns: Sequence[str]) -> str:
    """What is wrong with a reaches table's columns against :data:`REACH_COLUMNS`.

    A renamed column shows as one missing and one unexpected column, so a table written by
    another version is refused rather than read with an all-empty column.

    Args:
        columns: The table's column names, in order.

    Returns:
        ``""`` when the columns are exactly :data:`REACH_COLUMNS` in order; otherwise one
        sentence naming the missing and unexpected columns (or saying the order differs).
    """
    columns = [str(c) for c in columns]
    if tuple(columns) == REACH_COLUMNS:
        return ""
    missing = [c for c in REACH_COLUMNS if c not in columns]
    unexpected = [c for c in columns if c not in REACH_COLUMNS]
    if not missing and not unexpected:
        return f"columns {columns} are not in the reach schema's order {list(REACH_COLUMNS)}"
    parts = [
        f"missing {missing}" if missing else "",
        f"unexpected {unexpected}" if unexpected else "",
    ]
    return "columns do not follow the reach schema (ReachRecord): " + ", ".join(
        p for p in parts if p
    )


@dataclass(frozen=True)
class TrialSpec:
    """Everything that identifies one trial of a run."""

    trial: int
    arbiter_index: int
    participant: int  # 1-based
    order: int  # 1-based position in the participant's condition sequence
    ring_index: int
    gamma_index: int
    params: tuple[tuple[str, float], ...]  # the participant's parameters


@dataclass
class TrialResult:
    """What a trial produced: its movements, its log-rate trajectory, and how it ended."""

    spec: TrialSpec
    status: TrialStatus
    reason: str
    reaches: list[ReachRecord]
    trajectory: dict[str, np.ndarray]
    wall_s: float
    steps: int
    max_ik_error_m: float
    info: dict[str, Any] = field(default_factory=dict)
    limit_clipped_steps: int = 0  # control steps in which the joint limits clipped the targets
