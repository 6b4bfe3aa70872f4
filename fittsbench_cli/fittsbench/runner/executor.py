"""A run: expand a scenario into trials, run them (serially or in worker processes), stream each
trial to disk as it finishes, then assemble the result tables.

Randomness is keyed, never sequential: participants' parameters come from the seed alone and
each trial's generator from (seed, participant, ring, gamma), so results do not depend on the
number of workers or the order trials finish in. The same participant meets the same noise
under every arbiter (common random numbers), which sharpens comparisons between arbiters.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from fittsbench.config.population import parse_population
from fittsbench.config.scenario import Scenario
from fittsbench.core import interrupt
from fittsbench.core.errors import (
    EnvironmentProblem,
    PluginError,
    ScenarioError,
    shorten,
)
from fittsbench.core.exits import REAL_EXIT, PluginExit, guarded, unguard
from fittsbench.core.io import stale_temps
from fittsbench.core.schema import TrialStatus
from fittsbench.core.yamlsafe import load_yaml
from fittsbench.plugin.geometry import RingGeometry
from fittsbench.runner.limits import check_costs
from fittsbench.runner.results import PARTS, write_part
from fittsbench.sim.trial import (
    TRAJECTORY_COLUMNS,
    TrialEnvironment,
    TrialResult,
    TrialSpec,
    make_arbiter,
    make_human,
    run_trial,
)
from fittsbench_human_models import HUMAN_MODELS


def williams_square(n: int) -> list[list[int]]:
    """Balanced Latin square (Williams design) of ``n`` conditions: each condition precedes each
    other equally often (``n`` even) or twice over the square and its mirror (``n`` odd)."""
    first = [0]
    lo, hi = 1, n - 1
    for j in range(1, n):
        if j % 2 == 1:
            first.append(lo)
            lo += 1
        else:
            first.append(hi)
            hi -= 1
    rows = [[(c + r) % n for c in first] for r in range(n)]
    if n % 2 == 1:
        rows += [list(reversed(row)) for row in rows]
    return rows


SHIPPED_POPULATIONS = Path(str(resources.files("fittsbench_human_models"))) / "populations"


def population_path(scenario: Scenario) -> Path:
    """The population file a scenario names: a shipped population's name or a path.

    Raises:
        ScenarioError: when neither exists, listing the shipped populations.
    """
    ref = scenario.human.population or ""
    if "/" not in ref and "\\" not in ref and not ref.endswith((".yaml", ".yml")):
        path = SHIPPED_POPULATIONS / f"{ref}.yaml"
    else:
        path = scenario.resolve(ref)
    if not path.is_file():
        shipped = ", ".join(sorted(p.stem for p in SHIPPED_POPULATIONS.glob("*.yaml")))
        raise ScenarioError(
            f"human.population: {ref!r} is neither a shipped population ({shipped}) nor a file"
        )
    return path


def population(scenario: Scenario) -> list[dict[str, float]]:
    """The synthetic participants' parameters, drawn from the seed alone."""
    cls = HUMAN_MODELS.get(scenario.human.name)
    overrides: dict[str, Any] = {}
    if scenario.human.population:
        path = population_path(scenario)
        try:
            loaded = load_yaml(path.read_text(encoding="utf-8"), str(path)) or {}
        except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
            raise ScenarioError(
                f"human.population: cannot read {path}: {shorten(err, 400)}"
            ) from None
        overrides.update(parse_population(loaded, str(path)).overrides())
    rng = np.random.default_rng(np.random.SeedSequence([scenario.seed, 1]))
    try:
        return cls.sample_population(
            scenario.human.participants, rng, overrides, scenario.human.sampling
        )
    except ValueError as err:
        raise ScenarioError(f"human.population: {err}") from None


def expand_trials(scenario: Scenario) -> list[TrialSpec]:
    """Every trial of the run, numbered 0..n-1 (arbiter-major, then participant, then order).

    Raises:
        ScenarioError: past a cost limit (:mod:`fittsbench.runner.limits`), before allocating.
    """
    check_costs(scenario)
    people = population(scenario)
    n_rings = len(scenario.task.rings)
    n_gamma = len(scenario.autonomy.levels)
    conditions = [(r, g) for r in range(n_rings) for g in range(n_gamma)]
    square = williams_square(len(conditions))
    specs: list[TrialSpec] = []
    trial = 0
    for a in range(len(scenario.arbiters)):
        for p, params in enumerate(people, start=1):
            row = (
                square[(p - 1) % len(square)]
                if scenario.counterbalance == "latin_square"
                else list(range(len(conditions)))
            )
            for pos, c in enumerate(row, start=1):
                r, g = conditions[c]
                specs.append(TrialSpec(trial, a, p, pos, r, g, tuple(sorted(params.items()))))
                trial += 1
    return specs


def trial_rng(scenario: Scenario, spec: TrialSpec) -> np.random.Generator:
    """The trial's generator: keyed by seed, participant and condition, not by arbiter (common
    random numbers), unless the arbiter asks for another noise stream."""
    key = [scenario.seed, 2, spec.participant, spec.ring_index, spec.gamma_index]
    stream = getattr(scenario.arbiters[spec.arbiter_index], "noise_stream", 0)
    return np.random.default_rng(np.random.SeedSequence(key + ([stream] if stream else [])))


def validate_plugins(scenario: Scenario) -> None:
    """Instantiate every arbiter and the human model once, so bad names or parameters fail
    before any trial runs.

    Raises:
        ScenarioError: naming the arbiter or human model and the problem.
    """
    with guarded():
        _validate_plugins(scenario)


def _validate_plugins(scenario: Scenario) -> None:
    for i, a in enumerate(scenario.arbiters):
        try:
            make_arbiter(scenario, i)
        except PluginError as err:
            raise ScenarioError(f"arbiters[{i}].name: {err}") from None
        except (TypeError, ValueError) as err:
            raise ScenarioError(f"arbiters[{i}].params ({a.name}): {err}") from None
        except (Exception, SystemExit) as err:  # a plug-in's own failure
            raise PluginError(f"arbiters[{i}] ({a.name}): {_plugin_failure(err)}") from None
    _validate_conditions(scenario)
    try:
        make_human(scenario)
    except PluginError as err:
        raise ScenarioError(f"human.name: {err}") from None
    except (TypeError, ValueError) as err:
        raise ScenarioError(f"human.params ({scenario.human.name}): {err}") from None
    except (Exception, SystemExit) as err:
        raise PluginError(f"human ({scenario.human.name}): {_plugin_failure(err)}") from None


def _validate_conditions(scenario: Scenario) -> None:
    """Each of the scenario's conditions made once for a batch of one slot (their names and
    parameters were checked when the scenario was loaded)."""
    if not scenario.conditions:
        return
    from fittsbench.sim.conditions.plugged import make_conditions, zero_state

    for name in scenario.conditions:
        one = scenario.model_copy(update={"conditions": {name: scenario.conditions[name]}})
        try:
            make_conditions(one, zero_state(1), 1.0 / scenario.rates.control_hz)
        except (PluginError, TypeError, ValueError) as err:
            raise ScenarioError(f"conditions.{name}: {err}") from None
        except (Exception, SystemExit) as err:  # a plug-in's own failure
            raise PluginError(f"conditions.{name}: {_plugin_failure(err)}") from None


def _plugin_failure(err: BaseException) -> str:
    if isinstance(err, PluginExit):
        return str(err)
    if isinstance(err, SystemExit):
        return f"the plug-in called sys.exit({shorten(err.code, 80)})"
    return f"the plug-in raised {type(err).__name__}: {shorten(err, 300)}"


def check_rings(rings: list[RingGeometry]) -> None:
    """Each ring a distinct condition, and movements that start outside their target.

    Raises:
        ScenarioError: two rings sharing a label (their trials would merge into one cell), or
            consecutive targets closer than a target's width.
    """
    seen: dict[str, int] = {}
    for r, ring in enumerate(rings):
        if ring.label in seen:
            raise ScenarioError(
                f"task.rings[{seen[ring.label]}] and task.rings[{r}] are the same condition "
                f"{ring.label} (radius and width equal to 4 significant digits): their trials would "
                "be scored as one cell; valid: rings that differ in radius or width"
            )
        seen[ring.label] = r
        if ring.amplitude_m < ring.width_m:
            raise ScenarioError(
                f"task.rings[{r}] ({ring.label}): consecutive targets are {ring.amplitude_m:.4g} m "
                f"apart, less than the target width {ring.width_m:.4g} m, so a movement would start "
                "inside its target; valid: an amplitude of at least the width (ID >= 1 bit)"
            )


def preflight(scenario: Scenario) -> TrialEnvironment:
    """Check everything that can be checked before the first trial: plugins, the robot model,
    and that the arm reaches every target of every ring."""
    check_costs(scenario)
    validate_plugins(scenario)
    env = TrialEnvironment(scenario)
    check_rings(env.rings)
    reach = scenario.human.input_scale * scenario.human.workspace_m
    for r, ring in enumerate(env.rings):
        if ring.radius_m + 0.5 * ring.width_m > reach * 1.0000001:
            raise ScenarioError(
                f"task.rings[{r}] ({ring.label}): radius {ring.radius_m:.4g} m is beyond the stick's "
                f"reach of {reach:.4g} m (human.input_scale x human.workspace_m); valid: radius + "
                f"width/2 <= {reach:.4g} m"
            )
        env.start_posture(r)
    return env


# --- workers -------------------------------------------------------------------------------

_WORKER_ENV: dict[str, TrialEnvironment] = {}


def _environment(scenario_json: str) -> TrialEnvironment:
    env = _WORKER_ENV.get(scenario_json)
    if env is None:
        scenario = Scenario.model_validate_json(scenario_json)
        env = TrialEnvironment(scenario)
        _WORKER_ENV.clear()
        _WORKER_ENV[scenario_json] = env
    return env


@dataclass(frozen=True)
class PartWritten:
    """A trial whose part the process that ran it has written (what a worker returns when it
    writes its own parts: the main process only counts)."""

    spec: TrialSpec
    status: TrialStatus
    reason: str


def _deliver(
    env: TrialEnvironment, result: TrialResult, parts_dir: str | None
) -> TrialResult | PartWritten:
    """The result itself, or, with a result folder, its part written here and a receipt."""
    if parts_dir is None:
        return result
    write_part(Path(parts_dir), env.scenario, env.rings, result)
    return PartWritten(result.spec, result.status, result.reason)


def execute(
    scenario_json: str, spec: TrialSpec, parts_dir: str | None = None
) -> TrialResult | PartWritten:
    """Run one trial in this process (the unit of work for every executor); with
    ``parts_dir``, write its part here too (atomically, the status file last)."""
    with guarded():
        env = _environment(scenario_json)
        try:
            result = run_trial(env, spec, trial_rng(env.scenario, spec))
        except Exception as err:  # a plug-in's bug mid-trial: recorded with the trial, not fatal
            result = _error_result(spec, err)
        except SystemExit as err:  # ``raise SystemExit`` in a plug-in
            result = _error_result(spec, PluginExit(_plugin_failure(err)))
    return _deliver(env, result, parts_dir)


def execute_batch(
    scenario_json: str, specs: list[TrialSpec], batch_size: int, parts_dir: str | None = None
) -> list[TrialResult | PartWritten]:
    """Run ``specs`` in this process in lock-step batches (:mod:`fittsbench.sim.batch`);
    with ``parts_dir``, each trial's part is written here as it finishes."""
    from fittsbench.sim.batch import run_batched

    with guarded():
        env = _environment(scenario_json)
        trials = ((spec, trial_rng(env.scenario, spec)) for spec in specs)
        return [
            _deliver(env, r, parts_dir) for r in run_batched(env, trials, batch_size, _error_result)
        ]


def _error_result(spec: TrialSpec, err: Exception) -> TrialResult:
    """The failed result of a trial whose plug-in raised ``err`` (or tried to end the
    process: a plug-in error)."""
    reason = (
        f"plug-in error: {shorten(err, 300)}"
        if isinstance(err, PluginExit)
        else f"error: {type(err).__name__}: {shorten(err, 300)}"
    )
    return TrialResult(
        spec=spec,
        status=TrialStatus.FAILED,
        reason=reason,
        reaches=[],
        trajectory={
            c: np.zeros(0, dtype=np.int16 if c == "target" else float) for c in TRAJECTORY_COLUMNS
        },
        wall_s=0.0,
        steps=0,
        max_ik_error_m=0.0,
    )


def _with_base(scenario: Scenario) -> str:
    """The scenario as JSON for workers, loader-only fields included."""
    data = scenario.model_dump(mode="json")
    data["base_dir"] = scenario.base_dir
    return json.dumps(data, sort_keys=True)


#: Trials a worker runs in lock step by default (sim.batch): the same results as one by one,
#: at about two thirds of the time from 8 up (bench/run.py, docs/architecture.md).
DEFAULT_BATCH_SIZE = 32


@dataclass
class ExecutorOptions:
    """How trials are spread: ``jobs`` local processes (1 = in this process), or Dask; each
    process runs ``batch_size`` trials in lock step (sim.batch; 1: one trial after another)."""

    jobs: int = 1
    executor: str = "local"  # "local" | "dask"
    scheduler: str | None = None
    batch_size: int = DEFAULT_BATCH_SIZE


def default_jobs() -> int:
    """All cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def run_trials(
    scenario: Scenario,
    specs: list[TrialSpec],
    options: ExecutorOptions,
    on_result: Callable[[Any], None],
    parts_dir: Path | None = None,
) -> None:
    """Run ``specs`` and hand each result to ``on_result`` as it finishes (any order).

    With ``parts_dir`` (a result folder) each trial's part is written there by the process
    that ran it, so the main process never serialises the writes of its workers, and
    ``on_result`` gets a :class:`PartWritten` receipt; Dask's workers, which may not see the
    folder, return their results and the main process writes them.
    """
    payload = _with_base(scenario)
    where = None if parts_dir is None else str(parts_dir)
    with guarded():  # the trials that run in this process (workers guard their own)
        if where is not None and options.executor == "dask":
            env = _environment(payload)
            for result in _results(payload, specs, options, None):
                on_result(_deliver(env, result, where))
            return
        for result in _results(payload, specs, options, where):
            on_result(result)


def _results(
    payload: str, specs: list[TrialSpec], options: ExecutorOptions, parts_dir: str | None
) -> Iterator[Any]:
    if not specs:
        return
    if options.executor == "dask":
        yield from _dask_results(payload, specs, options.scheduler, options.batch_size)
        return
    if options.batch_size > 1:
        yield from _batch_results(payload, specs, options, parts_dir)
        return
    if options.jobs <= 1 or len(specs) == 1:
        for spec in specs:
            interrupt.check()
            yield execute(payload, spec, parts_dir)
        return
    yield from _pool_results(payload, specs, options.jobs, 1, parts_dir)


def _batch_results(
    payload: str, specs: list[TrialSpec], options: ExecutorOptions, parts_dir: str | None
) -> Iterator[Any]:
    """Lock-step batches: in this process, or a queue of trials per task in the workers."""
    from fittsbench.sim.batch import run_batched

    if options.jobs <= 1:
        env = _environment(payload)
        trials = ((spec, trial_rng(env.scenario, spec)) for spec in specs)
        for result in run_batched(env, trials, options.batch_size, _error_result):
            yield _deliver(env, result, parts_dir)
        return
    chunks = batch_chunks(specs, options.batch_size, options.jobs)
    for results in _pool_results(payload, chunks, options.jobs, options.batch_size, parts_dir):
        yield from results


def batch_chunks(specs: list[TrialSpec], batch_size: int, workers: int) -> list[list[TrialSpec]]:
    """The tasks of a lock-step run on ``workers`` processes, in the order they are handed out.

    A task is consecutive trials (one arbiter's and condition's trials together, as the scenario
    expands them), up to 4 batches' worth, and fewer when that would leave a worker idle (a run
    of fewer trials than workers times a batch runs smaller batches on every worker). The tasks
    are handed out taking the arbiters in turn (the arbiter of a task's first trial), so that an
    arbiter much slower than the others is spread over the run instead of filling its end, and
    the last ``workers`` tasks are cut into one batch each, so that the workers finish together.

    Measured on ``scenarios/arbiters.yaml`` (``--jobs 2``, runs alternating): at batch size 32,
    43.2-45.8 s against 46.8-47.5 s with the tasks in the scenario's order and uncut (taking the
    arbiters in turn does most of it: 44.4-45.0 s alone; cutting the last tasks alone 45.2-46.5
    s); at batch size 16, 45.6-46.9 s against 47.5-47.8 s. Earlier, at batch size 16: 52-56 s
    with tasks of 4 batches against 55-63 s with mixed (shuffled) or shrinking tasks and
    58-60 s with tasks of 8 batches: a batch refills its slots within a task and drains at its
    end, so tasks much shorter than 4 batches waste slots, and one arbiter's trials in a batch
    share one batched call. The results do not depend on the cut or the order: each trial has
    its own generator."""
    size = max(1, min(4 * batch_size, -(-len(specs) // max(workers, 1))))
    by_arbiter: dict[int, list[list[TrialSpec]]] = {}
    for k in range(0, len(specs), size):
        task = specs[k : k + size]
        by_arbiter.setdefault(task[0].arbiter_index, []).append(task)
    queues = [iter(group) for _, group in sorted(by_arbiter.items())]
    tasks: list[list[TrialSpec]] = []
    while queues:
        left = []
        for queue in queues:
            nxt = next(queue, None)
            if nxt is not None:
                tasks.append(nxt)
                left.append(queue)
        queues = left
    if len(tasks) > workers:
        last = tasks[-workers:]
        tasks = tasks[:-workers] + [
            t[k : k + batch_size] for t in last for k in range(0, len(t), batch_size)
        ]
    return tasks


class _Pool(ProcessPoolExecutor):
    """A process pool whose submit (where it forks its workers) holds a signal until the fork
    is over (see :func:`interrupt.holding`)."""

    def submit(self, fn: Any, /, *args: Any, **kwargs: Any) -> Future[Any]:
        with interrupt.holding():
            return super().submit(fn, *args, **kwargs)


#: How often the main process looks at the interrupt flag while it waits for workers [s].
POLL_S = 0.2


class _WorkerDied(Exception):
    """A worker process ended without a result (see :func:`_pool_results`)."""


def _pool_results(
    payload: str, specs: list[Any], jobs: int, batch_size: int = 1, parts_dir: str | None = None
) -> Iterator[Any]:
    """The results of ``specs`` (trials, or queues of trials for lock-step batches) from
    ``jobs`` worker processes. A worker that dies (a plug-in's ``os.kill`` or a signal, out of
    memory) fails only the trials that die with it: the work it shared the pool with is run
    again one trial per process, and a trial whose process dies again is recorded failed."""
    pool = _Pool(
        max_workers=min(jobs, len(specs)), initializer=_worker_init, initargs=(os.getpid(),)
    )
    kill_workers = _killer(pool, parts_dir)
    in_flight: dict[Future[Any], Any] = {}
    submitted = 0
    with interrupt.on_hard_exit(kill_workers):
        try:
            window = 4 * jobs  # bounded in-flight work keeps memory flat
            for spec in specs:
                interrupt.check()
                future = (
                    pool.submit(execute, payload, spec, parts_dir)
                    if batch_size <= 1
                    else pool.submit(execute_batch, payload, spec, batch_size, parts_dir)
                )
                in_flight[future] = spec
                submitted += 1
                while len(in_flight) >= window:
                    yield from _collect(in_flight)
            while in_flight:
                yield from _collect(in_flight)
        except _WorkerDied:
            kill_workers()
            pool.shutdown(wait=True, cancel_futures=True)
            yield from _one_by_one(payload, list(in_flight.values()), batch_size, parts_dir)
            if submitted < len(specs):
                yield from _pool_results(payload, specs[submitted:], jobs, batch_size, parts_dir)
            return
        except BaseException:
            # An interrupt or an error: the running trials are dropped at once (a resume runs
            # them again), the queued ones cancelled.
            kill_workers()
            pool.shutdown(wait=True, cancel_futures=True)
            raise
        _close(pool)


def _collect(in_flight: dict[Future[Any], Any]) -> Iterator[Any]:
    done, _ = wait(in_flight, timeout=POLL_S, return_when=FIRST_COMPLETED)
    for f in done:
        result = _result(f)
        del in_flight[f]
        yield result
    interrupt.check()


def _killer(pool: ProcessPoolExecutor, parts_dir: str | None) -> Callable[[], None]:
    def kill_workers() -> None:
        procs = list((getattr(pool, "_processes", None) or {}).values())
        for proc in procs:
            try:
                proc.kill()
            except (OSError, ValueError, AttributeError):
                pass
        if parts_dir is not None:
            # A worker killed while writing a part leaves its temporary file: once the
            # workers are gone, nobody else writes there.
            for proc in procs:
                try:
                    proc.join(timeout=2.0)
                except (OSError, ValueError, AssertionError, AttributeError):
                    pass
            for tmp in stale_temps(Path(parts_dir) / PARTS):
                tmp.unlink(missing_ok=True)

    return kill_workers


#: How long finished workers may take to exit before they are killed [s] (a plug-in's
#: non-daemon thread would keep a worker, and so the run, alive for ever).
WORKER_EXIT_S = 5.0


def _close(pool: ProcessPoolExecutor) -> None:
    """Shut a pool down whose work is all collected, killing a worker that does not exit."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False)
    deadline = time.monotonic() + WORKER_EXIT_S
    for proc in procs:
        try:
            proc.join(timeout=max(0.0, deadline - time.monotonic()))
            if proc.is_alive():
                proc.kill()
                proc.join(timeout=2.0)
        except (OSError, ValueError, AssertionError, AttributeError):
            pass
    pool.shutdown(wait=True)


def _one_by_one(
    payload: str, items: list[Any], batch_size: int, parts_dir: str | None
) -> Iterator[Any]:
    """Run the trials of ``items`` each in a process of its own (what a dead worker shared
    its pool with); a trial whose process dies is recorded failed with a plug-in error."""
    for item in items:
        results = []
        for spec in item if batch_size > 1 else [item]:
            pool = _Pool(max_workers=1, initializer=_worker_init, initargs=(os.getpid(),))
            kill = _killer(pool, parts_dir)
            with interrupt.on_hard_exit(kill):
                try:
                    future = pool.submit(execute, payload, spec, parts_dir)
                    while not future.done():
                        wait([future], timeout=POLL_S)
                        interrupt.check()
                    result = _result(future)
                except _WorkerDied:
                    env = _environment(payload)
                    result = _deliver(env, _died_result(spec), parts_dir)
                except BaseException:
                    kill()
                    pool.shutdown(wait=True, cancel_futures=True)
                    raise
            _close(pool)
            results.append(result)
        yield results if batch_size > 1 else results[0]


def _died_result(spec: TrialSpec) -> TrialResult:
    return _error_result(
        spec,
        PluginExit(
            "the process running the trial ended without a result (the plug-in killed it or "
            "called os._exit, or it ran out of memory)"
        ),
    )


@contextmanager
def worker_pool(jobs: int, folder: Path | None = None) -> Iterator[ProcessPoolExecutor | None]:
    """``jobs`` local worker processes for the work after the trials (the trajectories table,
    the per-arbiter fits, the plots, the verdict), or ``None`` for ``jobs <= 1`` (all of it in
    this process). What runs there is a pure function of its arguments and is collected in
    the order it was submitted, so the outputs do not depend on ``jobs``.

    The workers are forked at the first submission; on an error or an interrupt the queued
    work is cancelled (the running work finishes). A second signal kills the workers and
    removes the temporary files they left in ``folder``.
    """
    if jobs <= 1:
        yield None
        return
    pool = _Pool(max_workers=jobs, initializer=_worker_init, initargs=(os.getpid(),))

    def kill_workers() -> None:
        procs = list((getattr(pool, "_processes", None) or {}).values())
        for proc in procs:
            try:
                proc.kill()
                proc.join(timeout=2.0)
            except (OSError, ValueError, AssertionError, AttributeError):
                pass
        if folder is not None:
            for tmp in stale_temps(folder):
                tmp.unlink(missing_ok=True)

    with interrupt.on_hard_exit(kill_workers):
        try:
            yield pool
        except BaseException:
            pool.shutdown(wait=True, cancel_futures=True)
            raise
        pool.shutdown(wait=True)


def _worker_init(parent_pid: int) -> None:
    """Workers leave Ctrl-C to the main process, which saves what finished and exits; they die
    with it (never outlive it, even after kill -9)."""
    interrupt.in_worker()
    unguard()  # forked while the main process guarded its own plug-in code
    _die_with_parent(parent_pid)


_PR_SET_PDEATHSIG = 1


def _die_with_parent(parent_pid: int) -> None:
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent_pid:  # the parent died before the line above
        REAL_EXIT(1)
    threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True).start()


def _watch_parent(parent_pid: int, period_s: float = 1.0) -> None:
    """The fallback where the kernel cannot tie a worker to its parent."""
    while True:
        time.sleep(period_s)
        if os.getppid() != parent_pid:
            REAL_EXIT(1)


def _result(future: Future[Any]) -> Any:
    try:
        return future.result()
    except BrokenProcessPool:
        # SIGTERM to the whole process group kills the workers too: an interrupt, not a death.
        time.sleep(POLL_S)
        interrupt.check()
        raise _WorkerDied() from None


#: How long ``--executor dask`` waits for the scheduler to answer [s], and for a worker to
#: join a cluster that has none (before the first trial, or with trials still to run) [s].
DASK_CONNECT_S = 20.0
DASK_WORKERS_S = 30.0


def _dask_client(scheduler: str | None) -> Any:
    """A connected Dask client, within :data:`DASK_CONNECT_S` (Dask's own time-out does not
    cover a scheduler that accepts the connection and never answers); Ctrl-C and SIGTERM act
    while it waits.

    Raises:
        EnvironmentProblem: the scheduler cannot be reached or does not answer (exit 4).
    """
    from distributed import Client

    where = f"the Dask scheduler {shorten(scheduler, 200)}" if scheduler else "a local Dask cluster"
    box: dict[str, Any] = {}

    def connect() -> None:
        try:
            box["client"] = (
                Client(scheduler, timeout=f"{DASK_CONNECT_S:g}s")
                if scheduler
                else Client(processes=True)
            )
        except BaseException as err:  # noqa: BLE001 - reported by the waiting thread
            box["error"] = err

    thread = threading.Thread(target=connect, name="fittsbench-dask-connect", daemon=True)
    thread.start()
    deadline = time.monotonic() + (DASK_CONNECT_S if scheduler else 4 * DASK_CONNECT_S)
    while thread.is_alive() and time.monotonic() < deadline:
        thread.join(POLL_S)
        interrupt.check()
    err = box.get("error")
    if "client" in box:
        return box["client"]
    why = (
        f"no answer within {DASK_CONNECT_S:g} s"
        if err is None
        else f"{type(err).__name__}: {shorten(err, 300)}"
    )
    raise EnvironmentProblem(f"--scheduler: cannot reach {where} ({why})")


def _dask_workers(client: Any, since: float) -> int:
    """The cluster's worker threads, waiting up to :data:`DASK_WORKERS_S` from ``since`` for
    one to join (Ctrl-C and SIGTERM act while it waits).

    Raises:
        EnvironmentProblem: no worker joined in time (exit 4).
    """
    while True:
        try:
            threads = sum(client.nthreads().values())
        except (OSError, TimeoutError) as err:
            raise EnvironmentProblem(
                f"--scheduler: the Dask scheduler stopped answering ({shorten(err, 200)})"
            ) from None
        if threads:
            return threads
        if time.monotonic() - since > DASK_WORKERS_S:
            raise EnvironmentProblem(
                f"--scheduler: the Dask cluster has had no worker for {DASK_WORKERS_S:g} s "
                "(start workers: dask worker ADDRESS)"
            )
        time.sleep(POLL_S)
        interrupt.check()


def _dask_completed(client: Any, futures: list[Any]) -> Iterator[Any]:
    """``futures`` as they finish, checking for a signal and for workers every
    :data:`POLL_S` (a cluster whose workers are all gone ends the run, see
    :func:`_dask_workers`)."""
    from distributed import wait as dask_wait

    pending = set(futures)
    idle_since = time.monotonic()
    while pending:
        try:
            done, pending = dask_wait(pending, timeout=POLL_S, return_when="FIRST_COMPLETED")
        except TimeoutError:
            done = set()
        interrupt.check()
        for fut in done:
            yield fut.result()
        if done:
            idle_since = time.monotonic()
        elif time.monotonic() - idle_since > DASK_WORKERS_S:
            _dask_workers(client, idle_since)
            idle_since = time.monotonic()


def _dask_results(
    payload: str, specs: list[TrialSpec], scheduler: str | None, batch_size: int = 1
) -> Iterator[TrialResult]:
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise ScenarioError(
            "--executor dask needs the optional extra: in the fittsbench folder, "
            "pip install '.[dask]'"
        ) from None
    client = _dask_client(scheduler)
    try:
        workers = _dask_workers(client, time.monotonic())
        if batch_size <= 1:
            futures = client.map(execute, [payload] * len(specs), specs, pure=False)
            yield from _dask_completed(client, futures)
            return
        # Lock-step batches: a task is a queue of trials a worker runs in batches.
        chunks = batch_chunks(specs, batch_size, workers)
        n = len(chunks)
        batches = client.map(execute_batch, [payload] * n, chunks, [batch_size] * n, pure=False)
        for results in _dask_completed(client, batches):
            yield from results
    finally:
        client.close(timeout=5)
