"""Calibration on gamma = 0 only, recovery of known parameters, and validation on a subset."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from fittsbench.analysis.calibration import (
    KinematicSetup,
    calibrate,
    calibration_scenario,
    kinematic_trial,
    load_gamma0_cells,
    write_population,
)
from fittsbench.cli import app
from fittsbench.core.errors import DataError
from fittsbench.human_models import HUMAN_MODELS
from fittsbench.pipelines import validate
from fittsbench.sim.task import build_rings
from typer.testing import CliRunner

runner = CliRunner()


def _simulated_reaches(
    model: str, truth: dict[str, tuple[float, float]], n: int, seed: int, gammas=(0.0,)
) -> pd.DataFrame:
    """A reaches table made by the kinematic replay with known population parameters."""
    cls = HUMAN_MODELS.get(model)
    sc = calibration_scenario()
    rings = build_rings(sc.task, sc.ring, sc.autonomy.duration_s)
    rng = np.random.default_rng(seed)
    base = {k: v[0] for k, v in cls.population_defaults.items()}
    rows = []
    for p in range(1, n + 1):
        params = dict(base)
        for k, (mean, sd) in truth.items():
            params[k] = float(rng.normal(mean, sd))
        for ring in rings:
            for g in gammas:
                times, ok = kinematic_trial(
                    cls,
                    params,
                    ring,
                    g,
                    np.random.default_rng([seed, p, int(10 * g)]),
                    KinematicSetup(),
                )
                assert ok
                for m, t in enumerate(times, start=1):
                    rows.append(
                        {
                            "arbiter": "linear_blend",
                            "participant": p,
                            "ring": ring.label,
                            "radius_m": ring.radius_m,
                            "width_m": ring.width_m,
                            "gamma": g,
                            "id_bits": ring.id_bits,
                            "mt_s": t,
                            "movement": m,
                            "excluded": m == 1,
                        }
                    )
    return pd.DataFrame(rows)


def test_gamma_above_zero_never_enters_calibration(tmp_path: Path) -> None:
    table = _simulated_reaches("min_jerk", {}, 2, 1, gammas=(0.0,))
    poisoned = table.assign(gamma=0.8, mt_s=99.0)
    path = tmp_path / "reaches.csv"
    pd.concat([table, poisoned]).to_csv(path, index=False)
    cells, note = load_gamma0_cells(path)
    assert cells["mt_s"].max() < 10.0
    assert "gamma = 0" in note
    only_assisted = tmp_path / "assisted.csv"
    poisoned.to_csv(only_assisted, index=False)
    with pytest.raises(DataError, match="no gamma = 0 rows"):
        load_gamma0_cells(only_assisted)


def test_first_movement_is_dropped_from_flagged_tables(tmp_path: Path) -> None:
    table = _simulated_reaches("min_jerk", {}, 1, 2)
    table.loc[table["movement"] == 1, "mt_s"] = 50.0
    path = tmp_path / "reaches.csv"
    table.to_csv(path, index=False)
    cells, _ = load_gamma0_cells(path, first_movement="exclude")
    assert cells["mt_s"].max() < 10.0


def test_calibration_recovers_known_parameters(tmp_path: Path) -> None:
    truth = {"fitts_a_s": (0.5, 0.0), "fitts_b_s": (0.25, 0.0)}
    # Eight identical participants: the planner's speed-dependent end-point noise makes the
    # number of corrections, hence each trial's mean, vary; fewer leave the intercept loose.
    data = _simulated_reaches("min_jerk", truth, 8, 3)
    path = tmp_path / "reaches.csv"
    data.to_csv(path, index=False)
    result = calibrate(
        path,
        "min_jerk",
        grid=4,
        trials_per_point=3,
        clones=3,
        refine=1,
        refine_participants=6,
        seed=1,
    )
    got = result.parameters
    assert got["fitts_a_s"]["mean"] == pytest.approx(0.5, abs=0.15)
    assert got["fitts_b_s"]["mean"] == pytest.approx(0.25, abs=0.05)
    out = write_population(result, tmp_path / "pop.yaml")
    loaded = yaml.safe_load(out.read_text())
    assert loaded["model"] == "min_jerk" and "fitts_a_s,fitts_b_s" in loaded["correlations"]


@pytest.mark.slow
@pytest.mark.parametrize(
    "model, truth",
    [
        ("min_jerk", {"fitts_a_s": (0.6, 0.25), "fitts_b_s": (0.2, 0.07)}),
        ("visual_feedback", {"tau_s": (0.8, 0.15), "margin_w": (2.0, 0.6)}),
    ],
)
def test_calibration_recovers_a_population(tmp_path: Path, model: str, truth) -> None:
    data = _simulated_reaches(model, truth, 24, 4)
    path = tmp_path / "reaches.csv"
    data.to_csv(path, index=False)
    result = calibrate(path, model, grid=5, trials_per_point=4, seed=2)
    for name, (mean, sd) in truth.items():
        assert result.parameters[name]["mean"] == pytest.approx(mean, rel=0.15)
        assert result.parameters[name]["sd"] == pytest.approx(sd, rel=0.6)


def test_calibration_of_the_study_data_is_gamma0_only(study_data: Path) -> None:
    cells, note = load_gamma0_cells(study_data / "all_times")
    assert cells["participant"].nunique() == 24 and cells["ring"].nunique() == 4
    assert len(cells) == 96
    lines, _ = load_gamma0_cells(study_data / "linreg_params.csv")
    assert len(lines) == 96


def test_validate_runs_on_a_small_subset(study_data: Path, tmp_path: Path) -> None:
    result = validate(study_data / "all_times", participants=2, engine="kinematic", out=tmp_path)
    assert len(result.cells) == 12
    assert result.cells["held_out"].sum() == 8
    for name in (
        "validation.md",
        "validation_mt_vs_id.png",
        "validation_cells.csv",
        "validation.json",
    ):
        assert (tmp_path / name).is_file()
    assert "held out" in (tmp_path / "validation.md").read_text()


@pytest.mark.slow
def test_validate_command_on_the_simulator(study_data: Path, tmp_path: Path) -> None:
    result = runner.invoke(
        app,
        [
            "validate",
            "--data",
            str(study_data / "all_times"),
            "--participants",
            "1",
            "--out",
            str(tmp_path / "v"),
        ],
    )
    assert result.exit_code == 0, result.output
    assert "held out" in result.output and "gamma0_cells" in result.output


def test_calibrate_command_errors_are_readable(tmp_path: Path) -> None:
    result = runner.invoke(
        app,
        [
            "calibrate",
            str(tmp_path / "none.csv"),
            "--model",
            "min_jerk",
            "--out",
            str(tmp_path / "p.yaml"),
        ],
    )
    assert result.exit_code == 2
    assert "no such file" in result.output and "Traceback" not in result.output
    result = runner.invoke(
        app, ["calibrate", str(tmp_path), "--model", "nope", "--out", str(tmp_path / "p.yaml")]
    )
    assert result.exit_code == 2 and "Valid:" in result.output
