"""Signals at every point: a flag checked between control steps and between trials, SIGTERM like
Ctrl-C (exit 143), a second Ctrl-C that stops at once and still leaves a resumable folder,
workers that die with their parent, no temporary file left behind."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from fittsbench.cli import app
from fittsbench.core import interrupt
from fittsbench.runner.executor import expand_trials, preflight, trial_rng
from fittsbench.runner.results import read_manifest
from fittsbench.sim.trial import run_trial

from ..conftest import REPO, small_scenario_dict

runner = CliRunner()


def _start(scenario: Path, out: Path, jobs: int) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.Popen(
        [
            sys.executable,
            "-c",
            "from fittsbench.cli import main; main()",
            "run",
            str(scenario),
            "--out",
            str(out),
            "-q",
            "-j",
            str(jobs),
        ],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _wait_for_parts(out: Path, n: int, proc: subprocess.Popen, timeout_s: float = 180) -> None:
    t0 = time.time()
    while True:
        parts = out / "parts"
        if parts.is_dir() and len(list(parts.glob("trial-*.json"))) >= n:
            return
        assert proc.poll() is None, proc.communicate()
        assert time.time() - t0 < timeout_s, "no parts written"
        time.sleep(0.05)


def _children(pid: int) -> list[int]:
    out = subprocess.run(
        ["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True, text=True, check=False
    )
    return [int(p) for p in out.stdout.split()]


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


def _gone(pids: list[int], timeout_s: float = 60) -> bool:
    t0 = time.time()
    while time.time() - t0 < timeout_s:
        if not any(_alive(p) for p in pids):
            return True
        time.sleep(0.1)
    return False


@pytest.fixture(scope="module")
def scenario(tmp_path_factory) -> Path:
    import yaml

    path = tmp_path_factory.mktemp("signals") / "scenario.yaml"
    path.write_text(yaml.safe_dump(small_scenario_dict(human={"participants": 4})))
    return path


@pytest.fixture(scope="module")
def reference(scenario) -> Path:
    out = scenario.parent / "ref"
    proc = _start(scenario, out, 1)
    assert proc.wait(timeout=600) == 0, proc.communicate()
    return out


def _resume_matches(out: Path, reference: Path) -> None:
    result = runner.invoke(app, ["run", "--resume", str(out), "-q", "-j", "1"])
    assert result.exit_code == 0, result.output
    assert (out / "reaches.csv").read_bytes() == (reference / "reaches.csv").read_bytes()
    assert not [p for p in out.rglob("*") if ".fbtmp" in p.name]


@pytest.mark.parametrize(
    ("signals", "code"),
    [((signal.SIGTERM,), 143), ((signal.SIGINT, signal.SIGINT), 130)],
    ids=["sigterm", "ctrl-c-twice"],
)
@pytest.mark.slow  # long end-to-end check: `.ci/run` runs -m slow
def test_interrupts_leave_a_resumable_folder_and_no_worker(
    scenario, reference, tmp_path, signals, code
) -> None:
    out = tmp_path / "cut"
    proc = _start(scenario, out, 2)
    _wait_for_parts(out, 2, proc)
    workers = _children(proc.pid)
    for sig in signals:
        proc.send_signal(sig)
        time.sleep(0.02)
    proc.wait(timeout=120)
    stderr = proc.stderr.read() if proc.stderr else ""
    assert proc.returncode == code, stderr
    assert "Traceback" not in stderr and "SystemError" not in stderr
    assert "interrupted" in stderr
    assert read_manifest(out)["status"] == "interrupted"
    assert _gone(workers), "a worker outlived the interrupted run"
    assert not [p for p in out.rglob("*") if ".fbtmp" in p.name]
    _resume_matches(out, reference)


@pytest.mark.slow  # long end-to-end check: `.ci/run` runs -m slow
def test_workers_die_with_a_killed_parent(scenario, reference, tmp_path) -> None:
    out = tmp_path / "killed"
    proc = _start(scenario, out, 2)
    _wait_for_parts(out, 1, proc)
    workers = _children(proc.pid)
    assert workers
    proc.kill()
    proc.wait(timeout=60)
    assert _gone(workers), "workers outlived a kill -9 of their parent"
    _resume_matches(out, reference)


@pytest.mark.slow  # long end-to-end check: `.ci/run` runs -m slow
def test_ctrl_c_in_a_single_process_run_stops_between_steps(scenario, reference, tmp_path):
    out = tmp_path / "serial"
    proc = _start(scenario, out, 1)
    _wait_for_parts(out, 1, proc)
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=120)
    stderr = proc.stderr.read() if proc.stderr else ""
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr and "SystemError" not in stderr
    assert "--resume" in stderr
    _resume_matches(out, reference)


def test_the_flag_stops_a_trial_between_control_steps(small_scenario) -> None:
    env = preflight(small_scenario)
    spec = expand_trials(small_scenario)[0]
    with interrupt.deferred():
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.01)
        assert interrupt.requested() == signal.SIGTERM
        t0 = time.perf_counter()
        with pytest.raises(interrupt.Interrupt) as caught:
            run_trial(env, spec, trial_rng(small_scenario, spec))
        assert time.perf_counter() - t0 < 5.0
    assert caught.value.exit_code == 143
    assert interrupt.requested() == 0  # cleared once the run is over


def test_an_interrupt_before_the_folder_exists_says_so(monkeypatch, write_scenario, tmp_path):
    import fittsbench.scored_run as scored_run

    def interrupted(*args, **kwargs):
        raise interrupt.Interrupt(signal.SIGINT)

    monkeypatch.setattr(scored_run, "run_scenario", interrupted)
    out = tmp_path / "never"
    result = runner.invoke(
        app, ["run", str(write_scenario(small_scenario_dict())), "--out", str(out)]
    )
    assert result.exit_code == 130
    assert "before the run started; nothing was written" in result.output
    assert "--resume" not in result.output


def test_an_interrupt_after_the_run_finished_does_not_advise_a_resume(
    monkeypatch, write_scenario, tmp_path
):
    import json

    import fittsbench.scored_run as scored_run

    out = tmp_path / "done"

    def finished_then_interrupted(sc, out_dir, *args, **kwargs):
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / "manifest.json").write_text(json.dumps({"kind": "run", "status": "complete"}))
        raise interrupt.Interrupt(signal.SIGTERM)

    monkeypatch.setattr(scored_run, "run_scenario", finished_then_interrupted)
    result = runner.invoke(
        app, ["run", str(write_scenario(small_scenario_dict())), "--out", str(out)]
    )
    assert result.exit_code == 143
    assert f"after the run had finished; its results are complete in {out}" in result.output
    assert "--resume" not in result.output


def test_a_worker_is_tied_to_its_parent() -> None:
    """The worker initialiser exits at once when the parent is already gone."""
    from fittsbench.runner.executor import _die_with_parent

    code = (
        "import os, sys\n"
        "from fittsbench.runner.executor import _die_with_parent\n"
        "_die_with_parent(1)\n"  # not our parent: must exit
        "sys.exit(0)\n"
    )
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    done = subprocess.run([sys.executable, "-c", code], env=env, timeout=120)
    assert done.returncode == 1
    assert callable(_die_with_parent)


def _past_start_up(pid: int, timeout_s: float = 120) -> None:
    """Wait until the process has imported NumPy (after fittsbench installed its handlers)."""
    t0 = time.time()
    while time.time() - t0 < timeout_s:
        try:
            if "_multiarray_umath" in Path(f"/proc/{pid}/maps").read_text():
                return
        except OSError:
            return
        time.sleep(0.005)


@pytest.mark.parametrize("delay_s", [0.0, 0.3, 1.0])
@pytest.mark.parametrize("twice", [False, True], ids=["once", "twice"])
def test_ctrl_c_while_the_command_starts_is_one_message(scenario, tmp_path, delay_s, twice):
    """Through the installed console script: an interrupt while the command line is imported
    or its options read is exit 130 with one message, never a traceback, never a death by
    the signal (also when the second Ctrl-C comes while Python shuts down)."""
    script = Path(sys.executable).parent / "fittsbench"
    if not script.is_file():
        pytest.skip("the fittsbench console script is not installed here")
    proc = subprocess.Popen(
        [str(script), "run", str(scenario), "--out", str(tmp_path / "o"), "-q", "-j", "2"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    _past_start_up(proc.pid)
    time.sleep(delay_s)
    proc.send_signal(signal.SIGINT)
    if twice:
        time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
    proc.wait(timeout=120)
    stderr = proc.stderr.read() if proc.stderr else ""
    assert proc.returncode == 130, stderr
    assert "interrupted" in stderr and "Traceback" not in stderr


_FORK_SIGNAL = """
import os, signal
from concurrent.futures.process import BrokenProcessPool
from fittsbench.core import interrupt
from fittsbench.runner.executor import worker_pool

interrupt.install()
sent = []


def send():
    if not sent:
        sent.append(1)
        os.kill(os.getpid(), signal.SIGTERM)


os.register_at_fork({side}=send)
try:
    with worker_pool(2) as pool:
        pool.submit(os.getpid).result()
    print("not interrupted")
except interrupt.Interrupt as err:
    print("interrupted", err.exit_code)
except BrokenProcessPool:
    print("worker died")
"""


@pytest.mark.parametrize(
    ("side", "expected"),
    [("after_in_parent", "interrupted 143"), ("after_in_child", "worker died")],
    ids=["parent", "worker"],
)
def test_a_signal_during_a_pools_fork_is_acted_on(side, expected) -> None:
    """A SIGTERM that arrives while a pool forks its workers (sent from the interpreter's own
    fork hooks): in the main process it is the interrupt, raised when the submit returns, never
    an exception printed as "ignored" inside the fork hooks and lost; in a worker not reset yet
    it kills the worker."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    done = subprocess.run(
        [sys.executable, "-c", _FORK_SIGNAL.format(side=side)],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.stdout.strip() == expected, done.stdout + done.stderr
    assert "Traceback" not in done.stderr and "ignored" not in done.stderr, done.stderr
