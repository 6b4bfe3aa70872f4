"""A simulated run beside real data: cell by cell and coefficient by coefficient, with intervals.

The real side is a folder written by ``fittsbench score`` (its ``means.csv`` and
``coefficients.json``) or a lab's table read directly (anything ``fittsbench score`` reads:
a reaches table, the study's ``all_data.csv`` or ``all_times/``). The simulated side is a
result folder of ``fittsbench run``, re-averaged with the real data's first-movement rule (the
study's ``all_data.csv`` averages all 8 movements of a trial, its ``all_times`` files 7), and
its adapted-Fitts model is fitted with the random-effects structure the real fit used where
that structure fits, so the two sides are formed the same way.

Cells are matched by ring geometry (radius and target width), never by ring number, and by
gamma. Each cell gives both means with 95 % t intervals over participants, the difference
(simulated - real) with a Welch interval (the two populations are independent) and the
relative error; each coefficient gives both estimates with their Wald intervals and the
difference with the interval of independent estimates.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from fittsbench.analysis.scoring.adapted_fitts import STRUCTURE_NAMES, fit_adapted_fitts
from fittsbench.analysis.scoring.means import condition_means
from fittsbench.analysis.verdicts import Z_975, _ci, _f, _md_table, _p, _text_table, run_means
from fittsbench.core.errors import DataError, ResultsError

TERMS = ("a", "b1", "b2", "b3")


@dataclass
class DataSide:
    """The real data: condition means per group, and coefficients per group."""

    label: str
    kind: str  # "scored folder" or "table"
    first_movement: str
    means: pd.DataFrame  # arbiter, participant, ring, gamma, id_bits, radius_m, width_m, mt_s
    coefficients: dict[str, dict[str, Any]]
    note: str = ""


@dataclass
class DataComparison:
    """The simulation beside the real data."""

    run: str
    data: str
    first_movement: str
    pairs: list[tuple[str, str]]  # (simulated arbiter, real group)
    cells: pd.DataFrame
    coefficients: pd.DataFrame
    summary: pd.DataFrame
    sim_means: pd.DataFrame
    data_means: pd.DataFrame
    notes: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        from fittsbench.analysis.verdicts import _records

        return {
            "run": self.run,
            "data": self.data,
            "first_movement": self.first_movement,
            "pairs": [list(p) for p in self.pairs],
            "cells": _records(self.cells),
            "coefficients": _records(self.coefficients),
            "summary": _records(self.summary),
            "notes": list(self.notes),
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, sort_keys=True)

    def to_text(self, markdown: bool = False) -> str:
        table = _md_table if markdown else _text_table
        out = [
            f"Simulation {self.run} beside the data {self.data} (first movement: "
            f"{self.first_movement} on both sides)",
            "",
            "Mean MT per ring x gamma cell [s], 95 % t intervals over participants; "
            "difference = simulated - real (Welch):",
        ]
        rows = [
            [
                r.arbiter,
                r.ring,
                f"{r.gamma:g}",
                f"{_f(r.sim_mt_s)} {_ci(r.sim_ci_low, r.sim_ci_high)}",
                f"{_f(r.data_mt_s)} {_ci(r.data_ci_low, r.data_ci_high)}",
                _f(r.diff),
                _ci(r.diff_ci_low, r.diff_ci_high),
                f"{r.rel_error * 100:+.1f} %",
                _p(r.p),
            ]
            for r in self.cells.itertuples()
        ]
        out.append(
            table(
                [
                    "arbiter",
                    "ring",
                    "gamma",
                    "simulated",
                    "real",
                    "diff",
                    "diff 95 % CI",
                    "rel.",
                    "p",
                ],
                rows,
            )
        )
        out += ["", "Adapted-Fitts coefficients, Wald 95 % intervals:"]
        rows = [
            [
                r.arbiter,
                r.term,
                f"{_f(r.sim)} {_ci(r.sim_ci_low, r.sim_ci_high)}",
                f"{_f(r.data)} {_ci(r.data_ci_low, r.data_ci_high)}",
                _f(r.diff),
                _ci(r.diff_ci_low, r.diff_ci_high),
                _p(r.p),
                f"{r.sim_random_effects} / {r.data_random_effects}",
            ]
            for r in self.coefficients.itertuples()
        ]
        out.append(
            table(
                [
                    "arbiter",
                    "term",
                    "simulated",
                    "real",
                    "diff",
                    "diff 95 % CI",
                    "p",
                    "random effects (sim / real)",
                ],
                rows,
            )
        )
        out += [""]
        for r in self.summary.itertuples():
            out.append(
                f"{r.arbiter} vs {r.data_group}: mean absolute error {r.mae_s:.3f} s "
                f"({r.mape * 100:.1f} % of the real means) over {int(r.n_cells)} cells; "
                f"{int(r.n_cells_outside)} cell(s) whose difference interval excludes 0; "
                f"{int(r.sim_participants)} simulated vs {int(r.data_participants)} real participants"
            )
        out += [f"note: {n}" for n in self.notes]
        return "\n".join(out)


def is_scored_folder(path: Path) -> bool:
    """A folder written by ``fittsbench score`` (coefficients.json and means.csv, no manifest)."""
    return (
        path.is_dir()
        and not (path / "manifest.json").is_file()
        and (path / "coefficients.json").is_file()
        and (path / "means.csv").is_file()
    )


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ResultsError(f"{path}: unreadable JSON ({err})") from None


def load_scored_folder(folder: Path) -> DataSide:
    """The means and coefficients of a ``fittsbench score`` output folder."""
    coefficients = _read_json(folder / "coefficients.json")
    if not isinstance(coefficients, dict) or not isinstance(coefficients.get("arbiters"), dict):
        raise ResultsError(f"{folder / 'coefficients.json'}: lacks the 'arbiters' object")
    try:
        means = pd.read_csv(folder / "means.csv")
    except (OSError, ValueError) as err:
        raise ResultsError(f"{folder / 'means.csv'}: unreadable ({err})") from None
    group = "arbiter_group" if "arbiter_group" in means.columns else "group"
    if group not in means.columns:
        group = "arbiter"
    needed = {"participant", "ring", "gamma", "id_bits", "mt_s"}
    missing = sorted(needed - set(means.columns))
    if missing:
        raise ResultsError(f"{folder / 'means.csv'}: lacks column(s) {missing}")
    means = means.drop(columns=[c for c in ("arbiter",) if c != group and c in means.columns])
    means = means.rename(columns={group: "arbiter"})
    return DataSide(
        label=folder.name or str(folder),
        kind="scored folder",
        first_movement=str(coefficients.get("first_movement") or "exclude"),
        means=means,
        coefficients=coefficients["arbiters"],
        note=str(coefficients.get("source") or ""),
    )


def load_data_table(
    path: Path, first_movement: str = "exclude", column_map: Mapping[str, str] | None = None
) -> DataSide:
    """A lab's table (anything ``fittsbench score`` reads), averaged and fitted here."""
    from fittsbench.analysis.scoring.study_data import load_table

    table, info = load_table(path, column_map or None)
    rule = info.first_movement or first_movement
    trials = None
    if info.trials_path is not None:
        trials = pd.read_parquet(info.trials_path)
    result = condition_means(table, [], first_movement=rule, trials=trials, source=str(path))
    means = result.means.drop(columns=["arbiter"]).rename(columns={"group": "arbiter"})
    coefficients: dict[str, dict[str, Any]] = {}
    for group in result.groups:
        fit = fit_adapted_fitts(means[means["arbiter"] == group], "mt_s")
        entry: dict[str, Any] = {
            k: (None if c is None else c.as_dict()) for k, c in fit.coefficients.items()
        }
        entry["random_effects"] = fit.random_effects
        coefficients[group] = entry
    return DataSide(
        label=path.name or str(path),
        kind="table",
        first_movement=rule,
        means=means,
        coefficients=coefficients,
        note=info.note,
    )


def _cell_key(means: pd.DataFrame) -> pd.Series:
    """Ring identity by geometry (radius and width) where both are known, else the label."""
    if {"radius_m", "width_m"} <= set(means.columns):
        r = pd.to_numeric(means["radius_m"], errors="coerce")
        w = pd.to_numeric(means["width_m"], errors="coerce")
        geo = "R" + r.round(6).map(lambda v: f"{v:g}") + "-W" + w.round(6).map(lambda v: f"{v:g}")
        known = r.notna() & w.notna()
        return geo.where(known, means["ring"].astype(str))
    return means["ring"].astype(str)


def _summarise(block: pd.DataFrame) -> pd.DataFrame:
    out = block.groupby(["_cell", "gamma"]).agg(
        ring=("ring", "first"),
        id_bits=("id_bits", "first"),
        mean=("mt_s", "mean"),
        sd=("mt_s", lambda s: s.std(ddof=1) if len(s) > 1 else float("nan")),
        n=("mt_s", "size"),
    )
    out["se"] = out["sd"] / np.sqrt(out["n"])
    return out


def _t_ci(mean: float, se: float, n: int) -> tuple[float, float]:
    if n < 2 or not math.isfinite(se):
        return float("nan"), float("nan")
    q = float(stats.t.ppf(0.975, n - 1))
    return mean - q * se, mean + q * se


def _pairs(sim_groups: Sequence[str], data_groups: Sequence[str]) -> tuple[list, list[str]]:
    notes: list[str] = []
    if len(data_groups) == 1:
        return [(s, data_groups[0]) for s in sim_groups], notes
    pairs = [(s, s) for s in sim_groups if s in data_groups]
    unmatched = [s for s in sim_groups if s not in data_groups]
    if unmatched:
        notes.append(f"simulated arbiter(s) {unmatched} have no group of that name in the data")
    if not pairs:
        raise DataError(
            f"no simulated arbiter {list(sim_groups)} matches a group of the data "
            f"{list(data_groups)}"
        )
    return pairs, notes


def _cell_row(
    sim_group: str, data_group: str, key: tuple[str, float], a: pd.Series, b: pd.Series
) -> tuple[dict[str, Any], tuple[float, float, bool]]:
    """One cell of the simulation beside the data's (Welch's t), and its absolute and relative
    errors and whether the difference's interval excludes zero."""
    diff = float(a["mean"] - b["mean"])
    se = math.hypot(a["se"], b["se"])
    # Welch-Satterthwaite degrees of freedom
    num = (a["se"] ** 2 + b["se"] ** 2) ** 2
    den = (a["se"] ** 4) / max(a["n"] - 1, 1) + (b["se"] ** 4) / max(b["n"] - 1, 1)
    df = num / den if den > 0 else float("nan")
    q = float(stats.t.ppf(0.975, df)) if math.isfinite(df) else Z_975
    p = float(2 * stats.t.sf(abs(diff) / se, df)) if se > 0 and math.isfinite(df) else float("nan")
    sim_lo, sim_hi = _t_ci(float(a["mean"]), float(a["se"]), int(a["n"]))
    dat_lo, dat_hi = _t_ci(float(b["mean"]), float(b["se"]), int(b["n"]))
    rel = diff / float(b["mean"])
    row = {
        "arbiter": sim_group,
        "data_group": data_group,
        "ring": key[0],
        "id_bits": float(a["id_bits"]),
        "gamma": float(key[1]),
        "sim_n": int(a["n"]),
        "sim_mt_s": float(a["mean"]),
        "sim_ci_low": sim_lo,
        "sim_ci_high": sim_hi,
        "data_n": int(b["n"]),
        "data_mt_s": float(b["mean"]),
        "data_ci_low": dat_lo,
        "data_ci_high": dat_hi,
        "diff": diff,
        "diff_ci_low": diff - q * se,
        "diff_ci_high": diff + q * se,
        "rel_error": rel,
        "p": p,
    }
    return row, (abs(diff), abs(rel), diff - q * se > 0 or diff + q * se < 0)


def _common_cells(
    s: pd.DataFrame, d: pd.DataFrame, sim_group: str, data_group: str, notes: list[str]
) -> list[Any]:
    """The cells both sides hold, by ID; a note on those only one side holds."""
    common = s.index.intersection(d.index)
    only_sim = s.index.difference(d.index)
    only_data = d.index.difference(s.index)
    if len(only_sim) or len(only_data):
        notes.append(
            f"{sim_group}: {len(only_sim)} simulated and {len(only_data)} real cell(s) have "
            "no counterpart (matched by ring radius and width, and gamma)"
        )
    if not len(common):
        raise DataError(
            f"{sim_group} and the data's {data_group} share no ring x gamma cell (rings are "
            "matched by radius and width)"
        )
    return sorted(common, key=lambda k: (float(s.loc[k, "id_bits"]), k[0], k[1]))


def _coefficient_rows(
    sim_group: str,
    data_group: str,
    sim_means: pd.DataFrame,
    real: Mapping[str, Any],
    notes: list[str],
) -> list[dict[str, Any]]:
    """The simulation's adapted-Fitts coefficients beside the data's (normal reference), fitted
    with the data's random effects where the simulation supports them."""
    real_structure = str(real.get("random_effects") or "")
    order = list(STRUCTURE_NAMES)
    if real_structure in order:
        order = order[order.index(real_structure) :]
    fit = fit_adapted_fitts(
        sim_means[sim_means["arbiter"] == sim_group], "mt_s", structures=tuple(order)
    )
    if real_structure and fit.random_effects != real_structure:
        notes.append(
            f"{sim_group}: the real fit's random effects '{real_structure}' do not fit the "
            f"simulation; it used '{fit.random_effects}'"
        )
    rows = []
    for term in TERMS:
        sc = fit.coefficients.get(term)
        rc = real.get(term)
        if sc is None or not isinstance(rc, Mapping):
            continue
        if not all(isinstance(rc.get(k), int | float) for k in ("estimate", "se")):
            continue  # a real coefficient without an estimate or a standard error
        diff = sc.estimate - float(rc["estimate"])
        se = math.hypot(sc.se, float(rc["se"]))
        rows.append(
            {
                "arbiter": sim_group,
                "data_group": data_group,
                "term": term,
                "sim": sc.estimate,
                "sim_se": sc.se,
                "sim_ci_low": sc.ci_low,
                "sim_ci_high": sc.ci_high,
                "data": float(rc["estimate"]),
                "data_se": float(rc["se"]),
                "data_ci_low": float(rc.get("ci_low", rc["estimate"] - Z_975 * rc["se"])),
                "data_ci_high": float(rc.get("ci_high", rc["estimate"] + Z_975 * rc["se"])),
                "diff": diff,
                "diff_ci_low": diff - Z_975 * se,
                "diff_ci_high": diff + Z_975 * se,
                "p": float(2 * stats.norm.sf(abs(diff) / se)) if se > 0 else float("nan"),
                "sim_random_effects": fit.random_effects,
                "data_random_effects": real_structure or "—",
            }
        )
    return rows


def compare_with_data(run_dir: Path, data: DataSide) -> DataComparison:
    """The simulation of ``run_dir`` beside ``data`` (see the module docstring)."""
    sim_means, rule, _, _ = run_means(run_dir, first_movement=data.first_movement, penalise=False)
    notes = []
    if data.note:
        notes.append(f"data: {data.note}")
    sim_groups = list(dict.fromkeys(sim_means["arbiter"].astype(str)))
    data_groups = list(dict.fromkeys(data.means["arbiter"].astype(str)))
    pairs, pair_notes = _pairs(sim_groups, data_groups)
    notes += pair_notes
    sim_means = sim_means.assign(_cell=_cell_key(sim_means), gamma=sim_means["gamma"].round(6))
    data_means = data.means.assign(
        _cell=_cell_key(data.means), gamma=data.means["gamma"].astype(float).round(6)
    )
    cell_rows, coef_rows, summary_rows = [], [], []
    for sim_group, data_group in pairs:
        s = _summarise(sim_means[sim_means["arbiter"] == sim_group])
        d = _summarise(data_means[data_means["arbiter"] == data_group])
        errors = []
        for key in _common_cells(s, d, sim_group, data_group, notes):
            row, error = _cell_row(sim_group, data_group, key, s.loc[key], d.loc[key])
            cell_rows.append(row)
            errors.append(error)
        real = data.coefficients.get(data_group, {})
        coef_rows += _coefficient_rows(sim_group, data_group, sim_means, real, notes)
        summary_rows.append(
            {
                "arbiter": sim_group,
                "data_group": data_group,
                "n_cells": len(errors),
                "mae_s": float(np.mean([e[0] for e in errors])),
                "mape": float(np.mean([e[1] for e in errors])),
                "n_cells_outside": int(sum(e[2] for e in errors)),
                "sim_participants": int(
                    sim_means.loc[sim_means["arbiter"] == sim_group, "participant"].nunique()
                ),
                "data_participants": int(
                    data_means.loc[data_means["arbiter"] == data_group, "participant"].nunique()
                ),
            }
        )
    return DataComparison(
        run=run_dir.name or str(run_dir),
        data=data.label,
        first_movement=rule,
        pairs=pairs,
        cells=pd.DataFrame(cell_rows),
        coefficients=pd.DataFrame(coef_rows),
        summary=pd.DataFrame(summary_rows),
        sim_means=sim_means.drop(columns=["_cell"]),
        data_means=data_means.drop(columns=["_cell"]),
        notes=notes,
    )
