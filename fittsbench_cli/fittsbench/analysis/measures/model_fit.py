"""How well the adapted Fitts' law fits, and the mean movement time: coefficient level."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pandas as pd

from fittsbench.analysis.measures import ArbiterScores, Measure, register

MT_COLUMN = "mt_s"
FIT = "The adapted Fitts' law"


def _mean_mt(scores: ArbiterScores) -> float:
    return float(scores.means[MT_COLUMN].mean())


def participant_mean_se(rows: pd.DataFrame) -> float | None:
    """Standard error of the mean movement time of ``rows`` over their participants' means
    [s]; ``None`` below two participants."""
    per_participant = rows.groupby("participant")[MT_COLUMN].mean()
    if len(per_participant) < 2:
        return None
    return float(per_participant.std(ddof=1) / np.sqrt(len(per_participant)))


def _mean_mt_se(scores: ArbiterScores) -> float:
    """Standard error of the mean movement time over participants' means [s]."""
    se = participant_mean_se(scores.means)
    return float("nan") if se is None else se


def _fit_value(name: str) -> Callable[[ArbiterScores], float | None]:
    """The fit's own value ``name`` (an R²)."""

    def value(scores: ArbiterScores) -> float | None:
        got = getattr(scores.fit, name)
        return None if got is None else float(got)

    return value


for _name, _label, _what, _rank in (
    ("r2_ols", "R² OLS", "R² of the fixed effects fitted by least squares", 1),
    ("r2_marginal", "R² marg.", "marginal R² of the mixed model (fixed effects)", 2),
    ("r2_conditional", "R² cond.", "conditional R² of the mixed model (with random effects)", 3),
):
    register(
        Measure(
            _name,
            "-",
            _label,
            "coefficient",
            f"{FIT}'s {_what}.",
            compute=_fit_value(_name),
            section=FIT,
            compare=True,
            tolerance=(0.05, 0.0),
            rank=_rank,
        )
    )

register(
    Measure(
        "mean_mt_s",
        "s",
        "mean MT [s]",
        "coefficient",
        "Mean movement time over the condition means; its SE over participants' means.",
        compute=_mean_mt,
        standard_error=_mean_mt_se,
        se_key="mean_mt_se_s",
        section=FIT,
        compare=True,
        tolerance=(0.02, 0.05),
        rank=4,
    )
)
