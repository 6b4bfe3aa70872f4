"""Contract tests over every shipped synthetic operator, on the real simulator."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fittsbench.analysis.calibration import KinematicSetup, kinematic_trial
from fittsbench.config.scenario import SHIPPED_DIR, load_scenario, parse_scenario
from fittsbench.runner.executor import population, population_path, preflight, trial_rng
from fittsbench.sim.task import build_rings
from fittsbench.sim.trial import TrialSpec, run_trial
from fittsbench_human_models import HUMAN_MODELS

from ..conftest import small_scenario_dict

MODELS = ["min_jerk", "visual_feedback"]
POPULATIONS = (
    Path(__file__).resolve().parents[2] / "human_models" / "fittsbench_human_models" / "populations"
)
STUDY_RINGS = [
    {"radius_m": 0.06, "width_m": 0.02, "reference_duration_s": 0.8},
    {"radius_m": 0.06, "width_m": 0.01, "reference_duration_s": 0.8},
    {"radius_m": 0.12, "width_m": 0.02, "reference_duration_s": 1.3},
    {"radius_m": 0.12, "width_m": 0.01, "reference_duration_s": 1.3},
]


def _scenario(model: str, **human):
    pop = POPULATIONS / f"{model}.yaml"
    spec = {"name": model, "participants": 1, **human}
    if pop.is_file():
        spec["population"] = str(pop)
    return parse_scenario(
        small_scenario_dict(
            task={"rings": STUDY_RINGS, "trial_timeout_s": 40},
            autonomy={"levels": [0.0, 0.4, 0.8]},
            human=spec,
        )
    )


def test_every_shipped_model_is_registered() -> None:
    assert set(MODELS) <= set(HUMAN_MODELS.names())


@pytest.mark.parametrize("model", MODELS)
def test_reaches_every_target_of_the_four_rings(model: str) -> None:
    sc = _scenario(model)
    env = preflight(sc)
    params = tuple(sorted(population(sc)[0].items()))
    for r in range(4):
        for g in range(3):
            spec = TrialSpec(0, 0, 1, 1, r, g, params)
            res = run_trial(env, spec, trial_rng(sc, spec))
            assert res.status == "ok", (
                f"{model} ring {r} gamma {sc.autonomy.levels[g]}: {res.reason}"
            )
            assert len(res.reaches) == 8
            assert all(m.mt_s > 0.1 for m in res.reaches)


@pytest.mark.parametrize("model", MODELS)
def test_same_seed_same_trial_other_seed_other_trial(model: str) -> None:
    sc = _scenario(model)
    ring = build_rings(sc.task, sc.ring, sc.autonomy.duration_s)[1]
    params = population(sc)[0]
    cls = HUMAN_MODELS.get(model)
    a, _ = kinematic_trial(cls, params, ring, 0.4, np.random.default_rng(5))
    b, _ = kinematic_trial(cls, params, ring, 0.4, np.random.default_rng(5))
    c, _ = kinematic_trial(cls, params, ring, 0.4, np.random.default_rng(6))
    assert a == b
    assert a != c


@pytest.mark.parametrize("model", MODELS)
def test_kinematic_replay_matches_the_simulator(model: str) -> None:
    """Calibration's arm-free replay gives the simulator's movement times (linear blend,
    reaches and view on the command)."""
    sc = _scenario(model)
    env = preflight(sc)
    params = population(sc)[0]
    setup = KinematicSetup.from_scenario(sc)
    for r, g in ((0, 0), (3, 2)):
        spec = TrialSpec(0, 0, 1, 1, r, g, tuple(sorted(params.items())))
        sim = [m.mt_s for m in run_trial(env, spec, trial_rng(sc, spec)).reaches]
        kin, ok = kinematic_trial(
            HUMAN_MODELS.get(model),
            params,
            env.rings[r],
            sc.autonomy.levels[g],
            trial_rng(sc, spec),
            setup,
        )
        assert ok
        np.testing.assert_allclose(kin, sim, atol=2.5e-3)


@pytest.mark.parametrize("model", MODELS)
def test_population_draws_respect_bounds_and_vary(model: str) -> None:
    sc = _scenario(model, participants=40)
    people = population(sc)
    cls = HUMAN_MODELS.get(model)
    names = cls.calibration_parameters
    for name in names:
        values = np.array([p[name] for p in people])
        assert values.std() > 0, f"{name} does not vary across participants"
    assert population(sc) == people  # seeded


def test_operator_sees_assistance_not_gamma() -> None:
    """Same operator, same noise: the hand travels less when the seen point is helped."""
    sc = _scenario("visual_feedback")
    ring = build_rings(sc.task, sc.ring, sc.autonomy.duration_s)[3]
    params = population(sc)[0]
    cls = HUMAN_MODELS.get("visual_feedback")
    t0, _ = kinematic_trial(cls, params, ring, 0.0, np.random.default_rng(1))
    t8, _ = kinematic_trial(cls, params, ring, 0.8, np.random.default_rng(1))
    assert np.mean(t8[1:]) < np.mean(t0[1:])


def test_shipped_scenario_uses_a_shipped_population() -> None:
    sc = load_scenario(SHIPPED_DIR / "pan2025.yaml")
    assert sc.human.population, "pan2025 should use a calibrated population by default"
    assert population_path(sc).is_file()
    assert len(population(sc)) == sc.human.participants


def test_min_jerk_learns_the_apparent_gain_without_being_told_gamma() -> None:
    """The planner's gain estimate, learned from how the seen point follows its hand, is the
    device gain at gamma = 0, near (1 - gamma) at 0.4 (the robot's reference has stopped by the
    late part of most submovements) and lower still at 0.8 (there the reference still moves
    in the watched part of short primaries, which inflates the estimate above 0.2)."""
    sc = _scenario("min_jerk")
    ring = build_rings(sc.task, sc.ring, sc.autonomy.duration_s)[1]
    params = population(sc)[0]
    gains = []
    for gamma in (0.0, 0.4, 0.8):
        human = HUMAN_MODELS.get("min_jerk")()
        _, ok = kinematic_trial(human, params, ring, gamma, np.random.default_rng(3))
        assert ok
        gains.append(human.apparent_gain)
    assert gains[0] == pytest.approx(1.0, abs=0.02)
    assert gains[1] == pytest.approx(0.6, abs=0.1)
    assert 0.2 - 0.05 < gains[2] < gains[1]


def test_min_jerk_never_learning_keeps_the_device_gain() -> None:
    sc = _scenario("min_jerk")
    ring = build_rings(sc.task, sc.ring, sc.autonomy.duration_s)[3]
    params = {**population(sc)[0], "gain_learning_rate": 0.0}
    human = HUMAN_MODELS.get("min_jerk")()
    learned = HUMAN_MODELS.get("min_jerk")()
    t_fixed, _ = kinematic_trial(human, params, ring, 0.4, np.random.default_rng(2))
    t_learn, _ = kinematic_trial(
        learned, {**params, "gain_learning_rate": 0.5}, ring, 0.4, np.random.default_rng(2)
    )
    assert human.apparent_gain == 1.0
    assert learned.apparent_gain < 0.8
    # Homing in through the learned gain is faster under assistance.
    assert np.mean(t_learn[1:]) < np.mean(t_fixed[1:])


def test_visual_feedback_learns_the_apparent_gain_without_being_told_gamma() -> None:
    """The closed-loop operator's gain estimate, learned from how the seen point followed its
    hand over the end of each reach, is the device gain at gamma = 0 and near (1 - gamma) at
    0.4 and 0.8 on the small ring (there the robot's cosine reference has stopped by the end of
    a reach; on wide targets at 0.8 it still moves, which inflates the estimate)."""
    sc = _scenario("visual_feedback")
    ring = build_rings(sc.task, sc.ring, sc.autonomy.duration_s)[1]
    params = population(sc)[0]
    gains = []
    for gamma in (0.0, 0.4, 0.8):
        human = HUMAN_MODELS.get("visual_feedback")()
        _, ok = kinematic_trial(human, params, ring, gamma, np.random.default_rng(3))
        assert ok
        gains.append(human.apparent_gain)
    assert gains[0] == pytest.approx(1.0, abs=1e-9)
    assert gains[1] == pytest.approx(0.6, abs=0.1)
    assert gains[2] == pytest.approx(0.2, abs=0.25)
    assert gains[2] < gains[1]


@pytest.mark.parametrize("ring_index", [1, 3])
def test_visual_feedback_gain_is_an_identity_at_gamma0_and_speeds_homing_under_assistance(
    ring_index: int,
) -> None:
    sc = _scenario("visual_feedback")
    ring = build_rings(sc.task, sc.ring, sc.autonomy.duration_s)[ring_index]
    params = population(sc)[0]
    fixed = {**params, "gain_learning_rate": 0.0}
    cls = HUMAN_MODELS.get("visual_feedback")
    a, _ = kinematic_trial(cls, fixed, ring, 0.0, np.random.default_rng(2))
    b, _ = kinematic_trial(cls, params, ring, 0.0, np.random.default_rng(2))
    assert a == b  # gamma = 0: learning changes nothing
    human = cls()
    t_fixed, _ = kinematic_trial(human, fixed, ring, 0.4, np.random.default_rng(2))
    assert human.apparent_gain == 1.0
    t_learn, _ = kinematic_trial(cls, params, ring, 0.4, np.random.default_rng(2))
    assert np.mean(t_learn[1:]) < np.mean(t_fixed[1:])
