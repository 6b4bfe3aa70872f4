"""Inverse kinematics of the TCP reference with Pinocchio: damped least squares, warm-started.

Each control step solves for joint positions that put the TCP on the reference (which lies in
the ring plane, so the TCP stays in it) while holding the hand's start orientation with a
weight, and pulls redundant motion toward a rest posture in the null space. The previous
solution is the start point, so one or two iterations a step suffice for a smooth reference.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from fittsbench.config.scenario import IKSpec
from fittsbench.core.errors import ScenarioError, TrialFault
from fittsbench.sim.kernels import dls_step
from fittsbench.sim.robot import Robot

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class IKResult(NamedTuple):
    """Joint solution and the TCP position error left [m]."""

    q: np.ndarray
    error_m: float
    iterations: int


class Kinematics:
    """Pinocchio kinematics of the TCP (shared by IK and arbiters that need Jacobians); it
    implements the plug-in API's :class:`fittsbench.plugin.Kinematics` protocol."""

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.model = robot.pin_model
        self.data = self.model.createData()
        self.frame_id = robot.tcp_frame_id
        self.nq: int = robot.nq
        self.home_q: np.ndarray = robot.home_q
        # The TCP placement and its translation: live views into the data (oMf is allocated
        # once, with the data).
        self._placement = self.data.oMf[self.frame_id]
        self._translation = self._placement.translation

    def last_pose(self) -> pin.SE3:
        """TCP placement at the ``q`` of the last :meth:`jacobian` or :meth:`tcp` call (a live
        view into the Pinocchio data)."""
        return self._placement

    def tcp(self, q: np.ndarray) -> np.ndarray:
        """TCP position [m] at ``q`` (a new array)."""
        pin.forwardKinematics(self.model, self.data, q)
        return pin.updateFramePlacement(self.model, self.data, self.frame_id).translation

    def tcp_into(self, q: np.ndarray, out: np.ndarray) -> None:
        """TCP position [m] at ``q``, written into ``out`` (:meth:`tcp` without its new
        arrays)."""
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacement(self.model, self.data, self.frame_id)
        out[:] = self._translation

    def tcp_pose(self, q: np.ndarray) -> pin.SE3:
        """TCP pose at ``q`` (a copy)."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return pin.SE3(self.data.oMf[self.frame_id])

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """6 x nq TCP Jacobian (linear rows first) in the world-aligned TCP frame; also updates
        the TCP placement in ``self.data.oMf``."""
        return pin.computeFrameJacobian(self.model, self.data, q, self.frame_id, _LWA)

    def jacobian_at(self, q: np.ndarray) -> Callable[[], np.ndarray]:
        """:meth:`jacobian` at the contents of ``q`` when called, its arguments bound once."""
        return functools.partial(
            pin.computeFrameJacobian, self.model, self.data, q, self.frame_id, _LWA
        )


class DampedLeastSquaresIK:
    """Warm-started damped least-squares IK with orientation hold and null-space posture.

    One update solves ``min |Jw dq - ew|^2 + lambda^2 |dq - p|^2`` with ``p`` the posture pull
    ``posture_gain * (rest - q)``: ``dq = p + Jw^T (Jw Jw^T + lambda^2 I)^-1 (ew - Jw p)``,
    which is the damped null-space projection of the posture pull onto the task, in a single
    6 x 6 Cholesky solve.
    """

    def __init__(self, kin: Kinematics, spec: IKSpec) -> None:
        self.kin = kin
        self.spec = spec
        self.nq = kin.robot.nq
        self.lower = kin.robot.q_lower
        self.upper = kin.robot.q_upper
        self.rest = kin.robot.home_q.copy()
        self.R_des = np.eye(3)
        self.q = self.rest.copy()
        self._w_o = spec.orientation_weight
        self._lam2 = spec.damping**2
        self._gain = spec.posture_gain
        self._tol = spec.tolerance_m
        self._max_iterations = spec.max_iterations
        self._err = np.zeros(6)
        self._lam2_eye = self._lam2 * np.eye(6)
        self._last_target = np.full(3, np.nan)
        #: TCP error of the previous solution against its own target [m], measured for free
        #: by the first forward kinematics of the next call (nan before the second call).
        self.last_residual_m = math.nan

    def reset(self, q: np.ndarray, R_des: np.ndarray | None = None) -> None:
        """Start from ``q``; hold ``R_des`` (default: the TCP orientation at ``q``)."""
        self.q = np.array(q, dtype=float)
        self.R_des = self.kin.tcp_pose(self.q).rotation.copy() if R_des is None else R_des.copy()
        self._last_target[:] = np.nan
        self.last_residual_m = math.nan

    def solve(self, target: np.ndarray) -> IKResult:
        """Joint positions putting the TCP at ``target`` [m], from the last solution.

        ``error_m`` is the TCP error at the last evaluated iterate: exact when the tolerance
        stopped the iteration, the error before the last update when the cap did.
        """
        q = self.q
        kin = self.kin
        model, data, fid = kin.model, kin.data, kin.frame_id
        err_norm = np.inf
        it = 0
        last = self._last_target
        for it in range(1, self._max_iterations + 1):
            J = pin.computeFrameJacobian(model, data, q, fid, _LWA)  # also updates oMf[fid]
            M = data.oMf[fid]
            q_new, err_norm, residual = dls_step(
                J,
                target,
                M.translation,
                last,
                self.R_des,
                M.rotation,
                q,
                self.rest,
                self.lower,
                self.upper,
                self._w_o,
                self._lam2,
                self._gain,
                self._tol,
            )
            if it == 1:
                self.last_residual_m = residual
            if err_norm < self._tol:  # within tolerance: no update was made
                break
            q = q_new
            if q[0] != q[0]:  # nan: a non-finite target or a singular system
                raise TrialFault(
                    "ik", f"IK diverged (non-finite solution for target {target.tolist()})"
                )
        self.q = q
        last[0], last[1], last[2] = target[0], target[1], target[2]
        return IKResult(q, err_norm, it)


def solve_start(
    kin: Kinematics,
    spec: IKSpec,
    target: np.ndarray,
    q0: np.ndarray,
    R_des: np.ndarray | None = None,
    iterations: int = 200,
) -> IKResult:
    """Converge IK from ``q0`` onto a fixed target (the start posture of a trial).

    The posture pull settles the redundancy first; a few iterations without it then remove
    the small bias the damped null-space projection leaves on the task (~1e-7 m).
    """
    ik = DampedLeastSquaresIK(
        kin, spec.model_copy(update={"max_iterations": iterations, "tolerance_m": 1e-12})
    )
    ik.reset(q0, R_des)
    ik.solve(target)
    exact = DampedLeastSquaresIK(
        kin,
        spec.model_copy(update={"max_iterations": 50, "tolerance_m": 1e-12, "posture_gain": 0.0}),
    )
    exact.reset(ik.q, ik.R_des)
    return exact.solve(target)


def check_reachable(
    kin: Kinematics, spec: IKSpec, points: np.ndarray, q0: np.ndarray, R_des: np.ndarray, what: str
) -> np.ndarray:
    """Solve IK for each point in turn and return the start posture for the first.

    Raises:
        ScenarioError: naming the first point the arm cannot reach within ``spec.fail_error_m``.
    """
    q = q0
    first = None
    for i, p in enumerate(points):
        res = solve_start(kin, spec, p, q, R_des)
        if res.error_m > min(spec.fail_error_m, 1e-4):
            raise ScenarioError(
                f"{what}: target {i} at {np.round(p, 4).tolist()} m is out of the arm's reach "
                f"(IK error {res.error_m * 1000:.1f} mm); move ring.origin_m or shrink the ring"
            )
        q = res.q
        if first is None:
            first = res.q.copy()
    assert first is not None
    return first
