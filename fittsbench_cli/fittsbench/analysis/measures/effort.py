"""The study's human-effort measures, written per movement by the simulation (and recomputed
from the log for tables that lack them: :mod:`fittsbench.analysis.scoring.effort`)."""

from __future__ import annotations

from fittsbench.analysis.measures import Measure, register

register(
    Measure(
        "human_mean_speed_mps",
        "m/s",
        "operator's mean speed [m/s]",
        "movement",
        "Mean speed of the operator's command in the ring plane.",
        verdict=True,
        rank=10,
    )
)
register(
    Measure(
        "human_peak_speed_mps",
        "m/s",
        "operator's peak speed [m/s]",
        "movement",
        "Peak speed of the operator's command in the ring plane.",
        rank=11,
    )
)
register(
    Measure(
        "robot_lead_m",
        "m",
        "robot's lead [m]",
        "movement",
        "Mean distance by which the robot's command is closer to the active target than the "
        "operator's (positive: the robot leads).",
        rank=12,
    )
)
