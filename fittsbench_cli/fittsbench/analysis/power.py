"""How many synthetic participants a comparison of two arbiters needs, found by simulation.

A pool of synthetic participants is run under both arbiters (common random numbers); for each
candidate number n, ``draws`` subsets of n participants are drawn without replacement from the
pool (which must be larger than every n, so that the subsets differ) and the verdict
(:mod:`fittsbench.analysis.verdicts`, its paired design by default) is computed on each. For
the chosen value (delta a, b1, b2, b3, or the difference in mean MT), with Student's t on
``n - 1`` degrees of freedom:

* with a target ``effect``, each subset's differences are shifted so that the pool's
  difference becomes the effect (the simulated noise kept, the effect imposed), and the power
  at n is the share of subsets in which the shifted difference is significant;
* without one, it is the share of subsets in which the simulated difference itself is
  significant (empirical power to detect what the simulation shows).

Beside each power its 95 % Clopper-Pearson interval over the draws (the subsets of a finite
pool overlap, so it understates the uncertainty somewhat). The answer is the smallest n whose
power reaches the target (80 % by default), and the smallest whose interval lies above it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from fittsbench.analysis.verdicts import VerdictOptions, fit_verdict
from fittsbench.core.errors import DataError

VALUES = ("a", "b1", "b2", "b3", "mean_mt")


@dataclass
class PowerResult:
    """Power per number of participants.

    Attributes:
        value: the value compared (``b3``, ``mean_mt``, ...).
        effect: the target difference, or None (the simulated one).
        table: one row per n: ``n``, ``draws``, ``se`` (median), ``estimate`` (median),
            ``power`` with ``power_low`` / ``power_high`` (its Clopper-Pearson 95 % interval),
            ``mdd`` (the difference detectable at 80 % power at that n, t-based).
        needed: the smallest n of the table with ``power >= target`` (None: none reaches it).
        needed_surely: the smallest n whose power interval lies above the target.
        target: the power aimed at.
    """

    value: str
    effect: float | None
    arbiters: tuple[str, str]
    pool: int
    table: pd.DataFrame
    needed: int | None
    target: float
    random_effects: str
    needed_surely: int | None = None

    def to_text(self) -> str:
        unit = {"a": "s", "b1": "s/bit", "b2": "s", "b3": "s/bit", "mean_mt": "s"}[self.value]
        goal = (
            f"a difference of {self.effect:g} {unit}"
            if self.effect is not None
            else "the simulated difference"
        )
        lines = [
            f"Power to detect {goal} in {self.value} between {self.arbiters[1]} and "
            f"{self.arbiters[0]} (two-sided alpha = .05; random effects '{self.random_effects}'; "
            f"pool of {self.pool} synthetic participants)",
            f"{'n':>5} {'draws':>6} {'estimate':>10} {'SE':>8} {'MDD 80 %':>9} {'power':>7}  "
            "95 % CI (Clopper-Pearson)",
        ]
        for r in self.table.itertuples():
            bar = "#" * int(round(20 * r.power))
            lines.append(
                f"{int(r.n):>5} {int(r.draws):>6} {r.estimate:>10.4f} {r.se:>8.4f} "
                f"{r.mdd:>9.4f} {r.power:>7.3f}  [{r.power_low:.2f}, {r.power_high:.2f}] {bar}"
            )
        if self.needed is None:
            lines.append(
                f"no n up to {int(self.table['n'].max())} reaches {self.target:.0%} power; run a "
                "larger pool (--pool) or a larger effect"
            )
        else:
            lines.append(f"participants needed for {self.target:.0%} power: {self.needed}")
            surely = (
                f"{self.needed_surely}"
                if self.needed_surely is not None
                else f"none up to {int(self.table['n'].max())}"
            )
            lines.append(f"smallest n whose power interval lies above {self.target:.0%}: {surely}")
        return "\n".join(lines)


def _value(verdict, arbiter: str, value: str) -> tuple[float, float, float]:
    """Estimate, SE and p of one value of a verdict."""
    if value == "mean_mt":
        row = verdict.mean_mt.set_index("arbiter").loc[arbiter]
        return float(row["diff"]), float(row["diff_se"]), float(row["p"])
    diffs = verdict.differences
    row = diffs[(diffs["arbiter"] == arbiter) & (diffs["term"] == value)]
    if row.empty:
        raise DataError(
            f"{value} is not estimable with this design (terms: {sorted(set(diffs['term']))})"
        )
    r = row.iloc[0]
    return float(r["estimate"]), float(r["se"]), float(r["p"])


def clopper_pearson(successes: int, trials: int) -> tuple[float, float]:
    """Exact 95 % interval of a proportion."""
    if trials == 0:
        return float("nan"), float("nan")
    ci = stats.binomtest(successes, trials).proportion_ci(confidence_level=0.95, method="exact")
    return float(ci.low), float(ci.high)


def _power_row(
    data: pd.DataFrame,
    ids: list[str],
    n: int,
    draws: int,
    rng: np.random.Generator,
    what: tuple[tuple[str, str], str, float | None, float],
    options: VerdictOptions,
) -> dict[str, Any]:
    """The power at ``n`` participants over ``draws`` subsets of the pool; ``what`` is the
    arbiters, the value, the effect to detect (None: the simulated one) and the pool's
    estimate."""
    arbiters, value, effect, pool_est = what
    estimates, ses, significant = [], [], []
    df = n - 1
    for _ in range(draws):
        chosen = set(rng.choice(ids, size=n, replace=False))
        verdict = fit_verdict(data[data["participant"].isin(chosen)], list(arbiters), options)
        est, se, p = _value(verdict, arbiters[1], value)
        if effect is not None:
            shifted = est - pool_est + effect
            p = float(2 * stats.t.sf(abs(shifted) / se, df)) if se > 0 else float(shifted == 0.0)
        estimates.append(est)
        ses.append(se)
        significant.append(p < 0.05)
    se = float(np.median(ses))
    hits = int(np.sum(significant))
    low, high = clopper_pearson(hits, draws)
    tq = float(stats.t.ppf(0.975, df)) + float(stats.t.ppf(0.8, df))
    return {
        "n": n,
        "draws": draws,
        "estimate": float(np.median(estimates)),
        "se": se,
        "mdd": tq * se,
        "power": hits / draws,
        "power_low": low,
        "power_high": high,
    }


def power_from_means(
    means: pd.DataFrame,
    arbiters: tuple[str, str],
    value: str = "b3",
    effect: float | None = None,
    participants: Sequence[int] = (4, 8, 12, 16, 24, 32),
    draws: int = 40,
    seed: int = 0,
    target: float = 0.8,
    random_effects: str = "paired",
) -> PowerResult:
    """Power per number of participants from a simulated pool (see the module docstring).

    Args:
        means: Condition means of both arbiters over the pool (``run_means``).
        arbiters: (reference, other).
        value: One of :data:`VALUES`.
        effect: The difference to detect (None: the simulated one).
        participants: Candidate numbers of participants (each smaller than the pool).
        draws: Subsets per candidate (at least 2).
        seed: Seed of the subsets.
        target: Power aimed at.
        random_effects: Structure of the verdict model.
    """
    if value not in VALUES:
        raise DataError(f"value {value!r} is not valid; valid: {', '.join(VALUES)}")
    if draws < 2:
        raise DataError(f"draws must be at least 2 (several subsets per size), got {draws}")
    ids = sorted(means["participant"].astype(str).unique(), key=lambda p: (len(p), p))
    pool = len(ids)
    grid = sorted(set(int(n) for n in participants))
    if not grid or grid[0] < 2:
        raise DataError("participant numbers must be >= 2")
    if grid[-1] >= pool:
        raise DataError(
            f"{grid[-1]} participants asked for but the pool holds {pool}: the pool must be "
            "larger than the largest size, so that its subsets differ; run a larger pool "
            f"(--pool {2 * grid[-1]})"
        )
    options = VerdictOptions(random_effects=random_effects, bootstrap=100)
    data = means.assign(participant=means["participant"].astype(str))
    pool_est = _value(fit_verdict(data, list(arbiters), options), arbiters[1], value)[0]
    rng = np.random.default_rng(np.random.SeedSequence([seed, 13]))
    rows = [
        _power_row(data, ids, n, draws, rng, (arbiters, value, effect, pool_est), options)
        for n in grid
    ]
    table = pd.DataFrame(rows)
    reached = table[table["power"] >= target]
    surely = table[table["power_low"] >= target]
    return PowerResult(
        value=value,
        effect=effect,
        arbiters=arbiters,
        pool=pool,
        table=table,
        needed=int(reached["n"].iloc[0]) if len(reached) else None,
        target=target,
        random_effects=random_effects,
        needed_surely=int(surely["n"].iloc[0]) if len(surely) else None,
    )
