"""`hindsight_optimization` against Javdani et al.'s (2015, 2018) qualitative finding, in a
real closed-loop trial: it assists before its belief is confident (toward the region the
likely goals share), where a single-goal blend does not."""

from __future__ import annotations

import numpy as np

from .helpers import make, recorded_trial, scenario


def test_hindsight_optimization_assists_before_its_belief_is_confident() -> None:
    """In the first 100 ms of a trial the operator has barely moved (the belief is near uniform
    over the 8 candidates): hindsight optimisation already moves the command toward the mean
    of the candidates, the region the likely goals share; the single-goal blend
    (``policy_blend``, no share below its confidence of 0.5) leaves the operator's command."""
    sc = scenario(gamma=0.8)
    _, hop = recorded_trial(sc, make("hindsight_optimization"))
    _, single = recorded_trial(sc, make("policy_blend"))
    ctx = hop.ctx
    assert ctx is not None
    early = [s for s in hop.steps if s.t_s <= 0.1]
    candidates = [k for k in range(len(ctx.targets_world)) if k != early[0].previous]
    mean = ctx.targets_world[candidates].mean(axis=0)
    lead = [np.linalg.norm(s.output - s.u_h) for s in early]
    assert lead[-1] > 5e-3  # millimetres ahead of the operator within 100 ms
    for s in early[10:]:
        toward = s.output - s.u_h
        aim = mean - s.u_h
        cos = float(toward @ aim / (np.linalg.norm(toward) * np.linalg.norm(aim)))
        assert cos > 0.95, (s.t_s, cos)
    for s in [s for s in single.steps if s.t_s <= 0.1]:
        assert np.array_equal(s.output, s.u_h), s.t_s


def test_hindsight_optimization_at_gamma_0_is_the_operator() -> None:
    _, rec = recorded_trial(scenario(gamma=0.0), make("hindsight_optimization"))
    assert all(np.array_equal(s.output, s.u_h) and s.weight == 0.0 for s in rec.steps)
