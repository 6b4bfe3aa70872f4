"""Other labs' tables, made from the study's own files (units changed, columns renamed,
delimiters changed, cells removed), so that every reading case is tested on real numbers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

#: The study's ring_id -> (R, W) [m].
RINGS_M = {1: (0.06, 0.02), 2: (0.12, 0.02), 3: (0.06, 0.01), 4: (0.12, 0.01)}

#: The study's published adapted-Fitts coefficients (a, b1, b2, b3), from all_data.csv.
PUBLISHED = {"a": -0.281, "b1": 0.535, "b2": -0.085, "b3": -0.177}

#: A lab's own column names for the condition table.
LAB_COLUMNS = {
    "participant": "Proband",
    "gamma": "Assistenz",
    "radius_m": "Radius",
    "width_m": "Breite",
    "id_bits": "ID",
    "mt_s": "Bewegungszeit",
}

_MT = {"s": 1.0, "ms": 1000.0}
_LENGTH = {"m": 1.0, "cm": 100.0, "mm": 1000.0}
_GAMMA = {"fraction": 1.0, "percent": 100.0}


def lab_conditions(
    study: Path,
    *,
    mt: str = "s",
    length: str = "m",
    gamma: str = "fraction",
    names: dict[str, str] | None = None,
) -> pd.DataFrame:
    """The study's all_data.csv as another lab would keep it: one row per participant x
    condition, its own column names and units, plus the TLX score and a constant column."""
    raw = pd.read_csv(study / "all_data.csv")
    names = names or LAB_COLUMNS
    radius = np.array([RINGS_M[i][0] for i in raw["ring_id"]])
    width = np.array([RINGS_M[i][1] for i in raw["ring_id"]])
    out = pd.DataFrame(
        {
            names["participant"]: raw["part_id"],
            names["gamma"]: raw["auto_num"] * _GAMMA[gamma],
            names["radius_m"]: radius * _LENGTH[length],
            names["width_m"]: width * _LENGTH[length],
            names["id_bits"]: raw["fitts_id_num"],
            names["mt_s"]: raw["average_mt"] * _MT[mt],
            "TLX": raw["tlx_ave"],
            "Sitzung": 1,
        }
    )
    return out


def lab_movements(study: Path, *, mt: str = "s") -> pd.DataFrame:
    """The study's all_times/ files as one per-movement table in fittsbench's names, without
    `arbiter` or `ring` columns (rings come from R and W)."""
    frames = []
    for file in sorted((study / "all_times").glob("part*_all_times.csv")):
        frames.append(pd.read_csv(file))
    raw = pd.concat(frames, ignore_index=True)
    return pd.DataFrame(
        {
            "participant": raw["pid"],
            "gamma": raw["auto_num"],
            "radius_m": [RINGS_M[i][0] for i in raw["ring_id"]],
            "width_m": [RINGS_M[i][1] for i in raw["ring_id"]],
            "mt_s": raw["move_time"] * _MT[mt],
        }
    )


def lab_column_options(names: dict[str, str] | None = None) -> list[str]:
    """``--column OURS=THEIRS`` options for :func:`lab_conditions`'s names."""
    out: list[str] = []
    for ours, theirs in (names or LAB_COLUMNS).items():
        out += ["--column", f"{ours}={theirs}"]
    return out


def write_european_csv(table: pd.DataFrame, path: Path) -> Path:
    """Semicolons between columns, decimal commas (as a spreadsheet in many locales saves it)."""
    table.to_csv(path, sep=";", decimal=",", index=False)
    return path
