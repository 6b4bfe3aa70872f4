"""Every external service has a time-out: a Dask scheduler that accepts connections and never
answers, or a cluster without workers, ends the run with exit 4 within a bounded time, and
Ctrl-C / SIGTERM act while it waits."""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
import threading
import time

import pytest
import yaml
from typer.testing import CliRunner

from fittsbench.cli import app
from fittsbench.runner import executor

from ..conftest import small_scenario_dict

pytest.importorskip("distributed")
runner = CliRunner()


@pytest.fixture
def silent_server():
    """A TCP server that accepts every connection and never sends a byte."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(16)
    held: list[socket.socket] = []
    stop = threading.Event()

    def serve() -> None:
        server.settimeout(0.2)
        while not stop.is_set():
            try:
                held.append(server.accept()[0])
            except OSError:
                continue

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    stop.set()
    thread.join(2)
    for conn in held:
        conn.close()
    server.close()


@pytest.fixture
def empty_cluster():
    """A real Dask scheduler with no worker."""
    from distributed import LocalCluster

    cluster = LocalCluster(n_workers=0, processes=False, protocol="tcp", dashboard_address=None)
    yield cluster.scheduler_address
    cluster.close()


def _argv(tmp_path, scheduler: str) -> list[str]:
    scenario = tmp_path / "s.yaml"
    scenario.write_text(yaml.safe_dump(small_scenario_dict()))
    out = tmp_path / "run"
    return [
        "run",
        str(scenario),
        "--out",
        str(out),
        "-q",
        "--executor",
        "dask",
        "--scheduler",
        scheduler,
    ]


def test_a_scheduler_that_never_answers_is_exit_4_in_bounded_time(
    silent_server, tmp_path, monkeypatch
) -> None:
    monkeypatch.setattr(executor, "DASK_CONNECT_S", 2.0)
    t0 = time.monotonic()
    result = runner.invoke(app, _argv(tmp_path, silent_server))
    assert result.exit_code == 4, result.output
    assert "no answer within 2 s" in result.output and "--resume" in result.output
    assert time.monotonic() - t0 < 30


def test_a_cluster_without_workers_is_exit_4_in_bounded_time(
    empty_cluster, tmp_path, monkeypatch
) -> None:
    monkeypatch.setattr(executor, "DASK_WORKERS_S", 2.0)
    t0 = time.monotonic()
    result = runner.invoke(app, _argv(tmp_path, empty_cluster))
    assert result.exit_code == 4, result.output
    assert "no worker for 2 s" in result.output
    assert time.monotonic() - t0 < 40


@pytest.mark.slow  # a fresh interpreter and a real cluster per signal
@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_while_waiting_for_workers_is_acted_on(empty_cluster, tmp_path, sig, code):
    command = [sys.executable, "-c", "from fittsbench.cli import main; main()"]
    proc = subprocess.Popen(
        [*command, *_argv(tmp_path, empty_cluster)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
    )
    manifest = tmp_path / "run" / "manifest.json"
    deadline = time.monotonic() + 60
    while not manifest.exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.1)
    time.sleep(2.0)  # connected by now, waiting for a worker (DASK_WORKERS_S is 30 s)
    proc.send_signal(sig)
    try:
        _, stderr = proc.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        pytest.fail(f"{signal.Signals(sig).name} was ignored while waiting for workers")
    assert proc.returncode == code, stderr
