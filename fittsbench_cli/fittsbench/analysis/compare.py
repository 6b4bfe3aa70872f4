"""Compare result folders side by side, and check a candidate against a committed baseline.

:func:`compare_dirs` puts the adapted-Fitts coefficients, R^2 and key measures of every arbiter
of every folder side by side (``table`` rendered with rich, ``md``, ``json`` or ``csv``). Folders
of different scenarios (any difference in the manifest's ``scenario`` other than ``seed``) are
refused with the list of differences unless ``allow_mismatch``.

:func:`check_baseline` is the CI regression check, in the spirit of asv's compare: a value
**drifts** only when the change is larger than its tolerance *and* statistically distinguishable:

* ``|cand - base| > abs_tol``, and
* ``|cand - base| > rel_tol * |base|``, and
* where both folders give a standard error (the mixed-model coefficients and the mean
  movement time, whose SE is over participants' means), the difference lies
  outside the combined 95 % interval, ``|cand - base| > 1.96 * sqrt(se_base^2 + se_cand^2)``.

Default tolerances (:func:`default_tolerances`): the model's coefficients below, and every
measure of :data:`fittsbench.analysis.measures.MEASURES` that declares a ``tolerance`` (the
R² values 0.05 / 0; ``mean_mt_s`` 0.02 s / 0.05; ``throughput_bps`` 0.10 bits/s / 0.05):

============================  ============  ============
value                         abs_tol       rel_tol
============================  ============  ============
``a`` [s]                     0.05          0.10
``b1`` [s/bit]                0.02          0.10
``b2`` [s]                    0.05          0.10
``b3`` [s/bit]                0.02          0.10
============================  ============  ============

An arbiter or a value present in the baseline but missing from the candidate is a drift too;
a change of the random-effects structure used is reported but not a drift.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

from fittsbench.analysis.measures import MEASURES
from fittsbench.core.errors import ResultsError
from fittsbench.core.schema import COEFFICIENTS_SCHEMA_VERSION
from fittsbench.runner.manifest import read_manifest

COEFFICIENTS = "coefficients.json"
FORMATS = ("table", "md", "json", "csv")

#: Two-sided 95 % normal quantile for the combined interval.
Z_95 = 1.959963984540054

COEFFICIENT_NAMES = ("a", "b1", "b2", "b3")


def scalar_names() -> tuple[str, ...]:
    """The measures compared side by side and checked against a baseline: those of the table
    (:data:`fittsbench.analysis.measures.MEASURES`) marked ``compare`` or with a tolerance."""
    return tuple(m.name for m in MEASURES if m.compare or m.tolerance is not None)


@dataclass(frozen=True)
class Tolerance:
    """Tolerance of one value: drift needs ``|diff| > abs_tol`` and ``|diff| > rel_tol*|base|``."""

    abs_tol: float
    rel_tol: float

    def __post_init__(self) -> None:
        for name in ("abs_tol", "rel_tol"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and value >= 0 and math.isfinite(value)):
                raise ResultsError(f"tolerance {name} must be a finite number >= 0, got {value!r}")


#: The model's coefficients' tolerances.
COEFFICIENT_TOLERANCES: dict[str, Tolerance] = {
    "a": Tolerance(0.05, 0.10),
    "b1": Tolerance(0.02, 0.10),
    "b2": Tolerance(0.05, 0.10),
    "b3": Tolerance(0.02, 0.10),
}


def default_tolerances() -> dict[str, Tolerance]:
    """The baseline gate's tolerances: the coefficients', then every measure's that declares
    one."""
    return {
        **COEFFICIENT_TOLERANCES,
        **{m.name: Tolerance(*m.tolerance) for m in MEASURES if m.tolerance is not None},
    }


class CompareResult(NamedTuple):
    """Outcome of :func:`check_baseline`; unpacks as ``ok, text``."""

    ok: bool
    text: str


@dataclass(frozen=True)
class Drift:
    """One value checked against the baseline."""

    arbiter: str
    name: str
    base: float | None
    cand: float | None
    diff: float | None
    limit: str
    drifted: bool


@dataclass(frozen=True)
class ResultFolder:
    """A result folder's manifest and coefficients, validated."""

    path: Path
    manifest: dict[str, Any]
    coefficients: dict[str, Any]

    @property
    def label(self) -> str:
        """Short name of the folder."""
        return self.path.name or str(self.path)


def _read_json(path: Path) -> Any:
    if not path.is_file():
        raise ResultsError(f"{path}: missing; is {path.parent} a scored result folder?")
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ResultsError(f"{path}: unreadable JSON ({exc})") from None


def load_result(folder: Path | str) -> ResultFolder:
    """Read and validate ``manifest.json`` and ``coefficients.json`` of a result folder.

    Raises:
        ResultsError: Missing folder or file, unreadable JSON, another schema version, or
            missing keys; the message names the file.
    """
    folder = Path(folder)
    manifest = read_manifest(folder)
    coefficients = _read_json(folder / COEFFICIENTS)
    if not isinstance(coefficients, dict):
        raise ResultsError(f"{folder / COEFFICIENTS}: not a JSON object")
    if coefficients.get("schema_version") != COEFFICIENTS_SCHEMA_VERSION:
        raise ResultsError(
            f"{folder / COEFFICIENTS}: schema_version {coefficients.get('schema_version')!r}; "
            f"this fittsbench reads version {COEFFICIENTS_SCHEMA_VERSION}"
        )
    if not isinstance(coefficients.get("arbiters"), dict):
        raise ResultsError(f"{folder / COEFFICIENTS}: lacks the 'arbiters' object")
    return ResultFolder(folder, manifest, coefficients)


def _flatten(value: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(value, Mapping):
        out: dict[str, Any] = {}
        for key, sub in value.items():
            out.update(_flatten(sub, f"{prefix}.{key}" if prefix else str(key)))
        return out
    if isinstance(value, list):
        out = {}
        for i, sub in enumerate(value):
            out.update(_flatten(sub, f"{prefix}[{i}]"))
        return out or {prefix: []}
    return {prefix: value}


def _ignored(key: str, ignore: Sequence[str]) -> bool:
    return any(key == name or key.startswith((f"{name}[", f"{name}.")) for name in ignore)


def scenario_differences(
    first: ResultFolder, other: ResultFolder, ignore: Sequence[str] = ("seed",)
) -> list[str]:
    """Scenario settings that differ between two folders (the keys in ``ignore`` excluded,
    by default the seed)."""
    a = {k: v for k, v in _flatten(first.manifest["scenario"]).items() if not _ignored(k, ignore)}
    b = {k: v for k, v in _flatten(other.manifest["scenario"]).items() if not _ignored(k, ignore)}
    missing = object()
    diffs = []
    for key in sorted(set(a) | set(b)):
        va, vb = a.get(key, missing), b.get(key, missing)
        if va != vb:
            show_a = "<absent>" if va is missing else json.dumps(va)
            show_b = "<absent>" if vb is missing else json.dumps(vb)
            diffs.append(f"{key}: {show_a} ({first.label}) vs {show_b} ({other.label})")
    return diffs


#: Scalar values whose standard error is stored under a sibling key.
SE_KEYS = {m.name: m.se_key for m in MEASURES if m.se_key}


def _estimate(entry: Mapping[str, Any], name: str) -> tuple[float | None, float | None]:
    value = entry.get(name)
    if name in SE_KEYS and isinstance(value, int | float) and not isinstance(value, bool):
        se = entry.get(SE_KEYS[name])
        return float(value), float(se) if isinstance(se, int | float) else None
    if isinstance(value, Mapping):
        est, se = value.get("estimate"), value.get("se")
        return (
            float(est) if isinstance(est, int | float) else None,
            float(se) if isinstance(se, int | float) else None,
        )
    if isinstance(value, int | float) and not isinstance(value, bool):
        return float(value), None
    return None, None


def comparison_rows(folders: Sequence[ResultFolder]) -> list[dict[str, Any]]:
    """One row per folder x arbiter with the coefficients and key measures."""
    rows = []
    for folder in folders:
        for arbiter, entry in folder.coefficients["arbiters"].items():
            row: dict[str, Any] = {
                "result": folder.label,
                "seed": folder.manifest.get("seed"),
                "arbiter": arbiter,
            }
            for name in COEFFICIENT_NAMES:
                est, se = _estimate(entry, name)
                row[name] = est
                row[f"{name}_se"] = se
            for name in scalar_names():
                row[name] = _estimate(entry, name)[0]
            row["random_effects"] = entry.get("random_effects")
            row["n_participants"] = entry.get("n_participants")
            rows.append(row)
    return rows


def _num(value: Any, digits: int = 3) -> str:
    if value is None:
        return "—"
    if isinstance(value, float):
        return f"{value:.{digits}f}" if math.isfinite(value) else "—"
    return str(value)


def _pm(row: Mapping[str, Any], name: str) -> str:
    est, se = row.get(name), row.get(f"{name}_se")
    if est is None:
        return "—"
    return f"{est:.3f} ± {se:.3f}" if se is not None else f"{est:.3f}"


def _display() -> list[tuple[str, str]]:
    """The columns shown (key, header): the coefficients, then the compared measures."""
    names = scalar_names()
    return [
        ("result", "result"),
        ("seed", "seed"),
        ("arbiter", "arbiter"),
        ("a", "a [s]"),
        ("b1", "b1 [s/bit]"),
        ("b2", "b2 [s]"),
        ("b3", "b3 [s/bit]"),
        *((m.name, m.label) for m in MEASURES if m.name in names),
        ("random_effects", "random effects"),
        ("n_participants", "n"),
    ]


def _display_cells(row: Mapping[str, Any]) -> list[str]:
    cells = []
    for key, _ in _display():
        cells.append(_pm(row, key) if key in COEFFICIENT_NAMES else _num(row.get(key)))
    return cells


def format_rows(rows: Sequence[Mapping[str, Any]], fmt: str, notes: Sequence[str] = ()) -> str:
    """Render comparison rows as ``table`` (rich), ``md``, ``json`` or ``csv``."""
    if fmt == "json":
        return json.dumps({"rows": list(rows), "notes": list(notes)}, indent=2)
    if fmt == "csv":
        buffer = io.StringIO()
        fields = list(rows[0]) if rows else ["result", "arbiter"]
        writer = csv.DictWriter(buffer, fieldnames=fields, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
        return buffer.getvalue().rstrip("\n")
    headers = [h for _, h in _display()]
    if fmt == "md":
        lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
        lines += ["| " + " | ".join(_display_cells(r)) + " |" for r in rows]
        lines += [f"\n{n}" for n in notes]
        return "\n".join(lines)
    if fmt == "table":
        from rich.console import Console
        from rich.table import Table

        table = Table(title="fittsbench compare", show_lines=False)
        for header in headers:
            table.add_column(header, overflow="fold")
        for row in rows:
            table.add_row(*_display_cells(row))
        console = Console(file=io.StringIO(), width=200, color_system=None, record=True)
        console.print(table)
        for note in notes:
            console.print(note, markup=False, highlight=False)
        return console.export_text().rstrip("\n")
    raise ResultsError(f"format {fmt!r} is not valid; valid formats are {list(FORMATS)}")


#: Scenario keys that may differ between runs compared arbiter against arbiter: the arbiters,
#: and the name and description, which do not change a trial.
ARBITER_KEYS = ("arbiters", "name", "description")


@dataclass
class Comparison:
    """What :func:`compare_paths` found and rendered.

    Attributes:
        kind: ``"side_by_side"`` (folders of one scenario, e.g. two seeds), ``"verdict"``
            (runs that differ only in their arbiters, compared statistically) or ``"data"``
            (a simulated run beside real data).
        text: The rendered comparison.
        verdict: The verdict (kind ``"verdict"``) and the means it was fitted to.
        data: The simulation-vs-data comparison (kind ``"data"``).
    """

    kind: str
    text: str
    verdict: Any = None
    means: Any = None
    data: Any = None
    notes: list[str] | None = None


def classify(path: Path) -> str:
    """``"run"`` (a result folder of ``fittsbench run``), ``"scored"`` (a folder of
    ``fittsbench score``) or ``"table"`` (a lab's table, or the study's files)."""
    from fittsbench.analysis.data_compare import is_scored_folder

    if path.is_dir() and (path / "manifest.json").is_file():
        return "run"
    if path.is_dir() and any(
        (path / n).exists() for n in ("parts", "trials.csv", "trajectories.parquet")
    ):
        return "run"  # a run's folder without its manifest: the run reader names what is missing
    if is_scored_folder(path):
        return "scored"
    if path.is_dir() and not any(path.glob("*.csv")) and not any(path.glob("*.parquet")):
        return "run"  # not a table either: let the run reader name what is missing
    if not path.exists():
        return "run"
    return "table"


def _run_folder(path: Path) -> ResultFolder:
    """Manifest, and coefficients where the folder is scored."""
    manifest = read_manifest(path)
    coefficients: dict[str, Any] = {"arbiters": {}}
    if (path / COEFFICIENTS).is_file():
        coefficients = load_result(path).coefficients
    return ResultFolder(path, manifest, coefficients)


def _arbiter_labels(folder: ResultFolder) -> list[str]:
    specs = folder.manifest["scenario"].get("arbiters") or []
    return [str(a.get("label") or a.get("name")) for a in specs if isinstance(a, Mapping)]


def compare_paths(
    paths: Sequence[Path | str],
    *,
    allow_mismatch: bool = False,
    fmt: str = "table",
    options: Any = None,
    column_map: Mapping[str, str] | None = None,
    first_movement: str = "exclude",
) -> Comparison:
    """Compare result folders, or a run with real data, answering the question they pose.

    * Runs of one scenario with the same arbiters (e.g. two seeds): coefficients side by side.
    * Runs that differ only in their arbiters (one folder holding several arbiters, or
      folders of the same scenario and seed with other arbiters): one model over every arbiter
      (:mod:`fittsbench.analysis.verdicts`), the differences with intervals and tests.
    * One run and real data (a ``fittsbench score`` folder, or a lab's table): the simulation
      beside the data, cell by cell and coefficient by coefficient
      (:mod:`fittsbench.analysis.data_compare`).

    Args:
        paths: Result folders, a ``score`` folder or a table.
        allow_mismatch: Put runs of different scenarios side by side anyway.
        fmt: ``"table"``, ``"md"``, ``"json"`` or ``"csv"``.
        options: :class:`fittsbench.analysis.verdicts.VerdictOptions` for a verdict.
        column_map: For a lab's table: ``{our_column: their_column}``.
        first_movement: For a lab's table that flags first movements: the rule to apply.

    Raises:
        ResultsError: Missing or corrupt folders, scenarios that differ in other keys than the
            arbiters (listed), arbiters compared across different seeds.
        DataError: Data that cannot be compared.
    """
    if fmt not in FORMATS:
        raise ResultsError(f"format {fmt!r} is not valid; valid formats are {list(FORMATS)}")
    if not paths:
        raise ResultsError("no result folder to compare")
    resolved = [Path(p) for p in paths]
    kinds = [classify(p) for p in resolved]
    if any(k != "run" for k in kinds):
        return _compare_data(resolved, kinds, fmt, column_map, first_movement)
    folders = [_run_folder(p) for p in resolved]
    label_sets = [_arbiter_labels(f) for f in folders]
    same_arbiters = all(labels == label_sets[0] for labels in label_sets)
    several = len({a for labels in label_sets for a in labels}) > 1
    if same_arbiters and (len(folders) > 1 or not several):
        return Comparison("side_by_side", _side_by_side(folders, allow_mismatch, fmt))
    notes = _pairing_notes(folders, allow_mismatch)
    if notes is None:
        return Comparison("side_by_side", _side_by_side(folders, True, fmt))
    return _verdict_comparison(folders, fmt, options, notes)


def _pairing_notes(folders: list[ResultFolder], allow_mismatch: bool) -> list[str] | None:
    """Whether runs with other arbiters can be compared paired: the notes on the scenario's
    differences that affect no trial when every run differs from the first in its arbiters
    only and has its seed; None when they differ in more and ``allow_mismatch`` puts them side
    by side. Raises ResultsError for such runs without ``allow_mismatch``."""
    notes: list[str] = []
    for other in folders[1:]:
        diffs = scenario_differences(folders[0], other, ignore=("seed", *ARBITER_KEYS))
        if diffs and not allow_mismatch:
            listing = "\n  ".join(diffs)
            raise ResultsError(
                f"{other.path} was run with a different scenario than {folders[0].path} in more "
                f"than its arbiters:\n  {listing}\nonly runs that differ in their arbiters are "
                "compared statistically; use --allow-mismatch to put them side by side"
            )
        if diffs:
            return None
        if other.manifest.get("seed") != folders[0].manifest.get("seed"):
            if allow_mismatch:
                return None
            raise ResultsError(
                f"{other.path} (seed {other.manifest.get('seed')}) and {folders[0].path} (seed "
                f"{folders[0].manifest.get('seed')}) have other seeds, so other synthetic "
                "participants: their arbiters cannot be compared paired; run both with the same "
                "--seed (or use --allow-mismatch to put them side by side)"
            )
        cosmetic = scenario_differences(folders[0], other, ignore=("seed", "arbiters"))
        notes += [f"differs, without effect on a trial: {d}" for d in cosmetic]
    return notes


def _verdict_comparison(
    folders: list[ResultFolder], fmt: str, options: Any, notes: list[str]
) -> Comparison:
    """One model over the arbiters of ``folders`` (:mod:`fittsbench.analysis.verdicts`), its
    text in ``fmt``."""
    from fittsbench.analysis.verdicts import verdict_from_folders

    labels = {f.path: f.label for f in folders}
    if len(set(labels.values())) < len(labels):
        labels = {f.path: str(f.path) for f in folders}
    verdict, means = verdict_from_folders([f.path for f in folders], options, labels)
    verdict.notes += notes
    head = (
        "runs: "
        + ", ".join(f"{f.label} (seed {f.manifest.get('seed')})" for f in folders)
        + f"; scenario {folders[0].manifest['scenario'].get('name')!r}"
    )
    if fmt == "json":
        text = json.dumps(
            {
                "kind": "verdict",
                "runs": [str(f.path) for f in folders],
                "rows": comparison_rows(folders),
                "verdict": verdict.to_dict(),
            },
            indent=2,
            sort_keys=True,
        )
    elif fmt == "csv":
        from fittsbench.analysis.verdicts import summary_rows

        text = format_rows(summary_rows(verdict), "csv")
    else:
        text = head + "\n" + verdict.to_text(markdown=fmt == "md")
    return Comparison("verdict", text, verdict=verdict, means=means, notes=notes)


def _compare_data(
    paths: list[Path],
    kinds: list[str],
    fmt: str,
    column_map: Mapping[str, str] | None,
    first_movement: str,
) -> Comparison:
    from fittsbench.analysis.data_compare import (
        compare_with_data,
        load_data_table,
        load_scored_folder,
    )

    runs = [p for p, k in zip(paths, kinds, strict=True) if k == "run"]
    data = [(p, k) for p, k in zip(paths, kinds, strict=True) if k != "run"]
    if len(runs) != 1 or len(data) != 1:
        raise ResultsError(
            "a simulation is compared with real data one to one: give one result folder of "
            "`fittsbench run` and one `fittsbench score` folder or data table, got "
            f"{len(runs)} run(s) and {len(data)} data source(s)"
        )
    path, kind = data[0]
    side = (
        load_scored_folder(path)
        if kind == "scored"
        else load_data_table(path, first_movement, column_map)
    )
    result = compare_with_data(runs[0], side)
    if fmt == "json":
        payload = {"kind": "data", **result.to_dict()}
        payload["rows"] = payload["cells"]  # what the Python API's compare() tabulates
        text = json.dumps(payload, indent=2, sort_keys=True)
    elif fmt == "csv":
        text = format_rows(result.cells.to_dict(orient="records"), "csv")
    else:
        text = result.to_text(markdown=fmt == "md")
    return Comparison("data", text, data=result)


def compare_dirs(
    dirs: Sequence[Path | str],
    allow_mismatch: bool = False,
    fmt: str = "table",
    options: Any = None,
) -> str:
    """The rendered comparison of :func:`compare_paths` (kept for the API and scripts).

    Args:
        dirs: Result folders (each with ``manifest.json`` and ``coefficients.json``), or one
            run and real data.
        allow_mismatch: Compare folders whose scenarios differ (the differences are listed
            under the table).
        fmt: ``"table"``, ``"md"``, ``"json"`` or ``"csv"``.
        options: Verdict options (for runs that differ in their arbiters).

    Returns:
        The rendered comparison.

    Raises:
        ResultsError: A folder is missing or corrupt, the format is unknown, or the scenarios
            differ and ``allow_mismatch`` is false.
    """
    return compare_paths(dirs, allow_mismatch=allow_mismatch, fmt=fmt, options=options).text


def _side_by_side(folders: list[ResultFolder], allow_mismatch: bool, fmt: str) -> str:
    """Coefficients, R^2 and key measures of every arbiter of every folder, side by side."""
    folders = [f if f.coefficients.get("arbiters") else load_result(f.path) for f in folders]
    notes: list[str] = []
    for other in folders[1:]:
        diffs = scenario_differences(folders[0], other)
        if diffs and not allow_mismatch:
            listing = "\n  ".join(diffs)
            raise ResultsError(
                f"{other.path} was run with a different scenario than {folders[0].path}:\n  "
                f"{listing}\nuse --allow-mismatch to compare them anyway"
            )
        if diffs:
            notes.append(
                f"scenario differs ({other.label} vs {folders[0].label}): " + "; ".join(diffs)
            )
    return format_rows(comparison_rows(folders), fmt, notes)


def parse_tolerances(
    tolerances: Mapping[str, Any] | None,
) -> dict[str, Tolerance]:
    """Merge user tolerances into the defaults.

    Accepted keys: ``"abs"`` / ``"rel"`` (one value for every coefficient), or a value name
    (``"b1"``, ``"r2_marginal"``, ...) mapped to a :class:`Tolerance`, an ``(abs, rel)`` pair
    or ``{"abs": ..., "rel": ...}``.

    Raises:
        ResultsError: Unknown names or invalid numbers.
    """
    defaults = default_tolerances()
    merged = dict(defaults)
    if not tolerances:
        return merged
    global_abs, global_rel = tolerances.get("abs"), tolerances.get("rel")
    if global_abs is not None or global_rel is not None:
        merged = {
            name: Tolerance(
                float(global_abs) if global_abs is not None else tol.abs_tol,
                float(global_rel) if global_rel is not None else tol.rel_tol,
            )
            for name, tol in merged.items()
        }
    for name, value in tolerances.items():
        if name in ("abs", "rel"):
            continue
        if name not in defaults:
            raise ResultsError(
                f"tolerance for unknown value {name!r}; valid names are "
                f"{sorted(defaults)} or 'abs' / 'rel' for all"
            )
        if isinstance(value, Tolerance):
            merged[name] = value
        elif isinstance(value, Mapping):
            merged[name] = Tolerance(
                float(value.get("abs", merged[name].abs_tol)),
                float(value.get("rel", merged[name].rel_tol)),
            )
        elif isinstance(value, Sequence) and len(value) == 2:
            merged[name] = Tolerance(float(value[0]), float(value[1]))
        else:
            raise ResultsError(f"tolerance for {name!r} must be (abs, rel), got {value!r}")
    return merged


def _check_value(
    arbiter: str,
    name: str,
    b_entry: Mapping[str, Any],
    c_entry: Mapping[str, Any],
    tol: Tolerance,
) -> Drift | None:
    """One value of one arbiter against the baseline; ``None`` when the baseline lacks it.

    A value that is missing, NaN or infinite on either side is a drift: a CI gate must not
    pass on nothing (every comparison with NaN is false, so it would never drift)."""
    b_val, b_se = _estimate(b_entry, name)
    c_val, c_se = _estimate(c_entry, name)
    if b_val is None:
        return None  # nothing to regress against (e.g. no throughput in the baseline)
    if c_val is None:
        return Drift(arbiter, name, b_val, None, None, "missing in candidate", True)
    if not math.isfinite(b_val):
        return Drift(arbiter, name, b_val, c_val, None, f"baseline value is {b_val}", True)
    if not math.isfinite(c_val):
        return Drift(
            arbiter, name, b_val, c_val, None, f"candidate value is {c_val}; valid: finite", True
        )
    diff = c_val - b_val
    limit = max(tol.abs_tol, tol.rel_tol * abs(b_val))
    beyond = abs(diff) > tol.abs_tol and abs(diff) > tol.rel_tol * abs(b_val)
    limit_text = f"tol {limit:.3g}"
    if b_se is not None and c_se is not None:
        ci = Z_95 * math.hypot(b_se, c_se)
        if not math.isfinite(ci):
            # a NaN or infinite standard error would hide any drift behind the interval
            return Drift(arbiter, name, b_val, c_val, diff, f"standard error is {ci}", True)
        beyond = beyond and abs(diff) > ci
        limit_text += f", 95% CI {ci:.3g}"
    return Drift(arbiter, name, b_val, c_val, diff, limit_text, beyond)


def _per_gamma_checks(
    arbiter: str,
    b_entry: Mapping[str, Any],
    c_entry: Mapping[str, Any],
    tolerances: Mapping[str, Tolerance],
) -> list[Drift]:
    """The mean movement time at each of the baseline's gammas (``mean_mt_s@GAMMA``), with
    ``mean_mt_s``'s tolerance and the per-gamma standard errors where both folders hold them.
    An arbiter that changes how it assists can keep its overall mean within the combined
    interval of a few participants while its mean at the highest gamma moves by a third."""
    tol = tolerances.get("mean_mt_s")
    base_means = b_entry.get("mean_mt_by_gamma_s")
    if tol is None or not isinstance(base_means, Mapping):
        return []
    cand_means = c_entry.get("mean_mt_by_gamma_s")
    cand_means = cand_means if isinstance(cand_means, Mapping) else {}
    b_se = b_entry.get("mean_mt_by_gamma_se_s") or {}
    c_se = c_entry.get("mean_mt_by_gamma_se_s") or {}
    checks = []
    for gamma in base_means:
        name = f"mean_mt_s@{gamma}"
        base = {name: {"estimate": base_means[gamma], "se": b_se.get(gamma)}}
        cand = {name: {"estimate": cand_means.get(gamma), "se": c_se.get(gamma)}}
        check = _check_value(arbiter, name, base, cand, tol)
        if check is not None:
            checks.append(check)
    return checks


def baseline_drifts(
    base: ResultFolder, cand: ResultFolder, tolerances: Mapping[str, Tolerance]
) -> tuple[list[Drift], list[str]]:
    """Check every value of every baseline arbiter; return the checks and extra notes."""
    checks: list[Drift] = []
    notes: list[str] = []
    base_arbiters = base.coefficients["arbiters"]
    cand_arbiters = cand.coefficients["arbiters"]
    if base.coefficients.get("first_movement") != cand.coefficients.get("first_movement"):
        checks.append(
            Drift(
                "*",
                "first_movement",
                None,
                None,
                None,
                f"rule {base.coefficients.get('first_movement')!r} -> "
                f"{cand.coefficients.get('first_movement')!r}",
                True,
            )
        )
    for arbiter, b_entry in base_arbiters.items():
        c_entry = cand_arbiters.get(arbiter)
        if c_entry is None:
            checks.append(
                Drift(arbiter, "(arbiter)", None, None, None, "missing in candidate", True)
            )
            continue
        if b_entry.get("random_effects") != c_entry.get("random_effects"):
            notes.append(
                f"{arbiter}: random effects {b_entry.get('random_effects')!r} -> "
                f"{c_entry.get('random_effects')!r}"
            )
        for name, tol in tolerances.items():
            check = _check_value(arbiter, name, b_entry, c_entry, tol)
            if check is not None:
                checks.append(check)
        checks += _per_gamma_checks(arbiter, b_entry, c_entry, tolerances)
    for arbiter in cand_arbiters:
        if arbiter not in base_arbiters:
            notes.append(f"{arbiter}: new in the candidate (not in the baseline)")
    return checks, notes


def check_baseline(
    base_dir: Path | str,
    cand_dir: Path | str,
    tolerances: Mapping[str, Any] | None = None,
) -> CompareResult:
    """CI regression check of a candidate result folder against a baseline.

    Args:
        base_dir: The committed baseline folder.
        cand_dir: The freshly computed folder.
        tolerances: Overrides of :func:`default_tolerances` (see :func:`parse_tolerances`).

    Returns:
        ``CompareResult(ok, text)``: ``ok`` is false when any value drifts; ``text`` lists
        every checked value, drifts first.

    Raises:
        ResultsError: A folder is missing or corrupt, or the two were run with different
            scenarios (the seed excepted): regenerate the baseline instead.
    """
    base = load_result(base_dir)
    cand = load_result(cand_dir)
    diffs = scenario_differences(base, cand)
    if diffs:
        raise ResultsError(
            f"{cand.path} was run with a different scenario than the baseline {base.path}:\n  "
            + "\n  ".join(diffs)
            + "\nregenerate the baseline if the scenario change is intended"
        )
    checks, notes = baseline_drifts(base, cand, parse_tolerances(tolerances))
    drifted = [c for c in checks if c.drifted]
    lines = [
        (
            f"baseline {base.path} (seed {base.manifest.get('seed')}) vs candidate {cand.path} "
            f"(seed {cand.manifest.get('seed')})"
        )
    ]
    if not checks:
        lines.append(
            f"FAIL: nothing to check: the baseline {base.path} has no finite coefficient of "
            "any arbiter"
        )
    elif drifted:
        not_finite = [c for c in drifted if c.diff is None and c.cand is not None]
        lines.append(f"DRIFT: {len(drifted)} value(s) beyond tolerance")
        if not_finite:
            lines.append(
                f"FAIL: {len(not_finite)} value(s) NaN or infinite (a fit that did not converge "
                "or a folder scored on no data); valid: finite numbers"
            )
    else:
        lines.append(f"ok: {len(checks)} value(s) within tolerance")
    header = f"{'':2}{'arbiter':<20} {'value':<16} {'baseline':>10} {'candidate':>10} {'diff':>10}  limit"
    lines.append(header)
    for check in sorted(checks, key=lambda c: not c.drifted):
        mark = "!!" if check.drifted else "  "
        lines.append(
            f"{mark}{check.arbiter:<20} {check.name:<16} {_num(check.base, 4):>10} "
            f"{_num(check.cand, 4):>10} {_num(check.diff, 4):>10}  {check.limit}"
        )
    lines += [f"note: {n}" for n in notes]
    return CompareResult(bool(checks) and not drifted, "\n".join(lines))
