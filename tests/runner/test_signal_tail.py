"""A signal at any point of a run ends it as interrupted (130/143), the last trial included."""

from __future__ import annotations

import json
import os
import signal
import time

import pytest

from fittsbench.core import interrupt
from fittsbench.runner.executor import ExecutorOptions
from fittsbench.runner.session import run_scenario


def test_a_signal_after_the_last_trial_is_not_swallowed(small_scenario, tmp_path) -> None:
    """The signal arrives while the scoring stack is imported (after the last trial's check):
    the run is interrupted, never marked complete."""

    out = tmp_path / "run"

    def prepare() -> None:
        deadline = time.time() + 60
        while len(list((out / "parts").glob("trial-*.json"))) < 2 and time.time() < deadline:
            time.sleep(0.01)
        time.sleep(0.3)  # the runner's last check is behind it: it waits for this thread
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.3)

    with pytest.raises(interrupt.Interrupt) as caught:
        run_scenario(
            small_scenario,
            out,
            ExecutorOptions(jobs=1, batch_size=1),
            progress=False,
            prepare=prepare,
        )
    assert caught.value.exit_code == 143
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "interrupted"
    assert not (out / "reaches.csv").exists()


def test_a_signal_left_pending_at_the_end_of_a_deferred_block_is_raised() -> None:
    with pytest.raises(interrupt.Interrupt) as caught:
        with interrupt.deferred():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
    assert caught.value.exit_code == 130
    assert interrupt.requested() == 0
