"""A run session: scenario -> checked -> trials streamed to a result folder -> assembled tables.

Scoring is not part of this layer: :func:`run_scenario` calls an optional ``finish`` hook with
the assembled tables before it marks the folder complete (``fittsbench.pipelines`` passes the
scoring there).
"""

from __future__ import annotations

import json
import math
import threading
import time
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import pandas as pd
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

from fittsbench.config.scenario import Scenario, parse_scenario
from fittsbench.core import interrupt
from fittsbench.core.errors import (
    EnvironmentProblem,
    FittsbenchError,
    ResultsError,
    RunError,
    ScenarioError,
    shorten,
)
from fittsbench.core.locks import LOCK_NAME, folder_lock
from fittsbench.core.outputs import BASELINE, RUN, describe, folder_kind
from fittsbench.core.schema import TrialStatus
from fittsbench.runner import results
from fittsbench.runner.executor import (
    ExecutorOptions,
    PartWritten,
    expand_trials,
    preflight,
    run_trials,
    worker_pool,
)
from fittsbench.runner.inputs import input_pins
from fittsbench.runner.resume import check_resume
from fittsbench.sim.trial import TrialSpec

EXIT_TRIAL_FAILED = 3
EXIT_INTERRUPTED = 130


@dataclass(frozen=True)
class RunTables:
    """A run's assembled tables, handed to the ``finish`` hook of :func:`run_scenario`.

    Attributes:
        out_dir: the result folder.
        scenario: the scenario run.
        reaches: one row per movement.
        trials: one row per trial.
        manifest: the manifest as written so far.
        failures: one sentence per failed trial.
        executor: worker processes the hook may hand pure work to (``None``: do it here).
    """

    out_dir: Path
    scenario: Scenario
    reaches: pd.DataFrame
    trials: pd.DataFrame
    manifest: dict[str, Any]
    failures: tuple[str, ...]
    executor: Executor | None = None


@dataclass(frozen=True)
class RunSummary:
    """How a run ended."""

    out_dir: Path
    n_trials: int
    n_failed: int
    n_run: int
    wall_s: float
    failures: tuple[str, ...]
    notes: tuple[str, ...] = ()


class _Meanwhile:
    """``fn`` in a thread of its own: started by the first :meth:`start`, joined by
    :meth:`wait` (before the process forks again or leaves the run), which raises what ``fn``
    raised. No fork happens while it runs: a process pool forks its workers at its first
    submission, before the first trial's result, and the next pool after :meth:`wait`."""

    def __init__(self, fn: Callable[[], None] | None) -> None:
        self.fn = fn
        self.thread: threading.Thread | None = None
        self.error: BaseException | None = None

    def start(self) -> None:
        if self.fn is None or self.thread is not None:
            return
        fn = self.fn

        def run() -> None:
            try:
                fn()
            except BaseException as err:  # noqa: BLE001 - raised by wait(), in the main thread
                self.error = err

        self.thread = threading.Thread(target=run, name="fittsbench-prepare", daemon=True)
        self.thread.start()

    def wait(self, raise_error: bool = True) -> None:
        if self.thread is None:
            return
        self.thread.join()
        if raise_error and self.error is not None:
            raise self.error


def default_out_dir(scenario: Scenario) -> Path:
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{scenario.name}-{stamp}"


def scenario_from_manifest(folder: Path) -> Scenario:
    """The scenario a result folder was run with (for ``--resume``)."""
    manifest = results.read_manifest(folder)
    data = dict(manifest["scenario"])
    return parse_scenario(
        data, source=f"{folder / results.MANIFEST}", base_dir=manifest.get("base_dir", ".")
    )


def _non_finite(value: Any, path: str = "") -> str | None:
    if isinstance(value, float) and not math.isfinite(value):
        return path or "<value>"
    if isinstance(value, dict):
        for k, v in value.items():
            found = _non_finite(v, f"{path}.{k}" if path else str(k))
            if found:
                return found
    if isinstance(value, list | tuple):
        for i, v in enumerate(value):
            found = _non_finite(v, f"{path}[{i}]")
            if found:
                return found
    return None


def check_round_trip(scenario: Scenario) -> None:
    """Refuse a scenario that the manifest could not store exactly (so could not resume).

    Raises:
        ScenarioError: naming a non-finite value, or a scenario that parses differently once
            stored.
    """
    plain = scenario.model_dump()  # Python values (the JSON dump writes NaN as null)
    where = _non_finite(plain)
    if where:
        raise ScenarioError(
            f"{where}: {shorten(repr(_lookup(plain, where)), 40)} is not a finite number; valid: "
            "finite numbers (a result folder stores every value exactly)"
        )
    data = scenario.canonical()
    again = parse_scenario(json.loads(json.dumps(data)), base_dir=scenario.base_dir)
    if again.sha256() != scenario.sha256() or _lists(again.model_dump()) != _lists(plain):
        raise ScenarioError(
            "the scenario does not read back the same once stored in the manifest; "
            "check plug-in parameters for values JSON cannot hold"
        )


def _lists(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _lists(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_lists(v) for v in value]
    return value


def _lookup(data: Any, path: str) -> Any:
    import re

    cur = data
    for key, index in re.findall(r"([^.\[\]]+)|\[(\d+)\]", path):
        try:
            cur = cur[int(index)] if index else cur[key]
        except (KeyError, IndexError, TypeError):
            return None
    return cur


def run_scenario(
    scenario: Scenario,
    out_dir: Path,
    options: ExecutorOptions,
    *,
    resume: bool = False,
    progress: bool = True,
    finish: Callable[[RunTables], None] | None = None,
    prepare: Callable[[], None] | None = None,
) -> RunSummary:
    """Run every (missing) trial of ``scenario`` into ``out_dir`` and assemble its tables.

    Args:
        scenario: the scenario.
        out_dir: the result folder (new, or the one to resume).
        options: executor and workers.
        resume: continue the interrupted run in ``out_dir``.
        progress: show a progress bar.
        finish: called with the assembled tables before the folder is marked complete (the
            scoring, for ``fittsbench run``).
        prepare: called once while the trials run, in a thread of its own, when the first
            trial has finished (the workers are running by then), and waited for before the
            work after the trials: where ``finish``'s imports go, so that they overlap the
            trials instead of delaying the workers' start (the main thread stays free to act
            on a signal at once).

    Raises:
        ScenarioError: before anything is written, for a scenario that cannot run.
        ResultsError: for an output folder that cannot be used.
        KeyboardInterrupt: after saving the finished trials and marking the folder interrupted.
    """
    with folder_lock(out_dir, "--resume" if resume else "--out"):
        return _run_locked(scenario, out_dir, options, resume, progress, finish, prepare)


def _check_resumable(out_dir: Path) -> dict[str, Any]:
    """The manifest of an unfinished run in ``out_dir``.

    Raises:
        ResultsError: a folder that is not a run (a baseline, a scoring), a live study, or a
            finished run: nothing of it is touched.
    """
    kind = folder_kind(out_dir)
    valid = "valid: the folder of an interrupted `fittsbench run`"
    if kind not in (RUN, BASELINE):  # an interrupted run may hold its manifest alone
        what = describe(kind) if kind else "an empty or missing folder"
        raise ResultsError(f"--resume: {out_dir} is {what}, not an unfinished run; {valid}")
    manifest = results.read_manifest(out_dir)
    if manifest.get("kind") == "live":
        raise ResultsError(
            f"--resume: {out_dir} is a live study; continue it with `fittsbench live --resume`"
        )
    status = manifest.get("status")
    if status not in ("running", "interrupted"):
        what = describe(kind) if kind == BASELINE else f"a finished run (status {status!r})"
        raise ResultsError(
            f"--resume: {out_dir} is {what}: nothing to resume; {valid} (a finished run is "
            "scored with `fittsbench score`, re-run into a new folder)"
        )
    return manifest


def _opening_manifest(
    scenario: Scenario,
    out_dir: Path,
    resume: bool,
    pins: dict[str, Any],
    specs: list[TrialSpec],
    rings: Any,
) -> tuple[dict[str, Any], list[str]]:
    """The manifest a run starts from (a resumed run's, checked against this scenario and its
    parts, with the resume's notes; or a new one for an empty ``out_dir``)."""
    if resume:
        manifest = _check_resumable(out_dir)
        if manifest["scenario_sha256"] != scenario.sha256():
            raise ResultsError(
                f"{out_dir}: was run with another scenario; cannot resume it with this one"
            )
        return manifest, check_resume(out_dir, manifest, pins, scenario, specs, rings)
    if out_dir.exists() and (
        not out_dir.is_dir() or any(p.name != LOCK_NAME for p in out_dir.iterdir())
    ):
        raise ResultsError(
            f"output folder {out_dir} exists and is not empty; choose another --out, or "
            f"continue it with: fittsbench run --resume {out_dir}"
        )
    manifest = results.new_manifest(scenario, len(specs))
    manifest["base_dir"] = scenario.base_dir
    manifest["inputs"] = pins
    return manifest, []


def _run_todo(
    scenario: Scenario,
    todo: list[TrialSpec],
    options: ExecutorOptions,
    progress: bool,
    on_result: Callable[[PartWritten], None],
    out_dir: Path,
) -> None:
    """Run the trials still to do, with a progress bar when asked."""
    if not (progress and todo):
        run_trials(scenario, todo, options, on_result, parts_dir=out_dir)
        return
    with Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        transient=False,
    ) as bar:
        task = bar.add_task(f"{scenario.name}: trials", total=len(todo))

        def tick(res: PartWritten) -> None:
            bar.advance(task)
            on_result(res)

        run_trials(scenario, todo, options, tick, parts_dir=out_dir)


def _tail(
    scenario: Scenario,
    out_dir: Path,
    specs: list[TrialSpec],
    manifest: dict[str, Any],
    finish: Callable[[RunTables], None] | None,
    jobs: int,
) -> tuple[int, tuple[str, ...]]:
    """The tables of every trial, then ``finish`` (scoring, plots, reports) on ``jobs`` local
    workers; the trajectories table, which nothing after it reads, is written in one of them
    meanwhile. Returns the failed trials' number and their descriptions."""
    with worker_pool(jobs, out_dir) as pool:
        trial_ids = [s.trial for s in specs]
        trajectories = (
            None if pool is None else pool.submit(results.write_trajectories, out_dir, trial_ids)
        )
        reaches, trials = results.assemble(out_dir, trial_ids, trajectories=trajectories is None)
        n_failed = int((trials["status"] != TrialStatus.OK.value).sum())
        all_failures = tuple(
            f"trial {r.trial} ({r.arbiter}, participant {r.participant}, {r.ring}, gamma {r.gamma:g}): {r.reason}"
            for r in trials.itertuples()
            if r.status != TrialStatus.OK.value
        )
        if finish is not None:
            finish(RunTables(out_dir, scenario, reaches, trials, manifest, all_failures, pool))
        if trajectories is not None:
            trajectories.result()
    return n_failed, all_failures


def _run_locked(
    scenario: Scenario,
    out_dir: Path,
    options: ExecutorOptions,
    resume: bool,
    progress: bool,
    finish: Callable[[RunTables], None] | None,
    prepare: Callable[[], None] | None,
) -> RunSummary:
    """:func:`run_scenario`'s work, with ``out_dir`` locked for this process."""
    t0 = time.perf_counter()
    env = preflight(scenario)
    if not resume:
        check_round_trip(scenario)
    specs = expand_trials(scenario)
    pins = input_pins(scenario)
    manifest_path = out_dir / results.MANIFEST
    manifest, notes = _opening_manifest(scenario, out_dir, resume, pins, specs, env.rings)
    done = results.finished_trials(out_dir)
    todo = [s for s in specs if s.trial not in done]

    meanwhile = _Meanwhile(prepare)

    def on_result(res: PartWritten) -> None:
        """The part is on disk already (written by the process that ran the trial)."""
        meanwhile.start()

    def mark_interrupted() -> None:
        manifest["status"] = "interrupted"
        try:
            results.write_json(manifest_path, manifest)
        except FittsbenchError:
            pass  # a full disk: the old manifest (status "running") still resumes

    manifest["status"] = "running"
    results.write_json(manifest_path, manifest)
    # Signals only set a flag while trials run: the trial loop checks it between control steps,
    # the runner between trials; a second signal exits at once (mark_interrupted runs first).
    with interrupt.deferred(), interrupt.on_hard_exit(mark_interrupted):
        try:
            _run_todo(scenario, todo, options, progress, on_result, out_dir)
            interrupt.check()
            meanwhile.wait()  # before the work after the trials forks its workers
            interrupt.check()  # a signal while the scoring stack was imported
        except BaseException as err:
            meanwhile.wait(raise_error=False)  # the trials' workers are stopped already
            mark_interrupted()
            if isinstance(err, RunError):
                raise RunError(str(err).replace("DIR", str(out_dir))) from None
            if isinstance(err, EnvironmentProblem):
                raise EnvironmentProblem(
                    f"{str(err).replace('DIR', str(out_dir))}; the finished trials are saved: "
                    f"once fixed, continue with: fittsbench run --resume {out_dir}"
                ) from None
            raise
    # The tail (tables, scoring, plots, reports) uses the trials' number of local workers; the
    # trajectories table, which nothing after it reads, is written in one of them meanwhile.
    tail_jobs = options.jobs if options.executor == "local" else 1
    try:
        n_failed, all_failures = _tail(scenario, out_dir, specs, manifest, finish, tail_jobs)
    except BaseException:
        mark_interrupted()  # every trial is saved: a resume assembles and scores again
        raise
    manifest["status"] = "complete"
    manifest["finished"] = datetime.now(timezone.utc).isoformat(timespec="seconds")
    manifest["n_failed"] = n_failed
    results.write_json(manifest_path, manifest)
    return RunSummary(
        out_dir,
        len(specs),
        n_failed,
        len(todo),
        time.perf_counter() - t0,
        all_failures,
        tuple(notes),
    )
