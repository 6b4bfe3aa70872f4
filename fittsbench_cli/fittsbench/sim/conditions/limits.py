"""Joint limits that bind (``limits``): every arbiter's joint targets clipped to the scaled
speed limits and the shrunk ranges.

:class:`JointLimiter` is the per-trial form (and the limits' values, which the arbiters are
told); :func:`limit_slot` the batched one, which the trial loop's servo kernel calls per slot.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from fittsbench.config.scenario import Scenario

__all__ = ["JointLimiter", "limit_slot"]


class JointLimiter:
    """Every arbiter's joint targets clipped to the scenario's limits: the step from the last
    targets to the speed limit, then the position to the range.

    Attributes:
        lower, upper: the position range [rad] (the arm's, shrunk by the margin).
        v_max: the speed limits [rad/s] (the arm's, scaled).
        clipped_steps: control steps in which a target was clipped.
    """

    def __init__(
        self,
        q_lower: np.ndarray,
        q_upper: np.ndarray,
        v_max: np.ndarray,
        speed_scale: float,
        margin_rad: float,
        dt_s: float,
    ) -> None:
        self.lower = np.asarray(q_lower, dtype=float) + margin_rad
        self.upper = np.asarray(q_upper, dtype=float) - margin_rad
        if np.any(self.lower >= self.upper):
            raise ValueError(
                f"limits.joint_margin_rad {margin_rad} leaves an empty joint range; valid: below "
                f"half the smallest range ({float(np.min(q_upper - q_lower)) / 2:.3g} rad)"
            )
        self.v_max = np.asarray(v_max, dtype=float) * speed_scale
        self.step_max = self.v_max * dt_s
        self.clipped_steps = 0

    @classmethod
    def of(cls, scenario: Scenario, robot: Any) -> JointLimiter:
        """The scenario's limits (``limits``) on the robot's joints (``q_lower``, ``q_upper``,
        ``v_max``), at its control period; raises ``ValueError`` for an empty range."""
        return cls(
            robot.q_lower,
            robot.q_upper,
            robot.v_max,
            scenario.limits.joint_speed_scale,
            scenario.limits.joint_margin_rad,
            1.0 / scenario.rates.control_hz,
        )

    def clip(self, q_ref: np.ndarray, q_prev: np.ndarray) -> np.ndarray | None:
        """The clipped targets (a new array), or None when ``q_ref`` is within the limits."""
        q = np.clip(q_ref, q_prev - self.step_max, q_prev + self.step_max)
        # The range holds motion outward; a joint already outside it is not pulled in faster
        # than its speed limit.
        np.clip(q, np.minimum(self.lower, q_prev), np.maximum(self.upper, q_prev), out=q)
        if np.array_equal(q, q_ref):
            return None
        self.clipped_steps += 1
        return q


@njit(cache=True, fastmath=False)
def _max(a: float, b: float) -> float:  # pragma: no cover - compiled
    """NumPy's clip's lower bound (its ``_NPY_MAX``: a NaN ``a`` kept)."""
    if a != a:
        return a
    return a if a > b else b


@njit(cache=True, fastmath=False)
def _min(a: float, b: float) -> float:  # pragma: no cover - compiled
    """NumPy's clip's upper bound (its ``_NPY_MIN``)."""
    if a != a:
        return a
    return a if a < b else b


@njit(cache=True, fastmath=False)
def _clip1(
    x: float, prev: float, step: float, lower: float, upper: float
) -> float:  # pragma: no cover
    """One joint of :meth:`JointLimiter.clip`: the speed limit's ``np.clip``, then the range's
    (bounds ``np.minimum(lower, prev)``, ``np.maximum(upper, prev)``: a NaN of either kept)."""
    q = _min(_max(x, prev - step), prev + step)
    lo = lower if lower != lower else prev if prev != prev else lower if lower <= prev else prev
    hi = upper if upper != upper else prev if prev != prev else upper if upper >= prev else prev
    return _min(_max(q, lo), hi)


@njit(cache=True, fastmath=False)
def limit_slot(
    s: int,
    q_ref: np.ndarray,
    q_prev: np.ndarray,
    step_max: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
) -> bool:  # pragma: no cover - compiled
    """:meth:`JointLimiter.clip` for row ``s``: its targets ``q_ref`` clipped in place where one
    changes (True: the step from ``q_prev`` to the speed limit, then the range), left as they
    are otherwise (False)."""
    nq = q_ref.shape[1]
    changed = False
    for c in range(nq):
        x = q_ref[s, c]
        if not _clip1(x, q_prev[s, c], step_max[c], lower[c], upper[c]) == x:
            changed = True  # np.array_equal: a NaN is never equal
            break
    if not changed:
        return False
    for c in range(nq):
        q_ref[s, c] = _clip1(q_ref[s, c], q_prev[s, c], step_max[c], lower[c], upper[c])
    return True
