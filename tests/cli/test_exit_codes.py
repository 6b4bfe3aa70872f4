"""Exit codes a CI job can trust: 1 only for a drift, one clear message for everything else, and a
traceback only with --debug."""

from __future__ import annotations

import errno
import os
import resource
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from fittsbench import cli
from fittsbench.cli import app, classify
from fittsbench.core.errors import EnvironmentProblem, ResultsError, ScenarioError, os_problem
from fittsbench.core.interrupt import Interrupt

from ..conftest import REPO

runner = CliRunner()


@pytest.mark.parametrize(
    ("exc", "code", "words"),
    [
        (ScenarioError("task.rings: bad"), 2, "task.rings"),
        (EnvironmentProblem("cannot write x: no space left"), 4, "no space"),
        (OSError(errno.ENOSPC, "No space left on device", "f.parquet"), 4, "no space left"),
        (OSError(errno.EFBIG, "File too large", "f.parquet"), 4, "file-size limit"),
        (PermissionError(errno.EACCES, "Permission denied", "/x"), 4, "permission denied"),
        (OSError(errno.ENAMETOOLONG, "File name too long", "a" * 300), 2, "name too long"),
        (NotADirectoryError(errno.ENOTDIR, "Not a directory", "/dev/null/x"), 2, "not a folder"),
        (MemoryError(), 4, "out of memory"),
        (RecursionError("maximum recursion depth exceeded"), 2, "nested too deeply"),
        (ImportError("libEGL.so.1: cannot open shared object file"), 4, "libEGL"),
        (Interrupt(signal.SIGINT), 130, "interrupted"),
        (Interrupt(signal.SIGTERM), 143, "SIGTERM"),
        (KeyboardInterrupt(), 130, "interrupted"),
        (ZeroDivisionError("division by zero"), 70, "internal error"),
        (SystemExit(42), 70, "sys.exit(42)"),
    ],
)
def test_every_exception_has_one_exit_code_and_message(exc, code, words) -> None:
    got, text = classify(exc)
    assert got == code
    assert words in text


def test_an_interrupt_wrapped_by_compiled_code_is_an_interrupt() -> None:
    """A SIGINT landing in a compiled kernel surfaces as SystemError with the interrupt as its
    context: still an interrupt, exit 130."""
    try:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as inner:
            raise SystemError(
                "<built-in function> returned a result with an exception set"
            ) from inner
    except SystemError as outer:
        assert classify(outer)[0] == 130


def test_os_problem_separates_the_machine_from_the_path() -> None:
    assert isinstance(os_problem(OSError(errno.ENOSPC, "x"), "cannot write f"), EnvironmentProblem)
    assert isinstance(os_problem(OSError(errno.ENOTDIR, "x"), "cannot write f"), ResultsError)


def _boom(*args, **kwargs):
    raise ZeroDivisionError("division by zero")


def test_an_unexpected_error_is_exit_70_without_a_traceback(monkeypatch, tmp_path) -> None:
    import fittsbench.pipelines as pipelines

    monkeypatch.setattr(pipelines, "score_file", _boom)
    (tmp_path / "t.csv").write_text("a\n1\n")
    result = runner.invoke(app, ["score", str(tmp_path / "t.csv"), "--out", str(tmp_path / "o")])
    assert result.exit_code == 70, result.output
    assert "internal error (ZeroDivisionError: division by zero)" in result.output
    assert "--debug" in result.output and "Traceback" not in result.output


def test_debug_shows_the_traceback(monkeypatch, tmp_path, capsys) -> None:
    import fittsbench.pipelines as pipelines

    monkeypatch.setattr(pipelines, "score_file", _boom)
    monkeypatch.setattr(cli.OPTIONS, "debug", False)
    (tmp_path / "t.csv").write_text("a\n1\n")
    result = runner.invoke(
        app, ["--debug", "score", str(tmp_path / "t.csv"), "--out", str(tmp_path / "o")]
    )
    assert result.exit_code == 70
    assert "Traceback" in result.output + capsys.readouterr().err


def test_a_long_hostile_message_is_cut(monkeypatch, tmp_path) -> None:
    import fittsbench.pipelines as pipelines

    def flood(*args, **kwargs):
        raise ScenarioError("x" * 1_000_000)

    monkeypatch.setattr(pipelines, "score_file", flood)
    (tmp_path / "t.csv").write_text("a\n1\n")
    result = runner.invoke(app, ["score", str(tmp_path / "t.csv"), "--out", str(tmp_path / "o")])
    assert result.exit_code == 2
    assert len(result.output) < 2000


def _fittsbench(*args: str, fsize: int | None = None, cwd: Path | None = None):
    def limit() -> None:
        if fsize is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))

    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run(
        [sys.executable, "-c", "from fittsbench.cli import main; main()", *args],
        capture_output=True,
        text=True,
        timeout=300,
        preexec_fn=limit,
        env=env,
        cwd=cwd,
    )


@pytest.fixture(scope="module")
def reaches_csv(tmp_path_factory) -> Path:
    """A small synthetic reaches table."""
    from ..scoring.synthetic import make_reaches

    path = tmp_path_factory.mktemp("table") / "reaches.csv"
    make_reaches().to_csv(path, index=False)
    return path


def test_a_file_size_limit_is_an_environment_error(reaches_csv, tmp_path) -> None:
    """`ulimit -f` (RLIMIT_FSIZE) during the writes: exit 4, one message, nothing half-written."""
    out = tmp_path / "scored"
    done = _fittsbench("score", str(reaches_csv), "--out", str(out), fsize=2000)
    assert done.returncode == 4, done.stderr
    assert "file-size limit" in done.stderr and "Traceback" not in done.stderr
    assert not [p for p in out.rglob("*") if ".fbtmp" in p.name]


def test_debug_after_the_command_name_is_accepted(tmp_path) -> None:
    done = _fittsbench("score", str(tmp_path / "none.csv"), "--out", str(tmp_path / "o"), "--debug")
    assert done.returncode == 2, done.stderr
    assert "no such file" in done.stderr


def test_out_a_file_is_a_user_error(reaches_csv, tmp_path) -> None:
    target = tmp_path / "a_file"
    target.write_text("mine")
    done = _fittsbench("score", str(reaches_csv), "--out", str(target))
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    assert target.read_text() == "mine"
