"""The Python API for notebooks and scripts: run, load, score and compare.

Every function imports the heavy parts (MuJoCo, Pinocchio, statsmodels, matplotlib) when it is
called, so ``import fittsbench`` stays cheap. See ``docs/api.md`` for a worked example.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fittsbench.core.counts import MAX_JOBS, check_count
from fittsbench.core.errors import DataError, FittsbenchError, ResultsError, ScenarioError
from fittsbench.core.guard import project_errors
from fittsbench.core.paths import check_path

if TYPE_CHECKING:
    import pandas as pd

    from fittsbench.config.scenario import Scenario
    from fittsbench.pipelines import ScoreSummary
    from fittsbench.runner.session import RunSummary


#: Largest seed: trial seeds derive from it and are stored as 64-bit integers.
MAX_SEED = 2**63 - 1


def _path(name: str, value: Any, kind: type[FittsbenchError]) -> Path:
    """Argument ``name`` as a path, or ``kind`` naming the value and what is valid."""
    valid = "valid: a str or pathlib.Path naming a file or folder"
    if isinstance(value, bytes) or not isinstance(value, str | Path):
        raise kind(f"{name}: {shorten_repr(value)} ({type(value).__name__}) is not a path; {valid}")
    if str(value) == "":
        raise kind(f"{name}: an empty path; {valid}")
    return check_path(name, value, kind)


def shorten_repr(value: Any) -> str:
    from fittsbench.core.errors import shorten

    return shorten(repr(value))


@project_errors(ScenarioError)
def load_scenario(scenario: str | Path | Scenario = "pan2025") -> Scenario:
    """A validated scenario.

    Args:
        scenario: a shipped scenario's name (``"pan2025"``, ``"quick"``, ...), a YAML file, a
            mapping with the YAML's content, or a ``Scenario`` (returned as is).

    Raises:
        ScenarioError: for an unknown name, a missing file or invalid values.
    """
    from fittsbench.config.scenario import Scenario, parse_scenario
    from fittsbench.config.scenario import load_scenario as load_file

    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, dict):
        return parse_scenario(scenario)
    if isinstance(scenario, str | Path):
        return load_file(_path("scenario", scenario, ScenarioError))
    raise ScenarioError(
        f"scenario: {shorten_repr(scenario)} ({type(scenario).__name__}) is not valid; valid: a "
        "shipped scenario's name, a YAML file's path, a mapping or a Scenario"
    )


@project_errors(ScenarioError)
def run(
    scenario: str | Path | Scenario = "pan2025",
    out: str | Path | None = None,
    *,
    seed: int | None = None,
    jobs: int | None = None,
    progress: bool = False,
) -> RunSummary:
    """Run a scenario into a scored result folder (what ``fittsbench run`` does).

    Args:
        scenario: see :func:`load_scenario`.
        out: the result folder, new or empty (default: ``runs/<name>-<time stamp>``).
        seed: override the scenario's seed.
        jobs: worker processes (default: all cores; 1 runs in this process).
        progress: show a progress bar.

    Returns:
        How the run ended (``out_dir``, ``n_trials``, ``n_failed``, ``failures``, ...).

    Raises:
        ScenarioError: for a scenario that cannot run, a seed below 0 or a ``jobs`` outside
            1 to 1,024 (nothing is written).
        ResultsError: for an output folder that is not empty.
    """
    from fittsbench.runner.executor import ExecutorOptions, default_jobs
    from fittsbench.runner.session import default_out_dir
    from fittsbench.scored_run import run_scenario

    if seed is not None:
        check_count("seed", seed, 0, MAX_SEED)
    if jobs is not None:
        check_count("jobs", jobs, 1, MAX_JOBS)
    sc = load_scenario(scenario)
    if seed is not None:
        sc = sc.model_copy(update={"seed": int(seed)})
    out_dir = _path("out", out, ResultsError) if out is not None else default_out_dir(sc)
    options = ExecutorOptions(jobs=int(jobs) if jobs is not None else default_jobs())
    return run_scenario(sc, out_dir, options, progress=progress)


@dataclass(frozen=True)
class Result:
    """A result folder loaded into pandas.

    Attributes:
        path: the folder.
        manifest: ``manifest.json`` (scenario, seed, versions, status, ...).
        reaches: one row per movement (``reaches.parquet``).
        trials: one row per trial (``trials.parquet``).
        coefficients: ``coefficients.json`` (empty when the folder is not scored).
    """

    path: Path
    manifest: dict[str, Any]
    reaches: pd.DataFrame
    trials: pd.DataFrame
    coefficients: dict[str, Any]

    @project_errors(ResultsError)
    def trajectories(self, trials: Sequence[int] | None = None) -> pd.DataFrame:
        """The log-rate trajectories (``trajectories.parquet``), optionally of some trials.

        Args:
            trials: trial numbers to read (default: every trial; this can be large).
        """
        import pyarrow.parquet as pq

        path = self.path / "trajectories.parquet"
        if trials is not None:
            if isinstance(trials, str | bytes) or not isinstance(trials, Sequence | set):
                raise ResultsError(
                    f"trials: {shorten_repr(trials)} is not valid; valid: a list of trial numbers"
                )
            trials = [check_count("trials[]", t, 0, MAX_SEED, ResultsError) for t in trials]
        if not path.is_file():
            raise ResultsError(f"{path}: missing; this result folder has no trajectories")
        filters = None if trials is None else [("trial", "in", list(trials))]
        return pq.read_table(path, filters=filters).to_pandas()


@project_errors(ResultsError)
def load(result_dir: str | Path) -> Result:
    """Load a result folder of ``fittsbench run``.

    Args:
        result_dir: the folder.

    Raises:
        ResultsError: for a missing folder, another schema version, missing tables, or a
            reaches table whose columns are not the reach schema's.
    """
    from fittsbench.core.schema import reach_columns_problem
    from fittsbench.runner import results

    folder = _path("result_dir", result_dir, ResultsError)
    manifest = results.read_manifest(folder)
    coefficients_path = folder / "coefficients.json"
    coefficients = (
        json.loads(coefficients_path.read_text(encoding="utf-8"))
        if coefficients_path.is_file()
        else {}
    )
    reaches = results.read_table(folder, "reaches.parquet")
    problem = reach_columns_problem(reaches.columns)
    if problem:
        raise ResultsError(f"{folder / 'reaches.parquet'}: {problem}")
    return Result(
        path=folder,
        manifest=manifest,
        reaches=reaches,
        trials=results.read_table(folder, "trials.parquet"),
        coefficients=coefficients,
    )


@project_errors(DataError)
def score(
    data: str | Path | pd.DataFrame,
    out: str | Path,
    *,
    measures: Sequence[str] = (),
    first_movement: str = "exclude",
    column_map: dict[str, str] | None = None,
    units: dict[str, str] | str | None = None,
    random_effects: str = "auto",
    force: bool = False,
) -> ScoreSummary:
    """Score a reaches table (what ``fittsbench score`` does): coefficients, tables, reports.

    A DataFrame is read as a file with its columns would be: mapped, converted from the
    declared units and checked against the ranges of a Fitts task (a table in milliseconds
    declared as seconds is refused, naming the ``units`` that would read it).

    Args:
        data: a reaches DataFrame, a reaches file, a result folder, or the study's files.
        out: folder for the outputs (``coefficients.json``, ``report.md``, ``report.html``, ...).
        measures: columns to analyse besides ``mt_s``.
        first_movement: ``exclude`` or ``include`` the first movement of each trial.
        column_map: ``{ours: theirs}`` column names.
        units: the table's units, e.g. ``{"mt": "ms", "length": "cm"}`` or ``"mt=ms,length=cm"``
            (default: s, m, bits, gamma as a fraction).
        random_effects: the mixed model's random effects: ``auto`` (the richest structure the
            data support, down to the study's random intercept) or one structure, e.g.
            ``intercept`` (see ``docs/scoring.md``).
        force: write even where ``out`` holds another kind of folder (a run, a baseline,
            anything not fittsbench's): the old one is moved aside, never deleted.

    Raises:
        DataError: for a table that cannot be scored (missing, empty, no finite movement
            time, a movement time that is infinite or not above 0) or an argument of the wrong
            type.
        ResultsError: for an ``out`` that holds something else (without ``force``), the input
            itself, or a folder another fittsbench is writing.
    """
    import pandas as pd

    from fittsbench.analysis.scoring.wording import api_wording
    from fittsbench.core.errors import DataError
    from fittsbench.core.outputs import SCORE, claim_folder
    from fittsbench.pipelines import score_file
    from fittsbench.report.html_report import write_html_report

    out = _path("out", out, DataError)
    measures = _names("measures", measures)
    if first_movement not in ("exclude", "include"):
        raise DataError(f"first_movement {first_movement!r} is not valid; valid: exclude, include")
    if column_map is not None and not (
        isinstance(column_map, dict)
        and all(isinstance(k, str) and isinstance(v, str) for k, v in column_map.items())
    ):
        raise DataError(
            f"column_map: {shorten_repr(column_map)} is not valid; valid: a dict of str to str"
        )
    if isinstance(data, pd.DataFrame):
        if data.empty:
            raise DataError(
                f"data: an empty DataFrame ({data.shape[0]} rows, {data.shape[1]} columns); "
                "valid: a reaches table with one row per movement"
            )
    else:
        data = _path("data", data, DataError)
    inputs = () if isinstance(data, pd.DataFrame) else (Path(data),)
    with claim_folder(out, SCORE, force=force, inputs=inputs, option="out"):
        with api_wording():  # messages name these arguments, not the command line's options
            summary = score_file(
                data,
                out,
                measures=tuple(measures),
                first_movement=first_movement,
                column_map=column_map or {},
                units=units,
                random_effects=random_effects,
            )
        write_html_report(out)
    return summary


def _names(name: str, value: Any) -> tuple[str, ...]:
    """Argument ``name`` as a tuple of str (one str is one name)."""
    if isinstance(value, str):
        return (value,)
    if isinstance(value, Sequence | set) and all(isinstance(v, str) for v in value):
        return tuple(value)
    raise DataError(f"{name}: {shorten_repr(value)} is not valid; valid: a list of column names")


@project_errors(ResultsError)
def compare(dirs: Sequence[str | Path], *, allow_mismatch: bool = False) -> pd.DataFrame:
    """Coefficients, R^2 and key measures of every arbiter of every folder, one row each.

    Args:
        dirs: scored result folders (one path is one folder).
        allow_mismatch: compare folders whose scenarios differ.

    Raises:
        ResultsError: a folder is missing or corrupt, or the scenarios differ and
            ``allow_mismatch`` is false.
    """
    import pandas as pd

    from fittsbench.analysis.compare import compare_dirs

    if isinstance(dirs, str | Path):
        dirs = [dirs]  # one folder, not the characters of its name
    if not isinstance(dirs, Sequence | set):
        raise ResultsError(
            f"dirs: {shorten_repr(dirs)} is not valid; valid: a list of result folders"
        )
    folders = [_path(f"dirs[{i}]", d, ResultsError) for i, d in enumerate(dirs)]
    payload = json.loads(compare_dirs(folders, allow_mismatch=allow_mismatch, fmt="json"))
    return pd.DataFrame(payload["rows"])
