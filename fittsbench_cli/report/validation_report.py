"""The validation's files: an MT-ID plot, a markdown report, the cell table and a JSON summary."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
from fittsbench.analysis.validation import ValidationResult


def write_outputs(result: ValidationResult, out: Path) -> list[Path]:
    """Plot, markdown report, cell CSV and JSON summary into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    real_m, sim_m = result.real_means, result.sim_means
    files = [plot_mt_vs_id(real_m, sim_m, out / "validation_mt_vs_id.png")]
    if not result.kinematics.empty:
        files.append(plot_kinematics(result.kinematics, out / "validation_kinematics.png"))
        kin_csv = out / "validation_kinematics.csv"
        result.kinematics.to_csv(kin_csv, index=False)
        files.append(kin_csv)
    if not result.shape.empty:
        shape_csv = out / "validation_shape.csv"
        result.shape.to_csv(shape_csv, index=False)
        files.append(shape_csv)
    cells_csv = out / "validation_cells.csv"
    result.cells.to_csv(cells_csv, index=False)
    files.append(cells_csv)
    md = out / "validation.md"
    md.write_text(markdown(result), encoding="utf-8")
    files.append(md)
    summary = out / "validation.json"
    summary.write_text(
        json.dumps(
            {
                "note": result.note,
                "n_failed_trials": result.n_failed,
                "coefficients": result.coefficients,
                "slope_sd": result.slope_sd,
                "bars": result.bars,
                "cells": result.cells.to_dict(orient="records"),
            },
            indent=2,
            default=float,
        ),
        encoding="utf-8",
    )
    files.append(summary)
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


def plot_mt_vs_id(real_m: pd.DataFrame, sim_m: pd.DataFrame, path: Path) -> Path:
    """MT against ID, one colour per gamma: real solid, simulated dashed (mean over participants)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 4.2))
    gammas = sorted(set(real_m["gamma"]).union(sim_m["gamma"]))
    colours = plt.cm.viridis(np.linspace(0.0, 0.85, max(len(gammas), 1)))
    for colour, g in zip(colours, gammas, strict=True):
        for m, style, tag in ((real_m, "-", "real"), (sim_m, "--", "simulated")):
            d = m[np.isclose(m["gamma"], g)].groupby("id_bits")["mt_s"].mean()
            if len(d):
                ax.plot(
                    d.index,
                    d.to_numpy(),
                    style,
                    marker="o",
                    color=colour,
                    label=f"gamma {g:g} {tag}",
                )
    ax.set_xlabel("index of difficulty ID [bit]")
    ax.set_ylabel("movement time MT [s]")
    ax.set_title("Movement time against ID: real (solid) and simulated (dashed)")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_kinematics(kin: pd.DataFrame, path: Path) -> Path:
    """Real against simulated kinematics per (gamma, ring): peak count, single-peak fraction,
    peak speed (one panel each; real filled, simulated hatched)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    measures = (
        ("n_peaks", "velocity peaks per movement [-]"),
        ("single_peak", "single-peak movements [fraction]"),
        ("peak_speed_mps", "peak speed of u_h [m/s]"),
    )
    fig, axes = plt.subplots(1, 3, figsize=(12.0, 4.6))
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
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
