"""ISO 9241-411 effective throughput (mean of means): coefficient level."""

from __future__ import annotations

from fittsbench.analysis.measures import ArbiterScores, Measure, register


def _throughput(scores: ArbiterScores) -> float | None:
    value = scores.iso.throughput_bps
    return None if value is None else float(value)


register(
    Measure(
        "throughput_bps",
        "bits/s",
        "TPe [bit/s]",
        "coefficient",
        "ISO 9241-411 effective throughput, the mean over participants of their mean TPe "
        "(none where the reach rule leaves no end-point spread).",
        compute=_throughput,
        section="ISO 9241-411 throughput",
        compare=True,
        tolerance=(0.10, 0.05),
        rank=5,
    )
)
