"""Timing of a live trial: per control step the lateness and the input sample's age, per frame
the input-to-display latency, and the bound a trial is marked against.

Per step (at the scenario's control rate):

* ``late_ms``: how long after its wall-clock deadline the step started. A step more than one
  control period late has **missed its deadline**. A step more than :data:`STALL_S` late is a
  **stall**: the loop cannot catch up without a jump, so the trial's clock pauses there (the
  movement times exclude the stall) and the stall is counted.
* ``age_ms``: the age of the newest input sample the step used (time since the server received
  it).
* ``delay_ms``: the interpolation delay in force (:mod:`fittsbench.live.samples`): how far
  behind the newest samples, beyond their transport time, the stick is reconstructed.

Per displayed frame the page reports the **input-to-display latency**: from the input event
(its page time, the instant the stick was reconstructed at) to the animation frame that draws
the state computed from it (the draw call; the display's own scan-out comes on top), so it
includes the interpolation delay.

A trial is within the bound when at most :data:`MAX_MISSED_FRACTION` of its steps missed their
deadline and of its input samples arrived late (:mod:`fittsbench.live.samples`), no step
stalled, and the 95th percentiles of the sample age and of the latency are at
most ``max_latency_ms`` (``fittsbench live --max-latency-ms``, default
:data:`DEFAULT_MAX_LATENCY_MS`). Trials outside it are marked in ``timing.csv`` (``timing_ok``
false, ``timing_problem`` saying why) and listed in the report; they are scored as they are.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

#: A step this late [s] is a stall: the trial clock pauses instead of catching up.
STALL_S = 0.1
#: Fraction of a trial's steps that may miss their deadline.
MAX_MISSED_FRACTION = 0.01
#: Default bound on the 95th percentiles of sample age and input-to-display latency [ms].
DEFAULT_MAX_LATENCY_MS = 100.0

#: Columns of ``timing.csv`` after the trial's identification.
SUMMARY_COLUMNS = (
    "steps",
    "control_hz",
    "missed_deadlines",
    "missed_fraction",
    "late_p99_ms",
    "late_max_ms",
    "stalls",
    "stalled_s",
    "age_p50_ms",
    "age_p95_ms",
    "age_max_ms",
    "latency_n",
    "latency_p50_ms",
    "latency_p95_ms",
    "latency_max_ms",
    "max_latency_ms",
    "delay_p50_ms",
    "delay_max_ms",
    "speed_limited_steps",
    "timing_ok",
    "timing_problem",
)


class StepLog:
    """Preallocated per-step timing of one trial (filled by the trial's thread)."""

    def __init__(self, capacity: int) -> None:
        self.late_s = np.zeros(capacity)
        self.age_s = np.full(capacity, np.nan)
        self.delay_s = np.full(capacity, np.nan)
        self.hand = np.zeros((capacity, 2))  # the stick the step returned [m]
        self.seq = np.full(capacity, -1, dtype=np.int64)
        self.n = 0
        self.stalls = 0
        self.stalled_s = 0.0
        self.limited = 0  # steps where the stick's speed limit acted

    def arrays(self, dt_s: float) -> dict[str, np.ndarray]:
        """The per-step table: step, trial time [s], lateness, sample age and interpolation
        delay [ms], the newest sample used, the stick position returned [m]."""
        n = self.n
        return {
            "step": np.arange(n, dtype=np.int64),
            "t_s": np.arange(n) * dt_s,
            "late_ms": self.late_s[:n] * 1e3,
            "age_ms": self.age_s[:n] * 1e3,
            "delay_ms": self.delay_s[:n] * 1e3,
            "sample": self.seq[:n].copy(),
            "stick_x_m": self.hand[:n, 0].copy(),
            "stick_y_m": self.hand[:n, 1].copy(),
        }


def _pct(values: np.ndarray, q: float) -> float:
    values = values[np.isfinite(values)]
    return float(np.percentile(values, q)) if len(values) else math.nan


@dataclass(frozen=True)
class Bound:
    """What a trial's timing must stay within."""

    max_latency_ms: float = DEFAULT_MAX_LATENCY_MS
    max_missed_fraction: float = MAX_MISSED_FRACTION


def summarize(
    log: StepLog,
    latencies_ms: list[float],
    control_hz: float,
    bound: Bound,
    samples: int = 0,
    late_samples: int = 0,
) -> dict[str, Any]:
    """One trial's timing figures and whether they stay within ``bound`` (``samples``,
    ``late_samples``: the input samples received and those the stick held for)."""
    dt = 1.0 / control_hz
    n = log.n
    late = log.late_s[:n]
    age_ms = log.age_s[:n] * 1e3
    lat = np.asarray(latencies_ms, dtype=float)
    missed = int(np.count_nonzero(late > dt))
    out: dict[str, Any] = {
        "steps": n,
        "control_hz": control_hz,
        "missed_deadlines": missed,
        "missed_fraction": missed / n if n else 0.0,
        "late_p99_ms": _pct(late * 1e3, 99),
        "late_max_ms": float(late.max() * 1e3) if n else math.nan,
        "stalls": log.stalls,
        "stalled_s": log.stalled_s,
        "age_p50_ms": _pct(age_ms, 50),
        "age_p95_ms": _pct(age_ms, 95),
        "age_max_ms": float(np.nanmax(age_ms)) if np.isfinite(age_ms).any() else math.nan,
        "latency_n": len(lat),
        "latency_p50_ms": _pct(lat, 50),
        "latency_p95_ms": _pct(lat, 95),
        "latency_max_ms": float(lat.max()) if len(lat) else math.nan,
        "max_latency_ms": bound.max_latency_ms,
        "delay_p50_ms": _pct(log.delay_s[:n] * 1e3, 50),
        "delay_max_ms": _pct(log.delay_s[:n] * 1e3, 100),
        "speed_limited_steps": log.limited,
    }
    problems = []
    if out["missed_fraction"] > bound.max_missed_fraction:
        problems.append(
            f"{missed} of {n} steps ({100 * out['missed_fraction']:.1f} %) missed their deadline "
            f"(bound {100 * bound.max_missed_fraction:g} %)"
        )
    if samples and late_samples / samples > bound.max_missed_fraction:
        problems.append(
            f"{late_samples} of {samples} input samples arrived late (the stick held for them; "
            f"bound {100 * bound.max_missed_fraction:g} %)"
        )
    if log.stalls:
        problems.append(f"{log.stalls} stall(s) of {log.stalled_s * 1e3:.0f} ms in all")
    if not math.isfinite(out["age_p95_ms"]):
        problems.append("no input sample arrived")
    elif out["age_p95_ms"] > bound.max_latency_ms:
        problems.append(
            f"input sample age p95 {out['age_p95_ms']:.1f} ms > {bound.max_latency_ms:g} ms"
        )
    if not len(lat):
        problems.append("no input-to-display latency was measured")
    elif out["latency_p95_ms"] > bound.max_latency_ms:
        problems.append(
            f"input-to-display latency p95 {out['latency_p95_ms']:.1f} ms > "
            f"{bound.max_latency_ms:g} ms"
        )
    out["timing_ok"] = not problems
    out["timing_problem"] = "; ".join(problems)
    return out
