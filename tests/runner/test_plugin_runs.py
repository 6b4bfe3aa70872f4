"""Plug-ins named by `module:Class` in real runs: loaded from --plugin-path, a failure mid-trial
recorded with the trial, and their code pinned so a resume after an edit is refused."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from fittsbench.cli import app

from ..conftest import small_scenario_dict

runner = CliRunner()

PLUGIN = '''
import numpy as np
from fittsbench.plugin import Arbiter, StepState


class Steady(Arbiter):
    """The linear blend."""

    def reset(self, ctx) -> None:
        super().reset(ctx)
        self._gamma = ctx.gamma

    def command(self, state: StepState) -> np.ndarray:
        return self._gamma * state.u_r + (1.0 - self._gamma) * state.u_h


class Crashing(Arbiter):
    """Raises after 0.3 s: a bug in a plug-in, mid-trial."""

    def command(self, state: StepState) -> np.ndarray:
        if state.t_s > 0.3:
            raise RuntimeError("plug-in bug")
        return state.u_h
'''


@pytest.fixture
def lab(tmp_path: Path):
    folder = tmp_path / "lab"
    folder.mkdir()
    (folder / "lab_plugins_run.py").write_text(PLUGIN, encoding="utf-8")
    yield folder
    sys.modules.pop("lab_plugins_run", None)


def _scenario(tmp_path: Path, arbiter: str, participants: int = 1) -> Path:
    path = tmp_path / "s.yaml"
    data = small_scenario_dict(
        arbiters=[{"name": f"lab_plugins_run:{arbiter}"}], human={"participants": participants}
    )
    path.write_text(yaml.safe_dump(data))
    return path


def test_a_plugin_that_raises_mid_trial_fails_that_trial(lab, tmp_path) -> None:
    out = tmp_path / "run"
    result = runner.invoke(
        app,
        [
            "run",
            str(_scenario(tmp_path, "Crashing")),
            "--out",
            str(out),
            "-q",
            "-j",
            "1",
            "--plugin-path",
            str(lab),
        ],
    )
    assert result.exit_code == 3, result.output
    trials = pd.read_csv(out / "trials.csv")
    assert trials.reason.str.startswith("error: RuntimeError: plug-in bug").all()


def test_a_resume_after_the_plugin_changed_is_refused(lab, tmp_path) -> None:
    out = tmp_path / "run"
    scenario = _scenario(tmp_path, "Steady", participants=2)
    result = runner.invoke(
        app, ["run", str(scenario), "--out", str(out), "-q", "-j", "1", "--plugin-path", str(lab)]
    )
    assert result.exit_code == 0, result.output
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["inputs"]["arbiters[0]"]["class"] == "lab_plugins_run:Steady"
    manifest["status"] = "interrupted"
    (out / "manifest.json").write_text(json.dumps(manifest))
    for f in (out / "parts").glob("trial-000001.*"):
        f.unlink()
    cut = tmp_path / "cut"
    shutil.copytree(out, cut)
    # Resuming needs the plug-in's folder again, and its code as it was.
    result = runner.invoke(app, ["run", "--resume", str(cut), "-q", "-j", "1"])
    assert result.exit_code == 2 and "--plugin-path" in result.output
    (lab / "lab_plugins_run.py").write_text(PLUGIN + "\n# edited\n", encoding="utf-8")
    result = runner.invoke(
        app, ["run", "--resume", str(cut), "-q", "-j", "1", "--plugin-path", str(lab)]
    )
    assert result.exit_code == 2, result.output
    assert "the code of arbiters[0]" in result.output
