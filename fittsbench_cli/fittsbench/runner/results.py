"""Result folders: a versioned artefact written atomically, trial by trial.

Layout::

    manifest.json          schema version, scenario and its sha256, seed, versions, commit, times
    parts/trial-NNNNNN.*   one finished trial: .json (status), .reaches.parquet, .traj.parquet
    reaches.parquet/.csv   one row per movement, sorted by trial and movement
    trials.parquet/.csv    one row per trial: status ("ok" | "failed") and reason
    trajectories.parquet   the log-rate trajectories of every trial
    coefficients.json, fitts.csv, anova.csv, posthoc.csv, report.md, plots/   (scoring)

Every file is written to a temporary name in the same folder and renamed, so a killed run
leaves whole files only; the parts make ``--resume`` possible.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from fittsbench.config.scenario import Scenario
from fittsbench.core.errors import ResultsError
from fittsbench.core.io import (
    atomic_path,
    write_csv_atomic,
    write_json_atomic,
    write_parquet_atomic,
    write_text_atomic,
)
from fittsbench.core.schema import (
    REACH_COLUMNS,
    REACH_TYPES,
    ReachRecord,
    TrialResult,
    TrialSpec,
    reach_columns_problem,
)
from fittsbench.plugin.geometry import RingGeometry
from fittsbench.runner.manifest import MANIFEST, SCHEMA_VERSION, new_manifest, read_manifest  # noqa: F401 (re-exported)

PARTS = "parts"

__all__ = ["REACH_COLUMNS", "TRIAL_COLUMNS"]  # REACH_COLUMNS: fields of core.schema.ReachRecord
TRIAL_COLUMNS = (
    "trial",
    "arbiter",
    "human_model",
    "participant",
    "order",
    "ring",
    "radius_m",
    "width_m",
    "id_bits",
    "gamma",
    "status",
    "reason",
    "n_movements",
    "steps",
    "max_ik_error_m",
    "limit_clipped_steps",
    "wall_s",
)


# --- atomic writes (one implementation: fittsbench.core.io) --------------------------------

write_text = write_text_atomic
write_json = write_json_atomic
write_csv = write_csv_atomic
write_parquet = write_parquet_atomic


# --- per-trial parts -----------------------------------------------------------------------


def part_stem(folder: Path, trial: int) -> Path:
    return folder / PARTS / f"trial-{trial:06d}"


def trial_row(
    scenario: Scenario, spec: TrialSpec, ring: RingGeometry, result: TrialResult
) -> dict[str, Any]:
    a = scenario.arbiters[spec.arbiter_index]
    return {
        "trial": spec.trial,
        "arbiter": a.display,
        "human_model": scenario.human.display,
        "participant": spec.participant,
        "order": spec.order,
        "ring": ring.label,
        "radius_m": ring.radius_m,
        "width_m": ring.width_m,
        "id_bits": ring.id_bits,
        "gamma": scenario.autonomy.levels[spec.gamma_index],
        "status": result.status.value,
        "reason": result.reason,
        "n_movements": len(result.reaches),
        "steps": result.steps,
        "max_ik_error_m": result.max_ik_error_m,
        "limit_clipped_steps": result.limit_clipped_steps,
        "wall_s": result.wall_s,
    }


def write_part(
    folder: Path, scenario: Scenario, rings: list[RingGeometry], result: TrialResult
) -> None:
    """Store one finished trial (its reaches, trajectory and status), atomically; the status
    file is written last, so its presence means the trial is complete."""
    spec = result.spec
    ring = rings[spec.ring_index]
    row = trial_row(scenario, spec, ring, result)
    stem = part_stem(folder, spec.trial)
    write_parquet(stem.with_suffix(".reaches.parquet"), reaches_table(result.reaches))
    traj = {
        "trial": np.full(len(result.trajectory["t_s"]), spec.trial, dtype=np.int64),
        **result.trajectory,
    }
    write_parquet(stem.with_suffix(".traj.parquet"), pa.table(traj))
    row[PART_KEY] = part_identity(scenario, stem)
    write_json(stem.with_suffix(".json"), row)


#: The key of a part's status file that says whose part it is (not a column of trials.csv).
PART_KEY = "part"
#: The tables of a part, beside its status file ``.json``.
PART_TABLES = (".reaches.parquet", ".traj.parquet")


def part_sha256(path: Path) -> str:
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


def part_identity(scenario: Scenario, stem: Path) -> dict[str, Any]:
    """What a part's status file records of its run and its tables: the scenario's sha256 and
    seed, and each table's sha256 (``--resume`` checks all of them)."""
    return {
        "scenario_sha256": scenario.sha256(),
        "seed": scenario.seed,
        "sha256": {s: part_sha256(stem.with_suffix(s)) for s in PART_TABLES},
    }


_DTYPES = {int: "int64", float: "float64", bool: bool, str: str}


def _frame_table(rows: list[ReachRecord]) -> pa.Table:
    """Reach records as a table through a data frame: each column ``astype`` its type."""
    df = pd.DataFrame(rows, columns=list(REACH_COLUMNS))
    for c in REACH_COLUMNS:
        df[c] = df[c].astype(_DTYPES[REACH_TYPES[c]])
    return pa.Table.from_pandas(df, preserve_index=False)


#: The reaches table's schema (Arrow types and the metadata pandas records), as the data frame
#: of one record gives it.
_REACH_SCHEMA = _frame_table([ReachRecord(*(REACH_TYPES[c]() for c in REACH_COLUMNS))]).schema
#: The NumPy type a column's values are converted to (as ``astype`` converts them: ``None`` is
#: NaN in a float column and ``False`` in a bool one; see :func:`_text` for text).
_NUMPY = {int: np.int64, float: np.float64, bool: np.bool_}


def _text(value: Any) -> str | None:
    """A text cell as pandas' ``astype(str)`` gives it: missing stays missing."""
    return None if value is None or (isinstance(value, float) and value != value) else str(value)


def reaches_table(rows: list[ReachRecord]) -> pa.Table:
    """Reach records as a table in the reaches schema (column order and types from
    :class:`~fittsbench.core.schema.ReachRecord`): the table of :func:`_frame_table`, built
    column by column (a trial writes one per part; through a data frame it cost some 13 ms,
    this way 0.3 ms)."""
    columns = list(zip(*rows, strict=True)) if rows else [()] * len(REACH_COLUMNS)
    arrays = []
    for field, values in zip(_REACH_SCHEMA, columns, strict=True):
        kind = REACH_TYPES[field.name]
        if kind is str:
            arrays.append(pa.array([_text(v) for v in values], type=field.type))
        else:
            data: np.ndarray = np.asarray(values, dtype=_NUMPY[kind])
            arrays.append(pa.array(data, type=field.type, from_pandas=True))
    return pa.Table.from_arrays(arrays, schema=_REACH_SCHEMA)


def finished_trials(folder: Path) -> set[int]:
    """Trials whose part is complete (status file present and its tables readable)."""
    done: set[int] = set()
    parts = folder / PARTS
    if not parts.is_dir():
        return done
    for status in parts.glob("trial-*.json"):
        try:
            trial = int(status.name[len("trial-") : -len(".json")])
            json.loads(status.read_text(encoding="utf-8"))
        except (ValueError, OSError):
            continue
        stem = part_stem(folder, trial)
        if (
            stem.with_suffix(".reaches.parquet").is_file()
            and stem.with_suffix(".traj.parquet").is_file()
        ):
            done.add(trial)
    return done


def _read_part(path: Path) -> pa.Table:
    """One part's table: the table ``pq.read_table`` gives, read without its dataset layer
    (whose per-file cost was most of the time of reading a part's small tables)."""
    with pq.ParquetFile(path) as handle:
        return handle.read()


def assemble(
    folder: Path, trials: Iterable[int], *, trajectories: bool = True
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Concatenate the parts, in trial order, into the run's tables (streamed for the
    trajectories, so memory does not grow with the number of trials).

    Args:
        folder: the result folder.
        trials: the trials to assemble.
        trajectories: also write ``trajectories.parquet``; ``False`` leaves it to the caller
            (:func:`write_trajectories`, which a run calls in a worker process beside the
            scoring).
    """
    trials = sorted(trials)
    rows = []
    reach_tables = []
    for t in trials:
        stem = part_stem(folder, t)
        rows.append(json.loads(stem.with_suffix(".json").read_text(encoding="utf-8")))
        table = _read_part(stem.with_suffix(".reaches.parquet"))
        problem = reach_columns_problem(table.column_names)
        if problem:
            raise ResultsError(
                f"{stem.with_suffix('.reaches.parquet')}: {problem}; it was written by another "
                "fittsbench version: run the scenario again into a new folder"
            )
        reach_tables.append(table)
    reaches = (pa.concat_tables(reach_tables) if reach_tables else reaches_table([])).to_pandas()
    trials_df = pd.DataFrame(rows, columns=list(TRIAL_COLUMNS))
    write_parquet(folder / "reaches.parquet", pa.Table.from_pandas(reaches, preserve_index=False))
    write_csv(folder / "reaches.csv", reaches)
    write_parquet(folder / "trials.parquet", pa.Table.from_pandas(trials_df, preserve_index=False))
    write_csv(folder / "trials.csv", trials_df)
    if trajectories:
        write_trajectories(folder, trials)
    return reaches, trials_df


def read_trajectory_columns(
    folder: Path, trials: pd.DataFrame | None, columns: Sequence[str]
) -> pd.DataFrame | None:
    """Some columns of a run's trajectories (``trial`` among them), from the trials' parts where
    the folder has every one (a run's scoring and verdict read them while
    ``trajectories.parquet`` is still being written), otherwise from ``trajectories.parquet``;
    the same rows either way. ``None`` when neither is there or a column is missing."""
    columns = list(columns)
    try:
        if trials is not None and len(trials):
            stems = [
                part_stem(folder, int(t)).with_suffix(".traj.parquet") for t in trials["trial"]
            ]
            if all(p.is_file() for p in stems):
                tables = [_read_part_columns(p, columns) for p in stems]
                return pa.concat_tables(tables).to_pandas() if tables else None
        path = folder / "trajectories.parquet"
        if not path.is_file():
            return None
        return pq.read_table(path, columns=columns).to_pandas()
    except (KeyError, ValueError, OSError, pa.ArrowException):
        return None


def _read_part_columns(path: Path, columns: list[str]) -> pa.Table:
    with pq.ParquetFile(path) as handle:
        return handle.read(columns=columns)


def write_trajectories(folder: Path, trials: Iterable[int]) -> None:
    """``trajectories.parquet``: the parts' trajectories in trial order, one row group per
    part, streamed (memory does not grow with the number of trials)."""
    with atomic_path(folder / "trajectories.parquet", ".tmp") as tmp:
        writer = None
        try:
            for t in sorted(trials):
                table = _read_part(part_stem(folder, t).with_suffix(".traj.parquet"))
                if writer is None:
                    writer = pq.ParquetWriter(tmp, table.schema)
                writer.write_table(table)
        finally:
            if writer is not None:
                writer.close()
        if writer is None:
            pq.write_table(pa.table({"trial": pa.array([], pa.int64())}), tmp)


def read_table(folder: Path, name: str) -> pd.DataFrame:
    """A result table, with a clear error when missing or corrupt."""
    path = folder / name
    if not path.is_file():
        raise ResultsError(f"{folder}: {name} is missing")
    try:
        return pq.read_table(path).to_pandas() if path.suffix == ".parquet" else pd.read_csv(path)
    except Exception as err:  # pyarrow raises several kinds for corrupt files
        raise ResultsError(f"{path}: unreadable ({type(err).__name__}: {err})") from None
