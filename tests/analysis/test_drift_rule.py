"""The baseline drift rule, one clause at a time.

A value drifts only when ``|diff| > abs_tol`` **and** ``|diff| > rel_tol * |base|`` **and**
(where both folders give a standard error) ``|diff| > 1.96 * sqrt(se_base^2 + se_cand^2)``.
Each test below makes the other two clauses say "drift", so the clause under test alone decides
the verdict, and shows it flipping on both sides of its limit.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from fittsbench.analysis.compare import ResultFolder, Tolerance, baseline_drifts

#: A standard error small enough that the interval clause always says "drift".
TINY_SE = 1e-9


def _entry(name: str, value: float, se: float | None) -> dict:
    if name == "mean_mt_s":  # a scalar whose standard error is a sibling key
        return {"mean_mt_s": value, "mean_mt_se_s": se}
    return {name: {"estimate": value, "se": se}}


def _folder(name: str, value: float, se: float | None) -> ResultFolder:
    coefficients = {
        "schema_version": 1,
        "first_movement": "exclude",
        "arbiters": {"linear_blend": _entry(name, value, se)},
    }
    return ResultFolder(Path("x"), {"scenario": {}, "seed": 1}, coefficients)


def drifted(
    name: str,
    base: float,
    cand: float,
    tol: Tolerance,
    se_base: float | None = TINY_SE,
    se_cand: float | None = TINY_SE,
) -> bool:
    """The verdict of the rule on one value."""
    checks, _ = baseline_drifts(
        _folder(name, base, se_base), _folder(name, cand, se_cand), {name: tol}
    )
    (check,) = checks
    return check.drifted


VALUES = ["b1", "mean_mt_s"]


@pytest.mark.parametrize("name", VALUES)
def test_abs_tol_alone_decides(name: str) -> None:
    tol = Tolerance(abs_tol=0.10, rel_tol=0.0)
    assert not drifted(name, 1.0, 1.09, tol)
    assert not drifted(name, 1.0, 0.91, tol)
    assert drifted(name, 1.0, 1.11, tol)
    assert drifted(name, 1.0, 0.89, tol)


@pytest.mark.parametrize("name", VALUES)
def test_rel_tol_alone_decides(name: str) -> None:
    tol = Tolerance(abs_tol=0.0, rel_tol=0.10)
    assert not drifted(name, 2.0, 2.19, tol)  # 0.19 < 10 % of 2.0
    assert drifted(name, 2.0, 2.21, tol)
    # relative to |base|: a negative baseline has the same limit
    assert not drifted(name, -2.0, -2.19, tol)
    assert drifted(name, -2.0, -1.79, tol)


@pytest.mark.parametrize("name", VALUES)
def test_95_percent_interval_alone_decides(name: str) -> None:
    tol = Tolerance(abs_tol=0.0, rel_tol=0.0)
    se = 0.1
    half_width = 1.959963984540054 * math.hypot(se, se)  # 0.277: the combined 95 % interval
    # inside the 95 % interval but outside a 68 % (1 sigma = 0.141) one: no drift
    assert not drifted(name, 1.0, 1.0 + 0.2, tol, se, se)
    assert not drifted(name, 1.0, 1.0 + 0.99 * half_width, tol, se, se)
    assert drifted(name, 1.0, 1.0 + 1.01 * half_width, tol, se, se)
    assert drifted(name, 1.0, 1.0 - 1.01 * half_width, tol, se, se)


@pytest.mark.parametrize("name", VALUES)
def test_interval_needs_both_standard_errors(name: str) -> None:
    """Where one folder gives no standard error, only the tolerances decide."""
    tol = Tolerance(abs_tol=0.0, rel_tol=0.0)
    assert drifted(name, 1.0, 1.2, tol, se_base=0.1, se_cand=None)
    assert drifted(name, 1.0, 1.2, tol, se_base=None, se_cand=0.1)


def test_every_clause_must_agree() -> None:
    """Two clauses saying drift are not enough when the third does not."""
    assert not drifted("b1", 1.0, 1.3, Tolerance(0.5, 0.0))  # abs says no
    assert not drifted("b1", 1.0, 1.3, Tolerance(0.0, 0.5))  # rel says no
    assert not drifted("b1", 1.0, 1.3, Tolerance(0.0, 0.0), 0.2, 0.2)  # interval says no
    assert drifted("b1", 1.0, 1.3, Tolerance(0.2, 0.2), 0.05, 0.05)  # all say drift
