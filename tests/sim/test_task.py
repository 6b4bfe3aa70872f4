"""Ring geometry of the study: amplitudes, IDs, visiting order, the autonomous reference."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from fittsbench.config.scenario import RingPlacement, TaskSpec, load_scenario
from fittsbench.core.fitts import shannon_id
from fittsbench.sim.task import (
    AutonomousReference,
    build_rings,
    chord_amplitude,
)


def test_study_rings_give_the_papers_amplitudes_and_ids() -> None:
    sc = load_scenario("pan2025")
    rings = build_rings(sc.task, sc.ring, sc.autonomy.duration_s)
    by_rw = {(r.radius_m, r.width_m): r for r in rings}
    expected = {
        (0.06, 0.02): (0.118, 2.788),
        (0.06, 0.01): (0.118, 3.680),
        (0.12, 0.02): (0.236, 3.680),
        (0.12, 0.01): (0.236, 4.623),
    }
    for rw, (a, id_bits) in expected.items():
        assert by_rw[rw].amplitude_m == pytest.approx(a, abs=5e-4)
        assert by_rw[rw].id_bits == pytest.approx(id_bits, abs=5e-4)
    assert by_rw[(0.06, 0.01)].id_bits == pytest.approx(by_rw[(0.12, 0.02)].id_bits, abs=1e-12)


def test_visiting_order_is_the_studys() -> None:
    sc = load_scenario("pan2025")
    assert sc.task.visiting_order() == [0, 5, 1, 6, 2, 7, 3, 8, 4]
    ring = build_rings(sc.task, sc.ring, 1.0)[0]
    seq = ring.sequence_2d
    # 160 degrees between consecutive targets: every step has the same chord.
    steps = np.linalg.norm(np.diff(seq, axis=0), axis=1)
    assert np.allclose(steps, 2 * 0.06 * math.sin(math.radians(80)), atol=1e-12)
    # Target 0 at the top, in the y-z plane of the base frame at the ring origin.
    assert np.allclose(ring.to_world(ring.targets_2d[0]), [0.5059, 0.0, 0.4346 + 0.06])


def test_ring_by_id_sets_the_radius() -> None:
    task = TaskSpec(rings=[{"width_m": 0.01, "id_bits": 4.0}])
    ring = build_rings(task, RingPlacement(), 1.0)[0]
    assert ring.id_bits == pytest.approx(4.0, abs=1e-12)


@given(
    radius=st.floats(0.01, 0.3), width=st.floats(0.002, 0.1), step=st.sampled_from([1, 2, 4, 5, 7])
)
def test_id_identity(radius: float, width: float, step: int) -> None:
    a = chord_amplitude(radius, 9, step)
    assert shannon_id(a, width) == pytest.approx(math.log2(a / width + 1))
    assert 0 < a <= 2 * radius + 1e-15


@pytest.mark.parametrize("profile", ["cosine", "linear"])
def test_reference_reaches_target_after_its_duration(profile: str) -> None:
    ref = AutonomousReference(profile, 0.8)
    ref.activate(1.0, np.array([0.01, 0.0]), np.array([0.0, 0.0]), np.array([0.1, 0.05]))
    assert np.allclose(ref.command(1.0 + 0.8), [0.1, 0.05])
    assert np.allclose(ref.command(5.0), [0.1, 0.05])
    start = [0.01, 0.0] if profile == "cosine" else [0.0, 0.0]
    assert np.allclose(ref.command(1.0), start)
    mid = ref.fraction(1.4)
    assert mid == pytest.approx(0.5)
