"""The damped least-squares IK of :mod:`fittsbench.sim.ik`, for a batch of trials at once.

Each slot of the batch is one trial's IK: its warm start ``q``, its hand orientation, its last
target and the residual its last solution left. A call solves the slots it is given: the
Jacobians come from Pinocchio one slot at a time (exactly the call
:class:`~fittsbench.sim.ik.DampedLeastSquaresIK` makes), the update for all of them from one
compiled call per iteration (:func:`dls_pass`), which runs the same kernel
(:func:`fittsbench.sim.kernels.dls_step`) slot by slot and keeps the per-trial IK's books (the
residual, which slots go on iterating, the last target); so every slot's solution is bit for
bit the one the per-trial IK computes, whatever the batch.

The TCP placement the Jacobian's call leaves in each slot's Pinocchio data is read there by
the compiled call, not copied out slot by slot (:mod:`fittsbench.plugin.placement`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from fittsbench.config.scenario import IKSpec
from fittsbench.plugin.placement import Placements, placement
from fittsbench.sim.ik import Kinematics
from fittsbench.sim.kernels import dls_step


@njit(cache=True, fastmath=False)
def dls_pass(
    slots: np.ndarray,
    J: np.ndarray,
    target: np.ndarray,
    places: np.ndarray,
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
    first: bool,
    final: bool,
    err: np.ndarray,
    last_residual: np.ndarray,
    moving: np.ndarray,
    diverged: np.ndarray,
) -> tuple[int, int]:  # pragma: no cover - compiled
    """One iteration of :func:`dls_step` for the slots ``slots`` (row ``k`` of the gathered
    ``J`` is slot ``slots[k]``; its TCP placement is at the addresses ``places[s]``,
    :func:`~fittsbench.plugin.placement.placement`), with the per-trial
    IK's bookkeeping: the residual recorded on the ``first`` iteration, a slot's ``q`` row
    updated where its error is not within ``tol`` and the update is finite, and its
    ``last_target`` row set once it is done (within tolerance, diverged, or the ``final``
    iteration). The slots still moving go to ``moving``, those whose update is not finite to
    ``diverged`` (their ``q`` rows as they were); returns how many of each. ``moving`` may be
    ``slots`` itself (compacted in place)."""
    n_moving = 0
    n_diverged = 0
    nq = q.shape[1]
    for k in range(slots.shape[0]):
        s = slots[k]
        x, R = placement(places, s)
        out, e, res = dls_step(
            J[k],
            target[s],
            x,
            last_target[s],
            R_des[s],
            R,
            q[s],
            rest,
            lower,
            upper,
            w_o,
            lam2,
            gain,
            tol,
        )
        err[s] = e
        if first:
            last_residual[s] = res
        done = True
        if e >= tol:  # not within tolerance: an update was made
            if out[0] != out[0]:  # nan: a non-finite target or system
                diverged[n_diverged] = s
                n_diverged += 1
            else:
                for c in range(nq):
                    q[s, c] = out[c]
                if not final:
                    moving[n_moving] = s
                    n_moving += 1
                    done = False
        if done:
            for c in range(3):
                last_target[s, c] = target[s, c]
    return n_moving, n_diverged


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
        self._J = np.zeros((n_slots, 6, nq))
        self._Jrows = list(self._J)
        self._moving = np.zeros(n_slots, dtype=np.int64)
        self._diverged = np.zeros(n_slots, dtype=np.int64)
        # Each slot's Jacobian call, bound to its row of q (Kinematics.jacobian_at), and where
        # the compiled call reads its TCP placement (a live view into the slot's Pinocchio data,
        # which the Jacobian's call updates).
        self._jacobians = [k.jacobian_at(self.q[s]) for s, k in enumerate(kins)]
        self._placements = Placements(n_slots)
        for s, k in enumerate(kins):
            self._placements.set(s, k.last_pose())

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
        q, err, res = self.q, self.err, self.last_residual_m
        J, Jrows, jacobians = self._J, self._Jrows, self._jacobians
        places = self._placements
        moving, diverged = self._moving, self._diverged
        last = self._max_iterations
        pending = slots
        n_diverged = 0
        for it in range(1, last + 1):
            r = 0
            for s in pending.tolist():
                Jrows[r][...] = jacobians[s]()  # also updates the slot's placement (oMf[fid])
                r += 1
                if places.copies:
                    places.copy(s)
            n, nd = dls_pass(
                pending,
                J,
                target,
                places.places,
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
                it == 1,
                it == last,
                err,
                res,
                moving,
                diverged[n_diverged:],
            )
            n_diverged += nd
            if n == 0:
                break
            pending = moving[:n]
        return diverged[:n_diverged].tolist() if n_diverged else []
