"""Property tests of the scoring on random tables (hypothesis)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fittsbench.analysis.scoring.adapted_fitts import fit_adapted_fitts
from fittsbench.analysis.scoring.anova import posthoc_tests, rm_anova_ring_gamma
from fittsbench.analysis.scoring.fitts_line import effective_id, fit_line
from fittsbench.analysis.scoring.iso import effective_id as iso_id
from fittsbench.analysis.scoring.means import condition_means
from fittsbench.analysis.scoring.study_data import amplitude_m
from fittsbench.core.io import to_jsonable

FAST = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])

finite = st.floats(min_value=-5, max_value=5, allow_nan=False, allow_infinity=False)


@st.composite
def design(draw) -> pd.DataFrame:
    """Random complete within-subject table: participants x rings x gammas."""
    n_p = draw(st.integers(3, 7))
    n_r = draw(st.integers(2, 4))
    n_g = draw(st.integers(2, 3))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    rows = []
    for p in range(1, n_p + 1):
        base = rng.normal()
        for r in range(n_r):
            for g in range(n_g):
                rows.append(
                    {
                        "participant": p,
                        "ring": f"R{r}",
                        "gamma": g / 2,
                        "y": base + 0.3 * r - 0.2 * g + rng.normal(),
                    }
                )
    return pd.DataFrame(rows)


@given(
    a=finite,
    b=st.floats(0.05, 2.0),
    ids=st.lists(st.floats(1, 8), min_size=3, max_size=8, unique=True),
)
@FAST
def test_fit_line_recovers_an_exact_line(a, b, ids) -> None:
    x = np.array(ids)
    line = fit_line(x, a + b * x)
    assert line.a == pytest.approx(a, abs=1e-8)
    assert line.b == pytest.approx(b, abs=1e-8)
    assert line.r2 == pytest.approx(1.0, abs=1e-9)


@given(data=design(), scale=st.floats(0.1, 100), shift=finite)
@FAST
def test_anova_is_invariant_to_affine_rescaling_and_row_order(data, scale, shift) -> None:
    base = rm_anova_ring_gamma(data, "y", "x")
    moved = data.assign(y=scale * data["y"] + shift).sample(frac=1.0, random_state=1)
    other = rm_anova_ring_gamma(moved, "y", "x")
    for column in ("F", "p", "ges", "epsilon", "df_num", "df_den"):
        np.testing.assert_allclose(base[column], other[column], rtol=1e-7, atol=1e-10)
    assert base["p"].between(0, 1).all()
    assert base["ges"].between(0, 1).all()
    k = data.groupby("ring").ngroups
    assert (base["epsilon"] <= 1 + 1e-9).all()
    ring_eps = base.set_index("effect").loc["ring", "epsilon"]
    assert ring_eps >= 1 / max(k - 1, 1) - 1e-9


@given(data=design())
@FAST
def test_holm_never_lowers_p_and_stays_in_range(data) -> None:
    table = posthoc_tests(data, "y", "x")
    finite_rows = table.dropna(subset=["p_unc"])
    assert (finite_rows["p_holm"] >= finite_rows["p_unc"] - 1e-12).all()
    assert finite_rows["p_holm"].between(0, 1).all()
    n_r, n_g = data["ring"].nunique(), data["gamma"].nunique()
    assert len(table) == n_r * math.comb(n_g, 2) + n_g * math.comb(n_r, 2)


@given(
    a=st.floats(-1, 1),
    b1=st.floats(0.1, 1),
    b2=st.floats(-0.5, 0.5),
    b3=st.floats(-0.3, 0.3),
    seed=st.integers(0, 1000),
)
@settings(max_examples=8, deadline=None)
def test_adapted_fit_recovers_noise_free_coefficients(a, b1, b2, b3, seed) -> None:
    rng = np.random.default_rng(seed)
    offsets = rng.normal(0, 0.1, size=5)
    offsets -= offsets.mean()  # the intercept estimates a plus the participants' mean offset
    rows = []
    for p, offset in enumerate(offsets, start=1):
        for id_bits in (2.8, 3.7, 4.6):
            for gamma in (0.0, 0.4, 0.8):
                mt = a + b1 * id_bits + b2 * gamma + b3 * gamma * id_bits + offset
                rows.append(
                    {
                        "participant": p,
                        "id_bits": id_bits,
                        "gamma": gamma,
                        "mt_s": mt + rng.normal(0, 1e-3),
                    }
                )
    fit = fit_adapted_fitts(pd.DataFrame(rows), structures=("intercept",))
    assert fit.coefficients["a"].estimate == pytest.approx(a, abs=0.02)
    assert fit.coefficients["b1"].estimate == pytest.approx(b1, abs=0.005)
    assert fit.coefficients["b2"].estimate == pytest.approx(b2, abs=0.02)
    assert fit.coefficients["b3"].estimate == pytest.approx(b3, abs=0.005)
    assert fit.r2_marginal <= fit.r2_conditional + 1e-12


@given(n_moves=st.integers(2, 8), value=st.floats(0.2, 5.0), first=st.floats(0.0, 3.0))
@FAST
def test_condition_means_follow_the_first_movement_rule(n_moves, value, first) -> None:
    rows = [
        {
            "arbiter": "x",
            "participant": 1,
            "ring": "R",
            "gamma": 0.0,
            "id_bits": 3.0,
            "mt_s": value + (first if m == 1 else 0.0),
            "excluded": m == 1,
        }
        for m in range(1, n_moves + 1)
    ]
    table = pd.DataFrame(rows)
    excl = condition_means(table, ["mt_s"], first_movement="exclude").means
    incl = condition_means(table, ["mt_s"], first_movement="include").means
    assert excl["mt_s"].iloc[0] == pytest.approx(value)
    assert incl["mt_s"].iloc[0] == pytest.approx(value + first / n_moves)
    assert excl["n_rows"].iloc[0] == n_moves - 1 and incl["n_rows"].iloc[0] == n_moves


@given(a=st.floats(-0.5, 0.5), b=st.floats(0.2, 1.0), id_bits=st.floats(1.0, 6.0))
@FAST
def test_effective_id_inverts_the_unassisted_line(a, b, id_bits) -> None:
    ids = [2.8, 3.7, 4.6]
    rows = [
        {"group": "x", "participant": 1, "gamma": 0.0, "id_bits": i, "mt_s": a + b * i} for i in ids
    ]
    rows.append(
        {"group": "x", "participant": 1, "gamma": 0.8, "id_bits": 9.9, "mt_s": a + b * id_bits}
    )
    means = pd.DataFrame(rows)
    eff = effective_id(means)
    np.testing.assert_allclose(eff.iloc[:3], ids, atol=1e-8)
    assert eff.iloc[3] == pytest.approx(id_bits, abs=1e-8)


@given(radius=st.floats(0.01, 1.0), width=st.floats(0.001, 0.1))
@FAST
def test_id_of_the_ring_is_shannon(radius, width) -> None:
    amp = float(amplitude_m(radius))
    assert amp == pytest.approx(2 * radius * math.sin(math.radians(80)))
    assert iso_id(amp, width) == pytest.approx(math.log2(amp / width + 1))


@given(
    st.lists(st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers()), max_size=6)
)
@FAST
def test_to_jsonable_turns_non_finite_into_null(values) -> None:
    out = to_jsonable({"v": [np.float64(v) if isinstance(v, float) else v for v in values]})
    for original, converted in zip(values, out["v"], strict=True):
        if isinstance(original, float) and not math.isfinite(original):
            assert converted is None
        else:
            assert converted == original


def test_study_ids_are_the_papers() -> None:
    """The four rings of the study have the paper's IDs (2.788, 3.680, 3.680, 4.623 bits)."""
    for radius, width, expected in (
        (0.06, 0.02, 2.788),
        (0.06, 0.01, 3.680),
        (0.12, 0.02, 3.680),
        (0.12, 0.01, 4.623),
    ):
        assert iso_id(float(amplitude_m(radius)), width) == pytest.approx(expected, abs=6e-4)
