"""How often the scenario's joint limits clipped the arm's targets: trial level."""

from __future__ import annotations

from typing import Any

from fittsbench.analysis.measures import Measure, register


def _clipped(trial: Any) -> float:
    return float(trial["limit_clipped_steps"])


register(
    Measure(
        "limit_clipped_steps",
        "steps per trial",
        "clipped steps per trial",
        "trial",
        "Control steps per trial in which the joint limits clipped the targets.",
        compute=_clipped,
        verdict=True,
        rank=30,
    )
)
