"""The arm-free replay in lock step (``replay_many``, the operators' batched forms) against each
trial replayed alone with a new instance of its operator (its per-trial form), bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from fittsbench.config.scenario import SHIPPED_DIR, load_scenario
from fittsbench.sim.replay import (
    KinematicSetup,
    ReplayTrial,
    kinematic_log,
    kinematic_trial,
    replay_many,
)
from fittsbench.sim.task import build_rings
from fittsbench_human_models import HUMAN_MODELS


@pytest.fixture(scope="module")
def study_rings():
    sc = load_scenario(SHIPPED_DIR / "pan2025.yaml")
    return build_rings(sc.task, sc.ring, sc.autonomy.duration_s), KinematicSetup.from_scenario(sc)


def _trials(name: str, rings, extra: dict | None = None):
    cls = HUMAN_MODELS.get(name)
    people = cls.sample_population(2, np.random.default_rng(4))
    return cls, [
        (({**p, **(extra or {})}), ring, gamma, (i, j, k))
        for i, p in enumerate(people)
        for j, ring in enumerate(rings)
        for k, gamma in enumerate((0.0, 0.4, 0.8))
    ]


@pytest.mark.parametrize(
    ("name", "extra"),
    [
        ("intermittent", None),
        ("speed_accuracy", {"drift_horizon_s": 0.2, "undershoot_exponent": 2.0}),
        ("min_jerk", None),
        ("visual_feedback", None),  # no batched form: stepped trial by trial
    ],
)
def test_replay_many_gives_each_trial_its_per_trial_replay_bit_for_bit(
    study_rings, name: str, extra: dict | None
) -> None:
    rings, setup = study_rings
    cls, specs = _trials(name, rings, extra)
    serial = [
        kinematic_log(cls(), p, r, g, np.random.default_rng(list(key)), setup)
        for p, r, g, key in specs
    ]
    # Batches of 5 (uneven, several batches) and one batch of all.
    for size in (5, len(specs)):
        batch = replay_many(
            cls,
            [ReplayTrial(p, r, g, np.random.default_rng(list(key))) for p, r, g, key in specs],
            setup,
            log_hz=40.0,
            batch_size=size,
        )
        for (a, la), (b, lb) in zip(serial, batch, strict=True):
            assert a.times_s == b.times_s
            assert a.completed == b.completed
            assert lb is not None and np.array_equal(la, lb)


def test_replay_many_without_a_log_and_with_a_timeout(study_rings) -> None:
    rings, setup = study_rings
    short = KinematicSetup(
        setup.input_scale, setup.workspace_m, setup.dt_s, timeout_s=3.0, profile="linear"
    )
    cls, specs = _trials("intermittent", rings)
    batch = replay_many(
        cls, [ReplayTrial(p, r, g, np.random.default_rng(list(k))) for p, r, g, k in specs], short
    )
    for (p, r, g, k), (res, log) in zip(specs, batch, strict=True):
        assert log is None
        assert res == kinematic_trial(cls(), p, r, g, np.random.default_rng(list(k)), short)
    # A 3 s limit stops most of these 8-movement trials: they are reported incomplete.
    assert any(not res.completed for res, _ in batch)
