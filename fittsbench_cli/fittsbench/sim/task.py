"""The ring task: a scenario's rings built into :class:`~fittsbench.plugin.RingGeometry`.

Ring-plane coordinates are 2-D offsets (horizontal, vertical) from the ring origin [m]; target k
sits at angle 2*pi*k/n from the vertical axis, as in the study's software.
"""

from __future__ import annotations

import math

import numpy as np

from fittsbench.config.scenario import Ring, RingPlacement, TaskSpec
from fittsbench.core.fitts import ring_label, shannon_id
from fittsbench.plugin.geometry import AutonomousReference, RingGeometry

__all__ = [
    "AutonomousReference",
    "RingGeometry",
    "build_ring",
    "build_rings",
    "chord_amplitude",
    "ring_label",
    "shannon_id",
]

_PLANE_AXES = {"yz": (1, 2, 0), "xz": (0, 2, 1), "xy": (0, 1, 2)}


def chord_amplitude(radius_m: float, n_targets: int, step: int) -> float:
    """Distance between consecutive targets, A = 2 R sin(theta / 2) [m]."""
    theta = 2.0 * math.pi * step / n_targets
    return 2.0 * radius_m * abs(math.sin(theta / 2.0))


def build_ring(
    ring: Ring, task: TaskSpec, placement: RingPlacement, default_duration_s: float
) -> RingGeometry:
    """Concrete geometry of one ring of a scenario."""
    order = task.visiting_order()
    # The angular step between consecutive targets of the sequence sets the amplitude.
    step = (order[1] - order[0]) % task.n_targets
    unit_amp = chord_amplitude(1.0, task.n_targets, step)
    if ring.radius_m is not None:
        radius = ring.radius_m
    else:
        assert ring.id_bits is not None  # guaranteed by the schema
        radius = ring.width_m * (2.0**ring.id_bits - 1.0) / unit_amp
    amplitude = unit_amp * radius
    angles = 2.0 * math.pi * np.arange(task.n_targets) / task.n_targets
    targets = np.column_stack([radius * np.sin(angles), radius * np.cos(angles)])
    h, v, n = _PLANE_AXES[placement.plane]
    basis = np.zeros((3, 2))
    basis[h, 0] = 1.0
    basis[v, 1] = 1.0
    return RingGeometry(
        label=ring_label(radius, ring.width_m),
        radius_m=radius,
        width_m=ring.width_m,
        amplitude_m=amplitude,
        id_bits=shannon_id(amplitude, ring.width_m),
        order=tuple(order),
        targets_2d=targets,
        origin=np.asarray(placement.origin_m, dtype=float),
        basis=basis,
        normal_axis=n,
        reference_duration_s=ring.reference_duration_s or default_duration_s,
    )


def build_rings(
    task: TaskSpec, placement: RingPlacement, default_duration_s: float
) -> list[RingGeometry]:
    """All rings of a scenario, in scenario order."""
    return [build_ring(r, task, placement, default_duration_s) for r in task.rings]
