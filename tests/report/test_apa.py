"""Results for a paper: APA sentences and LaTeX tables, checked against the study's data
(its movement-time ANOVA over gamma is F(1.58, 36.42) = 222.8, p < .001, eta2G = .55)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest

from fittsbench.pipelines import score_file
from fittsbench.report.apa import (
    _tex,
    anova_sentence,
    coefficient_sentence,
    dof,
    no_zero,
    p_text,
    stat,
)


@pytest.fixture(scope="module")
def scored(study_data, tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    score_file(study_data / "all_data.csv", out)
    return out


def test_the_studys_results_as_apa_sentences(scored) -> None:
    lines = (scored / "apa.txt").read_text().splitlines()
    assert (
        "linear_blend, mt_s, gamma: F(1.58, 36.42) = 222.8, p < .001, eta2G = .55 "
        "(Greenhouse-Geisser corrected)"
    ) in lines
    assert "linear_blend, mt_s, ring: F(3, 69) = 225.5, p < .001, eta2G = .67" in lines
    assert "linear_blend, mt_s, ring:gamma: F(6, 138) = 8.16, p < .001, eta2G = .06" in lines
    assert "linear_blend, ID (b1): b = 0.535, SE = 0.026, t(83.80) = 20.24, p < .001" in lines
    assert "linear_blend, gamma (b2): b = -0.085, SE = 0.182, t(240.69) = -0.47, p = .642" in lines
    report = (scored / "report.md").read_text()
    assert "- linear_blend, mt_s, gamma: F(1.58, 36.42) = 222.8, p < .001, eta2G = .55" in report
    assert "- linear_blend, gamma x ID (b3): b = -0.177" in report


def test_the_studys_results_as_latex_tables(scored) -> None:
    tex = (scored / "tables.tex").read_text()
    assert r"gamma & 222.8 & 1.58 & 36.42 & $<$ .001 & .55 \\" in tex
    assert r"ring $\times$ gamma & 8.16 & 6 & 138 & $<$ .001 & .06 \\" in tex
    assert r"ID ($b_1$) & 0.535 & 0.026 & 20.24 & 83.80 & $<$ .001 \\" in tex
    assert r"\label{tab:anova-linear-blend-mt-s}" in tex and "linear\\_blend" in tex
    # every environment is closed, every row has the header's columns
    assert tex.count(r"\begin{table}") == tex.count(r"\end{table}") == 2
    assert tex.count(r"\begin{tabular}") == tex.count(r"\end{tabular}") == 2
    for block in tex.split(r"\midrule")[1:]:
        rows = block.split(r"\bottomrule")[0].strip().splitlines()
        assert rows and all(row.count("&") == 5 for row in rows)


def test_apa_number_rules() -> None:
    assert (stat(222.807), stat(8.157), stat(-2.981)) == ("222.8", "8.16", "-2.98")
    assert (dof(3.0), dof(36.421091), dof(138.0)) == ("3", "36.42", "138")
    assert (no_zero(0.549, 2), no_zero(-0.12, 2), no_zero(1.0, 2)) == (".55", "-.12", "1.00")
    assert (p_text(0.0234), p_text(0.0009), p_text(0.6419)) == ("p = .023", "p < .001", "p = .642")
    missing = SimpleNamespace(F=math.nan, df_num=2, df_den=10, p=math.nan, ges=math.nan)
    assert anova_sentence(missing) == ""
    no_df = {"estimate": 0.5341, "se": 0.05, "t": 10.2, "df": None, "p_t": None}
    assert coefficient_sentence(no_df) == (
        "b = 0.534, SE = 0.050 (no t test: its degrees of freedom could not be formed)"
    )
    assert _tex("a_b & 50% #1") == r"a\_b \& 50\% \#1"
