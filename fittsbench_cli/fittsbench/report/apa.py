"""Results as a paper reports them: APA-style sentences and LaTeX tables.

``F(1.58, 36.42) = 222.8, p < .001, eta2G = .55`` for an effect of the repeated-measures
ANOVA (the df actually used: Greenhouse-Geisser-corrected ones with two decimals, whole ones
as integers), ``b = 0.535, SE = 0.026, t(83.80) = 20.54, p < .001`` for a fixed effect of the
mixed model (Satterthwaite df). Statistics below 100 get two decimals, larger ones one; p and
effect sizes, which cannot exceed 1, have no leading zero (APA 7th edition, 6.36); p below
.001 is written ``p < .001``.

``tables.tex`` holds the same numbers as LaTeX tables (``booktabs`` rules), one for the
ANOVA and one for the fixed effects of each arbiter, to ``\\input`` in a paper.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from fittsbench.core.io import write_text_atomic

#: The adapted Fitts' law's terms, as a paper names them.
TERMS = {"a": "intercept a", "b1": "ID (b1)", "b2": "gamma (b2)", "b3": "gamma x ID (b3)"}
#: The same in LaTeX.
TEX_TERMS = {
    "a": "Intercept $a$",
    "b1": "ID ($b_1$)",
    "b2": r"$\gamma$ ($b_2$)",
    "b3": r"$\gamma \times$ ID ($b_3$)",
}


def _finite(value: Any) -> bool:
    try:
        return math.isfinite(float(value))
    except (TypeError, ValueError):
        return False


def stat(value: float) -> str:
    """A test statistic: two decimals below 100, one above (``222.8``, ``8.16``)."""
    return f"{value:.1f}" if abs(value) >= 100 else f"{value:.2f}"


def dof(value: float) -> str:
    """Degrees of freedom: whole ones as integers, corrected or estimated ones to .01."""
    return str(int(round(value))) if abs(value - round(value)) < 1e-9 else f"{value:.2f}"


def no_zero(value: float, digits: int) -> str:
    """A number that cannot exceed 1 without its leading zero (``.55``, ``-.12``)."""
    text = f"{value:.{digits}f}"
    return text.replace("0.", ".", 1) if text.startswith(("0.", "-0.")) else text


def p_text(p: float) -> str:
    """``p < .001`` or ``p = .023``."""
    return "p < .001" if p < 0.001 else f"p = {no_zero(p, 3)}"


def anova_sentence(row: Any) -> str:
    """``F(1.58, 36.42) = 222.8, p < .001, eta2G = .55`` for a row of ``anova.csv``
    ("" where F was not computed)."""
    if not all(_finite(getattr(row, k)) for k in ("F", "df_num", "df_den", "p")):
        return ""
    text = f"F({dof(row.df_num)}, {dof(row.df_den)}) = {stat(row.F)}, {p_text(row.p)}"
    if _finite(row.ges):
        text += f", eta2G = {no_zero(row.ges, 2)}"
    return text


def coefficient_sentence(coef: Mapping[str, Any] | None) -> str:
    """``b = 0.535, SE = 0.026, t(83.80) = 20.54, p < .001`` for a fixed effect (the t test
    with its Satterthwaite df; without df, the reason is said)."""
    if not coef or not _finite(coef.get("estimate")):
        return ""
    text = f"b = {coef['estimate']:.3f}, SE = {coef['se']:.3f}"
    if _finite(coef.get("df")) and _finite(coef.get("t")) and _finite(coef.get("p_t")):
        return text + f", t({dof(coef['df'])}) = {stat(coef['t'])}, {p_text(coef['p_t'])}"
    return text + " (no t test: its degrees of freedom could not be formed)"


def apa_lines(arbiters: Mapping[str, Any], anova: pd.DataFrame) -> list[str]:
    """Every result as a sentence fragment, one line each: the fixed effects of each arbiter,
    then each ANOVA effect (with whether its df are Greenhouse-Geisser-corrected)."""
    lines = []
    for group, entry in arbiters.items():
        for key, name in TERMS.items():
            text = coefficient_sentence(entry.get(key))
            if text:
                lines.append(f"{group}, {name}: {text}")
    for row in anova.itertuples():
        text = anova_sentence(row)
        if text:
            corrected = " (Greenhouse-Geisser corrected)" if bool(row.corrected) else ""
            lines.append(f"{row.arbiter}, {row.measure}, {row.effect}: {text}{corrected}")
    return lines


def _tex(text: Any) -> str:
    """Text safe in LaTeX (the special characters of names escaped)."""
    out = str(text)
    for char, repl in (("\\", r"\textbackslash{}"), ("&", r"\&"), ("%", r"\%"), ("$", r"\$")):
        out = out.replace(char, repl)
    for char in "#_{}":
        out = out.replace(char, "\\" + char)
    return out.replace("~", r"\textasciitilde{}").replace("^", r"\textasciicircum{}")


def _tex_p(p: float) -> str:
    return "$<$ .001" if p < 0.001 else no_zero(p, 3)


def _tex_table(caption: str, label: str, header: list[str], rows: list[list[str]]) -> list[str]:
    spec = "l" + "r" * (len(header) - 1)
    return [
        r"\begin{table}[t]",
        r"  \centering",
        f"  \\caption{{{caption}}}",
        f"  \\label{{{label}}}",
        f"  \\begin{{tabular}}{{{spec}}}",
        r"    \toprule",
        "    " + " & ".join(header) + r" \\",
        r"    \midrule",
        *["    " + " & ".join(row) + r" \\" for row in rows],
        r"    \bottomrule",
        r"  \end{tabular}",
        r"\end{table}",
        "",
    ]


def tables_tex(arbiters: Mapping[str, Any], anova: pd.DataFrame) -> str:
    """``tables.tex``: the fixed effects of every arbiter, and the ANOVA of every measure."""
    out = ["% fittsbench score: results tables (needs \\usepackage{booktabs})", ""]
    for group, entry in arbiters.items():
        rows = []
        for key, name in TEX_TERMS.items():
            c = entry.get(key)
            if not c or not _finite(c.get("estimate")):
                continue
            has_t = _finite(c.get("df")) and _finite(c.get("p_t"))
            rows.append(
                [
                    name,
                    f"{c['estimate']:.3f}",
                    f"{c['se']:.3f}",
                    stat(c["t"]) if _finite(c.get("t")) else "--",
                    dof(c["df"]) if has_t else "--",
                    _tex_p(c["p_t"]) if has_t else "--",
                ]
            )
        caption = (
            f"Adapted Fitts' law, {_tex(group)}: fixed effects (random effects: "
            f"{_tex(entry.get('random_effects', ''))}; t tests with Satterthwaite's df)."
        )
        header = ["Term", "Estimate", "SE", "$t$", "df", "$p$"]
        out += _tex_table(caption, f"tab:fitts-{slug_tex(group)}", header, rows)
    for (group, measure), block in anova.groupby(["arbiter", "measure"], sort=False):
        rows = [
            [
                _tex(r.effect).replace(":", r" $\times$ "),
                stat(r.F),
                dof(r.df_num),
                dof(r.df_den),
                _tex_p(r.p),
                no_zero(r.ges, 2) if _finite(r.ges) else "--",
            ]
            for r in block.itertuples()
            if _finite(r.F)
        ]
        caption = (
            f"Repeated-measures ANOVA of {_tex(measure)}, {_tex(group)} (df Greenhouse-Geisser "
            r"corrected where sphericity is rejected; $\eta^2_G$: generalized eta squared)."
        )
        header = ["Effect", "$F$", "$df_1$", "$df_2$", "$p$", r"$\eta^2_G$"]
        out += _tex_table(caption, f"tab:anova-{slug_tex(group)}-{slug_tex(measure)}", header, rows)
    return "\n".join(out)


def slug_tex(text: Any) -> str:
    """A LaTeX label part: letters, digits and hyphens."""
    return "".join(ch if ch.isalnum() else "-" for ch in str(text)).strip("-").lower() or "x"


def write_paper_tables(
    out_dir: Path, arbiters: Mapping[str, Any], anova: pd.DataFrame
) -> list[str]:
    """Write ``tables.tex`` and ``apa.txt`` into ``out_dir``; returns their names."""
    write_text_atomic(out_dir / "tables.tex", tables_tex(arbiters, anova))
    write_text_atomic(out_dir / "apa.txt", "\n".join(apa_lines(arbiters, anova)) + "\n")
    return ["tables.tex", "apa.txt"]
