"""Shared fixtures: small real scenarios, the study's data folder (when present)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import pytest
import yaml

from fittsbench.config.scenario import Scenario, parse_scenario

REPO = Path(__file__).resolve().parents[1]
STUDY_DATA = REPO.parent / "shared" / "data" / "autonomyfitts"


def small_scenario_dict(**overrides: Any) -> dict[str, Any]:
    """A one-participant, one-ring scenario on the study's geometry (seconds to run)."""
    data: dict[str, Any] = {
        "name": "small",
        "seed": 3,
        "task": {
            "rings": [{"radius_m": 0.06, "width_m": 0.02, "reference_duration_s": 0.8}],
            "trial_timeout_s": 20,
        },
        "autonomy": {"levels": [0.0, 0.8]},
        "human": {"participants": 1},
    }
    for key, value in overrides.items():
        if isinstance(value, dict) and isinstance(data.get(key), dict):
            data[key] = {**data[key], **value}
        else:
            data[key] = value
    return data


def stiff_fr3_model(folder: Path) -> Path:
    """An FR3 whose servos are a million times too stiff for the 2 ms step (a real MuJoCo
    blow-up within a few steps), written as MJCF into ``folder``."""
    from fittsbench.config.scenario import RobotSpec
    from fittsbench.sim.robot import _fr3_spec

    spec = _fr3_spec(RobotSpec())
    for act in spec.actuators:
        act.gainprm[0] *= 1e6
        act.biasprm[1] *= 1e6
        act.biasprm[2] = 0.0
        act.forcerange = [-1e12, 1e12]
    for j in spec.joints:
        j.actfrcrange = [-1e12, 1e12]
        j.frictionloss = 0.0
        j.damping = [0.0, 0.0, 0.0]
    mjcf = folder / "stiff_fr3.xml"
    mjcf.write_text(spec.to_xml())
    return mjcf


@pytest.fixture
def small_scenario() -> Scenario:
    return parse_scenario(small_scenario_dict())


@pytest.fixture
def write_scenario(tmp_path: Path):
    """Write a scenario mapping (or raw text) to a YAML file and return its path."""

    def _write(data: dict[str, Any] | str, name: str = "scenario.yaml") -> Path:
        path = tmp_path / name
        path.write_text(data if isinstance(data, str) else yaml.safe_dump(data), encoding="utf-8")
        return path

    return _write


@pytest.fixture(scope="session")
def study_data() -> Path:
    """The reference study's data beside the repository (validation only, never copied)."""
    if not (STUDY_DATA / "all_data.csv").is_file():
        pytest.skip(f"the study's data is not here ({STUDY_DATA} is absent); these tests need it")
    return STUDY_DATA


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """Where the study's data must be present (CI sets FITTSBENCH_REQUIRE_STUDY_DATA=1), a
    test skipped for want of it is a failure."""
    outcome = yield
    report = outcome.get_result()
    if report.skipped and os.environ.get("FITTSBENCH_REQUIRE_STUDY_DATA") == "1":
        reason = (
            str(report.longrepr[-1]) if isinstance(report.longrepr, tuple) else str(report.longrepr)
        )
        if "autonomyfitts" in reason or "study" in reason.lower():
            report.outcome = "failed"
            report.longrepr = f"the study's data is required here but was not found: {reason}"
