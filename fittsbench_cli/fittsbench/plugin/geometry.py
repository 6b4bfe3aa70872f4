"""Ring geometry and the robot's autonomous reference: plain NumPy, what arbiters may read.

Ring-plane coordinates are 2-D offsets (horizontal, vertical) from the ring origin [m].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RingGeometry:
    """One concrete ring: its targets in the plane and in the robot base frame."""

    label: str
    radius_m: float
    width_m: float
    amplitude_m: float
    id_bits: float
    order: tuple[int, ...]
    targets_2d: np.ndarray  # (n_targets, 2) ring-plane offsets [m]
    origin: np.ndarray  # (3,) ring centre, base frame [m]
    basis: np.ndarray  # (3, 2) columns: ring horizontal and vertical axes in the base frame
    normal_axis: int  # base-frame axis index normal to the plane
    reference_duration_s: float

    def to_world(self, p2: np.ndarray) -> np.ndarray:
        """Ring-plane offset [m] to a base-frame point [m]."""
        return self.origin + self.basis @ p2

    def to_plane(self, p3: np.ndarray) -> np.ndarray:
        """Base-frame point [m] to its ring-plane offset [m] (orthogonal projection)."""
        return self.basis.T @ (p3 - self.origin)

    @property
    def sequence_2d(self) -> np.ndarray:
        """Target centres in visiting order, (n_targets, 2) [m]."""
        return self.targets_2d[list(self.order)]


class AutonomousReference:
    """The robot's autonomous command toward the active target, in ring-plane offsets [m].

    ``cosine``: s(mu) = (1 - cos(pi mu)) / 2 from the point given at activation (the blended
    command, as the study's software ran); ``linear``: constant velocity from the previous
    target's centre (the paper's text). Both reach the target after ``duration_s`` and hold.
    """

    def __init__(self, profile: str, duration_s: float) -> None:
        if profile not in ("cosine", "linear"):
            raise ValueError(f"profile must be 'cosine' or 'linear', got {profile!r}")
        if duration_s <= 0.0:
            raise ValueError(f"duration_s must be > 0, got {duration_s}")
        self.profile = profile
        self._cosine = profile == "cosine"
        self.duration_s = duration_s
        self._start = np.zeros(2)
        self._delta = np.zeros(2)
        self._t0 = 0.0
        self._out = np.zeros(2)

    def bind_output(self, out: np.ndarray) -> None:
        """Make ``out`` (2,) the buffer every later :meth:`command` writes and returns (a
        lock-step batch passes a row of its own array; the values are the same)."""
        out[:] = self._out
        self._out = out

    def activate(
        self,
        t_s: float,
        blended_2d: np.ndarray,
        previous_target_2d: np.ndarray,
        target_2d: np.ndarray,
    ) -> None:
        """A new target becomes active at ``t_s``."""
        start = blended_2d if self.profile == "cosine" else previous_target_2d
        self._start[:] = start
        self._delta[:] = target_2d - start
        self._t0 = t_s

    def fraction(self, t_s: float) -> float:
        """Progress s in [0, 1] along the reference at time ``t_s``."""
        mu = (t_s - self._t0) / self.duration_s
        if mu >= 1.0:
            return 1.0
        if mu <= 0.0:
            return 0.0
        if self.profile == "cosine":
            return 0.5 * (1.0 - math.cos(math.pi * mu))
        return mu

    def command(self, t_s: float) -> np.ndarray:
        """The reference at ``t_s`` (a view reused between calls; copy to keep it)."""
        mu = (t_s - self._t0) / self.duration_s  # fraction(), inlined: this runs every step
        if mu >= 1.0:
            s = 1.0
        elif mu <= 0.0:
            s = 0.0
        elif self._cosine:
            s = 0.5 * (1.0 - math.cos(math.pi * mu))
        else:
            s = mu
        out, start, delta = self._out, self._start, self._delta
        out[0] = start[0] + s * delta[0]
        out[1] = start[1] + s * delta[1]
        return out
