"""The kinematics service an arbiter may call, and the IK settings it must agree with."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np


class Pose(Protocol):
    """A rigid placement: ``translation`` (3,) [m] and ``rotation`` (3, 3), base frame, and
    both as the (4, 4) ``homogeneous`` matrix."""

    @property
    def translation(self) -> np.ndarray: ...

    @property
    def rotation(self) -> np.ndarray: ...

    @property
    def homogeneous(self) -> np.ndarray: ...


class Kinematics(Protocol):
    """Forward kinematics and Jacobians of the TCP (fittsbench passes a Pinocchio model).

    Attributes:
        nq: number of joints.
        home_q: the arm's rest posture [rad] (the IK's null-space target).
    """

    @property
    def nq(self) -> int: ...

    @property
    def home_q(self) -> np.ndarray: ...

    def tcp(self, q: np.ndarray) -> np.ndarray:
        """TCP position [m] at ``q``, base frame."""
        ...

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """6 x nq TCP Jacobian (linear rows first) in the world-aligned TCP frame at ``q``; also
        updates :meth:`last_pose`."""
        ...

    def jacobian_at(self, q: np.ndarray) -> Callable[[], np.ndarray]:
        """A call without arguments that computes :meth:`jacobian` at the contents of the array
        ``q`` when it is called (``q`` is read then, not copied now): bound once per trial, it
        spares a compiled loop the per-step argument handling. It also updates
        :meth:`last_pose`."""
        ...

    def last_pose(self) -> Pose:
        """TCP placement at the ``q`` of the last :meth:`jacobian` call (a live view)."""
        ...


@dataclass(frozen=True)
class IKSettings:
    """The scenario's IK settings, for arbiters that solve IK themselves.

    Attributes:
        damping: damping lambda of the least-squares step [-].
        orientation_weight: weight of the orientation rows against the position rows [m/rad].
        posture_gain: null-space pull toward the rest posture per step [-].
        tolerance_m: TCP error below which no update is made [m].
    """

    damping: float = 1e-3
    orientation_weight: float = 0.5
    posture_gain: float = 0.05
    tolerance_m: float = 1e-6


def hand_down_rotation() -> np.ndarray:
    """TCP orientation with the tool z axis pointing down (the FR3's usual pose)."""
    return np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
