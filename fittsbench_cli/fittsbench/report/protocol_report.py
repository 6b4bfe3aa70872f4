"""The files of ``fittsbench validate --protocol``: JSON, markdown, CSV and a figure."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from fittsbench.analysis.protocol import ProtocolResult


def _levels_table(result: ProtocolResult) -> pd.DataFrame:
    """Per (fold, gamma): the median over seeds of every level figure, real beside simulated."""
    rows = []
    for r in result.runs:
        for g, e in r["levels"].items():
            rows.append({"fold": r["fold"], "seed": r["seed"], "gamma": float(g), **e})
    df = pd.DataFrame(rows)
    if df.empty:
        return df
    num = [c for c in df.columns if c not in ("fold", "seed", "gamma", "test")]
    agg = df.groupby(["fold", "gamma"], sort=False)[num].median().reset_index()
    test = df.groupby(["fold", "gamma"], sort=False)["test"].first().reset_index(drop=True)
    agg.insert(2, "test", test.to_numpy())
    return agg


def _cells_table(result: ProtocolResult) -> pd.DataFrame:
    rows = []
    for r in result.runs:
        for c in r["cells"]:
            rows.append({"fold": r["fold"], "seed": r["seed"], **c})
    return pd.DataFrame(rows)


def write_outputs(result: ProtocolResult, out: Path) -> list[Path]:
    """Write ``protocol.json``, ``protocol.md``, ``protocol_cells.csv``,
    ``protocol_levels.csv`` and ``protocol_cells.png`` into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    files = []
    cells = _cells_table(result)
    levels = _levels_table(result)
    p = out / "protocol_cells.csv"
    cells.to_csv(p, index=False)
    files.append(p)
    p = out / "protocol_levels.csv"
    levels.to_csv(p, index=False)
    files.append(p)
    payload: dict[str, Any] = {
        "note": result.note,
        "protocols": result.protocols,
        "folds": {
            k: {
                "train_participants": list(f.train_participants),
                "test_participants": list(f.test_participants),
                "train_gammas": list(f.train_gammas),
                "test_gammas": list(f.test_gammas),
                "population": result.populations.get(k, ""),
            }
            for k, f in result.folds.items()
        },
        "bars": result.bars,
        "noise_floors": {k: {str(g): v for g, v in fl.items()} for k, fl in result.floors.items()},
    }
    p = out / "protocol.json"
    p.write_text(json.dumps(payload, indent=2, default=_json_default), encoding="utf-8")
    files.append(p)
    png = _figure(cells, out / "protocol_cells.png")
    if png is not None:
        files.append(png)
    p = out / "protocol.md"
    p.write_text(_markdown(result, levels, png), encoding="utf-8")
    files.append(p)
    return files


def _json_default(x: Any) -> Any:
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.bool_):
        return bool(x)
    raise TypeError(type(x))


def _markdown(result: ProtocolResult, levels: pd.DataFrame, png: Path | None) -> str:
    lines = ["# Cross-validation of the operator (pre-registered protocol)", "", result.note, ""]
    lines += ["## Bars", "", "| bar | result | figure |", "|---|---|---|"]
    for name, b in result.bars.items():
        lines.append(f"| {name} | {'pass' if b['pass'] else '**miss**'} | {b['text']} |")
    if png is not None:
        lines += ["", f"![cells]({png.name})", ""]
    if not levels.empty:
        lines += [
            "",
            "## Kinematics and movement times per level (median over seeds, simulated / real)",
            "",
            "| fold | gamma | test | MAPE % | peaks | single-peak | peak speed m/s | peak-speed ratio | "
            "time to start s | reach speed / peak | within-participant CV | SD ratio (min-max) |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for r in levels.itertuples():

            def pair(m: str, r: Any = r) -> str:
                a, b = getattr(r, f"{m}_sim", math.nan), getattr(r, f"{m}_real", math.nan)
                return f"{a:.3f} / {b:.3f}"

            lines.append(
                f"| {r.fold} | {r.gamma:g} | {'yes' if r.test else ''} | {r.mape_pct:.1f} | "
                f"{pair('n_peaks')} | {pair('single_peak')} | {pair('peak_speed_mps')} | "
                f"{pair('peak_speed_ratio')} | {pair('time_to_start_s')} | "
                f"{pair('reach_speed_frac')} | {pair('cv_within')} | "
                f"{r.sd_ratio_min:.2f}-{r.sd_ratio_max:.2f} |"
            )
    lines += [
        "",
        "Every fold's population file (fitted on its training data only) is in `populations/`.",
        "",
    ]
    return "\n".join(lines)


def _figure(cells: pd.DataFrame, path: Path) -> Path | None:
    """Per held-out level of each leave-one-gamma-out fold (and the ``all`` fold's levels):
    the real cell means with their 95 % intervals beside the simulated medians and ranges."""
    if cells.empty:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = []
    for fold, grp in cells.groupby("fold", sort=False):
        if str(fold).startswith("split"):
            continue
        for g, sub in grp.groupby("gamma"):
            if str(fold) == "all" or bool(sub["test"].iloc[0]):
                panels.append((str(fold), float(g), sub))
    if not panels:
        return None
    fig, axes = plt.subplots(1, len(panels), figsize=(3.2 * len(panels), 3.2), squeeze=False)
    for ax, (fold, g, sub) in zip(axes[0], panels, strict=True):
        per = sub.groupby("ring").agg(
            real=("mean_real", "first"),
            lo=("ci_low", "first"),
            hi=("ci_high", "first"),
            sim=("mean_sim", "median"),
            smin=("mean_sim", "min"),
            smax=("mean_sim", "max"),
        )
        x = np.arange(len(per))
        ax.errorbar(
            x - 0.1,
            per["real"],
            yerr=[per["real"] - per["lo"], per["hi"] - per["real"]],
            fmt="o",
            color="k",
            label="real (95 % CI)",
        )
        ax.errorbar(
            x + 0.1,
            per["sim"],
            yerr=[per["sim"] - per["smin"], per["smax"] - per["sim"]],
            fmt="s",
            color="tab:orange",
            label="simulated (range over seeds)",
        )
        ax.set_xticks(x, [r.replace("-", "\n") for r in per.index], fontsize=7)
        ax.set_title(f"{fold}: gamma {g:g}", fontsize=9)
        ax.set_ylabel("MT [s]")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
