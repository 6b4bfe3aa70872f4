"""Readers that turn any supported input table into fittsbench's reaches schema.

Recognised inputs, by their columns rather than their names:

* a fittsbench reaches table (``reaches.parquet`` / ``.csv``, or a result folder holding one);
* the reference study's ``all_data.csv``: one row per participant x condition, where
  ``average_mt`` is the mean of **all 8** movements of the trial;
* the study's ``all_times/`` folder, or one ``partN_all_times.csv``: 7 movements per trial,
  the first movement already dropped;
* any other table, through a column mapping ``{our_column: their_column}``.

The study's files number rings differently from its paper, so rings are identified by their
radius and target width (``ring_id`` 1..4 = (0.06, 0.02), (0.12, 0.02), (0.06, 0.01),
(0.12, 0.01) m).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from fittsbench.analysis.scoring.conditions import with_condition_tables
from fittsbench.analysis.scoring.readers import data_sha256, describe_source, read_table_file
from fittsbench.analysis.scoring.units import (
    check_plausible,
    convert_units,
    describe_units,
    gamma_percent_problem,
    parse_units,
)
from fittsbench.analysis.scoring.wording import (
    column_declaration,
    column_option,
    column_pair,
    units_option,
)
from fittsbench.core.errors import DataError
from fittsbench.core.fitts import ring_label, shannon_id

#: Angle between consecutive targets of the study's 9-target ring [rad].
MOVE_ANGLE_RAD = math.radians(160.0)

#: The study's ``ring_id`` -> (radius [m], target width [m]), as its data files number them.
STUDY_RINGS_M: dict[int, tuple[float, float]] = {
    1: (0.06, 0.02),
    2: (0.12, 0.02),
    3: (0.06, 0.01),
    4: (0.12, 0.01),
}

#: Arbiter label given to the study's own data (its linear blend).
STUDY_ARBITER = "linear_blend"

#: Columns a fittsbench reaches table written by ``fittsbench run`` has (recognised as one).
REACHES_REQUIRED = ("arbiter", "participant", "ring", "gamma", "id_bits", "mt_s")

#: Columns every table must have, in fittsbench's names (after any ``--column`` mapping), for
#: ``score``, ``calibrate`` and ``validate`` alike; plus ``id_bits``, or ``radius_m`` and
#: ``width_m``, or ``amplitude_m`` and ``width_m``.
MINIMAL_REQUIRED = ("participant", "gamma", "mt_s")

#: The required columns in words, for messages.
REQUIRED_TEXT = (
    "participant, gamma, mt_s and id_bits (or radius_m and width_m, or amplitude_m and "
    "width_m); optional: arbiter (without it the table is one condition), ring (without it "
    "rings come from R and W, or from ID), block, movement, excluded"
)

#: Every column name of fittsbench's reaches schema that a mapping may target.
SCHEMA_COLUMNS = (
    "participant",
    "gamma",
    "mt_s",
    "id_bits",
    "radius_m",
    "width_m",
    "amplitude_m",
    "ring",
    "arbiter",
    "human_model",
    "block",
    "trial",
    "order",
    "movement",
    "target",
    "excluded",
    "endpoint_along_m",
    "endpoint_across_m",
    "actual_amplitude_m",
    "human_mean_speed_mps",
    "human_peak_speed_mps",
    "robot_lead_m",
)

STUDY_ALL_DATA_COLUMNS = ("part_id", "auto_num", "ring_id", "fitts_id_num", "average_mt")
STUDY_ALL_TIMES_COLUMNS = ("pid", "auto_num", "ring_id", "fitts_id_num", "move_time")

#: The study's effort columns and the reaches-schema names they are also exposed under.
STUDY_EFFORT_ALIASES = {
    "human_mean_vel": "human_mean_speed_mps",
    "human_max_vel": "human_peak_speed_mps",
    "robot_lead": "robot_lead_m",
}


@dataclass(frozen=True)
class TableInfo:
    """What :func:`load_table` recognised and how its rows must be read.

    Attributes:
        path: The file or folder read.
        kind: ``"reaches"``, ``"study_all_data"``, ``"study_all_times"`` or ``"mapped"``.
        rows_are: ``"movement"`` (one row per movement) or ``"condition"`` (one row per
            participant x condition, already averaged).
        first_movement: ``None`` when the table flags first movements (``excluded``) so the
            caller chooses; otherwise the rule already applied by the data's authors
            (``"include"`` or ``"exclude"``).
        note: One sentence for the report on how the movement times were formed.
        measures: Numeric columns available as ``--measure``.
        trials_path: A trials table found next to the reaches table, if any.
        units: The units declared for the table (``{quantity: unit}``; empty: fittsbench's
            own, s, m, bits, gamma as a fraction).
        column_map: The column mapping applied (``{ours: theirs}``).
        read_as: How the file was read (format, detected delimiter and decimal mark).
        sha256: The file's (or folder's) sha256.
        conditions: The per-condition table joined onto the rows (a result folder's
            ``questionnaires.parquet``), which scoring tests its measures on; ``None``: none.
    """

    path: Path
    kind: str
    rows_are: str
    first_movement: str | None
    note: str
    measures: tuple[str, ...] = field(default_factory=tuple)
    trials_path: Path | None = None
    units: dict[str, str] = field(default_factory=dict)
    column_map: dict[str, str] = field(default_factory=dict)
    read_as: str = ""
    sha256: str = ""
    conditions: pd.DataFrame | None = field(default=None, compare=False, repr=False)

    @property
    def units_text(self) -> str:
        """The units the table was read in, for the report."""
        return describe_units(self.units)


def amplitude_m(radius_m: float | np.ndarray) -> float | np.ndarray:
    """Movement amplitude ``A = 2 R sin(theta / 2)`` for the 160-degree step [m]."""
    return 2.0 * np.asarray(radius_m, dtype=float) * math.sin(MOVE_ANGLE_RAD / 2.0)


def _read_any(path: Path) -> pd.DataFrame:
    """Read a CSV (any delimiter and decimal mark), Excel or parquet file, naming the file in
    any error (see :mod:`.readers`)."""
    return read_table_file(path)[0]


def _numeric_columns(table: pd.DataFrame) -> tuple[str, ...]:
    return tuple(
        str(c)
        for c in table.columns
        if pd.api.types.is_numeric_dtype(table[c]) and not pd.api.types.is_bool_dtype(table[c])
    )


def _study_rings(path: Path, ring_id: pd.Series) -> tuple[np.ndarray, np.ndarray]:
    """Map the study's ``ring_id`` to radius and width arrays, refusing unknown ids."""
    ring_id = _numeric_column(ring_id, "ring_id", path, required=False)
    bad = sorted(set(ring_id.dropna()) - set(STUDY_RINGS_M))
    if bad or ring_id.isna().any():
        raise DataError(
            f"{path}: ring_id values {bad or ['<missing>']} are not the study's rings; "
            f"valid ids are {sorted(STUDY_RINGS_M)} = (R, W) {list(STUDY_RINGS_M.values())} m"
        )
    ids = ring_id.astype(int).to_numpy()
    radius = np.array([STUDY_RINGS_M[i][0] for i in ids])
    width = np.array([STUDY_RINGS_M[i][1] for i in ids])
    return radius, width


def _study_column(raw: pd.DataFrame, col: str, path: Path) -> pd.Series:
    """The study file's column ``col`` as floats; a DataError naming the first cell that is
    not a finite number (:func:`_numeric_column`; a missing cell stays missing, for the checks
    after the conversion to name)."""
    return _numeric_column(raw[col], col, path, required=False)


def _add_geometry(table: pd.DataFrame, radius: np.ndarray, width: np.ndarray) -> None:
    table["radius_m"] = radius
    table["width_m"] = width
    table["amplitude_m"] = amplitude_m(radius)
    table["ring"] = [ring_label(r, w) for r, w in zip(radius, width, strict=True)]


def from_study_all_data(raw: pd.DataFrame, path: Path) -> pd.DataFrame:
    """Convert the study's ``all_data.csv`` (one row per participant x condition).

    ``average_mt`` becomes ``mt_s``; every numeric column is kept under its own name so that
    ``tlx_ave``, ``mdmt_ave``, ``per_auto`` ... can be scored as measures.
    """
    out = raw.copy()
    radius, width = _study_rings(path, raw["ring_id"])
    out["scenario"] = "autonomyfitts-study"
    out["arbiter"] = STUDY_ARBITER
    out["human_model"] = "human"
    out["participant"] = _study_column(raw, "part_id", path).astype(int)
    if "trial_number" in raw.columns:
        out["order"] = _study_column(raw, "trial_number", path).astype(int)
        out["trial"] = (out["participant"] - 1) * 12 + out["order"]
    _add_geometry(out, radius, width)
    out["id_bits"] = _study_column(raw, "fitts_id_num", path)
    out["gamma"] = _study_column(raw, "auto_num", path)
    out["mt_s"] = _study_column(raw, "average_mt", path)
    out["movement"] = pd.array([pd.NA] * len(out), dtype="Int64")
    out["excluded"] = False
    for theirs, ours in STUDY_EFFORT_ALIASES.items():
        if theirs in raw.columns and ours not in raw.columns:
            out[ours] = _study_column(raw, theirs, path)
    return out


def from_study_all_times(raw: pd.DataFrame, path: Path) -> pd.DataFrame:
    """Convert the study's per-movement ``partN_all_times.csv`` rows (first movement dropped)."""
    out = pd.DataFrame(index=raw.index)
    radius, width = _study_rings(path, raw["ring_id"])
    out["scenario"] = "autonomyfitts-study"
    out["arbiter"] = STUDY_ARBITER
    out["human_model"] = "human"
    out["participant"] = _study_column(raw, "pid", path).astype(int)
    _add_geometry(out, radius, width)
    out["id_bits"] = _study_column(raw, "fitts_id_num", path)
    out["gamma"] = _study_column(raw, "auto_num", path)
    out["mt_s"] = _study_column(raw, "move_time", path)
    out["move_time"] = out["mt_s"]
    # The files keep the 7 scored movements in order; the dropped first one was movement 1.
    out["movement"] = out.groupby(["participant", "gamma", "ring"]).cumcount() + 2
    out["excluded"] = False
    return out.reset_index(drop=True)


def _mapping_problem(raw: pd.DataFrame, ours: str, theirs: str) -> str:
    """Why ``ours=theirs`` cannot be applied to ``raw`` ("" when it can)."""
    columns = [str(c) for c in raw.columns]
    if theirs in columns:
        if ours not in SCHEMA_COLUMNS:
            close = difflib.get_close_matches(ours, SCHEMA_COLUMNS, n=1, cutoff=0.6)
            if close:
                return (
                    f"{column_declaration(ours, theirs)}: {ours!r} is not a column of "
                    f"fittsbench's schema; did you mean {column_pair(close[0], theirs)}?"
                )
        return ""
    if ours in columns and theirs in SCHEMA_COLUMNS:
        return (
            f"{column_declaration(ours, theirs)}: the mapping looks reversed ({ours!r} is the "
            f"file's column, {theirs!r} fittsbench's); the form is {column_pair('OURS', 'THEIRS')}: swap "
            f"it to {column_declaration(theirs, ours)}"
        )
    close = difflib.get_close_matches(theirs, columns, n=1, cutoff=0.6)
    hint = f"; did you mean {column_pair(ours, close[0])}?" if close else ""
    return (
        f"{column_declaration(ours, theirs)}: the file has no column {theirs!r}{hint} Its "
        f"columns are {columns}"
    )


def apply_column_map(
    raw: pd.DataFrame,
    column_map: Mapping[str, str],
    path: Path,
    units: Mapping[str, str] | None = None,
) -> pd.DataFrame:
    """Rename another lab's columns into the reaches schema, convert units, fill what is implied.

    Args:
        raw: The table as read.
        column_map: ``{our_column: their_column}``; ours must include ``participant``,
            ``gamma`` and ``mt_s`` plus either ``id_bits``, or ``radius_m`` and ``width_m``
            (from which ID is computed for the 160-degree ring), or ``amplitude_m`` and
            ``width_m``.
        path: For error messages.
        units: Declared units (``{quantity: unit}``, see :mod:`.units`); columns are converted
            before ID and ring labels are formed.

    Returns:
        A reaches-schema table; unmapped numeric columns are kept under their own names.
    """
    problems = [_mapping_problem(raw, o, t) for o, t in column_map.items()]
    problems = [p for p in problems if p]
    if problems:
        raise DataError(f"{path}: " + "; ".join(problems))
    out = raw.copy()
    for ours, theirs in column_map.items():
        out[ours] = raw[theirs]
    return complete_schema(out, path, units)


def complete_schema(
    table: pd.DataFrame, path: Path, units: Mapping[str, str] | None = None
) -> pd.DataFrame:
    """Convert declared units and fill the columns the required ones imply.

    ``amplitude_m`` from ``radius_m`` (the 160-degree ring), ``id_bits`` from amplitude and
    width, ``ring`` from (R, W) or from ID, ``arbiter`` (one condition, ``"data"``) and
    ``excluded`` (false) where absent.

    Raises:
        DataError: A required column is missing (naming the ones still missing and the ones
            needed, the same for every command).
    """
    out = convert_units(table, units or {}, str(path))
    missing = [c for c in MINIMAL_REQUIRED if c not in out.columns]
    has_id = "id_bits" in out.columns or {"width_m", "radius_m"} <= set(out.columns)
    has_id = has_id or {"width_m", "amplitude_m"} <= set(out.columns)
    if missing or not has_id:
        if not has_id:
            missing.append("id_bits (or radius_m and width_m)")
        raise DataError(
            f"{path}: missing column(s) {missing}; map them with {column_declaration()}. "
            f"Needed: {REQUIRED_TEXT}. The file's columns are {[str(c) for c in table.columns]}"
        )
    if "width_m" in out.columns and "amplitude_m" not in out.columns and "radius_m" in out.columns:
        out["amplitude_m"] = amplitude_m(pd.to_numeric(out["radius_m"], errors="coerce"))
    if "id_bits" not in out.columns:
        amp = pd.to_numeric(out["amplitude_m"], errors="coerce").astype(float)
        wid = pd.to_numeric(out["width_m"], errors="coerce").astype(float)
        with np.errstate(all="ignore"):
            out["id_bits"] = shannon_id(amp, wid)
    if "ring" not in out.columns:
        if {"radius_m", "width_m"} <= set(out.columns):
            radius = pd.to_numeric(out["radius_m"], errors="coerce")
            width = pd.to_numeric(out["width_m"], errors="coerce")
            out["ring"] = [
                ring_label(r, w) if pd.notna(r) and pd.notna(w) else None
                for r, w in zip(radius, width, strict=True)
            ]
        else:
            ids = pd.to_numeric(out["id_bits"], errors="coerce")
            out["ring"] = [f"ID{v:.3f}" if pd.notna(v) else None for v in ids]
    if "arbiter" not in out.columns:
        out["arbiter"] = "data"
    if "excluded" not in out.columns:
        out["excluded"] = False
    return out


def parse_column_map(
    items: Mapping[str, str] | Sequence[str] | None,
) -> dict[str, str]:
    """Accept ``{ours: theirs}`` or ``["ours=theirs", ...]`` (as typed on a command line)."""
    if items is None:
        return {}
    if isinstance(items, Mapping):
        return {str(k): str(v) for k, v in items.items()}
    mapping: dict[str, str] = {}
    for item in items:
        ours, sep, theirs = str(item).partition("=")
        if not sep or not ours.strip() or not theirs.strip():
            raise DataError(f"column mapping {item!r} must look like OUR_COLUMN=THEIR_COLUMN")
        mapping[ours.strip()] = theirs.strip()
    return mapping


def read_mapping_file(path: Path | str) -> tuple[dict[str, str], dict[str, str]]:
    """``(column_map, units)`` from a mapping file, for a lab's tables declared once.

    The file is YAML (or JSON)::

        columns:            # fittsbench's name: the file's name
          participant: subject
          gamma: assistance
          mt_s: movement_time
        units:              # quantity: unit (see fittsbench.analysis.scoring.units)
          mt: ms
          length: cm

    Raises:
        DataError: the file is missing, not a mapping, or has other keys.
    """
    import yaml

    path = Path(path)
    try:
        loaded = yaml.safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise DataError(f"--mapping: {path}: no such file") from None
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise DataError(f"--mapping: {path}: cannot read as YAML ({exc})") from None
    if not isinstance(loaded, dict):
        raise DataError(f"--mapping: {path} must be a mapping with 'columns' and/or 'units'")
    unknown = sorted(str(k) for k in loaded if k not in ("columns", "units"))
    if unknown:
        raise DataError(f"--mapping: {path}: unknown key(s) {unknown}; valid: columns, units")
    out = []
    for key in ("columns", "units"):
        value = loaded.get(key) or {}
        if not isinstance(value, dict) or not all(
            isinstance(v, (str, int, float)) for v in value.values()
        ):
            raise DataError(f"--mapping: {path}: {key!r} must map names to names")
        out.append({str(k): str(v) for k, v in value.items()})
    return out[0], parse_units(out[1])


def _check_reaches(
    table: pd.DataFrame, path: Path, units: Mapping[str, str] | None = None
) -> pd.DataFrame:
    """Check every cell of a reaches-schema table, then its plausibility in Fitts-task ranges."""
    missing = [c for c in REACHES_REQUIRED if c not in table.columns]
    if missing:
        raise DataError(
            f"{path}: missing column(s) {missing}. Needed: {REQUIRED_TEXT}; the study's "
            f"all_data.csv is recognised by {list(STUDY_ALL_DATA_COLUMNS)}, its all_times "
            f"files by {list(STUDY_ALL_TIMES_COLUMNS)}; other names need {column_declaration()}"
        )
    out = table.copy()
    if "excluded" not in out.columns:
        out["excluded"] = False
    out = out.reset_index(drop=True)
    for col in ("arbiter", "participant", "ring"):
        missing_rows = np.flatnonzero(out[col].isna().to_numpy())
        if len(missing_rows):
            raise DataError(f"{path}: column {col!r} has an empty cell (row {missing_rows[0] + 1})")
    out["ring"] = out["ring"].astype(str)
    for col in REACHES_NUMERIC:
        if col in out.columns:
            out[col] = _numeric_column(out[col], col, path, required=col in REACHES_REQUIRED)
    rows = np.flatnonzero(((out["gamma"] < 0) | (out["gamma"] > 1)).to_numpy())
    if len(rows) and gamma_percent_problem(out["gamma"], str(path)):
        raise DataError(gamma_percent_problem(out["gamma"], str(path)))
    if len(rows):
        raise DataError(
            f"{path}: column 'gamma' must lie in [0, 1], got {float(out['gamma'].iloc[rows[0]]):g} "
            f"(row {rows[0] + 1})"
        )
    rows = np.flatnonzero(((out["mt_s"] <= 0) | (out["id_bits"] <= 0)).to_numpy())
    if len(rows):
        raise DataError(
            f"{path}: 'mt_s' and 'id_bits' must be positive, got mt_s = "
            f"{float(out['mt_s'].iloc[rows[0]]):g}, id_bits = {float(out['id_bits'].iloc[rows[0]]):g} "
            f"(row {rows[0] + 1})"
        )
    flags = out["excluded"].map(_as_flag)
    rows = np.flatnonzero(flags.isna().to_numpy())
    if len(rows):
        raise DataError(
            f"{path}: column 'excluded' must hold true/false, got "
            f"{out['excluded'].iloc[rows[0]]!r} (row {rows[0] + 1})"
        )
    out["excluded"] = flags.astype(bool)
    check_plausible(out, units or {}, str(path))
    return out


#: Numeric columns of the reaches schema (those in REACHES_REQUIRED must be complete).
REACHES_NUMERIC = (
    "gamma",
    "id_bits",
    "mt_s",
    "radius_m",
    "width_m",
    "amplitude_m",
    "movement",
    "trial",
)


def _numeric_column(values: pd.Series, col: str, path: Path, *, required: bool) -> pd.Series:
    """``values`` as floats; a DataError naming the first cell that is not a finite number
    (missing cells are allowed in optional columns)."""
    numbers = pd.to_numeric(values, errors="coerce").astype(float)
    bad = numbers.isna() & values.notna() | ~np.isfinite(numbers.fillna(0.0))
    if required:
        bad |= numbers.isna()
    if bad.any():
        row = int(np.flatnonzero(bad.to_numpy())[0])
        raise DataError(
            f"{path}: column {col!r} must hold finite numbers, got {values.iloc[row]!r} "
            f"(row {row + 1})"
        )
    return numbers


def _as_flag(value: Any) -> bool | None:
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    text = str(value).strip().lower()
    if text in ("true", "1", "1.0"):
        return True
    if text in ("false", "0", "0.0"):
        return False
    return None


def _load_all_times_folder(folder: Path) -> pd.DataFrame:
    files = sorted(folder.glob("*all_times*.csv")) or sorted(folder.glob("*.csv"))
    if not files:
        raise DataError(f"{folder}: no partN_all_times.csv files in this folder")
    frames = []
    for file in files:
        raw = _read_any(file)
        missing = [c for c in STUDY_ALL_TIMES_COLUMNS if c not in raw.columns]
        if missing:
            raise DataError(f"{file}: missing column(s) {missing} of the study's all_times files")
        frames.append(from_study_all_times(raw, file))
    return pd.concat(frames, ignore_index=True)


def _study_units(units: Mapping[str, str], path: Path, kind: str) -> dict[str, str]:
    """The declared units that apply to the study's own files (movement time only: their
    rings are given by ``ring_id``, their gamma as a fraction)."""
    other = sorted(q for q in units if q != "mt")
    if other:
        raise DataError(
            f"{path}: {units_option()} {', '.join(other)} do not apply to the study's {kind} files, whose "
            "rings are given by ring_id and gamma as a fraction; only mt=UNIT does"
        )
    return dict(units)


def _check_result_folder_columns(folder: Path, name: str) -> None:
    """A fittsbench result folder's reaches table (one with a manifest) has exactly the
    declared columns: a renamed one is refused by name, not read as an empty column.

    Raises:
        DataError: the columns differ from :data:`fittsbench.core.schema.REACH_COLUMNS`.
    """
    from fittsbench.core.schema import reach_columns_problem

    if not (folder / "manifest.json").is_file():
        return  # a lab's own folder of tables: read with its mapping, not held to the schema
    table = folder / name
    if name.endswith(".parquet"):
        import pyarrow.parquet as pq

        try:
            columns = list(pq.read_schema(table).names)
        except Exception:  # unreadable: the reader below says so in its own words
            return
    else:
        columns = list(pd.read_csv(table, nrows=0).columns)
    problem = reach_columns_problem(columns)
    if problem:
        raise DataError(
            f"{table}: not the reaches table of this fittsbench version: {problem}; "
            f"re-run the scenario, or score the table with {column_option()} to map its columns"
        )


#: How a DataFrame given to the API is named in messages and the report.
FRAME_SOURCE = "DataFrame"


def load_table(
    path: Path | str | pd.DataFrame,
    column_map: Mapping[str, str] | Sequence[str] | None = None,
    *,
    units: Mapping[str, str] | Sequence[str] | str | None = None,
) -> tuple[pd.DataFrame, TableInfo]:
    """Read any supported table (CSV of any delimiter and decimal mark, ``.xlsx``, parquet, or a
    folder), with how it was read and its sha256 in the :class:`TableInfo`; see
    :func:`_load_table` for the formats and arguments. A DataFrame (the API's) is recognised,
    mapped, converted and checked exactly as a file with its columns would be."""
    if isinstance(path, pd.DataFrame):
        table, info = _table_from_raw(
            path, Path(FRAME_SOURCE), parse_column_map(column_map), parse_units(units)
        )
        return table, replace(
            info, read_as=f"a pandas DataFrame of {len(path)} rows", sha256=frame_sha256(path)
        )
    table, info = _load_table(path, column_map, units=units)
    if not info.sha256:
        source = Path(path)
        info = replace(info, read_as=describe_source(source), sha256=data_sha256(source))
    return table, info


def _load_table(
    path: Path | str,
    column_map: Mapping[str, str] | Sequence[str] | None = None,
    *,
    units: Mapping[str, str] | Sequence[str] | str | None = None,
) -> tuple[pd.DataFrame, TableInfo]:
    """Read any supported table and return it in the reaches schema with what was recognised.

    The same reader, column mapping, units and checks serve ``score``, ``calibrate`` and
    ``validate``.

    Args:
        path: A reaches table (parquet/CSV), a result folder holding ``reaches.parquet``, the
            study's ``all_data.csv``, its ``all_times/`` folder or one ``partN_all_times.csv``,
            or any table together with ``column_map``.
        column_map: ``{our_column: their_column}`` (or ``["ours=theirs", ...]``) for other labs'
            data; when given, the file is read through it whatever its columns.
        units: The table's units, ``{quantity: unit}`` or ``"mt=ms,radius=cm"`` (see
            :mod:`fittsbench.analysis.scoring.units`); default s, m, bits, gamma as a fraction.

    Returns:
        ``(table, info)``: the reaches-schema table (in s and m) and a :class:`TableInfo`.

    Raises:
        DataError: The path is missing or unreadable, lacks the columns of every format, or
            holds values outside the ranges of a Fitts task (with the unit they look like).
    """
    path = Path(path)
    mapping = parse_column_map(column_map)
    declared = parse_units(units)
    if not path.exists():
        raise DataError(f"{path}: no such file or folder")

    if path.is_dir():
        for name in ("reaches.parquet", "reaches.csv"):
            if (path / name).is_file():
                _check_result_folder_columns(path, name)
                table, info = load_table(path / name, mapping or None, units=declared)
                trials = path / "trials.parquet"
                # per-condition tables (a live study's questionnaires) join as measures
                table, added, conditions = with_condition_tables(table, path)
                return table, replace(
                    info,
                    trials_path=trials if trials.is_file() else None,
                    measures=(*info.measures, *added),
                    conditions=conditions,
                )
        declared = _study_units(declared, path, "all_times")
        table = _load_all_times_folder(path)
        table = _checked_study(table, declared, path)
        return table, TableInfo(
            path=path,
            kind="study_all_times",
            rows_are="movement",
            first_movement="exclude",
            note="the study's all_times files: 7 movements per trial, the first movement "
            "already dropped by the study",
            measures=_numeric_columns(table),
            units=declared,
        )

    return _table_from_raw(_read_any(path), path, mapping, declared)


def _table_from_raw(
    raw: pd.DataFrame, path: Path, mapping: Mapping[str, str], declared: Mapping[str, str]
) -> tuple[pd.DataFrame, TableInfo]:
    """A table as read (from a file, or a DataFrame given to the API), recognised by its
    columns, mapped, converted and checked; see :func:`_load_table`."""
    declared = dict(declared)
    columns = set(raw.columns)
    if mapping:
        table = apply_column_map(raw, mapping, path, declared)
        return _check_reaches(table, path, declared), TableInfo(
            path=path,
            kind="mapped",
            rows_are="movement" if "movement" in table.columns else "condition",
            first_movement=None if "excluded" in raw.columns else "include",
            note=f"columns mapped as {mapping}" + (f"; units {declared}" if declared else ""),
            measures=_numeric_columns(table),
            units=declared,
            column_map=dict(mapping),
        )
    if set(REACHES_REQUIRED) <= columns:
        table = _check_reaches(complete_schema(raw, path, declared), path, declared)
        return table, TableInfo(
            path=path,
            kind="reaches",
            rows_are="movement",
            first_movement=None,
            note="fittsbench reaches table, one row per movement",
            measures=_numeric_columns(table),
            units=declared,
        )
    if set(STUDY_ALL_DATA_COLUMNS) <= columns:
        declared = _study_units(declared, path, "all_data")
        table = _checked_study(from_study_all_data(raw, path), declared, path)
        return table, TableInfo(
            path=path,
            kind="study_all_data",
            rows_are="condition",
            first_movement="include",
            note="the study's all_data.csv: one row per participant x condition; average_mt is "
            "the mean of all 8 movements of the trial (first movement included), as in the "
            "study's published analysis",
            measures=_numeric_columns(table),
            units=declared,
        )
    if set(STUDY_ALL_TIMES_COLUMNS) <= columns:
        declared = _study_units(declared, path, "all_times")
        table = _checked_study(from_study_all_times(raw, path), declared, path)
        return table, TableInfo(
            path=path,
            kind="study_all_times",
            rows_are="movement",
            first_movement="exclude",
            note="the study's all_times file: 7 movements per trial, the first movement "
            "already dropped by the study",
            measures=_numeric_columns(table),
            units=declared,
        )
    # Any other table in fittsbench's names: the same required columns as a mapped one.
    table = _check_reaches(complete_schema(raw, path, declared), path, declared)
    return table, TableInfo(
        path=path,
        kind="table",
        rows_are="movement" if "movement" in table.columns else "condition",
        first_movement=None if "excluded" in raw.columns else "include",
        note="a table in fittsbench's column names",
        measures=_numeric_columns(table),
        units=declared,
    )


def frame_sha256(frame: pd.DataFrame) -> str:
    """A sha256 of a DataFrame's column names and values (the same frame, the same hash)."""
    import hashlib

    digest = hashlib.sha256(repr([str(c) for c in frame.columns]).encode("utf-8"))
    digest.update(pd.util.hash_pandas_object(frame, index=False).to_numpy().tobytes())
    return digest.hexdigest()


def _checked_study(table: pd.DataFrame, units: Mapping[str, str], path: Path) -> pd.DataFrame:
    """The study's files converted to seconds where declared, then checked for plausibility."""
    table = convert_units(table, units, str(path))
    if "move_time" in table.columns:
        table["move_time"] = table["mt_s"]
    for col in ("mt_s", "id_bits", "gamma"):
        table[col] = _numeric_column(table[col], col, path, required=True)
    check_plausible(table, units, str(path))
    return table
