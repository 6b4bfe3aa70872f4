"""Method-of-moments calibration core (a model-agnostic part of fittsbench.analysis.calibration)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

#: simulate(theta rows (n, 2): speed, accuracy; seed) -> ring means (n, n_rings)
Simulator = Callable[[np.ndarray, int], np.ndarray]


@dataclass(frozen=True)
class MomentFit:
    """The population that matches the data's moments.

    Attributes:
        speed_mean, speed_sd: the random per-participant parameter's mean and SD.
        accuracy_mean: the population-level parameter's value.
        iterations: moment-matching iterations run.
        ring_means_real, ring_means_sim: the data's and the fitted population's mean per ring [s].
        spread_real_s, spread_sim_s: SD over participants of their mean over rings [s].
    """

    speed_mean: float
    speed_sd: float
    accuracy_mean: float
    iterations: int
    ring_means_real: np.ndarray
    ring_means_sim: np.ndarray
    spread_real_s: float
    spread_sim_s: float


def fit_moments(
    real: np.ndarray,
    simulate: Simulator,
    start: tuple[float, float, float],
    lo: np.ndarray,
    hi: np.ndarray,
    *,
    design: int,
    iterations: int,
    seed: int,
    rel_step: float = 0.1,
) -> MomentFit:
    """Match a simulated population's moments to the data's.

    The population: ``speed ~ N(speed_mean, speed_sd)`` per participant, ``accuracy`` shared.
    Moments: the mean over participants of each ring's mean movement time (the ring pattern
    sets both means: the speed scales every ring, the accuracy mostly the narrow ones), and the
    SD over participants of their mean over rings (the speed's spread, trial noise included on
    both sides because the simulation has the data's trial layout). A Newton iteration with a
    Jacobian from central differences at the start, common random numbers throughout.

    Args:
        real: (participants, rings) mean movement time per participant and ring [s].
        simulate: runs participants with given (speed, accuracy) rows and a seed.
        start: starting (speed_mean, speed_sd, accuracy_mean).
        lo, hi: bounds of (speed, accuracy).
        design: simulated participants per population.
        iterations: Newton iterations.
        seed: seed of the standard normal draws and of every simulated trial.
        rel_step: relative step of the finite differences [-].
    """
    real = np.asarray(real, dtype=float)
    ybar = real.mean(axis=0)
    spread_real = float(real.mean(axis=1).std(ddof=1))
    z = np.random.default_rng(seed).standard_normal(design)
    z = (z - z.mean()) / z.std(ddof=1)  # exact moments of the draws: less Monte Carlo noise

    def population(mean: float, sd: float, acc: float) -> np.ndarray:
        theta = np.column_stack(
            [np.clip(mean + sd * z, lo[0], hi[0]), np.full(design, np.clip(acc, lo[1], hi[1]))]
        )
        return simulate(theta, seed)

    mean, sd, acc = (float(v) for v in start)
    # Jacobian of the ring means in (speed mean, accuracy), at the start, common random numbers.
    h = np.array([rel_step * abs(mean), rel_step * abs(acc)])
    cols = []
    for j in range(2):
        up = [mean, acc]
        dn = [mean, acc]
        up[j] += h[j]
        dn[j] -= h[j]
        cols.append(
            (population(up[0], sd, up[1]).mean(0) - population(dn[0], sd, dn[1]).mean(0))
            / (2 * h[j])
        )
    jac = np.column_stack(cols)
    slope = float(jac[:, 0].mean())  # d(mean over rings) / d(speed)
    sim = population(mean, sd, acc)
    for _ in range(iterations):
        step, *_ = np.linalg.lstsq(jac, ybar - sim.mean(0), rcond=None)
        mean = float(np.clip(mean + step[0], lo[0], hi[0]))
        acc = float(np.clip(acc + step[1], lo[1], hi[1]))
        spread = float(sim.mean(axis=1).std(ddof=1))
        var = sd * sd + (spread_real**2 - spread**2) / (slope * slope)
        sd = math.sqrt(max(var, (0.01 * mean) ** 2))
        sim = population(mean, sd, acc)
    return MomentFit(
        mean,
        sd,
        acc,
        iterations,
        ybar,
        sim.mean(0),
        spread_real,
        float(sim.mean(axis=1).std(ddof=1)),
    )
