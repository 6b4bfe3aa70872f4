"""How many synthetic participants a comparison of two arbiters needs, found by simulation.

A pool of synthetic participants is run under both arbiters (common random numbers); for each
candidate number n, ``draws`` subsets of n participants are drawn without replacement and the
verdict model (:mod:`fittsbench.analysis.verdicts`) is fitted to each. For the chosen value
(delta a, b1, b2, b3, or the difference in predicted mean MT):

* with a target ``effect``, the power at n is that of a two-sided z-test at alpha = .05 with the
  standard error the subsets give (their median): ``Phi(|effect| / SE - z.975) +
  Phi(-|effect| / SE - z.975)``;
* without one, it is the share of subsets in which the simulated difference itself is
  significant (empirical power to detect what the simulation shows).

The answer is the smallest n whose power reaches the target (80 % by default). n equal to the
pool has a single subset; candidates above the pool are refused (run a larger pool).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from fittsbench.analysis.verdicts import MDD_FACTOR, Z_975, VerdictOptions, fit_verdict
from fittsbench.core.errors import DataError
from scipy import stats

VALUES = ("a", "b1", "b2", "b3", "mean_mt")


@dataclass
class PowerResult:
    """Power per number of participants.

    Attributes:
        value: the value compared (``b3``, ``mean_mt``, ...).
        effect: the target difference, or None (the simulated one).
        table: one row per n: ``n``, ``draws``, ``se`` (median), ``estimate`` (median),
            ``power``, ``mdd`` (the difference detectable at 80 % power at that n).
        needed: the smallest n of the table with ``power >= target`` (None: none reaches it).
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
            f"{'n':>5} {'draws':>6} {'estimate':>10} {'SE':>8} {'MDD 80 %':>9} {'power':>7}",
        ]
        for r in self.table.itertuples():
            lines.append(
                f"{int(r.n):>5} {int(r.draws):>6} {r.estimate:>10.4f} {r.se:>8.4f} "
                f"{r.mdd:>9.4f} {r.power:>7.3f}"
            )
        if self.needed is None:
            lines.append(
                f"no n up to {int(self.table['n'].max())} reaches {self.target:.0%} power; run a "
                "larger pool (--pool) or a larger effect"
            )
        else:
            lines.append(f"participants needed for {self.target:.0%} power: {self.needed}")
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


def power_from_means(
    means: pd.DataFrame,
    arbiters: tuple[str, str],
    value: str = "b3",
    effect: float | None = None,
    participants: Sequence[int] = (4, 8, 12, 16, 24, 32),
    draws: int = 40,
    seed: int = 0,
    target: float = 0.8,
    random_effects: str = "intercept",
) -> PowerResult:
    """Power per number of participants from a simulated pool (see the module docstring).

    Args:
        means: Condition means of both arbiters over the pool (``run_means``).
        arbiters: (reference, other).
        value: One of :data:`VALUES`.
        effect: The difference to detect (None: the simulated one).
        participants: Candidate numbers of participants (each at most the pool).
        draws: Subsets per candidate.
        seed: Seed of the subsets.
        target: Power aimed at.
        random_effects: Structure of the verdict model.
    """
    if value not in VALUES:
        raise DataError(f"value {value!r} is not valid; valid: {', '.join(VALUES)}")
    ids = sorted(means["participant"].astype(str).unique(), key=lambda p: (len(p), p))
    pool = len(ids)
    grid = sorted(set(int(n) for n in participants))
    if not grid or grid[0] < 2:
        raise DataError("participant numbers must be >= 2")
    if grid[-1] > pool:
        raise DataError(
            f"{grid[-1]} participants asked for but the pool holds {pool}; run a larger pool"
        )
    options = VerdictOptions(random_effects=random_effects, bootstrap=100)
    rng = np.random.default_rng(np.random.SeedSequence([seed, 13]))
    rows = []
    data = means.assign(participant=means["participant"].astype(str))
    for n in grid:
        k = 1 if n == pool else draws
        estimates, ses, significant = [], [], []
        for _ in range(k):
            chosen = set(rng.choice(ids, size=n, replace=False)) if n < pool else set(ids)
            verdict = fit_verdict(data[data["participant"].isin(chosen)], list(arbiters), options)
            est, se, p = _value(verdict, arbiters[1], value)
            estimates.append(est)
            ses.append(se)
            significant.append(p < 0.05)
        se = float(np.median(ses))
        if effect is not None:
            z = abs(effect) / se if se > 0 else math.inf
            power = float(stats.norm.cdf(z - Z_975) + stats.norm.cdf(-z - Z_975))
        else:
            power = float(np.mean(significant))
        rows.append(
            {
                "n": n,
                "draws": k,
                "estimate": float(np.median(estimates)),
                "se": se,
                "mdd": MDD_FACTOR * se,
                "power": power,
            }
        )
    table = pd.DataFrame(rows)
    reached = table[table["power"] >= target]
    return PowerResult(
        value=value,
        effect=effect,
        arbiters=arbiters,
        pool=pool,
        table=table,
        needed=int(reached["n"].iloc[0]) if len(reached) else None,
        target=target,
        random_effects=random_effects,
    )
