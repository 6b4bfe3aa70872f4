"""Arbiter verdicts: one model over arbiters, known answers on constructed reaches tables."""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from fittsbench.analysis.scoring.means import condition_means
from fittsbench.analysis.verdicts import (
    MDD_FACTOR,
    RANDOM_EFFECTS,
    VerdictOptions,
    combine_means,
    fit_verdict,
    holm,
    tost_p,
)
from fittsbench.core.errors import DataError


def _synthetic():
    path = Path(__file__).resolve().parents[1] / "scoring" / "synthetic.py"
    spec = importlib.util.spec_from_file_location("scoring_synthetic_v", path)
    module = importlib.util.module_from_spec(spec)
    assert spec.loader is not None
    spec.loader.exec_module(module)
    return module


make_reaches = _synthetic().make_reaches

#: The constant by which the constructed arbiter is slower [s].
SLOWER_S = 0.12


def _means(reaches: pd.DataFrame) -> pd.DataFrame:
    result = condition_means(reaches, [])
    return result.means.drop(columns=["arbiter"]).rename(columns={"group": "arbiter"})


@pytest.fixture(scope="module")
def three_arbiters() -> pd.DataFrame:
    """The reference, a copy slower by SLOWER_S plus its own noise, and an identical copy."""
    ref = make_reaches(n_participants=10, seed=4)
    slow = make_reaches(n_participants=10, seed=4, arbiter="slow")
    rng = np.random.default_rng(11)
    slow["mt_s"] = slow["mt_s"] + SLOWER_S + rng.normal(0.0, 0.03, len(slow))
    same = make_reaches(n_participants=10, seed=4, arbiter="same")
    return _means(pd.concat([ref, slow, same], ignore_index=True))


def test_slower_arbiter_is_found_slower_by_the_constant(three_arbiters) -> None:
    verdict = fit_verdict(
        three_arbiters, ["linear_blend", "slow", "same"], VerdictOptions(margin_s=0.03)
    )
    mean = verdict.mean_mt.set_index("arbiter").loc["slow"]
    assert mean["diff_ci_low"] <= SLOWER_S <= mean["diff_ci_high"]
    assert mean["p"] < 0.001
    diffs = verdict.differences.set_index(["arbiter", "term"])
    a = diffs.loc[("slow", "a")]
    assert a["ci_low"] <= SLOWER_S <= a["ci_high"] and a["p_holm"] < 0.05
    for term in ("b1", "b2", "b3"):  # a constant shift changes no slope
        row = diffs.loc[("slow", term)]
        assert row["ci_low"] <= 0.0 <= row["ci_high"], term
    cells = verdict.cells[verdict.cells["arbiter"] == "slow"]
    assert len(cells) == 12
    inside = (cells["ci_low"] <= SLOWER_S) & (SLOWER_S <= cells["ci_high"])
    assert inside.mean() >= 0.75  # 95 % intervals: most cells cover the constant
    assert (cells["p_holm"] < 0.05).all()
    assert verdict.verdict_labels()["slow"]["mean_mt"] == "higher"
    ranking = verdict.ranking.set_index("arbiter")
    assert ranking.loc["slow", "rank"] == 3 and ranking.loc["slow", "p_best"] == 0.0


def test_identical_arbiter_is_equivalent_within_a_small_margin(three_arbiters) -> None:
    verdict = fit_verdict(
        three_arbiters,
        ["linear_blend", "slow", "same"],
        VerdictOptions(margin_s=0.01, margin_s_per_bit=0.02),
    )
    mean = verdict.mean_mt.set_index("arbiter").loc["same"]
    assert abs(mean["diff"]) < 1e-9
    assert mean["p_tost"] < 0.05
    same = verdict.cells[verdict.cells["arbiter"] == "same"]
    assert (same["diff"] == 0.0).all() and (same["p_tost"] == 0.0).all()
    diffs = verdict.differences.set_index(["arbiter", "term"])
    for term in ("b1", "b3"):
        assert diffs.loc[("same", term), "p_tost"] < 0.05
    assert verdict.verdict_labels()["same"] == {
        "a": "n.s.",
        "b1": "n.s.",
        "b2": "n.s.",
        "b3": "n.s.",
        "mean_mt": "n.s.",
    }


def test_interaction_difference_recovered() -> None:
    ref = make_reaches(n_participants=12, seed=2, b3=-0.18)
    other = make_reaches(n_participants=12, seed=2, b3=-0.38, arbiter="steeper")
    verdict = fit_verdict(_means(pd.concat([ref, other])), ["linear_blend", "steeper"])
    row = verdict.differences.set_index("term").loc["b3"]
    assert row["ci_low"] <= -0.20 <= row["ci_high"]
    assert verdict.verdict_labels()["steeper"]["b3"] == "lower"
    # the precision statement is the 80 %-power multiple of the standard error
    assert verdict.precision["steeper"]["b3_s_per_bit"] == pytest.approx(MDD_FACTOR * row["se"])
    assert "0.8" not in verdict.precision_lines()[0] or "80 %" in verdict.precision_lines()[0]


@pytest.mark.parametrize("structure", sorted(RANDOM_EFFECTS))
def test_every_structure_fits_and_is_recorded(three_arbiters, structure) -> None:
    verdict = fit_verdict(
        three_arbiters, ["linear_blend", "slow"], VerdictOptions(random_effects=structure)
    )
    assert verdict.random_effects == structure
    assert verdict.to_dict()["random_effects"] == structure
    mean = verdict.mean_mt.set_index("arbiter").loc["slow"]
    assert mean["diff_ci_low"] <= SLOWER_S <= mean["diff_ci_high"]


def test_verdict_is_deterministic_and_json_clean(three_arbiters) -> None:
    one = fit_verdict(three_arbiters, options=VerdictOptions(margin_s=0.02)).to_json()
    two = fit_verdict(three_arbiters, options=VerdictOptions(margin_s=0.02)).to_json()
    assert one == two
    payload = json.loads(one)
    assert payload["reference"] == "linear_blend"
    assert {"differences", "cells", "ranking", "precision", "mean_mt"} <= set(payload)
    assert "NaN" not in one


def test_reference_option_and_errors(three_arbiters) -> None:
    verdict = fit_verdict(three_arbiters, options=VerdictOptions(reference="slow"))
    assert verdict.reference == "slow" and verdict.arbiters[0] == "slow"
    mean = verdict.mean_mt.set_index("arbiter").loc["linear_blend"]
    assert mean["diff"] < 0
    with pytest.raises(DataError, match="reference arbiter 'nope'"):
        fit_verdict(three_arbiters, options=VerdictOptions(reference="nope"))
    with pytest.raises(DataError, match="random effects 'slopes'"):
        VerdictOptions(random_effects="slopes")
    with pytest.raises(DataError, match="at least two arbiters"):
        fit_verdict(three_arbiters, ["linear_blend"])
    with pytest.raises(DataError, match="margin_s"):
        VerdictOptions(margin_s=-1.0)


def test_reduced_design_single_gamma() -> None:
    ref = make_reaches(n_participants=5, seed=1, gammas=(0.0,))
    other = make_reaches(n_participants=5, seed=1, gammas=(0.0,), arbiter="b")
    other["mt_s"] += 0.05
    verdict = fit_verdict(_means(pd.concat([ref, other])), ["linear_blend", "b"])
    assert verdict.model == "fitts_line"
    assert set(verdict.differences["term"]) == {"a", "b1"}
    assert "b3_s_per_bit" not in verdict.precision["b"]
    assert verdict.precision_lines()[0].count("s in mean MT") == 1


def test_unpaired_participants_are_left_out_with_a_note() -> None:
    ref = make_reaches(n_participants=5, seed=1)
    other = make_reaches(n_participants=4, seed=1, arbiter="b")
    verdict = fit_verdict(_means(pd.concat([ref, other])), ["linear_blend", "b"])
    assert verdict.n_participants == 4
    assert any("without data under every arbiter" in n for n in verdict.notes)


def test_holm_and_tost() -> None:
    adjusted = holm([0.01, 0.04, 0.03, float("nan")])
    assert adjusted[0] == pytest.approx(0.03)
    assert adjusted[2] == pytest.approx(0.06)
    assert adjusted[1] == pytest.approx(0.06)
    assert math.isnan(adjusted[3])
    assert tost_p(0.0, 0.01, 0.05) < 1e-6
    assert tost_p(0.04, 0.01, 0.05) == pytest.approx(1 - 0.8413447, abs=1e-6)
    assert tost_p(0.1, 0.01, 0.05) > 0.99
    assert math.isnan(tost_p(0.0, 0.01, None))


def test_combine_means_dedupes_identical_and_labels_conflicts(three_arbiters) -> None:
    lb = three_arbiters[three_arbiters["arbiter"] == "linear_blend"]
    slow = three_arbiters[three_arbiters["arbiter"] == "slow"]
    merged, order, notes = combine_means([("run1", lb), ("run2", pd.concat([lb, slow]))])
    assert order == ["linear_blend", "slow"] and any("used once" in n for n in notes)
    changed = slow.assign(arbiter="linear_blend")
    merged, order, notes = combine_means([("run1", lb), ("run2", changed)])
    assert order == ["linear_blend (run1)", "linear_blend (run2)"]
    assert set(merged["arbiter"]) == set(order)


def test_power_by_simulation_finds_the_participants_needed(three_arbiters) -> None:
    from scipy import stats

    from fittsbench.analysis.power import power_from_means

    result = power_from_means(
        three_arbiters,
        ("linear_blend", "slow"),
        value="mean_mt",
        effect=SLOWER_S / 10,
        participants=(2, 4, 8),
        draws=6,
    )
    table = result.table.set_index("n")
    assert list(table["draws"]) == [6, 6, 6]  # several subsets at every size
    assert table["se"].is_monotonic_decreasing and table["power"].is_monotonic_increasing
    tq = stats.t.ppf(0.975, 7) + stats.t.ppf(0.8, 7)  # t-based, n - 1 df
    assert table.loc[8, "mdd"] == pytest.approx(tq * table.loc[8, "se"])
    assert (table["power_low"] <= table["power"]).all()
    assert (table["power"] <= table["power_high"]).all()
    assert result.needed in (2, 4, 8) and "participants needed" in result.to_text()
    assert "Clopper-Pearson" in result.to_text()
    empirical = power_from_means(
        three_arbiters, ("linear_blend", "slow"), value="b1", participants=(4, 8), draws=3
    )
    assert empirical.effect is None and (empirical.table["power"] <= 1).all()
    with pytest.raises(DataError, match="pool holds 10: the pool must be larger"):
        power_from_means(three_arbiters, ("linear_blend", "slow"), participants=(10,))
    with pytest.raises(DataError, match="draws must be at least 2"):
        power_from_means(three_arbiters, ("linear_blend", "slow"), participants=(4,), draws=1)


def test_broken_mixed_fits_are_refused_and_the_fallback_recorded(three_arbiters) -> None:
    verdict = fit_verdict(
        three_arbiters,
        ["linear_blend", "slow", "same"],
        VerdictOptions(random_effects="intercept+arbiter"),
    )
    # the participant x arbiter variance is zero for an identical arbiter: a boundary fit
    assert verdict.random_effects != "intercept+arbiter"
    assert any("refused" in a for a in verdict.fit_attempts)
    assert verdict.fit_attempts[-1].endswith("accepted")
    assert any("refused" in n and verdict.random_effects in n for n in verdict.notes)
    assert "fits tried:" in verdict.to_text()
    spread = float(three_arbiters["mt_s"].std())
    assert ((verdict.coefficients["ci_high"] - verdict.coefficients["ci_low"]) < 100 * spread).all()


def test_fit_checks_name_what_is_wrong(three_arbiters) -> None:
    from types import SimpleNamespace

    from statsmodels.regression.mixed_linear_model import MixedLM

    from fittsbench.analysis.verdict_mixed import fit_problem

    data = three_arbiters[three_arbiters["arbiter"] == "linear_blend"]
    x = np.column_stack([np.ones(len(data)), data["id_bits"], data["gamma"]])
    fit = MixedLM(data["mt_s"].to_numpy(), x, data["participant"].astype(str)).fit(reml=True)
    spread = float(data["mt_s"].std())
    assert fit_problem(fit, 3, spread) == ""

    def altered(**changes):
        attrs = {
            "llf": fit.llf,
            "converged": True,
            "cov_params": fit.cov_params,
            "scale": fit.scale,
            "cov_re": fit.cov_re,
            "vcomp": [],
        }
        return SimpleNamespace(**(attrs | changes))

    assert "log-likelihood inf" in fit_problem(altered(llf=float("inf")), 3, spread)
    assert "did not converge" in fit_problem(altered(converged=False), 3, spread)
    huge = np.diag([1.2e6**2, 1.0, 1.0])
    assert "100x" in fit_problem(altered(cov_params=lambda: huge), 3, spread)
    flat = np.ones((3, 3))
    assert "not positive definite" in fit_problem(altered(cov_params=lambda: flat), 3, spread)
    zero = np.zeros((1, 1))
    assert "boundary" in fit_problem(altered(cov_re=zero), 3, spread)
    perfect = np.array([[1.0, 1.0], [1.0, 1.0]]) * fit.scale
    assert "+-1" in fit_problem(altered(cov_re=perfect), 3, spread)
