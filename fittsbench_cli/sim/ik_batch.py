"""The damped least-squares IK of :mod:`fittsbench.sim.ik`, for a batch of trials at once.

Each slot of the batch is one trial's IK: its warm start ``q``, its hand orientation, its last
target and the residual its last solution left. A call solves the slots it is given: the
Jacobians come from Pinocchio one slot at a time (exactly the call
:class:`~fittsbench.sim.ik.DampedLeastSquaresIK` makes), the update for all of them from one
compiled call (:func:`dls_rows`), which runs the same kernel
(:func:`fittsbench.sim.kernels.dls_step`) row by row; so every slot's solution is bit for bit the
one the per-trial IK computes, whatever the batch.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from fittsbench.config.scenario import IKSpec
from fittsbench.sim.ik import Kinematics
from fittsbench.sim.kernels import dls_step
from numba import njit

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@njit(cache=True, fastmath=False)
def dls_rows(
    rows: np.ndarray,
    slots: np.ndarray,
    J: np.ndarray,
    target: np.ndarray,
    pose: np.ndarray,
    last_target: np.ndarray,
    R_des: np.ndarray,
    q: np.ndarray,
    rest: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    w_o: float,
    lam2: float,
    gain: float,
    tol: float,
    q_new: np.ndarray,
    err: np.ndarray,
    residual: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """:func:`dls_step` for rows ``rows`` of the gathered arrays (``J``, ``pose``: the TCP's
    4 x 4 placement) and slots ``slots`` of the per-slot ones (``target``, ``last_target``,
    ``R_des``, ``q``); results into ``q_new``, ``err`` and ``residual`` at the slot."""
    for k in range(rows.shape[0]):
        r = rows[k]
        s = slots[k]
        out, e, res = dls_step(
            J[r],
            target[s],
            pose[r, :3, 3],
            last_target[s],
            R_des[s],
            pose[r, :3, :3],
            q[s],
            rest,
            lower,
            upper,
            w_o,
            lam2,
            gain,
            tol,
        )
        for c in range(out.shape[0]):
            q_new[s, c] = out[c]
        err[s] = e
        residual[s] = res


class BatchIK:
    """Warm-started damped least-squares IK for ``n_slots`` trials (one per slot).

    Attributes:
        q: (n_slots, nq) each slot's last solution, the next call's start [rad].
        last_residual_m: (n_slots,) the TCP error each slot's previous solution left on its own
            target [m] (nan before a slot's second solve), as
            :attr:`DampedLeastSquaresIK.last_residual_m`.
    """

    def __init__(self, kins: list[Kinematics], spec: IKSpec) -> None:
        robot = kins[0].robot
        n_slots, nq = len(kins), robot.nq
        self.kins = kins
        self.nq = nq
        self.lower = robot.q_lower
        self.upper = robot.q_upper
        self.rest = robot.home_q.copy()
        self._w_o = spec.orientation_weight
        self._lam2 = spec.damping**2
        self._gain = spec.posture_gain
        self._tol = spec.tolerance_m
        self._max_iterations = spec.max_iterations
        self.q = np.zeros((n_slots, nq))
        self.R_des = np.zeros((n_slots, 3, 3))
        self.last_target = np.full((n_slots, 3), np.nan)
        self.last_residual_m = np.full(n_slots, math.nan)
        self.err = np.zeros(n_slots)
        self._q_new = np.zeros((n_slots, nq))
        self._residual = np.zeros(n_slots)
        self._J = np.zeros((n_slots, 6, nq))
        self._pose = np.zeros((n_slots, 4, 4))
        self._rows = np.arange(n_slots, dtype=np.int64)
        self._pins = [(k.model, k.data, k.data.oMf, k.frame_id) for k in kins]

    def reset(self, slot: int, q: np.ndarray, R_des: np.ndarray) -> None:
        """Start slot ``slot`` from ``q``, holding ``R_des``."""
        self.q[slot] = q
        self.R_des[slot] = R_des
        self.last_target[slot] = np.nan
        self.last_residual_m[slot] = math.nan

    def solve(self, slots: np.ndarray, target: np.ndarray) -> list[int]:
        """Solve the slots ``slots`` (int64) for their rows of ``target`` (n_slots, 3) [m],
        from their last solutions; their ``q`` rows take the solutions.

        Returns:
            The slots whose solution became non-finite (the per-trial IK raises there; their
            ``q`` rows are left as they were).
        """
        pending = slots
        diverged: list[int] = []
        q, q_new, err, res = self.q, self._q_new, self.err, self._residual
        J, pose, pins = self._J, self._pose, self._pins
        compute = pin.computeFrameJacobian
        for it in range(1, self._max_iterations + 1):
            for r, s in enumerate(pending.tolist()):
                model, data, oMf, fid = pins[s]
                J[r] = compute(model, data, q[s], fid, _LWA)  # also updates oMf[fid]
                pose[r] = oMf[fid].homogeneous
            dls_rows(
                self._rows[: len(pending)],
                pending,
                J,
                target,
                pose,
                self.last_target,
                self.R_des,
                q,
                self.rest,
                self.lower,
                self.upper,
                self._w_o,
                self._lam2,
                self._gain,
                self._tol,
                q_new,
                err,
                res,
            )
            if it == 1:
                self.last_residual_m[pending] = res[pending]
            moving = pending[err[pending] >= self._tol]  # within tolerance: no update, done
            if len(moving) == 0:
                break
            bad = q_new[moving, 0] != q_new[moving, 0]  # nan: a non-finite target or system
            if bad.any():
                diverged.extend(moving[bad].tolist())
                moving = moving[~bad]
            q[moving] = q_new[moving]
            pending = moving
        self.last_target[slots] = target[slots]
        return diverged
