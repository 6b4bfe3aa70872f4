"""The comparison section of a report: arbiters against a reference, or a simulation beside data.

Written by ``fittsbench compare ... --out DIR`` (a report of its own) and by a run with several
arbiters (a section appended to the run's ``report.md``). Plots: MT against ID per arbiter,
one panel per gamma level, with the verdict model's lines; the paired differences per cell;
for data, the simulated beside the real cell means. Each arbiter keeps one colour in every
plot (the reference first).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from fittsbench.analysis.verdicts import RANKING_HEADER, TERM_UNITS, Verdict
from fittsbench.core.io import write_csv_atomic, write_text_atomic
from fittsbench.report.figures import (
    parse_figure_formats,
    render_figures,
    ring_styles,
    save_figure_atomic,
    write_rendered,
)
from fittsbench.report.markdown import PLOTS_DIR, REPORT_NAME, append_section, fmt, fmt_p, md_table

#: One colour per arbiter, in the verdict's order (the reference first); data in black.
PALETTE = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf")
DATA_COLOUR = "#222222"


def arbiter_colours(arbiters: Sequence[str]) -> dict[str, str]:
    """The colour of each arbiter, stable for a given order."""
    return {a: PALETTE[i % len(PALETTE)] for i, a in enumerate(arbiters)}


def _cell_stats(block: pd.DataFrame) -> pd.DataFrame:
    out = block.groupby(["ring"]).agg(
        id_bits=("id_bits", "first"),
        mean=("mt_s", "mean"),
        sd=("mt_s", lambda s: s.std(ddof=1) if len(s) > 1 else 0.0),
        n=("mt_s", "size"),
    )
    out["ci"] = 1.96 * out["sd"] / np.sqrt(out["n"])
    return out.sort_values("id_bits")


def _panels(n: int) -> tuple[Figure, list[Any]]:
    figure = Figure(figsize=(max(4.2 * n, 5.0), 4.0))
    axes = [figure.add_subplot(1, n, i + 1) for i in range(n)]
    return figure, axes


def _ring_errorbars(ax: Any, x: Any, y: Any, yerr: Any, rings: Any, style: dict, **kw: Any):
    """One error bar per ring, in the ring's marker at its offset (equal-ID rings apart)."""
    markers, offsets = style["markers"], style["offsets"]
    yerr = np.asarray(yerr, dtype=float)
    yerr = np.vstack([yerr, yerr]) if yerr.ndim == 1 else yerr  # (2, n): below, above
    for k, ring in enumerate(rings):
        err = yerr[:, k : k + 1]
        ax.errorbar(
            [float(x[k]) + offsets.get(str(ring), 0.0)],
            [float(y[k])],
            yerr=err,
            fmt=markers.get(str(ring), "o"),
            capsize=3,
            markersize=4,
            **kw,
        )


def _ring_legend(ax: Any, style: dict, extra: Sequence[Any] = ()) -> None:
    """The arbiters' (or series') handles, then one marker per ring."""
    from matplotlib.lines import Line2D

    handles = list(extra) + [
        Line2D([], [], color="0.3", marker=mk, linestyle="none", label=ring)
        for ring, mk in style["markers"].items()
    ]
    ax.legend(handles=handles, fontsize=7)


def _style(frame: pd.DataFrame) -> dict:
    markers, offsets = ring_styles(frame)
    return {"markers": markers, "offsets": offsets}


def plot_mt_vs_id_by_gamma(
    verdict: Verdict, means: pd.DataFrame, path: Path, formats: Sequence[str] = ("png",)
) -> Path:
    """MT against ID per arbiter, one panel per gamma: cell means +- 95 % CI (one marker per
    ring, equal-ID rings set apart) and model lines."""
    from matplotlib.lines import Line2D

    colours = arbiter_colours(verdict.arbiters)
    coefs = verdict.coefficients.set_index(["arbiter", "term"])["estimate"]
    figure, axes = _panels(len(verdict.gammas))
    ids = np.linspace(min(verdict.ids), max(verdict.ids), 20)
    offsets = np.linspace(-0.01, 0.01, len(verdict.arbiters))
    style = _style(means)
    for ax, gamma in zip(axes, verdict.gammas, strict=True):
        for j, arbiter in enumerate(verdict.arbiters):
            block = means[(means["arbiter"] == arbiter) & np.isclose(means["gamma"], gamma)]
            if block.empty:
                continue
            st = _cell_stats(block)
            x = (st["id_bits"] + offsets[j]).to_numpy()
            _ring_errorbars(
                ax,
                x,
                st["mean"].to_numpy(),
                st["ci"].to_numpy(),
                st.index,
                style,
                color=colours[arbiter],
            )

            def c(term: str, arbiter: str = arbiter) -> float:
                return float(coefs.get((arbiter, term), 0.0))

            line = c("a") + c("b1") * ids + c("b2") * gamma + c("b3") * gamma * ids
            ax.plot(ids, line, color=colours[arbiter], linewidth=1.2)
        ax.set_title(f"γ = {gamma:g}")
        ax.set_xlabel("ID [bits]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("movement time [s]")
    arbiter_lines = [Line2D([], [], color=colours[a], label=a) for a in verdict.arbiters]
    _ring_legend(axes[0], style, arbiter_lines)
    figure.suptitle("MT against ID per arbiter (points: cell means ± 95 % CI; lines: one model)")
    return save_figure_atomic(path, figure, formats=formats)


def plot_cell_differences(verdict: Verdict, path: Path, formats: Sequence[str] = ("png",)) -> Path:
    """Paired MT differences from the reference per cell, one panel per gamma (one marker
    per ring, equal-ID rings set apart)."""
    from matplotlib.lines import Line2D

    colours = arbiter_colours(verdict.arbiters)
    figure, axes = _panels(len(verdict.gammas))
    others = verdict.arbiters[1:]
    offsets = np.linspace(-0.01, 0.01, max(len(others), 1))
    style = _style(verdict.cells)
    for ax, gamma in zip(axes, verdict.gammas, strict=True):
        ax.axhline(0.0, color="#888888", linewidth=0.8)
        for j, arbiter in enumerate(others):
            cells = verdict.cells
            block = cells[(cells["arbiter"] == arbiter) & np.isclose(cells["gamma"], gamma)]
            if block.empty:
                continue
            low = (block["diff"] - block["ci_low"]).fillna(0.0).to_numpy()
            high = (block["ci_high"] - block["diff"]).fillna(0.0).to_numpy()
            x = (block["id_bits"] + offsets[j]).to_numpy()
            _ring_errorbars(
                ax,
                x,
                block["diff"].to_numpy(),
                np.vstack([low, high]),
                block["ring"].tolist(),
                style,
                color=colours[arbiter],
            )
        ax.set_title(f"γ = {gamma:g}")
        ax.set_xlabel("ID [bits]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("MT difference [s]")
    if others:
        lines = [
            Line2D([], [], color=colours[a], label=f"{a} − {verdict.reference}") for a in others
        ]
        _ring_legend(axes[0], style, lines)
    figure.suptitle("Paired MT differences per ring × γ cell (95 % t intervals)")
    return save_figure_atomic(path, figure, formats=formats)


def verdict_markdown(verdict: Verdict, plots: dict[str, str], level: int = 2) -> str:
    """The comparison section (Markdown) of a verdict; ``plots`` maps names to relative links."""
    h = "#" * level
    out = [
        f"{h} Arbiter comparison",
        "",
        (
            f"Model: {verdict.model_text()}; reference **{verdict.reference}**. t 95 % "
            "intervals; d_z effect sizes (paired mean / SD); Holm-adjusted p over every "
            "difference and mean-MT difference (and, separately, over the cells)."
        ),
        "",
    ]
    if verdict.fit_attempts:
        out += ["Fits tried: " + "; ".join(verdict.fit_attempts), ""]
    out += _trials_section(verdict, h)
    out += [f"- {line}" for line in verdict.precision_lines()]
    out += [f"- Note: {n}" for n in verdict.notes]
    out += [""]
    if "mt_vs_id" in plots:
        out += [f"![MT against ID per arbiter and γ]({plots['mt_vs_id']})", ""]
    out += _differences_section(verdict, h)
    out += _measures_section(verdict, h)
    out += _ranking_section(verdict, h)
    out += _cells_section(verdict, h, plots)
    return "\n".join(out)


def _trials_section(verdict: Verdict, h: str) -> list[str]:
    outcome_rows = verdict.outcome_rows(fmt_p)
    if not outcome_rows:
        return []
    header = [
        "arbiter",
        "run",
        "succeeded",
        "failed",
        "failure kinds",
        "failed only here vs only in the reference (McNemar exact)",
    ]
    out = [f"{h}# Trials: successes and failures", "", md_table(header, outcome_rows), ""]
    failing = verdict.failing_cell_rows()
    if failing:
        out += [md_table(["arbiter", "ring", "γ", "run", "failed", "kinds"], failing), ""]
    return out


def _difference_cells(arbiter: str, what: str, est: float, low: float, high: float, r: Any) -> list:
    return [
        arbiter,
        what,
        fmt(est),
        f"[{fmt(low)}, {fmt(high)}]",
        fmt(r.effect_size, 2),
        fmt_p(r.p),
        fmt_p(r.p_holm),
        fmt(r.mdd),
        _tost(r.p_tost),
    ]


def _differences_section(verdict: Verdict, h: str) -> list[str]:
    rows = [
        _difference_cells(
            r.arbiter, f"Δ{r.term} [{TERM_UNITS[r.term]}]", r.estimate, r.ci_low, r.ci_high, r
        )
        for r in verdict.differences.itertuples()
    ]
    rows += [
        _difference_cells(r.arbiter, "Δ mean MT [s]", r.diff, r.diff_ci_low, r.diff_ci_high, r)
        for r in verdict.mean_mt.itertuples()
        if r.arbiter != verdict.reference
    ]
    header = [
        "arbiter",
        "difference",
        "estimate",
        "95 % CI",
        "d_z",
        "p",
        "p (Holm)",
        "MDD (80 %)",
        "TOST",
    ]
    return [
        f"{h}# Differences from {verdict.reference}",
        "",
        md_table(header, rows),
        "",
        "MDD: the smallest difference this run detects at 80 % power, (t.975 + t.8) × SE.",
        "",
    ]


def _ranking_section(verdict: Verdict, h: str) -> list[str]:
    rows = [
        [
            int(r.rank),
            r.arbiter,
            int(r.failed_cells),
            fmt(r.mean_mt_s),
            f"[{fmt(r.ci_low)}, {fmt(r.ci_high)}]",
            fmt(r.p_best),
            fmt(r.mean_rank, 2),
            f"{int(r.rank_low)}–{int(r.rank_high)}",
        ]
        for r in verdict.ranking.itertuples()
    ]
    out = [
        f"{h}# Ranking",
        "",
        (
            "Fewer failed cells first, then lower mean MT over the design's cells; uncertainty "
            f"from {verdict.options.bootstrap} bootstrap resamples of the participants. An "
            "arbiter that failed more is never ranked ahead on time."
        ),
        "",
        md_table(RANKING_HEADER, rows),
        "",
    ]
    if len(verdict.gammas) > 1:
        by_gamma = [
            [f"{r.gamma:g}", r.best, fmt(r.p_best), r.order]
            for r in verdict.ranking_by_gamma.itertuples()
        ]
        out += [md_table(["γ", "best", "P(best)", "order (mean MT)"], by_gamma), ""]
    return out


def _cells_section(verdict: Verdict, h: str, plots: dict[str, str]) -> list[str]:
    out = [f"{h}# Paired contrasts per ring × γ cell", ""]
    if "cells" in plots:
        out += [f"![Paired MT differences per cell]({plots['cells']})", ""]
    header = [
        "arbiter",
        "ring",
        "γ",
        "n",
        "reference MT [s]",
        "MT [s]",
        "Δ [s]",
        "95 % CI",
        "p (Holm)",
        "TOST",
    ]
    rows = [
        [
            r.arbiter,
            r.ring,
            f"{r.gamma:g}",
            int(r.n),
            fmt(r.ref_mt_s),
            fmt(r.mt_s),
            fmt(r.diff),
            f"[{fmt(r.ci_low)}, {fmt(r.ci_high)}]",
            fmt_p(r.p_holm),
            _tost(r.p_tost),
        ]
        for r in verdict.cells.itertuples()
    ]
    return out + [
        md_table(header, rows),
        "",
        "Files: `verdict.json`, `verdict_differences.csv`, `verdict_cells.csv`, "
        "`verdict_ranking.csv`, `verdict_outcomes.csv`, `verdict_measures.csv`.",
        "",
    ]


def _measures_section(verdict: Verdict, h: str) -> list[str]:
    """The shared-control measures beside time (empty without trajectories)."""
    if not len(verdict.measures):
        return []
    rows = verdict.measure_rows(fmt, fmt_p)
    return [
        f"{h}# Shared-control measures",
        "",
        "Per movement of the succeeded trials: path efficiency of the TCP (straight line / "
        "path), the operator's command path length and mean speed (effort), the robot's mean "
        "share of the blend, the mean distance between the operator's and the robot's commands "
        "(disagreement). Differences paired by participant, t 95 % CI, Holm over the table.",
        "",
        md_table(
            ["arbiter", "measure", "mean", "Δ", "95 % CI", "d_z", "p (Holm)"],
            rows,
        ),
        "",
    ]


def _tost(p: Any) -> str:
    try:
        v = float(p)
    except (TypeError, ValueError):
        return "—"
    if not np.isfinite(v):
        return "—"
    return f"{'equivalent' if v < 0.05 else 'not shown'} ({fmt_p(v)})"


def _verdict_plots(
    out_dir: Path, verdict: Verdict, means: pd.DataFrame, formats: Sequence[str] = ("png",)
) -> dict[str, str]:
    plot_dir = out_dir / PLOTS_DIR
    plot_mt_vs_id_by_gamma(verdict, means, plot_dir / "comparison_mt_vs_id.png", formats)
    plots = {"mt_vs_id": f"{PLOTS_DIR}/comparison_mt_vs_id.png"}
    if len(verdict.cells):
        plot_cell_differences(verdict, plot_dir / "comparison_cells.png", formats)
        plots["cells"] = f"{PLOTS_DIR}/comparison_cells.png"
    return plots


def write_verdict_files(
    out_dir: Path,
    verdict: Verdict,
    means: pd.DataFrame,
    rendered: tuple[dict[str, str], list[tuple[Path, bytes]]] | None = None,
    formats: Sequence[str] = ("png",),
) -> dict[str, str]:
    """``verdict.json``, the CSV tables and the plots; returns the plots' relative links.

    ``rendered``: the plots already drawn (the links and files of
    :func:`~fittsbench.report.figures.render_figures`), written as they are.
    """
    write_text_atomic(out_dir / "verdict.json", verdict.to_json() + "\n")
    write_csv_atomic(out_dir / "verdict_differences.csv", verdict.differences)
    write_csv_atomic(out_dir / "verdict_cells.csv", verdict.cells)
    write_csv_atomic(out_dir / "verdict_ranking.csv", verdict.ranking)
    write_csv_atomic(out_dir / "verdict_outcomes.csv", verdict.outcomes)
    write_csv_atomic(out_dir / "verdict_measures.csv", verdict.measures)
    if rendered is None:
        return _verdict_plots(out_dir, verdict, means, formats)
    plots, files = rendered
    write_rendered(files)
    return plots


def append_run_comparison(out_dir: Path, verdict: Verdict, means: pd.DataFrame) -> Path:
    """Add the comparison section and its files to a scored run folder with several arbiters."""
    plots = write_verdict_files(out_dir, verdict, means)
    return append_section(out_dir, verdict_markdown(verdict, plots))


def plot_data_cells(result: Any, path: Path, formats: Sequence[str] = ("png",)) -> Path:
    """Simulated beside real cell means (+- 95 % CI) against ID, one panel per gamma (one
    marker per ring, equal-ID rings set apart; the data in black, each arbiter in its colour)."""
    from matplotlib.lines import Line2D

    cells = result.cells
    gammas = sorted(cells["gamma"].unique())
    arbiters = list(dict.fromkeys(cells["arbiter"]))
    colours = arbiter_colours(arbiters)
    figure, axes = _panels(len(gammas))
    style = _style(cells)
    for ax, gamma in zip(axes, gammas, strict=True):
        block = cells[np.isclose(cells["gamma"], gamma)]
        real = block.drop_duplicates("ring").sort_values("id_bits")
        err = np.vstack(
            [real["data_mt_s"] - real["data_ci_low"], real["data_ci_high"] - real["data_mt_s"]]
        )
        x = (real["id_bits"] - 0.008).to_numpy()
        _ring_errorbars(
            ax,
            x,
            real["data_mt_s"].to_numpy(),
            err,
            real["ring"].tolist(),
            style,
            color=DATA_COLOUR,
        )
        for arbiter in arbiters:
            sim = block[block["arbiter"] == arbiter].sort_values("id_bits")
            err = np.vstack(
                [sim["sim_mt_s"] - sim["sim_ci_low"], sim["sim_ci_high"] - sim["sim_mt_s"]]
            )
            x = (sim["id_bits"] + 0.008).to_numpy()
            _ring_errorbars(
                ax,
                x,
                sim["sim_mt_s"].to_numpy(),
                err,
                sim["ring"].tolist(),
                style,
                color=colours[arbiter],
                markerfacecolor="white",
            )
        ax.set_title(f"γ = {gamma:g}")
        ax.set_xlabel("ID [bits]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("movement time [s]")
    series = [Line2D([], [], color=DATA_COLOUR, label=f"data ({result.data}, filled)")]
    series += [Line2D([], [], color=colours[a], label=f"simulated {a} (open)") for a in arbiters]
    _ring_legend(axes[0], style, series)
    figure.suptitle("Simulation beside the data: cell means ± 95 % CI")
    return save_figure_atomic(path, figure, formats=formats)


def data_markdown(result: Any, plots: dict[str, str], level: int = 2) -> str:
    """The simulation-vs-data section (Markdown)."""
    h = "#" * level
    out = [
        f"{h} Simulation beside the data",
        "",
        (
            f"Run `{result.run}` beside `{result.data}`, first movement {result.first_movement} "
            "on both sides; rings matched by radius and width; 95 % t intervals over "
            "participants; differences simulated − real with Welch intervals."
        ),
        "",
    ]
    for r in result.summary.itertuples():
        out.append(
            f"- {r.arbiter} vs {r.data_group}: mean absolute error {fmt(r.mae_s)} s "
            f"({fmt(r.mape * 100, 1)} %) over {int(r.n_cells)} cells; {int(r.n_cells_outside)} "
            f"cell(s) whose interval excludes 0; {int(r.sim_participants)} simulated vs "
            f"{int(r.data_participants)} real participants."
        )
    out += [f"- Note: {n}" for n in result.notes] + [""]
    if "cells" in plots:
        out += [f"![Simulated beside real cell means]({plots['cells']})", ""]
    return "\n".join([*out, *_data_tables(result, h)])


_DATA_CELL_HEADER = [
    "arbiter",
    "ring",
    "γ",
    "simulated [s]",
    "95 % CI",
    "real [s]",
    "95 % CI",
    "Δ [s]",
    "Δ 95 % CI",
    "rel.",
]
_DATA_COEFFICIENT_HEADER = [
    "arbiter",
    "term",
    "simulated",
    "95 % CI",
    "real",
    "95 % CI",
    "Δ",
    "Δ 95 % CI",
    "p",
    "random effects (sim / real)",
]


def _data_tables(result: Any, h: str) -> list[str]:
    """The cells and coefficients of a simulation beside data, as Markdown tables."""
    cells = [
        [
            r.arbiter,
            r.ring,
            f"{r.gamma:g}",
            fmt(r.sim_mt_s),
            f"[{fmt(r.sim_ci_low)}, {fmt(r.sim_ci_high)}]",
            fmt(r.data_mt_s),
            f"[{fmt(r.data_ci_low)}, {fmt(r.data_ci_high)}]",
            fmt(r.diff),
            f"[{fmt(r.diff_ci_low)}, {fmt(r.diff_ci_high)}]",
            f"{r.rel_error * 100:+.1f} %",
        ]
        for r in result.cells.itertuples()
    ]
    coefficients = [
        [
            r.arbiter,
            r.term,
            fmt(r.sim),
            f"[{fmt(r.sim_ci_low)}, {fmt(r.sim_ci_high)}]",
            fmt(r.data),
            f"[{fmt(r.data_ci_low)}, {fmt(r.data_ci_high)}]",
            fmt(r.diff),
            f"[{fmt(r.diff_ci_low)}, {fmt(r.diff_ci_high)}]",
            fmt_p(r.p),
            f"{r.sim_random_effects} / {r.data_random_effects}",
        ]
        for r in result.coefficients.itertuples()
    ]
    return [
        md_table(_DATA_CELL_HEADER, cells),
        "",
        f"{h}# Coefficients",
        "",
        md_table(_DATA_COEFFICIENT_HEADER, coefficients),
        "",
        "Files: `data_comparison.json`, `data_cells.csv`, `data_coefficients.csv`.",
        "",
    ]


def write_comparison(
    out_dir: Path | str, comparison: Any, figure_formats: Sequence[str] = ("png",)
) -> Path:
    """Write the report of a ``fittsbench compare`` (a verdict, or a simulation beside data)
    into ``out_dir``: ``report.md``, ``report.html``, the JSON and CSV tables, the plots (PNG,
    and each of ``figure_formats`` beside it). Returns the path of ``report.html``."""
    formats = parse_figure_formats(figure_formats)
    from fittsbench.report.html_report import write_html_report

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if comparison.kind == "verdict":
        plots = write_verdict_files(out_dir, comparison.verdict, comparison.means, formats=formats)
        body = verdict_markdown(comparison.verdict, plots)
        title = "Arbiter comparison: " + ", ".join(comparison.verdict.arbiters)
    else:
        result = comparison.data
        write_text_atomic(out_dir / "data_comparison.json", result.to_json() + "\n")
        write_csv_atomic(out_dir / "data_cells.csv", result.cells)
        write_csv_atomic(out_dir / "data_coefficients.csv", result.coefficients)
        plot_data_cells(result, out_dir / PLOTS_DIR / "data_cells.png", formats)
        body = data_markdown(result, {"cells": f"{PLOTS_DIR}/data_cells.png"})
        title = f"Simulation {result.run} beside {result.data}"
    write_text_atomic(out_dir / REPORT_NAME, f"# {title}\n\n{body}")
    return write_html_report(out_dir)


@dataclass(frozen=True)
class RunVerdict:
    """The comparison of a run computed in a worker process, for :func:`write_run_verdict`:
    the verdict, its means and its plots drawn (links, files), or why there is none."""

    verdict: Verdict | None
    means: pd.DataFrame | None
    problem: str = ""
    plots: tuple[dict[str, str], list[tuple[Path, bytes]]] = field(default_factory=lambda: ({}, []))


def compute_run_verdict(out_dir: Path, options: Any = None) -> RunVerdict:
    """The verdict of a run folder with its plots drawn, nothing written (it reads the
    folder's reaches and trials tables only, so it can run beside the scoring)."""
    from fittsbench.analysis.verdicts import verdict_from_folders
    from fittsbench.core.errors import DataError

    try:
        verdict, means = verdict_from_folders([Path(out_dir)], options)
    except DataError as err:
        return RunVerdict(None, None, str(err))
    return RunVerdict(
        verdict, means, "", render_figures(_verdict_plots, Path(out_dir), verdict, means)
    )


def write_run_verdict(
    out_dir: Path, options: Any = None, computed: RunVerdict | None = None
) -> Path:
    """The comparison section of a scored run with several arbiters (verdict over all of them,
    the scenario's first arbiter the reference), or a line saying why there is none.

    ``computed``: the result of :func:`compute_run_verdict` for this folder (run in a worker
    process meanwhile); written as it is.
    """
    if computed is None:
        from fittsbench.analysis.verdicts import verdict_from_folders
        from fittsbench.core.errors import DataError

        try:
            verdict, means = verdict_from_folders([Path(out_dir)], options)
        except DataError as err:
            return append_section(out_dir, f"## Arbiter comparison\n\nNot computed: {err}\n")
        return append_run_comparison(Path(out_dir), verdict, means)
    if computed.verdict is None or computed.means is None:
        return append_section(
            out_dir, f"## Arbiter comparison\n\nNot computed: {computed.problem}\n"
        )
    plots = write_verdict_files(Path(out_dir), computed.verdict, computed.means, computed.plots)
    return append_section(out_dir, verdict_markdown(computed.verdict, plots))
