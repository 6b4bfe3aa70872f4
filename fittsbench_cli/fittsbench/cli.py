"""The `fittsbench` command line: parse options, call one function, turn errors into exit codes.

Exit codes: 0 success; 1 a regression check found a drift (nothing else exits 1); 2 a user error
(bad scenario, option, data, plug-in or result folder; nothing is written); 3 the run finished but
some trials failed (they are recorded in trials.csv with their reason), or a worker process died
(resumable); 4 an environment error (disk full or a file-size limit, permissions, a missing system
library, an unreachable scheduler); 70 an internal error (a bug: please report it with the output
of ``--debug``); 130 / 143 interrupted by Ctrl-C / SIGTERM (finished trials are kept: continue
with ``fittsbench run --resume DIR``). No traceback is printed unless ``--debug`` is given.
"""

from __future__ import annotations

import contextlib
import functools
import json
import os
import signal
import sys
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, TypeVar

import click
import typer
from rich.console import Console
from rich.markup import escape

from fittsbench.core import interrupt
from fittsbench.core.counts import (
    MAX_BATCH_SIZE,
    MAX_CALIBRATION_TRIALS,
    MAX_DESIGN,
    MAX_DRAWS,
    MAX_JOBS,
    MAX_PARTICIPANTS,
    MAX_SEEDS,
)
from fittsbench.core.errors import FittsbenchError, os_problem, shorten

app = typer.Typer(
    help="Benchmark shared-control arbiters with the adapted Fitts' law on a simulated FR3.",
    no_args_is_help=True,
    add_completion=True,
    rich_markup_mode="markdown",  # text in square brackets is printed, not read as markup
    pretty_exceptions_enable=False,
)
# No markup in what fittsbench prints: messages hold square brackets (units, lists, extras).
err_console = Console(stderr=True, markup=False)
out_console = Console(soft_wrap=True, markup=False)

#: The options every data-reading command (score, calibrate, validate) shares.
ColumnOption = Annotated[
    list[str] | None,
    typer.Option(
        "--column",
        "-c",
        help="Map a column: OURS=THEIRS, fittsbench's name first (repeatable).",
    ),
]
UnitsOption = Annotated[
    list[str] | None,
    typer.Option(
        "--units",
        "-u",
        help="The table's units, e.g. mt=ms,radius=cm,width=cm,gamma=percent "
        "(default: s, m, bits, gamma as a fraction).",
    ),
]
MappingOption = Annotated[
    Path | None,
    typer.Option(
        "--mapping", help="YAML file with 'columns' (OURS: THEIRS) and 'units', declared once."
    ),
]


def _reading(
    column: list[str] | None, units: list[str] | None, mapping: Path | None
) -> tuple[dict[str, str], dict[str, str]]:
    """The column mapping and units of a data-reading command (options override the file)."""
    from fittsbench.analysis.scoring.study_data import parse_column_map, read_mapping_file
    from fittsbench.analysis.scoring.units import parse_units

    columns, declared = read_mapping_file(mapping) if mapping is not None else ({}, {})
    columns.update(parse_column_map(column or []))
    declared.update(parse_units(units or []))
    return columns, declared


FigureFormatOption = Annotated[
    list[str] | None,
    typer.Option(
        "--figure-format",
        help="Also write every plot as pdf and/or svg beside the PNG (e.g. pdf,svg).",
    ),
]
ErrorBarsOption = Annotated[
    str, typer.Option(help="se | ci95: error bars of one SE or a 95 % CI over participants.")
]


def parse_figure_formats(items: list[str] | None) -> tuple[str, ...]:
    """``--figure-format``'s formats (PNG always), or a DataError naming the valid ones."""
    from fittsbench.report.figures import parse_figure_formats as parse

    return parse(items)


def _reading_words(
    column: list[str] | None, units: list[str] | None, mapping: Path | None
) -> list[str]:
    """The data-reading options as given, for a command recorded in an output file."""
    words = ["--mapping", str(mapping)] if mapping is not None else []
    for item in column or []:
        words += ["--column", item]
    for item in units or []:
        words += ["--units", item]
    return words


EXIT_DRIFT = 1
#: `fittsbench check`: the plug-in fails a check of its contract.
EXIT_CHECK_FAILED = 1
EXIT_USER = 2
EXIT_ENVIRONMENT = 4
#: A bug in fittsbench (BSD sysexits' EX_SOFTWARE), never a drift.
EXIT_INTERNAL = 70
#: Longest message printed (a hostile input never floods the terminal).
MESSAGE_LIMIT = 4000


class _Options:
    debug = False
    reported = False  # an error message was printed
    plugin_paths: list[Path] = []


OPTIONS = _Options()


def _message(text: str) -> str:
    lines = [shorten(line, 600) for line in str(text).splitlines()[:60]]
    return shorten("\n".join(lines), MESSAGE_LIMIT)


def _print_error(text: str) -> None:
    from rich.text import Text

    OPTIONS.reported = True

    err_console.print(
        Text.assemble(("error:", "bold red"), " ", _message(text)), highlight=False, soft_wrap=True
    )


def _fail(err: FittsbenchError) -> None:
    _print_error(str(err))
    raise typer.Exit(err.exit_code)


def _chain(exc: BaseException) -> list[BaseException]:
    seen: list[BaseException] = []
    cur: BaseException | None = exc
    while cur is not None and cur not in seen and len(seen) < 20:
        seen.append(cur)
        cur = cur.__cause__ or cur.__context__
    return seen


def classify(exc: BaseException) -> tuple[int, str]:
    """The exit code and the one message for an exception that reached the command line."""
    chain = _chain(exc)
    for link in chain:  # an interrupt, even one a compiled kernel wrapped in a SystemError
        if isinstance(link, KeyboardInterrupt):
            code = interrupt.exit_code(link)
            name = "SIGTERM" if code == 143 else "Ctrl-C"
            return code, f"interrupted ({name}); files are written whole or not at all"
    if isinstance(exc, FittsbenchError):
        return exc.exit_code, str(exc)
    if isinstance(exc, MemoryError):
        return EXIT_ENVIRONMENT, "out of memory"
    if isinstance(exc, RecursionError):
        return EXIT_USER, "the input is nested too deeply"
    if isinstance(exc, OSError):
        target = exc.filename if exc.filename is not None else "a file"
        err = os_problem(exc, f"cannot use {target}")
        return err.exit_code, str(err)
    if isinstance(exc, ImportError):
        return (
            EXIT_ENVIRONMENT,
            f"a library is missing or cannot be loaded: {shorten(exc, 400)}",
        )
    what = f"{type(exc).__name__}: {shorten(exc, 400)}"
    if isinstance(exc, SystemExit):
        what = f"something called sys.exit({shorten(exc.code, 100)})"
    return (
        EXIT_INTERNAL,
        f"internal error ({what}); run again with --debug for the traceback and please report it",
    )


F = TypeVar("F", bound=Callable[..., Any])


def _scheduler(address: str) -> None:
    from fittsbench.runner.scheduler_address import check_scheduler_address

    check_scheduler_address(address)


#: Text options with a syntax of their own, checked before the command runs.
_ADDRESSES: dict[str, Callable[[str], None]] = {"scheduler": _scheduler}


@functools.cache
def _labels(fn: Callable[..., Any]) -> dict[str, str]:
    """A command's parameters as the user types them: ``--jobs`` for an option, ``DATA`` for
    an argument (read from the typer annotations)."""
    import typing

    labels = {}
    for name, hint in typing.get_type_hints(fn, include_extras=True).items():
        for meta in getattr(hint, "__metadata__", ()):
            if isinstance(meta, typer.models.ArgumentInfo):
                labels[name] = name.upper()
            elif isinstance(meta, typer.models.OptionInfo):
                decls = [d for d in meta.param_decls or () if d.startswith("--")]
                labels[name] = decls[0] if decls else "--" + name.replace("_", "-")
    return labels


def _check_arguments(fn: Callable[..., Any], kwargs: dict[str, Any]) -> None:
    """Every path and text option of a command, before the command runs: no NUL byte, no
    byte that is not UTF-8, no FIFO, device or socket where a file or folder is meant.

    Raises:
        DataError: naming the option as the user typed it, the value and what is valid.
    """
    from fittsbench.core.errors import DataError
    from fittsbench.core.names import encoding_problem
    from fittsbench.core.paths import check_path

    for name, value in kwargs.items():
        label = _labels(fn).get(name, name)
        for item in value if isinstance(value, list | tuple) else [value]:
            if isinstance(item, Path):
                check_path(label, item, DataError)
            elif isinstance(item, str) and not encoding_problem(item) and name in _ADDRESSES:
                _ADDRESSES[name](item)
            elif isinstance(item, str) and encoding_problem(item):
                raise DataError(
                    f"{label}: {shorten(repr(item))} {encoding_problem(item)}; valid: UTF-8 "
                    "text without null bytes"
                )


def _guarded(fn: F) -> F:
    """Every exception of a command becomes one message and its exit code (a traceback only
    with --debug)."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        from fittsbench.core.registry import PLUGIN_PATH_ENV, set_plugin_paths

        saved = os.environ.get(PLUGIN_PATH_ENV)
        try:
            _check_arguments(fn, kwargs)
            set_plugin_paths(OPTIONS.plugin_paths)
            return fn(*args, **kwargs)
        except (typer.Exit, typer.Abort, click.exceptions.Exit, click.ClickException, click.Abort):
            raise
        except BaseException as exc:  # noqa: BLE001 - the one place every error ends
            code, text = classify(exc)
            if OPTIONS.debug:
                traceback.print_exception(exc)
            _print_error(text)
            raise typer.Exit(code) from None
        finally:
            OPTIONS.plugin_paths = []
            if saved is None:
                os.environ.pop(PLUGIN_PATH_ENV, None)
            else:
                os.environ[PLUGIN_PATH_ENV] = saved

    return wrapper  # type: ignore[return-value]


def _command(*args: Any, **kwargs: Any) -> Callable[[F], F]:
    def register(fn: F) -> F:
        app.command(*args, **kwargs)(_guarded(fn))
        return fn

    return register


CalibrationDesignOption = Annotated[
    int,
    typer.Option(min=8, max=MAX_DESIGN, help="Simulated participants per population evaluation."),
]
CalibrationTrialsOption = Annotated[
    int,
    typer.Option(
        min=1,
        max=MAX_CALIBRATION_TRIALS,
        help="Simulated trials per participant and ring (the study: 1).",
    ),
]
PowerPoolOption = Annotated[
    int | None,
    typer.Option(
        min=3,
        max=MAX_PARTICIPANTS,
        help="Synthetic participants simulated (default: twice the largest candidate).",
    ),
]
PowerDrawsOption = Annotated[
    int, typer.Option(min=1, max=MAX_DRAWS, help="Subsets of participants per candidate.")
]
JobsOption = Annotated[
    int | None,
    typer.Option(
        "--jobs", "-j", min=1, max=MAX_JOBS, help="Worker processes (default: all cores)."
    ),
]
BatchSizeOption = Annotated[
    int,
    typer.Option(
        "--batch-size",
        min=1,
        max=MAX_BATCH_SIZE,
        help="Trials each worker runs in lock step, one control step for all at a time "
        "(the same results at any size; 1: one trial after another).",
    ),
]
ValidateParticipantsOption = Annotated[
    int | None,
    typer.Option(
        min=1, max=MAX_PARTICIPANTS, help="Synthetic participants (default: the scenario's)."
    ),
]
ValidateJobsOption = Annotated[
    int,
    typer.Option("--jobs", "-j", min=1, max=MAX_JOBS, help="Worker processes (mujoco engine)."),
]
ValidateSplitsOption = Annotated[
    int,
    typer.Option(
        min=1, max=MAX_SEEDS, help="--protocol participants: random halves (one seed each)."
    ),
]
ValidateDesignOption = Annotated[
    int,
    typer.Option(
        min=8, max=MAX_DESIGN, help="--protocol: simulated participants of each fold's fit."
    ),
]
ForceOption = Annotated[
    bool,
    typer.Option(
        "--force",
        help="Write even where --out holds something else: the old content is moved aside "
        "(renamed NAME.replaced-TIMESTAMP), never deleted.",
    ),
]


def _resume_alone(resume: Path, out: Path | None, scenario_or_seed: bool) -> None:
    """``--resume`` takes everything from its folder, and writes there only."""
    if scenario_or_seed:
        from fittsbench.core.errors import ScenarioError

        raise ScenarioError("--resume takes the scenario and seed from the folder; give neither")
    if out is not None and out.resolve() != resume.resolve():
        from fittsbench.core.errors import ResultsError

        raise ResultsError(
            f"--resume {resume} continues that folder in place; --out {out} names another: "
            "give --resume alone (or --out to start a new run instead)"
        )


def _moved_aside(old: Path, new: Path | None) -> None:
    if new is not None:
        err_console.print(f"--force: the old {old} was moved to {new}", highlight=False)


def _room_for(out: Path, suffixes: tuple[str, ...], force: bool) -> Callable[[], None]:
    """An image command's ``--out``, checked before any work (refused as ``prepare_file``
    refuses it); returns what makes room for the new image once it is written: the old one,
    with ``--force``, moved aside then and not before (a command that fails leaves it)."""
    from fittsbench.core.outputs import prepare_file

    prepare_file(out, suffixes, force=force, same_kind=False, move=False)

    def make_room() -> None:
        _moved_aside(out, prepare_file(out, suffixes, force=force, same_kind=False))

    return make_room


PluginPathOption = Annotated[
    list[Path] | None,
    typer.Option(
        "--plugin-path",
        help="A folder that `package.module:Class` plug-ins may be imported from (repeatable); "
        "a scenario naming a plug-in runs its code. Without it, only installed packages.",
    ),
]


def _print_version(value: bool) -> None:
    if value:
        from fittsbench.core.version import __version__

        typer.echo(f"fittsbench {__version__}")
        raise typer.Exit(0)


@app.callback()
def _root(
    debug: Annotated[
        bool, typer.Option("--debug", help="Show the traceback of an error (for bug reports).")
    ] = False,
    plugin_path: PluginPathOption = None,
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_print_version, is_eager=True, help="Print the version and exit."
        ),
    ] = False,
) -> None:
    """Benchmark shared-control arbiters with the adapted Fitts' law on a simulated FR3.

    A scenario that names a plug-in (`package.module:Class` or an installed entry point) runs
    that plug-in's code: module paths are imported only from installed packages or from a
    folder named with --plugin-path, never from the current folder.
    """
    OPTIONS.debug = debug or OPTIONS.debug
    OPTIONS.plugin_paths = list(plugin_path or [])


@_command()
def run(
    scenario: Annotated[
        Path | None,
        typer.Argument(help="Scenario YAML (default: the shipped study replica, pan2025)."),
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option("--out", "-o", help="Result folder (default: runs/NAME-TIMESTAMP)."),
    ] = None,
    jobs: JobsOption = None,
    seed: Annotated[
        int | None, typer.Option("--seed", min=0, help="Override the scenario's seed.")
    ] = None,
    resume: Annotated[
        Path | None, typer.Option("--resume", help="Continue an interrupted run in this folder.")
    ] = None,
    executor: Annotated[str, typer.Option(help="local | dask")] = "local",
    scheduler: Annotated[
        str | None, typer.Option(help="Dask scheduler address (with --executor dask).")
    ] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
    batch_size: BatchSizeOption = 32,
    force: ForceOption = False,
    plugin_path: PluginPathOption = None,
) -> None:
    """Run a scenario and write a scored result folder."""
    from fittsbench.config.scenario import SHIPPED_DIR, load_scenario
    from fittsbench.runner.executor import ExecutorOptions, default_jobs
    from fittsbench.runner.session import (
        EXIT_TRIAL_FAILED,
        default_out_dir,
        scenario_from_manifest,
    )
    from fittsbench.scored_run import run_scenario

    try:
        if plugin_path:
            from fittsbench.core.registry import plugin_paths, set_plugin_paths

            set_plugin_paths([*plugin_paths(), *plugin_path])
        if executor not in ("local", "dask"):
            from fittsbench.core.errors import ScenarioError

            raise ScenarioError(f"--executor: {executor!r} is not valid; valid: local, dask")
        if resume is not None:
            _resume_alone(resume, out, scenario is not None or seed is not None)
            sc = scenario_from_manifest(resume)
            out_dir = resume
        else:
            sc = load_scenario(scenario if scenario is not None else SHIPPED_DIR / "pan2025.yaml")
            if seed is not None:
                sc = sc.model_copy(update={"seed": seed})
            out_dir = out if out is not None else default_out_dir(sc)
            from fittsbench.core.outputs import RUN, prepare_folder

            _moved_aside(
                out_dir,
                prepare_folder(
                    out_dir,
                    RUN,
                    force=force,
                    hint=f", continue it with: fittsbench run --resume {out_dir}",
                ),
            )
        options = ExecutorOptions(
            jobs=jobs or default_jobs(),
            executor=executor,
            scheduler=scheduler,
            batch_size=batch_size,
        )
        summary = run_scenario(sc, out_dir, options, resume=resume is not None, progress=not quiet)
    except FittsbenchError as err:
        _fail(err)
    except KeyboardInterrupt as exc:
        text = _interrupted_run_text(locals().get("out_dir"))
        OPTIONS.reported = True
        err_console.print(f"interrupted: {text}", highlight=False, soft_wrap=True)
        raise typer.Exit(interrupt.exit_code(exc)) from None
    out_console.print(
        f"{summary.n_trials} trials ({summary.n_run} run now, {summary.n_failed} failed) in "
        f"{summary.wall_s:.1f} s -> {summary.out_dir}",
        highlight=False,
    )
    for note in getattr(summary, "notes", ()):
        err_console.print(f"note: {note}", highlight=False)
    if summary.n_failed:
        for line in summary.failures[:10]:
            err_console.print(f"  failed: {line}", highlight=False)
        raise typer.Exit(EXIT_TRIAL_FAILED)


def _interrupted_run_text(target: Path | None) -> str:
    """What an interrupted `run` left: nothing, a folder to resume, or a finished run."""
    manifest = None if target is None else Path(target) / "manifest.json"
    if manifest is None or not manifest.is_file():
        return "before the run started; nothing was written"
    try:
        status = json.loads(manifest.read_text()).get("status")
    except (OSError, ValueError, AttributeError):
        status = None
    if status == "complete":
        return f"after the run had finished; its results are complete in {target}"
    return f"finished trials are saved; continue with: fittsbench run --resume {target}"


@_command()
def live(
    scenario: Annotated[
        Path | None,
        typer.Argument(
            help="Scenario YAML (default: the study folder's, else the study replica pan2025)."
        ),
    ] = None,
    participant: Annotated[
        int, typer.Option("--participant", "-p", min=1, help="Participant number (1, 2, ...).")
    ] = ...,  # type: ignore[assignment]
    out: Annotated[
        Path, typer.Option("--out", "-o", help="Study folder (participants append to it).")
    ] = ...,  # type: ignore[assignment]
    device: Annotated[str, typer.Option(help="mouse | gamepad | spacemouse")] = "mouse",
    stick: Annotated[
        str | None,
        typer.Option(
            help="position | rate: how a gamepad or 3-D mouse deflection moves the stick."
        ),
    ] = None,
    gain: Annotated[
        float | None,
        typer.Option(
            help="mouse: mm of stick per count (0.05); position: workspace fraction at full "
            "deflection (1); rate: workspace half-widths per second (2)."
        ),
    ] = None,
    host: Annotated[str, typer.Option(help="Address to listen on.")] = "127.0.0.1",
    port: Annotated[int, typer.Option(min=0, max=65535, help="Port (0: a free one).")] = 8765,
    practice: Annotated[
        int, typer.Option(min=0, max=99, help="Practice trials before each condition.")
    ] = 1,
    resume: Annotated[
        bool, typer.Option("--resume", help="Continue this participant where they stopped.")
    ] = False,
    max_latency_ms: Annotated[
        float,
        typer.Option(help="Timing bound: p95 of input sample age and input-to-display latency."),
    ] = 100.0,
) -> None:
    """Run the scenario with a person at a mouse, gamepad or 3-D mouse, in the browser."""
    from fittsbench.config.scenario import load_scenario
    from fittsbench.live.server import DeviceSetup, LiveOptions, run_live

    def say(line: str) -> None:
        out_console.print(line, highlight=False, markup=False)

    try:
        options = LiveOptions(
            participant=participant,
            device=DeviceSetup.make(device, stick, gain),
            host=host,
            port=port,
            practice=practice,
            resume=resume,
            max_latency_ms=max_latency_ms,
        )
        sc = load_scenario(scenario) if scenario is not None else None
        summary = run_live(sc, out, options, say=say)
    except FittsbenchError as err:
        _fail(err)
    except KeyboardInterrupt as exc:
        if (out / "manifest.json").is_file():
            text = (
                "finished trials are saved; continue with: fittsbench live --resume "
                f"--participant {participant} --out {out}"
            )
        else:
            text = "before the session started; nothing was written"
        OPTIONS.reported = True
        err_console.print(f"interrupted: {text}", highlight=False, soft_wrap=True)
        raise typer.Exit(interrupt.exit_code(exc)) from None
    done = summary.finished
    say(
        f"participant {participant} complete: {done.n_trials} measured trials in the study "
        f"({len(done.participants)} participant(s), {done.n_failed} failed, {done.n_marked} "
        f"outside the timing bound) -> {out} (report.md)"
    )
    if not done.scored:
        err_console.print(f"not scored: {done.note}", highlight=False, soft_wrap=True)
    if done.n_failed:
        raise typer.Exit(3)


@_command()
def scenarios() -> None:
    """List the scenarios shipped with fittsbench."""
    from fittsbench.config.scenario import load_scenario, shipped_scenarios

    for path in shipped_scenarios():
        sc = load_scenario(path)
        out_console.print(
            f"[bold]{escape(path.stem)}[/]  {escape(sc.description)}  ({escape(str(path))})",
            highlight=False,
            markup=True,
        )


@_command()
def score(
    data: Annotated[
        Path,
        typer.Argument(
            help="A reaches table (parquet/csv), a result folder, the study's all_data.csv or all_times/."
        ),
    ],
    out: Annotated[Path, typer.Option("--out", "-o", help="Folder for the scoring outputs.")],
    force: ForceOption = False,
    measure: Annotated[
        list[str] | None, typer.Option("--measure", "-m", help="Column to analyse (repeatable).")
    ] = None,
    first_movement: Annotated[
        str,
        typer.Option(help="exclude | include: drop the first movement of each trial or keep it."),
    ] = "exclude",
    column: ColumnOption = None,
    units: UnitsOption = None,
    mapping: MappingOption = None,
    figure_format: Annotated[
        list[str] | None,
        typer.Option(
            "--figure-format",
            help="Also write every plot as pdf and/or svg beside the PNG (e.g. pdf,svg).",
        ),
    ] = None,
    error_bars: Annotated[
        str,
        typer.Option(help="se | ci95: error bars of one SE or a 95 % CI over participants."),
    ] = "se",
    random_effects: Annotated[
        str,
        typer.Option(
            help="The mixed model's random effects per participant: auto (the richest structure "
            "whose fit and t tests the data support, down to the study's random intercept) | "
            "intercept+gamma+id | intercept+gamma+id (uncorrelated) | intercept+id | "
            "intercept+gamma | intercept (the study's model)."
        ),
    ] = "auto",
) -> None:
    """Score a reaches table: adapted Fitts' law, Fitts lines, RM-ANOVA, post-hoc tests, report."""
    from fittsbench.core.errors import DataError
    from fittsbench.pipelines import score_file

    try:
        if first_movement not in ("exclude", "include"):
            raise DataError(
                f"--first-movement: {first_movement!r} is not valid; valid: exclude, include"
            )
        columns, declared = _reading(column, units, mapping)
        from fittsbench.analysis.scoring.adapted_fitts import structures_for
        from fittsbench.core.outputs import SCORE, claim_folder
        from fittsbench.report.html_report import write_html_report

        structures_for(random_effects)  # a bad choice stops before the folder is touched
        with claim_folder(out, SCORE, force=force, inputs=(data,)) as moved:
            _moved_aside(out, moved)
            summary = score_file(
                data,
                out,
                measures=tuple(measure or ()),
                first_movement=first_movement,
                column_map=columns,
                units=declared,
                figure_formats=tuple(figure_format or ()),
                error_bars=error_bars,
                random_effects=random_effects,
            )
            write_html_report(out)
    except FittsbenchError as err:
        _fail(err)
    out_console.print(f"scored {data} -> {out} (report.md, report.html)", highlight=False)
    text = getattr(summary, "text", None)
    if text:
        out_console.print(text, highlight=False)


@_command()
def compare(
    dirs: Annotated[
        list[Path],
        typer.Argument(
            help="Result folders (with --baseline: the candidate), or one run and real data "
            "(a `fittsbench score` folder or a table)."
        ),
    ],
    baseline: Annotated[
        Path | None, typer.Option(help="Baseline folder: exit 1 when a coefficient drifts.")
    ] = None,
    fmt: Annotated[str, typer.Option("--format", "-f", help="table | md | json | csv")] = "table",
    allow_mismatch: Annotated[
        bool, typer.Option(help="Put results of different scenarios side by side.")
    ] = False,
    abs_tol: Annotated[
        float | None, typer.Option(help="Absolute tolerance for every coefficient [s, s/bit].")
    ] = None,
    rel_tol: Annotated[
        float | None, typer.Option(help="Relative tolerance for every coefficient.")
    ] = None,
    reference: Annotated[
        str | None,
        typer.Option(help="Reference arbiter of a verdict (default: the first arbiter)."),
    ] = None,
    random_effects: Annotated[
        str,
        typer.Option(
            help="Model of the verdict: paired (the default: each participant's cells paired "
            "across arbiters, t over participants) or a mixed model with random effects, one "
            "for all arbiters: intercept (the study's model) | intercept+id | intercept+gamma | "
            "intercept+gamma+id | intercept+arbiter | intercept+cell; a mixed fit that fails "
            "its checks falls back to a simpler structure, and finally to paired."
        ),
    ] = "paired",
    margin: Annotated[
        float | None,
        typer.Option(
            help="Equivalence margin [s] for MT differences (TOST): mean MT, cells, a, b2."
        ),
    ] = None,
    margin_slope: Annotated[
        float | None,
        typer.Option(help="Equivalence margin [s/bit] for slope differences (TOST): b1, b3."),
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option(
            "--out", "-o", help="Write the comparison report (report.md, report.html, tables)."
        ),
    ] = None,
    force: ForceOption = False,
    column: Annotated[
        list[str] | None,
        typer.Option("--column", "-c", help="For a data table: map a column OURS=THEIRS."),
    ] = None,
    first_movement: Annotated[
        str, typer.Option(help="For a data table that flags first movements: exclude | include.")
    ] = "exclude",
    figure_format: FigureFormatOption = None,
) -> None:
    """Compare runs: side by side (seeds), statistically (runs differing only in arbiters),
    or a simulation beside real data; with --baseline, a regression check."""
    from fittsbench.analysis.compare import compare_paths
    from fittsbench.core.errors import DataError

    try:
        if fmt not in ("table", "md", "json", "csv"):
            raise DataError(f"--format: {fmt!r} is not valid; valid: table, md, json, csv")
        parse_figure_formats(figure_format)
        if baseline is not None:
            _compare_baseline(baseline, dirs, abs_tol, rel_tol)
        if first_movement not in ("exclude", "include"):
            raise DataError(
                f"--first-movement: {first_movement!r} is not valid; valid: exclude, include"
            )
        from fittsbench.analysis.scoring.study_data import parse_column_map
        from fittsbench.analysis.verdicts import VerdictOptions

        _write_comparison(out, dirs, None, force)  # a refused --out before the work

        options = VerdictOptions(
            reference=reference,
            random_effects=random_effects,
            margin_s=margin,
            margin_s_per_bit=margin_slope,
        )
        result = compare_paths(
            dirs,
            allow_mismatch=allow_mismatch,
            fmt=fmt,
            options=options,
            column_map=parse_column_map(column or []),
            first_movement=first_movement,
        )
        typer.echo(result.text)
        _write_comparison(out, dirs, result, force, tuple(figure_format or ()))
    except FittsbenchError as err:
        _fail(err)


def _compare_baseline(
    baseline: Path, dirs: list[Path], abs_tol: float | None, rel_tol: float | None
) -> None:
    """``compare --baseline``: exit 0 when the candidate's coefficients hold, 1 when one drifts."""
    from fittsbench.analysis.compare import check_baseline
    from fittsbench.core.errors import DataError

    if len(dirs) != 1:
        raise DataError("--baseline compares exactly one candidate folder")
    tolerances = {k: v for k, v in (("abs", abs_tol), ("rel", rel_tol)) if v is not None}
    ok, text = check_baseline(baseline, dirs[0], tolerances)
    typer.echo(text)
    raise typer.Exit(0 if ok else 1)


def _write_comparison(
    out: Path | None,
    dirs: list[Path],
    result: Any,
    force: bool,
    figure_formats: tuple[str, ...] = (),
) -> None:
    """``compare --out``: into a new or empty folder or an earlier comparison (``--force``:
    anything else moved aside); with no ``result`` yet, only refuse a folder of another kind."""
    from fittsbench.core.errors import DataError
    from fittsbench.core.outputs import COMPARISON, claim_folder, prepare_folder

    if out is None:
        return
    if result is None:
        if not force:
            prepare_folder(out, COMPARISON, inputs=(*dirs,))
        return
    if result.kind == "side_by_side":
        raise DataError(
            "--out writes the report of a verdict or of a simulation beside data; "
            "these folders were put side by side"
        )
    from fittsbench.report.comparison import write_comparison

    with claim_folder(out, COMPARISON, force=force, inputs=(*dirs,)) as moved:
        _moved_aside(out, moved)
        report = write_comparison(out, result, figure_formats)
    err_console.print(f"comparison report -> {report}", highlight=False)


@_command()
def baseline(
    run_dir: Annotated[Path, typer.Argument(help="A finished result folder.")],
    out: Annotated[
        Path,
        typer.Option("--out", "-o", help="Baseline folder to write (e.g. results/baseline-quick)."),
    ],
    force: ForceOption = False,
) -> None:
    """Store a run's manifest and coefficients as the baseline of `compare --baseline`."""
    from fittsbench.runner.manifest import write_baseline

    try:
        from fittsbench.core.outputs import BASELINE, claim_folder

        with claim_folder(out, BASELINE, force=force, inputs=(run_dir,)) as moved:
            _moved_aside(out, moved)
            write_baseline(run_dir, out)
    except FittsbenchError as err:
        _fail(err)
    out_console.print(f"baseline written: {out}", highlight=False)


@_command()
def calibrate(
    data: Annotated[
        Path,
        typer.Argument(
            help="Real movements: the study's all_times/, all_data.csv, linreg_params.csv, or a reaches table."
        ),
    ],
    model: Annotated[
        str, typer.Option("--model", "-m", help="Registered human model to calibrate.")
    ],
    out: Annotated[Path, typer.Option("--out", "-o", help="Population YAML to write.")],
    force: ForceOption = False,
    design: CalibrationDesignOption = 48,
    iterations: Annotated[int, typer.Option(min=1, max=20, help="Moment-matching iterations.")] = 3,
    trials: CalibrationTrialsOption = 1,
    seed: Annotated[int, typer.Option(min=0, help="Seed of the calibration's simulations.")] = 0,
    first_movement: Annotated[
        str, typer.Option(help="exclude | include (reaches tables that flag first movements).")
    ] = "exclude",
    column: ColumnOption = None,
    units: UnitsOption = None,
    mapping: MappingOption = None,
    assisted: Annotated[
        bool,
        typer.Option(
            "--assisted",
            help="Fit on every gamma level (the cross-validation's `all` fold): the gamma = 0 "
            "calibration, then the model's assistance parameters on the assisted levels and the "
            "raw logs beside DATA (iterations default 4).",
        ),
    ] = False,
) -> None:
    """Fit a human model's population to the real gamma = 0 movements only (or, with
    --assisted, to every level)."""
    from fittsbench.analysis.calibration import CalibrationOptions, write_population
    from fittsbench.analysis.calibration import calibrate as run_calibration

    try:
        from fittsbench.core.outputs import is_population_file, prepare_file

        replaced = prepare_file(
            out, (".yaml", ".yml"), force=force, same_kind=is_population_file(out)
        )
        if assisted:
            from fittsbench.analysis.protocol import FitOptions, calibrate_all_levels
            from fittsbench.core.io import write_text_atomic

            fit_options = FitOptions(design=design, iterations=max(iterations, 4), seed=seed)
            text = calibrate_all_levels(data, model, fit_options)
            _moved_aside(out, replaced)
            out.parent.mkdir(parents=True, exist_ok=True)
            write_text_atomic(out, text)
            out_console.print(f"calibrated {model} on every level -> {out}", highlight=False)
            return
        options = CalibrationOptions(
            design=design,
            iterations=iterations,
            seed=seed,
            trials=trials,
            first_movement=first_movement,
        )
        columns, declared = _reading(column, units, mapping)
        result = run_calibration(data, model, options, column_map=columns, units=declared)
        result.data_arg, result.out = str(data), str(out)  # the recorded command reproduces it
        result.reading = _reading_words(column, units, mapping)
        _moved_aside(out, replaced)
        path = write_population(result, out)
    except FittsbenchError as err:
        _fail(err)
    fit = result.fit
    out_console.print(
        f"calibrated {model} on {result.participants} participants (speed {fit.speed_mean:.4g} "
        f"+/- {fit.speed_sd:.3g}, accuracy {fit.accuracy_mean:.4g}; spread {fit.spread_sim_s:.3f} s "
        f"vs real {fit.spread_real_s:.3f} s) -> {path}",
        highlight=False,
    )


@_command()
def validate(
    scenario: Annotated[
        Path | None,
        typer.Argument(help="Scenario YAML (default: the shipped study replica, pan2025)."),
    ] = None,
    data: Annotated[
        Path,
        typer.Option(
            "--data",
            "-d",
            help="Real movements: the study's all_times/ (or all_data.csv, a reaches table).",
        ),
    ] = ...,  # type: ignore[assignment]
    params: Annotated[
        Path | None,
        typer.Option(
            "--params",
            "-p",
            help="Population YAML from `fittsbench calibrate` (default: the scenario's).",
        ),
    ] = None,
    participants: ValidateParticipantsOption = None,
    out: Annotated[
        Path | None,
        typer.Option("--out", "-o", help="Folder for the plot, markdown table, CSV and JSON."),
    ] = None,
    engine: Annotated[
        str, typer.Option(help="mujoco | kinematic (the arm-free replay used by calibration).")
    ] = "mujoco",
    jobs: ValidateJobsOption = 1,
    seed: Annotated[
        int | None, typer.Option(min=0, help="Seed of the simulation (default: the scenario's).")
    ] = None,
    seeds: Annotated[
        int | None,
        typer.Option(
            min=1,
            max=MAX_SEEDS,
            help="Run N seeds (from --seed, default 0) and report each figure's distribution.",
        ),
    ] = None,
    held_out: Annotated[
        bool,
        typer.Option(
            "--held-out/--no-held-out",
            help="--no-held-out: simulate and compare the gamma = 0 cells only, never the "
            "held-out gamma > 0 cells (for developing a model without reading its test).",
        ),
    ] = True,
    sampling: Annotated[
        str | None,
        typer.Option(
            help="random | stratified: how the participants are drawn from the population "
            "(default: the scenario's `human.sampling`)."
        ),
    ] = None,
    protocol: Annotated[
        str | None,
        typer.Option(
            help="Run the pre-registered cross-validation: leave-one-gamma-out, participants, "
            "all, or several separated by commas (each fold fitted on its training data only; "
            "needs --out). With it, --seeds defaults to 16.",
        ),
    ] = None,
    splits: ValidateSplitsOption = 20,
    design: ValidateDesignOption = 48,
    force: ForceOption = False,
    column: ColumnOption = None,
    units: UnitsOption = None,
    mapping: MappingOption = None,
    figure_format: FigureFormatOption = None,
    error_bars: ErrorBarsOption = "se",
) -> None:
    """Compare a simulated population with real data per (ring, gamma) cell; gamma > 0 is held out."""
    from fittsbench.analysis.validation import validate_seeds
    from fittsbench.pipelines import validate as run_validation

    if protocol is not None:
        _validate_protocol(
            scenario,
            data,
            params,
            participants,
            out,
            jobs,
            seed,
            seeds,
            sampling,
            protocol,
            splits,
            design,
            force,
        )
        return

    options: dict = {
        "params": params,
        "participants": participants,
        "engine": engine,
        "jobs": jobs,
        "held_out": held_out,
        "sampling": sampling,
    }
    with contextlib.ExitStack() as held:  # --out locked while it is written
        try:
            parse_figure_formats(figure_format)  # a bad format stops before anything is touched
            if out is not None:
                from fittsbench.core.outputs import VALIDATION, claim_folder

                claim = claim_folder(out, VALIDATION, force=force, inputs=(data,))
                _moved_aside(out, held.enter_context(claim))
            columns, declared = _reading(column, units, mapping)
            options.update(column_map=columns, units=declared)
            if seeds is not None:
                first = seed or 0
                summary = validate_seeds(
                    data, scenario, seeds=[first + k for k in range(seeds)], **options
                )
            else:
                figures: dict[str, Any] = {
                    "figure_formats": tuple(figure_format or ()),
                    "error_bars": error_bars,
                }
                result = run_validation(data, scenario, out=out, seed=seed, **options, **figures)
        except FittsbenchError as err:
            _fail(err)
        if seeds is not None:
            _seed_summary(summary, out)
            return
    out_console.print(result.table_text(), highlight=False, markup=False)
    if result.files:
        out_console.print(f"-> {result.files[0].parent}", highlight=False)


def _seed_summary(summary: Any, out: Path | None) -> None:
    """Print a multi-seed validation and write its tables into ``out`` (when given)."""
    import json

    from fittsbench.core.io import write_csv_atomic, write_text_atomic

    out_console.print(summary.table_text(), highlight=False, markup=False)
    if out is not None:
        write_csv_atomic(out / "validation_seeds_cells.csv", summary.cells)
        payload = {"seeds": [r.seed for r in summary.runs], "bars": summary.bars}
        write_text_atomic(out / "validation_seeds.json", json.dumps(payload, indent=2))
        out_console.print(f"-> {out}", highlight=False)


def _validate_protocol(
    scenario: Path | None,
    data: Path,
    params: Path | None,
    participants: int | None,
    out: Path | None,
    jobs: int,
    seed: int | None,
    seeds: int | None,
    sampling: str | None,
    protocol: str,
    splits: int,
    design: int,
    force: bool,
) -> None:
    """``fittsbench validate --protocol``: see :mod:`fittsbench.analysis.protocol`."""
    from rich.progress import Progress

    from fittsbench.analysis.protocol import PROTOCOLS, FitOptions, run_protocol
    from fittsbench.analysis.validation import with_population
    from fittsbench.config.scenario import SHIPPED_DIR, load_scenario
    from fittsbench.core.errors import ScenarioError
    from fittsbench.core.outputs import VALIDATION, claim_folder
    from fittsbench.report.protocol_report import write_outputs

    try:
        names = [p.strip() for p in protocol.split(",") if p.strip()]
        bad = [p for p in names if p not in PROTOCOLS]
        if not names or bad:
            raise ScenarioError(
                f"--protocol: {protocol!r} is not valid; valid: {', '.join(PROTOCOLS)} "
                "(several separated by commas)"
            )
        if out is None:
            raise ScenarioError(
                "--protocol: give --out DIR (each fold's population is written there)"
            )
        sc = load_scenario(scenario if scenario is not None else SHIPPED_DIR / "pan2025.yaml")
        sc = with_population(sc, params, None, sampling)
        with claim_folder(out, VALIDATION, force=force, inputs=(data,)) as moved:
            _moved_aside(out, moved)  # --out locked while it is written
            with Progress(console=err_console, transient=True) as bar:
                task = bar.add_task("cross-validation", total=None)

                def progress(done: int, total: int, what: str) -> None:
                    bar.update(task, completed=done, total=total, description=what)

                result = run_protocol(
                    data,
                    sc,
                    names,
                    out=out,
                    population=params,
                    seeds=seeds or 16,
                    first_seed=seed or 0,
                    participants=participants,
                    splits=splits,
                    options=FitOptions(design=design),
                    jobs=jobs,
                    progress=progress,
                )
            result.files = write_outputs(result, out)
    except FittsbenchError as err:
        _fail(err)
    out_console.print(result.table_text(), highlight=False, markup=False)
    out_console.print(f"-> {out}", highlight=False)


@_command()
def render(
    result_dir: Annotated[Path, typer.Argument(help="A result folder of `fittsbench run`.")],
    trial: Annotated[
        int, typer.Option("--trial", "-t", help="Trial number (the `trial` column of trials.csv).")
    ],
    out: Annotated[
        Path, typer.Option("--out", "-o", help="Output file: .gif, .mp4, or .png for a still.")
    ],
    frame: Annotated[
        int | None, typer.Option(help="For a .png still: frame number at --fps (0 = the start).")
    ] = None,
    time_s: Annotated[
        float | None,
        typer.Option("--time", help="For a .png still: trial time [s] (default: mid-trial)."),
    ] = None,
    fps: Annotated[float, typer.Option(help="Frames per second [Hz].")] = 20.0,
    width: Annotated[int, typer.Option(help="Image width [px].")] = 640,
    height: Annotated[int, typer.Option(help="Image height [px].")] = 480,
    force: ForceOption = False,
) -> None:
    """Render a trial: the arm from the front, the ring of targets, the human's, robot's and
    blended commands (needs offscreen OpenGL, e.g. MUJOCO_GL=egl)."""
    try:
        from fittsbench.report.render import render_trial

        make_room = _room_for(out, (".gif", ".mp4", ".png"), force)
        summary = render_trial(
            result_dir,
            trial,
            out,
            frame=frame,
            time_s=time_s,
            fps=fps,
            width=width,
            height=height,
            make_room=make_room,
        )
    except FittsbenchError as err:
        _fail(err)
    if summary.warning:
        err_console.print(f"warning: {summary.warning}", highlight=False, markup=False)
    out_console.print(
        f"trial {trial}: {summary.n_frames} frame(s) of {summary.duration_s:.2f} s -> {summary.out}",
        highlight=False,
    )


@_command("plot-trial")
def plot_trial(
    result_dir: Annotated[Path, typer.Argument(help="A result folder of `fittsbench run`.")],
    trial: Annotated[
        int, typer.Option("--trial", "-t", help="Trial number (the `trial` column of trials.csv).")
    ],
    out: Annotated[Path, typer.Option("--out", "-o", help="Output PNG file.")],
    force: ForceOption = False,
) -> None:
    """Plot a trial's u_h, u_r, u and TCP in the ring plane and their speeds over time (PNG)."""
    from fittsbench.report.trajectory_plots import plot_trial as write_plot

    try:
        path = write_plot(result_dir, trial, out, make_room=_room_for(out, (".png",), force))
    except FittsbenchError as err:
        _fail(err)
    out_console.print(f"trial {trial} -> {path}", highlight=False)


def _participant_grid(text: str) -> list[int]:
    """``power --participants``: distinct candidate numbers, each in [2, MAX_PARTICIPANTS]."""
    from fittsbench.core.counts import check_count
    from fittsbench.core.errors import ScenarioError

    valid = f"valid: integers from 2 to {MAX_PARTICIPANTS:,} separated by commas, e.g. 8,16,24"
    try:
        grid = sorted({int(n) for n in text.split(",") if n.strip()})
    except ValueError:
        raise ScenarioError(
            f"--participants: {shorten(repr(text))} is not a list of integers; {valid}"
        ) from None
    if not grid:
        raise ScenarioError(f"--participants: {shorten(repr(text))} names no number; {valid}")
    for n in grid:
        check_count("--participants", n, 2, MAX_PARTICIPANTS)
    return grid


@_command()
def power(
    scenario: Annotated[Path, typer.Argument(help="Scenario YAML (or a shipped name).")],
    arbiters: Annotated[
        str,
        typer.Option(
            help="Two arbiters, REFERENCE,OTHER: labels of the scenario's arbiters or registered "
            "names."
        ),
    ],
    effect: Annotated[
        str | None,
        typer.Option(
            help="The difference to detect, VALUE=X with VALUE one of a, b1, b2, b3 [s/bit for "
            "b1, b3; s otherwise] or mean_mt [s] (default: the simulated difference in b3)."
        ),
    ] = None,
    participants: Annotated[
        str, typer.Option(help="Candidate numbers of participants, comma-separated.")
    ] = "4,8,12,16,24,32",
    pool: PowerPoolOption = None,
    draws: PowerDrawsOption = 40,
    target: Annotated[float, typer.Option(min=0.5, max=0.99, help="Power aimed at.")] = 0.8,
    random_effects: Annotated[
        str, typer.Option(help="Random effects of the verdict model (see `compare`).")
    ] = "paired",
    seed: Annotated[
        int | None, typer.Option(min=0, help="Seed of the simulation (default: the scenario's).")
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option(
            "--out", "-o", help="Result folder of the pool's run (default: runs/power-NAME-TIME)."
        ),
    ] = None,
    jobs: JobsOption = None,
) -> None:
    """How many synthetic participants a comparison of two arbiters needs, by simulation."""
    from fittsbench.analysis.power import VALUES, power_from_means
    from fittsbench.analysis.verdicts import run_means
    from fittsbench.config.scenario import ArbiterSpec, load_scenario
    from fittsbench.core.errors import ScenarioError
    from fittsbench.runner.executor import ExecutorOptions, default_jobs
    from fittsbench.runner.session import default_out_dir
    from fittsbench.scored_run import run_scenario

    try:
        names = [a.strip() for a in arbiters.split(",") if a.strip()]
        if len(names) != 2:
            raise ScenarioError(f"--arbiters: {arbiters!r} must name two arbiters, REFERENCE,OTHER")
        value, size = "b3", None
        if effect is not None:
            key, sep, number = effect.partition("=")
            try:
                size = float(number)
            except ValueError:
                size = None
            if not sep or key not in VALUES or size is None:
                raise ScenarioError(
                    f"--effect: {effect!r} is not VALUE=X with VALUE one of {', '.join(VALUES)}"
                )
            value = key
        grid = _participant_grid(participants)
        sc = load_scenario(scenario)
        by_label = {a.display: a for a in sc.arbiters}
        specs = [by_label.get(n) or ArbiterSpec(name=n) for n in names]
        size_pool = pool or 2 * max(grid)
        sc = sc.model_copy(
            update={
                "arbiters": specs,
                "human": sc.human.model_copy(update={"participants": size_pool}),
                "seed": sc.seed if seed is None else seed,
            }
        )
        sc = type(sc).model_validate(sc.model_dump() | {"base_dir": sc.base_dir})
        out_dir = (
            out
            if out is not None
            else default_out_dir(sc).with_name("power-" + default_out_dir(sc).name)
        )
        run_scenario(sc, out_dir, ExecutorOptions(jobs=jobs or default_jobs()), progress=True)
        means = run_means(out_dir)[0]
        labels = [a.display for a in specs]
        result = power_from_means(
            means,
            (labels[0], labels[1]),
            value=value,
            effect=size,
            participants=grid,
            draws=draws,
            seed=sc.seed,
            target=target,
            random_effects=random_effects,
        )
    except FittsbenchError as err:
        _fail(err)
    out_console.print(result.to_text(), highlight=False, markup=False)
    out_console.print(f"pool run -> {out_dir}", highlight=False)


@_command()
def arbiters() -> None:
    """List the installed arbiters (built-in and plug-ins) with their parameters and defaults."""
    from fittsbench.report.plugins import arbiter_lines

    out_console.print("\n".join(arbiter_lines()).rstrip(), highlight=False)


@_command("human-models")
def human_models() -> None:
    """List the installed human models (built-in and plug-ins) with their population parameters."""
    from fittsbench.report.plugins import human_model_lines

    out_console.print("\n".join(human_model_lines()).rstrip(), highlight=False)


@_command()
def conditions() -> None:
    """List the installed condition plug-ins (a scenario's conditions: mapping) with what they
    act on and their parameters."""
    from fittsbench.report.plugins import condition_lines

    out_console.print("\n".join(condition_lines()).rstrip(), highlight=False)


def _json_object(text: str | None, option: str) -> dict[str, Any]:
    if text is None:
        return {}
    import json

    from fittsbench.core.errors import ScenarioError

    try:
        value = json.loads(text)
    except ValueError as err:
        raise ScenarioError(f"{option} {text!r} is not JSON ({err})") from None
    if not isinstance(value, dict):
        raise ScenarioError(
            f"{option} {text!r} is not a JSON object; valid: e.g. '{{\"ramp_s\": 0.3}}'"
        )
    return value


@_command()
def check(
    name: Annotated[
        str,
        typer.Argument(help="The plug-in: a registered name or package.module:Class."),
    ],
    kind: Annotated[
        str, typer.Option("--kind", help="arbiter | human-model: what NAME is.")
    ] = "arbiter",
    params: Annotated[
        str | None,
        typer.Option(
            "--params",
            help="The arbiter's parameters (or the operator's options) as a JSON object "
            "(default: its defaults).",
        ),
    ] = None,
    plugin_path: PluginPathOption = None,
) -> None:
    """Run the plug-in contract's checks on an arbiter or a synthetic operator, in real short
    trials on the simulated FR3; exit 1 if any check fails (fittsbench.plugin.checks)."""
    from fittsbench.core.errors import ScenarioError

    if kind not in ("arbiter", "human-model"):
        raise ScenarioError(f"--kind {kind!r} is not valid; valid: arbiter, human-model")
    values = _json_object(params, "--params")
    if plugin_path:
        from fittsbench.core.registry import plugin_paths, set_plugin_paths

        set_plugin_paths([*plugin_paths(), *plugin_path])
    from fittsbench.plugin.checks import check_arbiter, check_human_model

    try:
        if kind == "arbiter":
            report = check_arbiter(name, values)
        else:
            report = check_human_model(name, values)
    except FittsbenchError as err:
        _fail(err)
    out_console.print(str(report), highlight=False, markup=False)
    if not report.ok:
        raise typer.Exit(EXIT_CHECK_FAILED)


def main() -> None:
    """Console-script entry point: Ctrl-C and SIGTERM handled, a file-size limit reported as an
    error (not a crash), and whatever escapes a command mapped to its exit code."""
    argv = sys.argv[1:]
    if "--debug" in argv[1:]:  # accepted after the command name too
        OPTIONS.debug = True
        argv = [argv[0], *(a for a in argv[1:] if a != "--debug")]
    if hasattr(signal, "SIGXFSZ"):
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # writes past `ulimit -f` fail with EFBIG
    interrupt.install()
    if interrupt.received():  # Ctrl-C or SIGTERM while the command line was being imported
        _print_error("interrupted before the command started; nothing was written")
        interrupt.ignore_from_now_on()
        sys.exit(128 + interrupt.received())
    code: int = 0
    try:
        app(args=argv, prog_name="fittsbench")
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        if code == 130 and interrupt.received() and not OPTIONS.reported:
            # Ctrl-C or SIGTERM while the options were read: Typer exits 130 silently.
            code = 128 + interrupt.received()
            _print_error("interrupted before the command started; nothing was written")
            sys.exit(code)
        raise
    except BrokenPipeError:  # pragma: no cover - `fittsbench ... | head`
        code = 0
        sys.exit(0)
    except BaseException as exc:  # noqa: BLE001 - outside any command (option parsing)
        code, text = classify(exc)
        if OPTIONS.debug:
            traceback.print_exception(exc)
        _print_error(text)
        sys.exit(code)
    finally:
        # The command has decided how it ends: a signal while Python shuts down is ignored
        # (Python would otherwise restore the default action, and die of it).
        interrupt.ignore_from_now_on()
        _leave_without_lingering_threads(code)


def _leave_without_lingering_threads(code: int) -> None:
    """Exit now with ``code`` when a thread that is not a daemon is still running (a
    plug-in's): Python would wait for it at exit, for ever."""
    import threading

    lingering = [
        t
        for t in threading.enumerate()
        if t.is_alive() and not t.daemon and t is not threading.main_thread()
    ]
    if not lingering:
        return
    from fittsbench.core.exits import REAL_EXIT

    try:
        sys.stdout.flush()
        sys.stderr.flush()
    finally:
        REAL_EXIT(code)


if __name__ == "__main__":  # pragma: no cover
    main()
