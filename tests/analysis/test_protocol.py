"""The pre-registered cross-validation: folds, noise floors, fits that never see their test
data, and the command end to end on the study's data."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from fittsbench.analysis.protocol import (
    FitOptions,
    Fold,
    RealData,
    fit_fold,
    load_real,
    make_folds,
    noise_floor,
)
from fittsbench.cli import app
from fittsbench.config.scenario import SHIPPED_DIR, load_scenario

runner = CliRunner()
PEOPLE = list(range(1, 25))
GAMMAS = [0.0, 0.4, 0.8]


def test_leave_one_gamma_out_trains_on_every_other_level_and_tests_on_one() -> None:
    folds = make_folds("leave-one-gamma-out", PEOPLE, GAMMAS)
    assert [f.test_gammas for f in folds] == [(0.8,), (0.4,)]
    assert [f.train_gammas for f in folds] == [(0.0, 0.4), (0.0, 0.8)]
    for f in folds:
        assert set(f.test_gammas).isdisjoint(f.train_gammas)
        assert f.train_participants == f.test_participants == tuple(PEOPLE)


def test_participant_splits_are_disjoint_halves_each_with_its_seed() -> None:
    folds = make_folds("participants", PEOPLE, GAMMAS, splits=20, seed=3)
    assert len(folds) == 20
    halves = set()
    for k, f in enumerate(folds):
        assert len(f.train_participants) == len(f.test_participants) == 12
        assert set(f.train_participants).isdisjoint(f.test_participants)
        assert set(f.train_participants) | set(f.test_participants) == set(PEOPLE)
        assert f.seed == 3 + k
        halves.add(f.train_participants)
    assert len(halves) == 20  # distinct splits
    again = make_folds("participants", PEOPLE, GAMMAS, splits=20, seed=3)
    assert again == folds
    assert make_folds("participants", PEOPLE, GAMMAS, splits=20, seed=4) != folds


def _synthetic_real(n: int = 24, cv: float = 0.15, seed: int = 0) -> RealData:
    """Participants with a known between-participant CV of their cell means."""
    rng = np.random.default_rng(seed)
    rows = []
    for p in range(1, n + 1):
        f = 1.0 + cv * rng.standard_normal()
        for ring, mean in (("A", 1.0), ("B", 1.5)):
            for g in (0.0, 0.8):
                for _ in range(7):
                    rows.append(
                        {
                            "participant": p,
                            "ring": ring,
                            "gamma": g,
                            "id_bits": 3.0,
                            "mt_s": mean * f * (1 - 0.3 * g),
                        }
                    )
    return RealData(pd.DataFrame(rows), pd.DataFrame(), "synthetic")


def test_the_noise_floor_is_the_sampling_error_of_a_perfect_model() -> None:
    real = _synthetic_real()
    fold = Fold("test gamma 0.8", tuple(range(1, 25)), tuple(range(1, 25)), (0.0,), (0.8,))
    floor = noise_floor(real, fold, 24, draws=4000)
    # Two independent cohort means of 24 from a CV of about 0.15 differ by a normal of SD
    # sqrt(2) * CV / sqrt(24): its mean absolute value is sqrt(2 / pi) times that.
    x = real.movements.groupby(["participant", "ring", "gamma"])["mt_s"].mean()
    cv = float((x.groupby(["ring", "gamma"]).std() / x.groupby(["ring", "gamma"]).mean()).mean())
    expected = 100 * np.sqrt(2 / np.pi) * np.sqrt(2) * cv / np.sqrt(24)
    assert floor[0.8]["mape_pct"] == pytest.approx(expected, rel=0.25)
    # Inside a 95 % interval of the other cohort's mean: P(|Z| < 2.07 / sqrt(2)) = 0.86 per
    # cell; the two cells move together here (one factor per participant).
    assert 0.78 < floor[0.8]["all_inside_ci"] < 0.92
    bigger = noise_floor(real, fold, 240, draws=4000)
    # A larger simulated cohort removes only its own share of the noise (the real sample's
    # remains): sqrt((1/24 + 1/240) / (2/24)) = 0.74.
    assert bigger[0.8]["mape_pct"] / floor[0.8]["mape_pct"] == pytest.approx(0.74, abs=0.08)
    split = Fold("split 1", tuple(range(1, 13)), tuple(range(13, 25)), (0.0, 0.8), (0.0, 0.8), 0)
    assert set(noise_floor(real, split, 12)) == {0.0, 0.8}


@pytest.mark.slow  # long end-to-end: `.ci/run` runs it (`-m slow`)
def test_a_fold_fit_never_reads_its_test_level(study_data: Path) -> None:
    """The left-out level's movement times scrambled: the fitted population is the same."""
    real = load_real(study_data / "all_times")
    sc = load_scenario(SHIPPED_DIR / "pan2025.yaml")
    fold = make_folds("leave-one-gamma-out", PEOPLE, GAMMAS)[0]  # test gamma 0.8
    options = FitOptions(design=8, iterations=1, seed=2)
    clean = fit_fold("speed_accuracy", real, fold, sc, options)
    m = real.movements.copy()
    test = np.isclose(m["gamma"], 0.8)
    m.loc[test, "mt_s"] = m.loc[test, "mt_s"] * 3.0
    k = real.kinematics.copy()
    k.loc[np.isclose(k["gamma"], 0.8), "peak_speed_mps"] *= 5.0
    scrambled = fit_fold("speed_accuracy", RealData(m, k, "scrambled"), fold, sc, options)
    assert scrambled.parameters == clean.parameters
    # ... and it does read its training levels.
    m2 = real.movements.copy()
    train = np.isclose(m2["gamma"], 0.4)
    m2.loc[train, "mt_s"] = m2.loc[train, "mt_s"] * 1.3
    moved = fit_fold("speed_accuracy", RealData(m2, real.kinematics, "x"), fold, sc, options)
    assert moved.parameters != clean.parameters


@pytest.mark.slow  # long end-to-end: `.ci/run` runs it (`-m slow`)
def test_validate_protocol_end_to_end(study_data: Path, tmp_path: Path) -> None:
    out = tmp_path / "cv"
    res = runner.invoke(
        app,
        [
            "validate",
            "--data",
            str(study_data / "all_times"),
            "--protocol",
            "leave-one-gamma-out,all",
            "--seeds",
            "2",
            "--design",
            "8",
            "--participants",
            "6",
            "--jobs",
            "2",
            "--out",
            str(out),
        ],
    )
    assert res.exit_code == 0, res.output
    payload = json.loads((out / "protocol.json").read_text())
    names = set(payload["bars"])
    for g in ("0.8", "0.4"):
        assert f"gamma {g} held out: MAPE" in names
        assert f"gamma {g} held out: hand peak-speed ratio to gamma 0" in names
    assert "all: gamma 0 cells" in names and "all: b3" in names
    for bar in payload["bars"].values():
        assert bar["seeds"] == 2
    for name in ("protocol.md", "protocol_cells.csv", "protocol_levels.csv", "protocol_cells.png"):
        assert (out / name).is_file(), name
    pop = yaml.safe_load((out / "populations" / "test-gamma-0.8.yaml").read_text())
    assert pop["calibration"]["train_gammas"] == [0.0, 0.4]
    assert pop["model"] == "speed_accuracy"
    assert "noise floor" in (out / "protocol.md").read_text()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--protocol", "leave-one-out"], "--protocol: 'leave-one-out' is not valid"),
        (["--protocol", "all"], "--protocol: give --out DIR"),
    ],
)
def test_bad_protocol_options_are_user_errors(
    study_data: Path, args: list[str], message: str
) -> None:
    res = runner.invoke(app, ["validate", "--data", str(study_data / "all_times"), *args])
    assert res.exit_code == 2
    assert message in res.output


@pytest.mark.slow
def test_shipped_speed_accuracy_population_is_rewritten_by_its_recorded_command(
    study_data: Path, tmp_path: Path
) -> None:
    shipped = (
        Path(__file__).resolve().parents[2]
        / "human_models"
        / "fittsbench_human_models"
        / "populations"
        / "speed_accuracy.yaml"
    )
    text = shipped.read_text()
    options = yaml.safe_load(text)["calibration"]["options"]
    out = tmp_path / "pop.yaml"
    res = runner.invoke(
        app,
        [
            "calibrate",
            str(study_data / "all_times"),
            "--model",
            "speed_accuracy",
            "--assisted",
            "--design",
            str(options["design"]),
            "--iterations",
            str(options["iterations"]),
            "--seed",
            str(options["seed"]),
            "--out",
            str(out),
        ],
    )
    assert res.exit_code == 0, res.output
    assert out.read_text() == text
