"""fittsbench compare: side-by-side tables and the baseline regression check."""

from __future__ import annotations

import copy
import importlib.util
import json
from pathlib import Path

import pytest

from fittsbench.analysis.compare import (
    CompareResult,
    Tolerance,
    check_baseline,
    compare_dirs,
    default_tolerances,
    parse_tolerances,
)
from fittsbench.core.errors import ResultsError

SCENARIO = {
    "name": "quick",
    "seed": 7,
    "task": {"rings": [{"radius_m": 0.06, "width_m": 0.02}]},
    "autonomy": {"levels": [0.0, 0.8]},
}


def _coef(estimate: float, se: float) -> dict:
    return {
        "estimate": estimate,
        "se": se,
        "ci_low": estimate - 1.96 * se,
        "ci_high": estimate + 1.96 * se,
        "p": 0.01,
    }


def _coefficients(b1: float = 0.54, b3: float = -0.18) -> dict:
    return {
        "schema_version": 1,
        "first_movement": "exclude",
        "arbiters": {
            "linear_blend": {
                "a": _coef(-0.28, 0.05),
                "b1": _coef(b1, 0.02),
                "b2": _coef(0.1, 0.05),
                "b3": _coef(b3, 0.02),
                "random_effects": "intercept",
                "converged": True,
                "r2_ols": 0.74,
                "r2_marginal": 0.73,
                "r2_conditional": 0.85,
                "n_participants": 4,
                "n_observations": 16,
                "mean_mt_s": 1.4,
                "throughput_bps": None,
                "fitts_by_gamma": {},
            }
        },
    }


def _folder(
    root: Path,
    name: str,
    *,
    seed: int = 7,
    scenario: dict | None = None,
    coefficients: dict | None = None,
) -> Path:
    folder = root / name
    folder.mkdir(parents=True)
    sc = copy.deepcopy(scenario or SCENARIO)
    sc["seed"] = seed
    manifest = {"schema_version": 1, "scenario": sc, "scenario_sha256": "x" * 64, "seed": seed}
    (folder / "manifest.json").write_text(json.dumps(manifest))
    (folder / "coefficients.json").write_text(json.dumps(coefficients or _coefficients()))
    return folder


@pytest.mark.parametrize("fmt", ["table", "md", "json", "csv"])
def test_compare_formats(tmp_path, fmt) -> None:
    one = _folder(tmp_path, "run-seed7")
    two = _folder(tmp_path, "run-seed8", seed=8, coefficients=_coefficients(b1=0.50))
    text = compare_dirs([one, two], fmt=fmt)
    assert "run-seed7" in text and "run-seed8" in text
    if fmt == "json":
        rows = json.loads(text)["rows"]
        assert [r["b1"] for r in rows] == [0.54, 0.50]
        assert rows[1]["seed"] == 8
    elif fmt == "csv":
        header = text.splitlines()[0].split(",")
        assert {"result", "arbiter", "a", "b1_se", "r2_marginal"} <= set(header)
        assert len(text.splitlines()) == 3
    else:
        assert "0.540" in text and "0.500" in text


def test_compare_refuses_other_scenarios_and_lists_the_difference(tmp_path) -> None:
    other = copy.deepcopy(SCENARIO)
    other["autonomy"]["levels"] = [0.0, 0.4]
    one = _folder(tmp_path, "a")
    two = _folder(tmp_path, "b", scenario=other)
    with pytest.raises(ResultsError, match=r"autonomy\.levels\[1\]: 0\.8 \(a\) vs 0\.4 \(b\)"):
        compare_dirs([one, two])
    text = compare_dirs([one, two], allow_mismatch=True, fmt="md")
    assert "scenario differs" in text


def test_compare_errors_name_the_file(tmp_path) -> None:
    good = _folder(tmp_path, "good")
    missing = _folder(tmp_path, "missing")
    (missing / "coefficients.json").unlink()
    with pytest.raises(ResultsError, match=r"missing[/\\]coefficients\.json: missing"):
        compare_dirs([good, missing])
    corrupt = _folder(tmp_path, "corrupt")
    (corrupt / "coefficients.json").write_text("{not json")
    with pytest.raises(ResultsError, match=r"corrupt[/\\]coefficients\.json: unreadable JSON"):
        compare_dirs([corrupt])
    future = _folder(tmp_path, "future", coefficients={**_coefficients(), "schema_version": 9})
    with pytest.raises(ResultsError, match="schema_version 9"):
        compare_dirs([future])
    with pytest.raises(ResultsError, match="no such directory"):
        compare_dirs([tmp_path / "nowhere"])
    with pytest.raises(ResultsError, match="format"):
        compare_dirs([good], fmt="xml")


def test_baseline_same_values_pass(tmp_path) -> None:
    base = _folder(tmp_path, "base")
    cand = _folder(tmp_path, "cand")
    result = check_baseline(base, cand)
    assert isinstance(result, CompareResult)
    ok, text = result
    assert ok, text
    assert "within tolerance" in text


def test_baseline_drift_beyond_tolerance_and_interval_fails(tmp_path) -> None:
    base = _folder(tmp_path, "base")
    cand = _folder(tmp_path, "cand", coefficients=_coefficients(b3=-0.40))
    ok, text = check_baseline(base, cand)
    assert not ok
    assert "DRIFT" in text and "b3" in text
    assert "!!linear_blend" in text.replace(" ", "")  # the drift is listed and marked


def test_baseline_small_or_insignificant_changes_pass(tmp_path) -> None:
    base = _folder(tmp_path, "base")
    # 0.04 s/bit on b1 = 0.54: above abs_tol (0.02) but below rel_tol * |base| (0.054)
    assert check_baseline(base, _folder(tmp_path, "small", coefficients=_coefficients(b1=0.58)))[0]
    # 0.07 s/bit: beyond both tolerances and the combined 95 % interval (1.96 * 0.028 = 0.055)
    assert not check_baseline(base, _folder(tmp_path, "out", coefficients=_coefficients(b1=0.61)))[
        0
    ]
    # the same change with wide standard errors is not distinguishable: no drift
    wide = _coefficients(b1=0.61)
    wide["arbiters"]["linear_blend"]["b1"]["se"] = 0.2
    assert check_baseline(base, _folder(tmp_path, "wide", coefficients=wide))[0]


def _by_gamma(means: dict, errors: dict | None = None) -> dict:
    coefficients = _coefficients()
    entry = coefficients["arbiters"]["linear_blend"]
    entry["mean_mt_se_s"] = 0.1
    entry["mean_mt_by_gamma_s"] = means
    if errors is not None:
        entry["mean_mt_by_gamma_se_s"] = errors
    return coefficients


def test_baseline_checks_the_mean_movement_time_at_each_gamma(tmp_path) -> None:
    """The overall mean moves by 0.1 s (inside its combined interval, 1.96 * 0.14 = 0.28 s)
    while the mean at gamma = 0.8 moves by 0.2 s: the gate names that gamma."""
    errors = {"0.0": 0.03, "0.8": 0.03}
    base = _folder(tmp_path, "base", coefficients=_by_gamma({"0.0": 1.6, "0.8": 1.2}, errors))
    moved = _by_gamma({"0.0": 1.6, "0.8": 1.4}, errors)
    moved["arbiters"]["linear_blend"]["mean_mt_s"] = 1.5
    ok, text = check_baseline(base, _folder(tmp_path, "moved", coefficients=moved))
    assert not ok, text
    drifted = [line for line in text.splitlines() if line.startswith("!!")]
    assert len(drifted) == 1 and "mean_mt_s@0.8" in drifted[0], text
    assert "mean_mt_s@0.0" in text  # checked, within tolerance
    same = _by_gamma({"0.0": 1.6, "0.8": 1.2}, errors)
    assert check_baseline(base, _folder(tmp_path, "same", coefficients=same))[0]
    # a wide per-gamma interval hides the same move; a gamma the candidate lacks is a drift
    wide = _by_gamma({"0.0": 1.6, "0.8": 1.4}, {"0.0": 0.03, "0.8": 0.2})
    base_wide = _by_gamma({"0.0": 1.6, "0.8": 1.2}, {"0.0": 0.03, "0.8": 0.2})
    assert check_baseline(
        _folder(tmp_path, "base-wide", coefficients=base_wide),
        _folder(tmp_path, "wide", coefficients=wide),
    )[0]
    lacking = _by_gamma({"0.0": 1.6}, {"0.0": 0.03})
    ok, text = check_baseline(base, _folder(tmp_path, "lacking", coefficients=lacking))
    assert not ok and "missing in candidate" in text


def test_baseline_missing_arbiter_is_a_drift(tmp_path) -> None:
    base = _folder(tmp_path, "base")
    coefficients = _coefficients()
    coefficients["arbiters"] = {"other": coefficients["arbiters"]["linear_blend"]}
    ok, text = check_baseline(base, _folder(tmp_path, "cand", coefficients=coefficients))
    assert not ok and "missing in candidate" in text


def test_baseline_refuses_another_scenario_but_not_another_seed(tmp_path) -> None:
    base = _folder(tmp_path, "base")
    assert check_baseline(base, _folder(tmp_path, "seed", seed=99))[0]
    other = copy.deepcopy(SCENARIO)
    other["name"] = "pan2025"
    with pytest.raises(ResultsError, match="regenerate the baseline"):
        check_baseline(base, _folder(tmp_path, "other", scenario=other))


def test_tolerance_overrides(tmp_path) -> None:
    merged = parse_tolerances({"abs": 1.0})
    assert all(t.abs_tol == 1.0 for t in merged.values())
    assert merged["b1"].rel_tol == default_tolerances()["b1"].rel_tol
    assert parse_tolerances({"b1": (0.5, 0.0)})["b1"] == Tolerance(0.5, 0.0)
    assert (
        parse_tolerances({"b1": {"rel": 0.5}})["b1"].abs_tol == default_tolerances()["b1"].abs_tol
    )
    with pytest.raises(ResultsError, match="unknown value 'b9'"):
        parse_tolerances({"b9": (1, 1)})
    with pytest.raises(ResultsError, match="abs_tol"):
        Tolerance(-1.0, 0.0)
    base = _folder(tmp_path, "base")
    cand = _folder(tmp_path, "cand", coefficients=_coefficients(b3=-0.40))
    assert check_baseline(base, cand, {"abs": 1.0})[0]


def _synthetic():
    path = Path(__file__).resolve().parents[1] / "scoring" / "synthetic.py"
    spec = importlib.util.spec_from_file_location("scoring_synthetic", path)
    module = importlib.util.module_from_spec(spec)
    assert spec.loader is not None
    spec.loader.exec_module(module)
    return module


def test_end_to_end_on_scored_folders(tmp_path) -> None:
    """score_tables output compared: same data pass, a perturbed arbiter drifts."""
    from fittsbench.pipelines import score_tables

    make_reaches = _synthetic().make_reaches
    folders = {}
    for name, b3 in (("base", -0.18), ("same", -0.18), ("perturbed", -0.45)):
        folder = tmp_path / name
        score_tables(make_reaches(b3=b3, seed=3, n_participants=5), folder)
        manifest = {"schema_version": 1, "scenario": SCENARIO, "scenario_sha256": "x", "seed": 7}
        (folder / "manifest.json").write_text(json.dumps(manifest))
        folders[name] = folder
    assert check_baseline(folders["base"], folders["same"])[0]
    ok, text = check_baseline(folders["base"], folders["perturbed"])
    assert not ok, text
    table = compare_dirs([folders["base"], folders["perturbed"]])
    assert "linear_blend" in table


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), float("-inf"), None])
def test_baseline_fails_on_a_nan_infinite_or_missing_candidate_value(tmp_path, bad) -> None:
    """A CI gate that cannot pass on nothing: every comparison with NaN is false."""
    base = _folder(tmp_path, "base")
    coefficients = _coefficients()
    coefficients["arbiters"]["linear_blend"]["b1"]["estimate"] = bad
    ok, text = check_baseline(base, _folder(tmp_path, "cand", coefficients=coefficients))
    assert not ok, text
    assert "DRIFT: 1 value(s)" in text
    if bad is None:
        assert "missing in candidate" in text
    else:
        assert f"candidate value is {bad}" in text and "NaN or infinite" in text


def test_baseline_fails_on_nan_everywhere_and_on_nan_standard_errors(tmp_path) -> None:
    base = _folder(tmp_path, "base")
    all_nan = _coefficients()
    for name in ("a", "b1", "b2", "b3"):
        all_nan["arbiters"]["linear_blend"][name] = _coef(float("nan"), float("nan"))
    for name in ("r2_ols", "r2_marginal", "r2_conditional", "mean_mt_s"):
        all_nan["arbiters"]["linear_blend"][name] = float("nan")
    ok, text = check_baseline(base, _folder(tmp_path, "nan", coefficients=all_nan))
    assert not ok and "NaN or infinite" in text
    # a NaN standard error would hide a drift behind a NaN interval
    nan_se = _coefficients(b1=0.61)
    nan_se["arbiters"]["linear_blend"]["b1"]["se"] = float("nan")
    ok, text = check_baseline(base, _folder(tmp_path, "se", coefficients=nan_se))
    assert not ok and "standard error is nan" in text
    # a NaN baseline cannot vouch for anything either
    ok, text = check_baseline(_folder(tmp_path, "nanbase", coefficients=all_nan), base)
    assert not ok and "baseline value is nan" in text


def test_baseline_with_nothing_to_check_fails(tmp_path) -> None:
    empty = {**_coefficients(), "arbiters": {}}
    base = _folder(tmp_path, "base", coefficients=empty)
    ok, text = check_baseline(base, _folder(tmp_path, "cand", coefficients=empty))
    assert not ok and "nothing to check" in text
