"""The validation's files: an MT-ID plot, a markdown report, the cell table and a JSON summary."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from fittsbench.analysis.validation import ValidationResult
from fittsbench.core.io import write_csv_atomic, write_text_atomic
from fittsbench.report.figures import (
    check_error_bars,
    error_half_width,
    error_label,
    gamma_color,
    parse_figure_formats,
    ring_styles,
    save_figure_atomic,
)


def write_outputs(
    result: ValidationResult,
    out: Path,
    *,
    figure_formats: Sequence[str] = ("png",),
    error_bars: str = "se",
) -> list[Path]:
    """Plots (PNG, and each of ``figure_formats`` beside it), markdown report, cell CSV and
    JSON summary into ``out``, each written atomically."""
    formats = parse_figure_formats(figure_formats)
    error_bars = check_error_bars(error_bars)
    out.mkdir(parents=True, exist_ok=True)
    real_m, sim_m = result.real_means, result.sim_means
    files = [
        plot_mt_vs_id(
            real_m, sim_m, out / "validation_mt_vs_id.png", error_bars=error_bars, formats=formats
        )
    ]
    if not result.kinematics.empty:
        files.append(
            plot_kinematics(result.kinematics, out / "validation_kinematics.png", formats=formats)
        )
        files.append(write_csv_atomic(out / "validation_kinematics.csv", result.kinematics))
    if not result.shape.empty:
        files.append(write_csv_atomic(out / "validation_shape.csv", result.shape))
    files.append(write_csv_atomic(out / "validation_cells.csv", result.cells))
    files.append(write_text_atomic(out / "validation.md", markdown(result)))
    summary = {
        "note": result.note,
        "n_failed_trials": result.n_failed,
        "coefficients": result.coefficients,
        "slope_sd": result.slope_sd,
        "bars": result.bars,
        "cells": result.cells.to_dict(orient="records"),
    }
    text = json.dumps(summary, indent=2, default=float)
    files.append(write_text_atomic(out / "validation.json", text))
    plots = [f for f in files if f.suffix == ".png"]
    files += [p.with_suffix(f".{fmt}") for p in plots for fmt in formats if fmt != "png"]
    return files


def markdown(result: ValidationResult) -> str:
    """The validation report as markdown."""
    lines = [
        "# Validation of the synthetic operators",
        "",
        result.note,
        "",
        "| ring | ID [bit] | gamma | real MT [s] | real SD [s] | sim MT [s] | sim SD [s] | error [%] | |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in result.cells.itertuples():
        lines.append(
            f"| {r.ring} | {r.id_bits:.3f} | {r.gamma:.1f} | {r.real_mean_s:.3f} | {r.real_sd_s:.3f} | "
            f"{r.sim_mean_s:.3f} | {r.sim_sd_s:.3f} | {r.error_pct:+.1f} | {'held out' if r.held_out else 'calibration'} |"
        )
    lines += [
        "",
        "## Adapted Fitts' law",
        "",
        "| coefficient | real | simulated |",
        "|---|---|---|",
    ]
    for k in ("a", "b1", "b2", "b3"):
        rv, sv = result.coefficients["real"].get(k), result.coefficients["simulated"].get(k)
        lines.append(
            f"| {k} | {'' if rv is None else f'{rv:+.3f}'} | {'' if sv is None else f'{sv:+.3f}'} |"
        )
    if not result.kinematics.empty:
        lines += [
            "",
            "## Kinematics of the human command (real / simulated)",
            "",
            "Real: the study's raw logs (participants 1-4); the procedure is "
            "`fittsbench.analysis.kinematics` (40 Hz, 6 Hz low-pass, peaks of at least 10 % "
            "height and prominence).",
            "",
            "| gamma | ring | movements | peaks | single-peak | peak speed [m/s] | time to peak | path ratio |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in result.kinematics.itertuples():
            lines.append(
                f"| {r.gamma:g} | {r.ring} | {r.movements_real} / {r.movements_sim} | "
                f"{r.n_peaks_real:.2f} / {r.n_peaks_sim:.2f} | {r.single_peak_real:.2f} / "
                f"{r.single_peak_sim:.2f} | {r.peak_speed_mps_real:.3f} / {r.peak_speed_mps_sim:.3f} | "
                f"{r.time_to_peak_frac_real:.2f} / {r.time_to_peak_frac_sim:.2f} | "
                f"{r.path_ratio_real:.2f} / {r.path_ratio_sim:.2f} |"
            )
        lines += ["", "![kinematics](validation_kinematics.png)"]
    if not result.shape.empty:
        lines += [
            "",
            "## Movement-time distribution (real / simulated)",
            "",
            "| gamma | ring | skewness | > 2x median | within-participant CV | SD between [s] | SD within [s] |",
            "|---|---|---|---|---|---|---|",
        ]
        for r in result.shape.itertuples():
            lines.append(
                f"| {r.gamma:g} | {r.ring} | {r.skewness_real:.2f} / {r.skewness_sim:.2f} | "
                f"{r.over_2x_median_real:.3f} / {r.over_2x_median_sim:.3f} | "
                f"{r.cv_within_real:.2f} / {r.cv_within_sim:.2f} | {r.sd_between_s_real:.3f} / "
                f"{r.sd_between_s_sim:.3f} | {r.sd_within_s_real:.3f} / {r.sd_within_s_sim:.3f} |"
            )
    lines += ["", "## Bars", ""]
    for name, b in result.bars.items():
        lines.append(f"- **{'pass' if b['pass'] else 'FAIL'}** {name}: {b['text']}")
    if result.n_failed:
        lines.append(f"- {result.n_failed} simulated trial(s) failed and were left out")
    lines += ["", "![MT against ID](validation_mt_vs_id.png)", ""]
    return "\n".join(lines)


def plot_mt_vs_id(
    real_m: pd.DataFrame,
    sim_m: pd.DataFrame,
    path: Path,
    *,
    error_bars: str = "se",
    formats: Sequence[str] = ("png",),
) -> Path:
    """MT against ID, one colour per gamma, one marker per ring (equal-ID rings set apart):
    real cell means filled with solid lines, simulated open with dashed lines, each with its
    error bar over participants."""
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    figure = Figure(figsize=(6.8, 4.6))
    ax = figure.add_subplot()
    both = pd.concat([real_m, sim_m], ignore_index=True)
    markers, offsets = ring_styles(both)
    gammas = sorted(set(real_m["gamma"]).union(sim_m["gamma"]))
    for g in gammas:
        colour = gamma_color(g)
        for m, style, filled, shift in ((real_m, "-", True, -1), (sim_m, "--", False, 1)):
            cells = m[np.isclose(m["gamma"].astype(float), g)]
            points = []
            for ring, cell in cells.groupby("ring"):
                x = float(cell["id_bits"].iloc[0]) + offsets[str(ring)] + shift * 0.006
                y = float(cell["mt_s"].mean())
                ax.errorbar(
                    [x],
                    [y],
                    yerr=[error_half_width(cell["mt_s"].to_numpy(), error_bars)],
                    fmt=markers[str(ring)],
                    color=colour,
                    markerfacecolor=colour if filled else "white",
                    capsize=3,
                )
                points.append((x, y))
            if points:
                xs, ys = zip(*sorted(points), strict=True)
                ax.plot(xs, ys, style, color=colour, linewidth=1.0)
    handles = [
        Line2D([], [], color=gamma_color(g), linewidth=2.5, label=f"γ = {g:g}") for g in gammas
    ]
    handles += [
        Line2D([], [], color="0.3", marker=mk, linestyle="none", label=ring)
        for ring, mk in markers.items()
    ]
    handles += [
        Line2D([], [], color="0.3", linestyle="-", label="real (filled)"),
        Line2D([], [], color="0.3", linestyle="--", label="simulated (open)"),
        Line2D([], [], color="none", label=error_label(error_bars)),
    ]
    ax.set_xlabel("index of difficulty ID [bits]")
    ax.set_ylabel("movement time MT [s]")
    ax.set_title("Movement time against ID: real and simulated")
    ax.legend(handles=handles, fontsize=7)
    ax.grid(alpha=0.3)
    return save_figure_atomic(path, figure, formats=formats)


def plot_kinematics(kin: pd.DataFrame, path: Path, *, formats: Sequence[str] = ("png",)) -> Path:
    """Real against simulated kinematics per (gamma, ring): peak count, single-peak fraction,
    peak speed (one panel each; real filled, simulated hatched)."""
    from matplotlib.figure import Figure

    measures = (
        ("n_peaks", "velocity peaks per movement [-]"),
        ("single_peak", "single-peak movements [fraction]"),
        ("peak_speed_mps", "peak speed of u_h [m/s]"),
    )
    fig = Figure(figsize=(12.0, 4.6))
    axes = [fig.add_subplot(1, 3, i + 1) for i in range(3)]
    labels = [f"gamma {g:g}  {r}" for g, r in zip(kin["gamma"], kin["ring"], strict=True)]
    x = np.arange(len(kin))
    for ax, (col, title) in zip(axes, measures, strict=True):
        ax.bar(x - 0.2, kin[f"{col}_real"], 0.4, label="real", color="#4c72b0")
        ax.bar(x + 0.2, kin[f"{col}_sim"], 0.4, label="simulated", color="#dd8452", hatch="//")
        ax.set_xticks(x, labels, fontsize=6, rotation=90)
        ax.set_title(title, fontsize=9)
        ax.grid(axis="y", alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    return save_figure_atomic(path, fig, formats=formats)
