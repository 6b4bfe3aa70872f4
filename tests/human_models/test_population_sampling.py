"""How synthetic participants are drawn from a population: independent or stratified draws."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import ndtr

from fittsbench_human_models.intermittent import Intermittent
from fittsbench_human_models.min_jerk import MinJerk


def _speeds(method: str, seed: int, n: int = 24) -> np.ndarray:
    over = {"primary_time_s": {"mean": 0.65, "sd": 0.15}}
    people = Intermittent.sample_population(n, np.random.default_rng(seed), over, method)
    return np.array([p["primary_time_s"] for p in people])


def test_stratified_cohorts_hold_one_participant_per_stratum() -> None:
    for seed in range(5):
        z = (_speeds("stratified", seed) - 0.65) / 0.15
        strata = np.floor(ndtr(z) * 24).astype(int)
        assert sorted(strata) == list(range(24))
    # Independent draws leave some strata empty and others doubled.
    z = (_speeds("random", 0) - 0.65) / 0.15
    assert len(set(np.floor(ndtr(z) * 24).astype(int))) < 24


def test_stratified_cohort_means_vary_less_across_seeds_than_random_ones() -> None:
    strat = [_speeds("stratified", s).mean() for s in range(40)]
    rand = [_speeds("random", s).mean() for s in range(40)]
    assert np.std(strat) < 0.25 * np.std(rand)
    # Both are centred on the population mean, with its SD within the cohort.
    assert np.mean(strat) == pytest.approx(0.65, abs=0.005)
    assert np.mean([_speeds("stratified", s).std(ddof=1) for s in range(40)]) == pytest.approx(
        0.15, rel=0.05
    )


def test_stratified_draws_keep_the_correlations() -> None:
    people = MinJerk.sample_population(
        400, np.random.default_rng(3), {"correlations": {}}, "stratified"
    )
    (a, b), rho = next(iter(MinJerk.population_correlations.items()))
    assert MinJerk.population_defaults[a][1] > 0 and MinJerk.population_defaults[b][1] > 0
    x = np.array([p[a] for p in people])
    y = np.array([p[b] for p in people])
    assert np.corrcoef(x, y)[0, 1] == pytest.approx(rho, abs=0.1)


def test_an_unknown_sampling_method_is_refused() -> None:
    with pytest.raises(ValueError, match="valid: random, stratified"):
        Intermittent.sample_population(3, np.random.default_rng(0), None, "sobol")
