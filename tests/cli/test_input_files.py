"""FIFOs, devices, NUL bytes and bytes that are not UTF-8, given as any command's path or
text: a clear exit 2 naming the option, before anything opens the file (a FIFO would block)."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

import fittsbench
from fittsbench.cli import app

runner = CliRunner()


@pytest.fixture
def fifo(tmp_path) -> Path:
    path = tmp_path / "pipe.csv"
    os.mkfifo(path)
    return path


def _refused(args: list[str], *words: str) -> str:
    t0 = time.perf_counter()
    result = runner.invoke(app, args)
    assert time.perf_counter() - t0 < 30
    assert result.exit_code == 2, result.output
    for word in words:
        assert word.lower() in result.output.lower(), result.output
    assert "Traceback" not in result.output and "internal error" not in result.output
    return result.output


@pytest.mark.parametrize(
    ("make_args", "label"),
    [
        (lambda f, out: ["score", str(f), "-o", out], "DATA"),
        (lambda f, out: ["score", "x.csv", "-o", out, "--mapping", str(f)], "--mapping"),
        (lambda f, out: ["run", str(f), "-o", out], "SCENARIO"),
        (lambda f, out: ["calibrate", str(f), "-m", "min_jerk", "-o", out + ".yaml"], "DATA"),
        (lambda f, out: ["validate", "quick", "--data", str(f), "-o", out], "--data"),
        (lambda f, out: ["compare", str(f)], "DIRS"),
    ],
    ids=[
        "score-data",
        "score-mapping",
        "run-scenario",
        "calibrate-data",
        "validate-data",
        "compare",
    ],
)
def test_a_fifo_is_refused_as_any_input(tmp_path, fifo, make_args, label) -> None:
    out = str(tmp_path / "out")
    _refused(make_args(fifo, out), label, "FIFO (named pipe)", "valid: a regular file")
    assert not Path(out).exists() and not Path(out + ".yaml").exists()


def test_a_device_is_refused(tmp_path) -> None:
    _refused(["score", "/dev/zero", "-o", str(tmp_path / "o")], "DATA", "character device")


@pytest.mark.parametrize(
    ("args", "label", "words"),
    [
        (["run", "quick", "-o", "runs/a\x00b"], "--out", "null byte"),
        (["run", "quick", "-o", "runs/a\udcffb"], "--out", "not UTF-8"),
        (["score", "a\udcff.csv", "-o", "o"], "DATA", "not UTF-8"),
        (["power", "quick", "--arbiters", "a\x00,b"], "--arbiters", "null byte"),
    ],
    ids=["nul-path", "non-utf8-path", "non-utf8-data", "nul-text"],
)
def test_nul_and_non_utf8_bytes_are_a_clear_error(tmp_path, args, label, words) -> None:
    os.chdir(tmp_path)
    _refused(args, label, words)
    assert not (tmp_path / "runs").exists()


def test_the_api_refuses_a_fifo_too(tmp_path, fifo) -> None:
    t0 = time.perf_counter()
    with pytest.raises(fittsbench.DataError, match=r"data: .*FIFO"):
        fittsbench.score(fifo, out=tmp_path / "o")
    with pytest.raises(fittsbench.ScenarioError, match=r"scenario: .*FIFO"):
        fittsbench.load_scenario(fifo)
    assert time.perf_counter() - t0 < 10


@pytest.mark.parametrize(
    ("address", "words"),
    [
        ("http://localhost:8786", "scheme 'http'"),
        ("garbage address", "not HOST:PORT"),
        ("tcp://:::::", "port ''"),
        ("localhost:99999", "port '99999'"),
        ("tcp://localhost:notaport", "port 'notaport'"),
        ("tcp://h:1/x", "port '1/x'"),
        ("::1:8786", "brackets"),
    ],
)
def test_a_garbage_scheduler_address_is_a_clear_error(tmp_path, address, words) -> None:
    out = tmp_path / "o"
    args = ["run", "quick", "-o", str(out), "--executor", "dask", "--scheduler", address, "-q"]
    _refused(args, "--scheduler", words, "valid: tcp://HOST:PORT")
    assert not out.exists()


@pytest.mark.parametrize("address", ["tcp://127.0.0.1:8786", "localhost:8786", "[::1]:8786"])
def test_good_scheduler_addresses_pass_the_check(address) -> None:
    from fittsbench.runner.scheduler_address import check_scheduler_address

    assert check_scheduler_address(address) == address
