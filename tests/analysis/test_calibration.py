"""Calibration on gamma = 0 only, recovery of known parameters, and validation on a subset."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from fittsbench.analysis.calibration import (
    CalibrationOptions,
    KinematicSetup,
    base_parameters,
    calibrate,
    calibration_scenario,
    data_sha256,
    kinematic_trial,
    load_gamma0_cells,
    simulate_ring_means,
    write_population,
)
from fittsbench.cli import app
from fittsbench.core.errors import DataError
from fittsbench.pipelines import validate
from fittsbench.sim.task import build_rings
from fittsbench_human_models import HUMAN_MODELS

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
    poisoned = table.assign(gamma=0.8, mt_s=25.0)  # implausibly slow, yet in range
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


def _known_population_cells(
    n: int, truth: tuple[float, float, float], seed: int, rings=None
) -> pd.DataFrame:
    """gamma = 0 cells (one trial per participant and ring, the first movement dropped) of
    ``n`` intermittent operators drawn from a known population."""
    cls = HUMAN_MODELS.get("intermittent")
    sc = calibration_scenario()
    rings = rings or build_rings(sc.task, sc.ring, sc.autonomy.duration_s)
    names = cls.calibration_parameters
    rng = np.random.default_rng(seed)
    theta = np.column_stack([rng.normal(truth[0], truth[1], n), np.full(n, truth[2])])
    base = base_parameters(cls)
    means = simulate_ring_means(cls, base, names, theta, rings, KinematicSetup(), seed + 1)
    rows = [
        {
            "participant": i + 1,
            "ring": r.label,
            "radius_m": r.radius_m,
            "width_m": r.width_m,
            "id_bits": r.id_bits,
            "mt_s": means[i, j],
        }
        for i in range(n)
        for j, r in enumerate(rings)
    ]
    return pd.DataFrame(rows)


def test_calibration_recovers_a_known_population() -> None:
    # Speed: mean 0.85 s, SD 0.10 s per participant; accuracy floor 9.7 mm for everyone.
    truth = (0.85, 0.10, 0.0097)
    cells = _known_population_cells(48, truth, seed=11)
    result = calibrate(
        "known", "intermittent", CalibrationOptions(design=48, iterations=3, seed=3), cells=cells
    )
    fit = result.fit
    assert fit.speed_mean == pytest.approx(truth[0], rel=0.10)
    assert fit.speed_sd == pytest.approx(truth[1], rel=0.25)
    assert fit.accuracy_mean == pytest.approx(truth[2], rel=0.10)
    assert result.parameters["primary_time_s"]["sd"] == pytest.approx(fit.speed_sd)
    assert result.parameters["noise_floor_m"]["sd"] == 0.0


def test_calibration_is_reproducible_byte_for_byte(tmp_path: Path) -> None:
    sc = calibration_scenario()
    rings = build_rings(sc.task, sc.ring, sc.autonomy.duration_s)[:2]
    cells = _known_population_cells(5, (0.8, 0.1, 0.01), seed=5, rings=rings)
    path = tmp_path / "cells.csv"
    cells.assign(gamma=0.0, arbiter="linear_blend").to_csv(path, index=False)
    options = CalibrationOptions(design=8, iterations=1, seed=2)
    first = write_population(calibrate(path, "intermittent", options), tmp_path / "a.yaml")
    text = first.read_text()
    recorded = yaml.safe_load(text)["calibration"]
    assert recorded["options"] == {
        "design": 8,
        "iterations": 1,
        "seed": 2,
        "trials": 1,
        "first_movement": "exclude",
    }
    assert recorded["data_sha256"] == data_sha256(path) and recorded["fittsbench_version"]
    assert recorded["command"].startswith("fittsbench calibrate cells.csv --model intermittent")
    again = calibrate(path, "intermittent", CalibrationOptions(**recorded["options"]))
    assert again.to_yaml() == text
    other = calibrate(path, "intermittent", CalibrationOptions(design=8, iterations=1, seed=3))
    assert other.to_yaml() != text


@pytest.mark.slow
def test_shipped_population_is_rewritten_by_its_recorded_command(
    study_data: Path, tmp_path: Path
) -> None:
    shipped = (
        Path(__file__).resolve().parents[2]
        / "human_models"
        / "fittsbench_human_models"
        / "populations"
        / "intermittent.yaml"
    )
    recorded = yaml.safe_load(shipped.read_text())["calibration"]
    assert recorded["data_sha256"] == data_sha256(study_data / "all_times")
    result = calibrate(
        study_data / "all_times", "intermittent", CalibrationOptions(**recorded["options"])
    )
    assert result.to_yaml() == shipped.read_text()


def test_calibration_of_the_study_data_is_gamma0_only(study_data: Path) -> None:
    cells, note = load_gamma0_cells(study_data / "all_times")
    assert cells["participant"].nunique() == 24 and cells["ring"].nunique() == 4
    assert len(cells) == 96
    lines, _ = load_gamma0_cells(study_data / "linreg_params.csv")
    assert len(lines) == 96


@pytest.mark.slow  # long end-to-end check: `.ci/run` runs -m slow
def test_validate_runs_on_a_small_subset(study_data: Path, tmp_path: Path) -> None:
    result = validate(study_data / "all_times", participants=2, engine="kinematic", out=tmp_path)
    assert len(result.cells) == 12
    assert result.cells["held_out"].sum() == 8
    for name in (
        "validation.md",
        "validation_mt_vs_id.png",
        "validation_cells.csv",
        "validation.json",
        "validation_kinematics.png",
        "validation_kinematics.csv",
        "validation_shape.csv",
    ):
        assert (tmp_path / name).is_file()
    # Kinematics real (the raw logs beside all_times) beside simulated, per (gamma, ring).
    assert len(result.kinematics) == 12 and (result.kinematics["movements_real"] > 0).all()
    assert {"gamma0_n_peaks", "gamma0_skewness"} <= set(result.bars)
    assert "held out" in (tmp_path / "validation.md").read_text()


@pytest.mark.slow  # long end-to-end: `.ci/run` runs it (`-m slow`)
def test_validate_without_the_held_out_cells_gives_the_same_gamma0_figures(
    study_data: Path,
) -> None:
    from fittsbench.analysis.validation import validate as compute

    options = {"participants": 3, "engine": "kinematic", "sampling": "stratified", "seed": 4}
    full = compute(study_data / "all_times", **options)
    dev = compute(study_data / "all_times", held_out=False, **options)
    # Only the gamma = 0 cells are simulated and read; they are those of the full validation.
    assert not dev.cells["held_out"].any() and len(dev.cells) == 4
    assert (dev.shape["gamma"] == 0.0).all() and (dev.kinematics["gamma"] == 0.0).all()
    pd.testing.assert_frame_equal(
        dev.cells.reset_index(drop=True),
        full.cells[~full.cells["held_out"]].reset_index(drop=True),
    )
    assert "held_out_mape" not in dev.bars and "b3_interaction" not in dev.bars
    assert "stratified sampling" in dev.note
    result = runner.invoke(
        app,
        ["validate", "--data", str(study_data / "all_times"), "--participants", "1"]
        + ["--engine", "kinematic", "--no-held-out", "--sampling", "sobol"],
    )
    assert result.exit_code == 2 and "random, stratified" in result.output


@pytest.mark.slow  # long end-to-end check: `.ci/run` runs -m slow
def test_a_perfect_models_pass_rate_is_the_bars_ceiling(study_data: Path) -> None:
    """A model that is the real population passes the gamma = 0 cells bar always when the
    participants are alike, rarely when they differ widely; on the study's data, with random
    cohorts of its own 24 it passes in about two seeds of three, with 64 nearly always; and
    --seeds reports it beside the bar."""
    from fittsbench.analysis.scoring.study_data import load_table
    from fittsbench.analysis.validation import (
        _cell_means,
        perfect_model_pass_rate,
        validate_seeds,
    )

    rings = ["R0.06-W0.01", "R0.06-W0.02"]
    alike = pd.DataFrame(
        [(p, r, 0.0, 1.0 + 0.1 * k) for p in range(6) for k, r in enumerate(rings)],
        columns=["participant", "ring", "gamma", "mt_s"],
    )
    assert perfect_model_pass_rate(alike, 3) == 1.0
    rng = np.random.default_rng(1)
    wide = alike.assign(mt_s=alike["mt_s"] * rng.lognormal(0.0, 0.5, len(alike)))
    assert perfect_model_pass_rate(wide, 3) < 0.3
    assert perfect_model_pass_rate(wide, 3) == perfect_model_pass_rate(wide, 3)  # seeded
    rows, _ = load_table(study_data / "all_times")
    rows = rows[~rows["excluded"].fillna(False).astype(bool)]
    real = _cell_means(
        rows.assign(gamma=rows["gamma"].astype(float), ring=rows["ring"].astype(str))
    )
    assert 0.5 < perfect_model_pass_rate(real, 24) < 0.8
    assert perfect_model_pass_rate(real, 64) > 0.9
    summary = validate_seeds(
        study_data / "all_times",
        seeds=[0, 1],
        participants=2,
        engine="kinematic",
        held_out=False,
    )
    bar = summary.bars["gamma0_cells"]
    assert bar["perfect_model_participants"] == 2.0
    assert 0.0 <= bar["perfect_model_pass_fraction"] < 0.5
    assert "a perfect model, random cohorts of 2" in summary.table_text()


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
