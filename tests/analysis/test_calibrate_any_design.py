"""`calibrate` on any design: rings that are not the study's are simulated from the data's own
R and W; the command recorded in the population file, `--mapping` included, re-creates the
file byte for byte."""

from __future__ import annotations

import shlex
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from fittsbench.analysis.calibration import (
    KinematicSetup,
    base_parameters,
    calibration_scenario,
    data_rings,
    simulate_ring_means,
)
from fittsbench.cli import app
from fittsbench.config.scenario import Ring
from fittsbench.core.errors import DataError
from fittsbench.sim.task import build_ring
from fittsbench_human_models import HUMAN_MODELS

runner = CliRunner()

#: A lab's rings, none of them a ring of the study (R, W in metres).
LAB_RINGS = ((0.09, 0.015), (0.15, 0.03), (0.05, 0.008))


def lab_table(n: int = 5, seed: int = 4) -> pd.DataFrame:
    """gamma = 0 cells of known intermittent operators on :data:`LAB_RINGS`, as a lab keeps
    them: its own column names, milliseconds and centimetres."""
    cls = HUMAN_MODELS.get("intermittent")
    sc = calibration_scenario()
    rings = [
        build_ring(Ring(radius_m=r, width_m=w), sc.task, sc.ring, sc.autonomy.duration_s)
        for r, w in LAB_RINGS
    ]
    rng = np.random.default_rng(seed)
    theta = np.column_stack([rng.normal(0.8, 0.1, n), np.full(n, 0.01)])
    means = simulate_ring_means(
        cls, base_parameters(cls), cls.calibration_parameters, theta, rings, KinematicSetup(), 9
    )
    return pd.DataFrame(
        [
            {
                "Proband": i + 1,
                "Assistenz": 0.0,
                "Radius": ring.radius_m * 100,
                "Breite": ring.width_m * 100,
                "Zeit": means[i, j] * 1000,
            }
            for i in range(n)
            for j, ring in enumerate(rings)
        ]
    )


def test_rings_outside_the_study_are_built_from_the_data() -> None:
    sc = calibration_scenario()
    cells = pd.DataFrame(
        {
            "ring": ["a", "b"],
            "radius_m": [0.09, 0.12],
            "width_m": [0.015, 0.02],  # the second is a ring of the study
            "id_bits": [np.nan, np.nan],
        }
    )
    a, b = data_rings(cells, sc)
    assert (a.radius_m, a.width_m) == (0.09, 0.015) and a.label == "R0.09-W0.015"
    assert a.id_bits == pytest.approx(np.log2(2 * 0.09 * np.sin(np.radians(80)) / 0.015 + 1))
    assert b.label == "R0.12-W0.02" and b.id_bits == pytest.approx(3.680, abs=1e-3)
    id_only = pd.DataFrame({"ring": ["x"], "radius_m": [np.nan], "width_m": [np.nan]})
    with pytest.raises(DataError, match="give radius_m and width_m"):
        data_rings(id_only.assign(id_bits=5.5), sc)


def test_the_recorded_command_recreates_the_file(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)  # the command is recorded as typed: relative paths
    lab_table().to_csv("lab.csv", sep=";", decimal=",", index=False)
    Path("lab.yaml").write_text(
        yaml.safe_dump(
            {
                "columns": {
                    "participant": "Proband",
                    "gamma": "Assistenz",
                    "radius_m": "Radius",
                    "width_m": "Breite",
                    "mt_s": "Zeit",
                },
                "units": {"mt": "ms", "length": "cm"},
            }
        )
    )
    args = ["calibrate", "lab.csv", "--model", "intermittent", "--mapping", "lab.yaml"]
    args += ["--design", "8", "--iterations", "1", "--seed", "2", "--out", "pop.yaml"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    first = Path("pop.yaml").read_bytes()
    recorded = yaml.safe_load(first)["calibration"]
    assert recorded["rings"] == ["R0.05-W0.008", "R0.09-W0.015", "R0.15-W0.03"]
    command = shlex.split(recorded["command"])
    assert command[:3] == ["fittsbench", "calibrate", "lab.csv"]
    assert "--mapping" in command and command[command.index("--mapping") + 1] == "lab.yaml"
    assert command[command.index("--out") + 1] == "pop.yaml"
    Path("pop.yaml").rename("first.yaml")
    again = runner.invoke(app, command[1:])
    assert again.exit_code == 0, again.output
    assert Path("pop.yaml").read_bytes() == first
