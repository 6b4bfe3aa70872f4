"""``report.md`` and its PNG plots (MT against ID per gamma and arbiter; box plots per ring x gamma).

Figures are drawn with matplotlib's object API (:class:`matplotlib.figure.Figure`), so no
global backend is touched, and saved atomically into ``out_dir/plots/``; the report links them
relatively.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from fittsbench.core.errors import ResultsError
from fittsbench.core.io import write_text_atomic
from fittsbench.core.names import slug  # noqa: F401 - re-exported for the reports' file names
from fittsbench.report.apa import apa_lines
from fittsbench.report.figures import (
    RING_MARKERS,
    error_half_width,
    error_label,
    gamma_color,
    measure_label,
    save_figure_atomic,
)

PLOTS_DIR = "plots"
REPORT_NAME = "report.md"


def fmt(value: Any, digits: int = 3) -> str:
    """Compact number for tables; em dash for missing values."""
    if value is None:
        return "—"
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, int | np.integer):
        return str(int(value))
    try:
        number = float(value)
    except (TypeError, ValueError):
        return str(value)
    if not math.isfinite(number):
        return "—"
    if number != 0 and (abs(number) < 10 ** (-digits) or abs(number) >= 1e5):
        return f"{number:.{digits}g}" if abs(number) >= 1e5 else f"{number:.2e}"
    return f"{number:.{digits}f}"


def fmt_p(p: Any) -> str:
    """p-value as journals print it."""
    try:
        value = float(p)
    except (TypeError, ValueError):
        return "—"
    if not math.isfinite(value):
        return "—"
    return "< .001" if value < 0.001 else f"{value:.3f}"


def md_table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A GitHub-flavoured Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _ring_order(block: pd.DataFrame) -> list[str]:
    """Ring labels in order of (ID, radius, label)."""
    firsts = block.groupby("ring").agg(id_bits=("id_bits", "first"), radius=("radius_m", "first"))
    return sorted(
        firsts.index,
        key=lambda r: (
            float(firsts.loc[r, "id_bits"]),
            float(np.nan_to_num(float(firsts.loc[r, "radius"]))),
            r,
        ),
    )


def plot_mt_vs_id(
    means: pd.DataFrame,
    lines: pd.DataFrame,
    path: Path,
    measure: str,
    *,
    error_bars: str = "se",
    formats: Sequence[str] = ("png",),
) -> Path:
    """MT against ID: per-ring means (error bars over participants) and the Fitts line per gamma.

    One colour per gamma (the same in every plot), one marker per ring, so rings of equal ID
    (R0.06-W0.01 and R0.12-W0.02 in the study) are told apart, and they are set slightly apart
    along ID; a line style per arbiter.
    """
    figure = Figure(figsize=(6.8, 4.6))
    axes = figure.add_subplot()
    groups = sorted(means["group"].unique())
    rings = _ring_order(means)
    markers = {ring: RING_MARKERS[i % len(RING_MARKERS)] for i, ring in enumerate(rings)}
    ids = means.groupby("ring")["id_bits"].first()
    span = float(ids.max() - ids.min()) if len(ids) > 1 else 1.0
    offsets: dict[str, float] = {}
    for _, same in ids.groupby(ids.round(3)):
        for k, ring in enumerate(sorted(same.index, key=rings.index)):
            offsets[ring] = (k - (len(same) - 1) / 2) * 0.012 * span
    styles: list[Any] = ["-", "--", ":", "-."]
    for gi, group in enumerate(groups):
        block = means[means["group"] == group]
        for gamma in sorted(block["gamma"].unique()):
            sub = block[block["gamma"] == gamma]
            color = gamma_color(gamma)
            for ring, cell in sub.groupby("ring"):
                x = float(cell["id_bits"].iloc[0]) + offsets.get(str(ring), 0.0)
                axes.errorbar(
                    [x],
                    [float(cell[measure].mean())],
                    yerr=[error_half_width(cell[measure].to_numpy(), error_bars)],
                    fmt=markers[str(ring)],
                    color=color,
                    capsize=3,
                    alpha=0.9,
                )
            per_ring = sub.groupby("ring")["id_bits"].first()
            row = lines[(lines["arbiter"] == group) & np.isclose(lines["gamma"], gamma)]
            if len(row) and np.isfinite(row["b"].iloc[0]):
                xs = np.linspace(per_ring.min(), per_ring.max(), 20)
                axes.plot(
                    xs,
                    row["a"].iloc[0] + row["b"].iloc[0] * xs,
                    color=color,
                    linestyle=styles[gi % len(styles)],
                    linewidth=1.2,
                )
    handles = [
        Line2D([], [], color=gamma_color(g), linewidth=2.5, label=f"γ = {g:g}")
        for g in sorted(means["gamma"].unique())
    ]
    handles += [
        Line2D([], [], color="0.3", marker=markers[r], linestyle="none", label=r) for r in rings
    ]
    if len(groups) > 1:
        handles += [
            Line2D([], [], color="0.3", linestyle=styles[i % len(styles)], label=g)
            for i, g in enumerate(groups)
        ]
    handles.append(Line2D([], [], color="none", label=error_label(error_bars)))
    axes.set_xlabel("index of difficulty ID [bits]")
    axes.set_ylabel(measure_label(measure))
    axes.set_title("Movement time against ID (condition means over participants)")
    axes.grid(alpha=0.3)
    axes.legend(handles=handles, fontsize=7, loc="upper left")
    return save_figure_atomic(path, figure, formats=formats)


def plot_box(
    means: pd.DataFrame,
    group: str,
    measure: str,
    path: Path,
    *,
    formats: Sequence[str] = ("png",),
) -> Path:
    """Box plot of one measure per ring, one box per gamma level (as the study drew them), in
    the colours of :func:`~fittsbench.report.figures.gamma_color`."""
    block = means[means["group"] == group]
    rings = _ring_order(block)
    gammas = sorted(block["gamma"].unique())
    figure = Figure(figsize=(6.4, 4.2))
    axes = figure.add_subplot()
    width = 0.8 / max(len(gammas), 1)
    for ci, gamma in enumerate(gammas):
        data = [
            block[(block["ring"] == r) & (block["gamma"] == gamma)][measure].dropna().to_numpy()
            for r in rings
        ]
        positions = np.arange(len(rings)) + (ci - (len(gammas) - 1) / 2) * width
        parts = axes.boxplot(data, positions=positions, widths=width * 0.9, patch_artist=True)
        for box in parts["boxes"]:
            box.set_facecolor(gamma_color(gamma))
            box.set_alpha(0.7)
        axes.plot([], [], color=gamma_color(gamma), linewidth=6, alpha=0.7, label=f"γ = {gamma:g}")
    axes.set_xticks(np.arange(len(rings)))
    axes.set_xticklabels(rings, fontsize=8)
    axes.set_xlabel("ring (radius R [m], target width W [m])")
    axes.set_ylabel(measure_label(measure))
    axes.set_title(f"{measure} per ring and autonomy — {group} (participant means)")
    axes.grid(alpha=0.3, axis="y")
    axes.legend(fontsize=8)
    return save_figure_atomic(path, figure, formats=formats)


def _note(value: Any) -> str:
    """A table cell for a free-text note (empty for none)."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return ""
    return str(value).replace("|", "/")


def _coef_rows(group: str, entry: Mapping[str, Any]) -> list[list[str]]:
    rows = []
    for key, meaning in (
        ("a", "intercept [s]"),
        ("b1", "ID slope [s/bit]"),
        ("b2", "gamma effect [s]"),
        ("b3", "gamma x ID [s/bit]"),
    ):
        coef = entry.get(key)
        if coef is None:
            rows.append([group, key, meaning, "—", "—", "—", "—", "—", "—"])
        else:
            rows.append(
                [
                    group,
                    key,
                    meaning,
                    fmt(coef["estimate"]),
                    fmt(coef["se"]),
                    fmt(coef.get("t"), 2),
                    fmt(coef.get("df"), 1),
                    fmt_p(coef.get("p_t")),
                    f"[{fmt(coef['ci_low'])}, {fmt(coef['ci_high'])}]",
                ]
            )
    return rows


def build_report(
    *,
    title: str,
    preamble: str,
    source_note: str,
    first_movement: str,
    first_movement_note: str,
    coefficients: Mapping[str, Any],
    data_notes: Sequence[str] = (),
    not_computed: Sequence[str] = (),
    learning: pd.DataFrame | None = None,
    figure_note: str = "",
    fitts: pd.DataFrame,
    anova: pd.DataFrame,
    posthoc: pd.DataFrame,
    normality: pd.DataFrame,
    plots: Mapping[str, str],
    counts: Mapping[str, Any],
    warnings_list: Sequence[str],
) -> str:
    """Compose ``report.md`` from the computed tables (all paths relative to the report)."""
    out: list[str] = [f"# {title or 'fittsbench scoring report'}", ""]
    if preamble.strip():
        out += [preamble.rstrip(), ""]
    out += _data_section(
        source_note, first_movement, first_movement_note, data_notes, counts, warnings_list
    )
    out += _fixed_effects_section(coefficients)
    out += _information_criteria(coefficients)
    out += _random_effects_table(coefficients)
    out += _fit_summary(coefficients)
    out += _fitts_lines_section(fitts, plots, figure_note)
    out += _effective_id_section(coefficients)
    out += _anova_section(anova, not_computed)
    out += _normality_and_posthoc(normality, posthoc)
    out += _box_plots(plots)
    out += _learning_section(learning, coefficients)
    out += _iso_section(coefficients)
    out += _measures_section(coefficients)
    out += [
        (
            "Files: `coefficients.json`, `fitts.csv`, `means.csv`, `anova.csv`, `posthoc.csv`, "
            "`normality.csv`."
        ),
        "",
    ]
    return "\n".join(out)


def _data_section(
    source_note: str,
    first_movement: str,
    first_movement_note: str,
    data_notes: Sequence[str],
    counts: Mapping[str, Any],
    warnings_list: Sequence[str],
) -> list[str]:
    """The data read, the first-movement rule, the counts and the warnings."""
    out: list[str] = []
    rule = (
        "first movement of each trial **excluded** (rows flagged `excluded`)"
        if first_movement == "exclude"
        else "**all movements included** (first movement of each trial kept)"
    )
    out += ["## Data", "", f"- Source: {source_note}" if source_note else "- Source: reaches table"]
    out += [f"- First-movement rule: {rule}."]
    if first_movement_note:
        out += [f"- Note: {first_movement_note}"]
    out += [f"- {line}" for line in data_notes]
    out += [
        (
            f"- Rows read: {counts['n_rows_in']}; rows scored: {counts['n_rows_used']}; "
            f"failed trials dropped: {counts['n_failed_trials']}."
        ),
        "- Every statistic below is computed on participant x condition means.",
    ]
    for warning in warnings_list:
        out += [f"- Warning: {warning}"]
    out += [""]
    return out


def _fixed_effects_section(coefficients: Mapping[str, Any]) -> list[str]:
    """The adapted Fitts' law's fixed effects per arbiter."""
    out: list[str] = []
    out += [
        "## Adapted Fitts' law",
        "",
        (
            "MT = a + b1·ID + b2·γ + b3·γ·ID, linear mixed model "
            "(REML), random effects per participant as listed; t tests with Satterthwaite's "
            "degrees of freedom (as R's lmerTest; Kenward-Roger's are not computed), Wald 95 % "
            "intervals (`fixed_effects.csv`)."
        ),
        "",
    ]
    rows = []
    for group, entry in coefficients.items():
        rows += _coef_rows(group, entry)
    out += [
        md_table(
            ["arbiter", "term", "meaning", "estimate", "SE", "t", "df", "p", "95 % CI (Wald)"],
            rows,
        ),
        "",
    ]
    sentences = apa_lines(coefficients, pd.DataFrame())
    if sentences:
        out += ["In APA style (`apa.txt`, `tables.tex`):", ""]
        out += [f"- {line}" for line in sentences] + [""]
    return out


def _information_criteria(coefficients: Mapping[str, Any]) -> list[str]:
    """Log-likelihoods, AIC and BIC of each arbiter's model."""
    out: list[str] = []
    out += [
        md_table(
            ["arbiter", "logLik (REML)", "AIC", "BIC", "logLik (ML)", "AIC (ML)", "BIC (ML)", "df"],
            [
                [
                    group,
                    fmt(entry.get("loglik"), 2),
                    fmt(entry.get("aic"), 2),
                    fmt(entry.get("bic"), 2),
                    fmt(entry.get("loglik_ml"), 2),
                    fmt(entry.get("aic_ml"), 2),
                    fmt(entry.get("bic_ml"), 2),
                    entry.get("df_method", ""),
                ]
                for group, entry in coefficients.items()
            ],
        ),
        "",
        (
            "AIC = −2 logLik + 2k, BIC = −2 logLik + k ln(n) with k fixed effects + covariance "
            "parameters + residual variance (lme4's convention); compare models that differ in "
            "their fixed effects on the ML columns."
        ),
        "",
    ]
    return out


def _random_effects_table(coefficients: Mapping[str, Any]) -> list[str]:
    """The random effects per participant."""
    out: list[str] = []
    re_rows = []
    for group, entry in coefficients.items():
        cov = entry.get("random_effects_cov") or {}
        sd = entry.get("random_effects_sd") or {}
        corr = entry.get("random_effects_corr") or {}
        names = list(cov)
        for a in names:
            others = ", ".join(f"{b} {fmt(corr[a][b], 2)}" for b in names if b != a)
            re_rows.append([group, a, fmt(cov[a][a], 5), fmt(sd.get(a), 4), others or "—"])
        residual = entry.get("residual_variance")
        if residual is not None:
            re_rows.append(
                [group, "residual", fmt(residual, 5), fmt(math.sqrt(max(residual, 0.0)), 4), "—"]
            )
    if re_rows:
        out += [
            "Random effects per participant (`random_effects.csv`):",
            "",
            md_table(["arbiter", "term", "variance", "SD", "correlations"], re_rows),
            "",
        ]
    return out


def _fit_summary(coefficients: Mapping[str, Any]) -> list[str]:
    """The random effects used, convergence, R² and the structures rejected."""
    out: list[str] = []
    fit_rows = []
    for group, entry in coefficients.items():
        tried = "; ".join(
            f"{t['structure']}: {t['problem']}"
            for t in entry["random_effects_tried"]
            if t["problem"]
        )
        asked = entry.get("random_effects_asked") or ""
        fit_rows.append(
            [
                group,
                entry["random_effects"]
                + (" (chosen automatically)" if asked == "auto" else f" (asked: {asked})")
                * bool(asked),
                fmt(entry["converged"]),
                fmt(entry["r2_ols"]),
                fmt(entry["r2_marginal"]),
                fmt(entry["r2_conditional"]),
                entry["n_participants"],
                entry["n_observations"],
                tried or "—",
            ]
        )
    out += [
        md_table(
            [
                "arbiter",
                "random effects used",
                "converged",
                "R² (OLS)",
                "R² marginal",
                "R² conditional",
                "participants",
                "observations",
                "richer structures rejected",
            ],
            fit_rows,
        ),
        "",
        (
            "R² (OLS): OLS fit of the same fixed-effects formula. Marginal / conditional: "
            "Nakagawa & Schielzeth (fixed effects / fixed + random effects)."
        ),
        "",
    ]
    for group, entry in coefficients.items():
        if entry.get("model_note"):
            out += [f"- {group}: {entry['model_note']}."]
    out += [""]
    return out


def _fitts_lines_section(
    fitts: pd.DataFrame, plots: Mapping[str, str], figure_note: str
) -> list[str]:
    """The Fitts line per autonomy level, and the MT-against-ID plot."""
    out: list[str] = []
    out += [
        "## Fitts line per autonomy level",
        "",
        "MT = a + b·ID fitted to the per-ring means over participants.",
        "",
    ]
    out += [
        md_table(
            ["arbiter", "γ", "a [s]", "b [s/bit]", "r²", "points"],
            [
                [r.arbiter, f"{r.gamma:g}", fmt(r.a), fmt(r.b), fmt(r.r2), r.n_points]
                for r in fitts.itertuples()
            ],
        ),
        "",
    ]
    if "mt_vs_id" in plots:
        out += [f"![MT against ID]({plots['mt_vs_id']})", ""]
        if figure_note:
            out += [figure_note, ""]
    return out


def _effective_id_section(coefficients: Mapping[str, Any]) -> list[str]:
    """The effective ID under assistance."""
    out: list[str] = []
    out += [
        "## Effective ID under assistance",
        "",
        "MT of each condition inverted through the participant's own γ = 0 Fitts line.",
        "",
    ]
    eff_rows = []
    for group, entry in coefficients.items():
        for gamma, value in (entry.get("effective_id_bits") or {}).items():
            eff_rows.append([group, gamma, fmt(value), fmt(entry["mean_mt_by_gamma_s"].get(gamma))])
    out += [md_table(["arbiter", "γ", "mean effective ID [bits]", "mean MT [s]"], eff_rows), ""]
    return out


def _anova_section(anova: pd.DataFrame, not_computed: Sequence[str]) -> list[str]:
    """The repeated-measures ANOVA."""
    out: list[str] = []
    out += [
        "## Repeated-measures ANOVA (ring × γ)",
        "",
        (
            "Greenhouse-Geisser correction where Mauchly's test rejects sphericity (p < .05); "
            "df are those used for p; ges = generalized eta squared."
        ),
        "",
    ]
    if not_computed:
        out += ["Not analysed:", ""] + [f"- {line}" for line in not_computed] + [""]
    if anova.empty:
        out += [
            (
                "No ANOVA: fewer than two levels of both factors, or fewer than two complete "
                "participants."
            ),
            "",
        ]
    else:
        out += [
            md_table(
                ["arbiter", "measure", "effect", "df", "F", "p", "ges", "GG corrected", "note"],
                [
                    [
                        r.arbiter,
                        r.measure,
                        r.effect,
                        f"{fmt(r.df_num, 2)}, {fmt(r.df_den, 2)}",
                        fmt(r.F, 2),
                        fmt_p(r.p),
                        fmt(r.ges),
                        fmt(bool(r.corrected)),
                        _note(getattr(r, "note", "")),
                    ]
                    for r in anova.itertuples()
                ],
            ),
            "",
        ]
        sentences = apa_lines({}, anova)
        if sentences:
            out += ["In APA style (`apa.txt`, `tables.tex`):", ""]
            out += [f"- {line}" for line in sentences] + [""]
        out += _anova_details(anova)
    return out


def _anova_details(anova: pd.DataFrame) -> list[str]:
    """The ANOVA's sums of squares, sphericity and both corrections (``anova.csv``)."""
    return [
        (
            "Sums of squares, sphericity and both corrections (`anova.csv`; column names as "
            "pingouin's, their rstatix names in docs/scoring.md):"
        ),
        "",
        md_table(
            [
                "arbiter",
                "measure",
                "effect",
                "SS",
                "SS error",
                "MS",
                "df (unc.)",
                "p (unc.)",
                "Mauchly W",
                "Mauchly p",
                "ε GG",
                "p GG",
                "ε HF",
                "p HF",
            ],
            [
                [
                    r.arbiter,
                    r.measure,
                    r.effect,
                    fmt(r.SS, 4),
                    fmt(r.SS_error, 4),
                    fmt(r.MS, 4),
                    f"{fmt(r.ddof1)}, {fmt(r.ddof2)}",
                    fmt_p(r.p_unc),
                    fmt(r.W_spher),
                    fmt_p(r.sphericity_p),
                    fmt(r.epsilon),
                    fmt_p(r.p_GG_corr),
                    fmt(r.eps_HF),
                    fmt_p(r.p_HF_corr),
                ]
                for r in anova.itertuples()
            ],
        ),
        "",
    ]


def _normality_and_posthoc(normality: pd.DataFrame, posthoc: pd.DataFrame) -> list[str]:
    """The normality checks and the post-hoc tests."""
    out: list[str] = []
    if not normality.empty:
        rejected = normality[normality["normal"].map(lambda v: v is False or v is np.False_)]
        out += [
            (
                f"Shapiro-Wilk per ring × γ cell: {len(rejected)} of {len(normality)} cells reject "
                "normality at .05 (`normality.csv`)."
            ),
            "",
        ]
    if not posthoc.empty:
        significant = posthoc[posthoc["p_holm"] < 0.05]
        out += [
            "### Post-hoc tests",
            "",
            (
                f"Paired t-tests of each factor's levels within each level of the other, "
                f"Holm-corrected within that level: {len(significant)} of {len(posthoc)} "
                "comparisons significant at .05 (`posthoc.csv`); d_z = mean difference / SD of "
                "the differences."
            ),
            "",
            md_table(
                ["arbiter", "measure", "pair", "within", "n", "mean diff", "t (df)", "p", "p Holm"]
                + ["d_z", "note"],
                [
                    [
                        r.arbiter,
                        r.measure,
                        f"{r.factor} {r.a} vs {r.b}",
                        f"{r.within} {r.level}",
                        r.n,
                        fmt(r.mean_diff, 4),
                        f"{fmt(r.t, 2)} ({r.df})",
                        fmt_p(r.p_unc),
                        fmt_p(r.p_holm),
                        fmt(r.cohen_dz, 2),
                        _note(getattr(r, "note", "")),
                    ]
                    for r in posthoc.itertuples()
                ],
            ),
            "",
        ]
    return out


def _box_plots(plots: Mapping[str, str]) -> list[str]:
    """The box plots' links."""
    out: list[str] = []
    box_links = [(k, v) for k, v in plots.items() if k.startswith("box:")]
    for key, link in box_links:
        out += [f"![{key[4:]}]({link})", ""]
    return out


def _learning_section(learning: pd.DataFrame | None, coefficients: Mapping[str, Any]) -> list[str]:
    """Learning across blocks."""
    out: list[str] = []
    if learning is not None and not learning.empty:
        out += [
            "## Learning across blocks",
            "",
            (
                "Movement time per block, each taken relative to its ring × γ cell (conditions "
                "need not be spread evenly over blocks), mean ± SE over participants; the trend "
                "is the mean of each participant's slope over block positions (t-test against 0; "
                "negative: faster with practice). `learning.csv`."
            ),
            "",
            md_table(
                ["arbiter", "block", "participants", "rows", "MT [s]", "SE [s]"],
                [
                    [r.arbiter, r.block, r.n_participants, r.n_rows, fmt(r.mean_mt_s), fmt(r.se_s)]
                    for r in learning.itertuples()
                ],
            ),
            "",
        ]
        for group, entry in coefficients.items():
            trend = entry.get("learning")
            if not trend:
                continue
            if trend.get("note"):
                out += [f"- {group}: no trend tested — {trend['note']}."]
            else:
                out += [
                    f"- {group}: {fmt(trend['slope_s_per_block'], 4)} s per block "
                    f"(SE {fmt(trend['se'], 4)}), t({fmt(trend['df'], 0)}) = "
                    f"{fmt(trend['t'], 2)}, p = {fmt_p(trend['p'])}, "
                    f"{trend['n_participants']} participants."
                ]
        out += [""]
    return out


def _iso_section(coefficients: Mapping[str, Any]) -> list[str]:
    """ISO 9241-411 throughput per arbiter."""
    out: list[str] = []
    out += ["## ISO 9241-411 throughput", ""]
    for group, entry in coefficients.items():
        if entry.get("throughput_bps") is None:
            out += [f"- {group}: not computed — {entry.get('throughput_note', '')}."]
        else:
            out += [
                (
                    f"- {group}: TPe = {fmt(entry['throughput_bps'])} bits/s (mean of means), "
                    f"IDe = {fmt(entry['iso_effective_id_bits'])} bits, "
                    f"We = {fmt(entry['effective_width_m'], 4)} m, "
                    f"error rate = {fmt(entry['error_rate'])}."
                )
            ]
    out += [""]
    return out


def _measures_section(coefficients: Mapping[str, Any]) -> list[str]:
    """The movement and trial measures of the table (:mod:`fittsbench.analysis.measures`),
    under each one's ``section`` heading: each described, and their means per arbiter and
    gamma."""
    from fittsbench.analysis.measures import MEASURES

    sections: dict[str, list[Any]] = {}
    for m in MEASURES.of_level("movement", "trial"):
        sections.setdefault(m.section, []).append(m)
    out: list[str] = []
    for title, listed in sections.items():
        rows = []
        for group, entry in coefficients.items():
            effort = entry.get("effort") or {}
            for m in listed:
                for gamma, value in (effort.get(m.name) or {}).items():
                    rows.append([group, m.name, gamma, fmt(value, 4)])
        if not rows:
            continue
        shown = {r[1] for r in rows}
        legend = [f"- `{m.name}` [{m.unit}]: {m.description}" for m in listed if m.name in shown]
        out += [
            f"## {title}",
            "",
            "Per γ, the mean over condition means of each measure:",
            "",
            *legend,
            "",
            md_table(["arbiter", "measure", "γ", "mean"], rows),
            "",
        ]
    return out


def append_section(out_dir: Path | str, markdown: str) -> Path:
    """Append a Markdown section to ``out_dir/report.md`` atomically.

    Raises:
        ResultsError: There is no report to append to.
    """
    path = Path(out_dir) / REPORT_NAME
    if not path.is_file():
        raise ResultsError(f"{path}: no report to append to; score the results first")
    text = path.read_text(encoding="utf-8").rstrip("\n")
    return write_text_atomic(path, text + "\n\n" + markdown.strip("\n") + "\n")
