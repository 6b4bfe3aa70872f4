"""A sample of the hostile-input suite (bench/hostile.py): a few dozen generated hostile
commands, each a clear error or a right result; no traceback, hang, data loss or orphan."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from ..conftest import REPO


@pytest.mark.slow  # long end-to-end: `.ci/run` runs it (`-m slow`)
def test_the_hostile_sample_finds_nothing(tmp_path) -> None:
    out = tmp_path / "hostile.json"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    done = subprocess.run(
        [
            sys.executable,
            str(REPO / "bench" / "hostile.py"),
            "--sample",
            "--quiet",
            "--json",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=900,
        env=env,
        cwd=tmp_path,
    )
    assert out.is_file(), done.stdout + done.stderr
    summary = json.loads(out.read_text())
    assert summary["cases"] >= 30
    bad = {k: v for k, v in summary["totals"].items() if k not in ("ok", "clear_error") and v}
    assert not bad, done.stdout[-4000:]
    assert done.returncode == 0
