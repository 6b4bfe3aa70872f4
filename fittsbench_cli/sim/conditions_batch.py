"""The scenario's conditions (:mod:`fittsbench.sim.conditions`) for a lock-step batch, compiled.

A lock-step batch (:mod:`fittsbench.sim.batch`) runs every condition of its trials as rows of
its own arrays, one compiled call per lock step for all the slots:

* the delay lines (:class:`~fittsbench.sim.conditions.DelayLine`): the operator's view and the
  operator's command, each a ring buffer per slot (:func:`delay_rows`);
* the robot's reference under the scenario's goal knowledge and errors
  (:class:`~fittsbench.sim.conditions.ConditionedReference`: the inferred goal, the wrong-goal
  episodes, the bias and the smooth noise; :class:`BatchReferences`);
* the joint limits (:class:`~fittsbench.sim.conditions.JointLimiter`: :func:`limit_slot`, which the batch's
  servo kernel calls).

The per-trial classes stay the reference: each slot's trial still makes its own
:class:`ConditionedReference` (its draws of the wrong goals and the noise's start come from
it, and its ``activate`` runs at every activation), and its rows are loaded from it; the
kernels do what its ``command`` does, the same floating-point operations in the same order,
so a trial's numbers do not depend on the batch (``tests/sim/test_batch.py``, ``conditions``).

The noise: the per-trial reference draws two standard normals a step from the errors'
generator; a slot draws them ``NOISE_BLOCK`` steps at a time from the same generator (NumPy
gives the same numbers either way, and nothing else draws from that generator).
"""

from __future__ import annotations

import math

import numpy as np
from fittsbench.arbiters.goal_inference import posterior_rows, start_rows
from fittsbench.sim.conditions import ConditionedReference
from numba import njit

__all__ = ["NOISE_BLOCK", "BatchReferences", "delay_rows", "limit_slot"]

#: Steps of noise a slot draws at a time.
NOISE_BLOCK = 512

# Float columns of a slot's reference row: the base and the astray references (start time,
# start, change), the goal, the episode's end, the noise (state, decay, gain) and the bias, and
# the inference's state (its start time and last step's time, where its reference starts, the
# blended command and the human's command at activation, the start waiting to be folded in).
(_B_T0, _B_SX, _B_SY, _B_DX, _B_DY, _A_T0, _A_SX, _A_SY, _A_DX, _A_DY, _DUR, _GX, _GY,
 _EPISODE_END, _NX, _NY, _NA, _NB, _BX, _BY, _BETA, _I_T0, _LAST_T, _RSX, _RSY, _RSZ, _SX, _SY,
 _SZ, _H0X, _H0Y, _H0Z, _PSX, _PSY, _CONF) = range(35)  # fmt: skip
_NF = 35
# Integer columns: the row holds a reference, the profile, what is on, the inference's books,
# the noise block's next row.
(_ON, _COSINE, _INFERRED, _PENDING, _PREVIOUS, _PREDICTED, _N, _NOISY, _NOISE_I) = range(9)
_NI = 9


@njit(cache=True, fastmath=False)
def _fraction(t: float, t0: float, duration: float, cosine: int) -> float:  # pragma: no cover
    """:meth:`AutonomousReference.command`'s progress at ``t`` of a reference started at ``t0``."""
    mu = (t - t0) / duration
    if mu >= 1.0:
        return 1.0
    if mu <= 0.0:
        return 0.0
    if cosine:
        return 0.5 * (1.0 - math.cos(math.pi * mu))
    return mu


@njit(cache=True, fastmath=False)
def _toward_goal(s: int, t: float, f: np.ndarray, iv: np.ndarray, targets: np.ndarray):  # type: ignore[no-untyped-def]  # pragma: no cover
    """:meth:`GoalInference.robot_command` at ``t`` (its ring-plane part)."""
    g = iv[s, _PREDICTED]
    frac = _fraction(t - f[s, _I_T0], 0.0, f[s, _DUR], iv[s, _COSINE])
    r0, r1 = f[s, _RSX], f[s, _RSY]
    return r0 + frac * (targets[s, g, 0] - r0), r1 + frac * (targets[s, g, 1] - r1)


@njit(cache=True, fastmath=False)
def _reference_rows(
    slots: np.ndarray,
    t_s: np.ndarray,
    uh: np.ndarray,
    out: np.ndarray,
    f: np.ndarray,
    iv: np.ndarray,
    targets: np.ndarray,
    cost_start: np.ndarray,
    mask: np.ndarray,
    p: np.ndarray,
    noise: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """:meth:`ConditionedReference.command` for the rows ``slots`` that hold one (the others are
    skipped) at their times ``t_s``, from the human's commands ``uh`` (after the command's delay
    line) into ``out``. Returns how many slots used up their noise block."""
    block = noise.shape[1]
    refills = 0
    for k in range(slots.shape[0]):
        s = slots[k]
        if not iv[s, _ON]:
            continue
        t = t_s[s]
        inferred = iv[s, _INFERRED] != 0
        px = py = rx = ry = 0.0
        if inferred:  # ConditionedReference._infer: GoalInference.update, then robot_command
            n = iv[s, _N]
            if iv[s, _PENDING]:  # the step's state says "activated"
                f[s, _I_T0] = f[s, _LAST_T]
                sx, sy, sz = f[s, _PSX], f[s, _PSY], 0.0
                f[s, _SX], f[s, _SY], f[s, _SZ] = sx, sy, sz
                f[s, _H0X], f[s, _H0Y], f[s, _H0Z] = uh[s, 0], uh[s, 1], 0.0
                prev = iv[s, _PREVIOUS]
                start_rows(s, sx, sy, sz, prev, n, targets, cost_start, mask)
                if iv[s, _COSINE]:
                    f[s, _RSX], f[s, _RSY], f[s, _RSZ] = sx, sy, sz
                else:
                    f[s, _RSX], f[s, _RSY] = targets[s, prev, 0], targets[s, prev, 1]
                    f[s, _RSZ] = targets[s, prev, 2]
                iv[s, _PENDING] = 0
            f[s, _LAST_T] = t
            x = f[s, _SX] + (uh[s, 0] - f[s, _H0X])
            y = f[s, _SY] + (uh[s, 1] - f[s, _H0Y])
            z = f[s, _SZ] + (0.0 - f[s, _H0Z])
            arg, inv = posterior_rows(s, x, y, z, f[s, _BETA], n, targets, cost_start, mask, p)
            iv[s, _PREDICTED] = arg
            f[s, _CONF] = inv
            px, py = _toward_goal(s, t, f, iv, targets)
        astray = False
        if f[s, _EPISODE_END] >= 0.0:
            frac = _fraction(t, f[s, _A_T0], f[s, _DUR], iv[s, _COSINE])
            hx = f[s, _A_SX] + frac * f[s, _A_DX]
            hy = f[s, _A_SY] + frac * f[s, _A_DY]
            if t < f[s, _EPISODE_END]:
                rx, ry = hx, hy
                astray = True
            else:  # the episode ends: afresh toward the goal from where the robot is
                f[s, _EPISODE_END] = -1.0
                if inferred:
                    f[s, _I_T0] = t
                    f[s, _RSX], f[s, _RSY], f[s, _RSZ] = hx, hy, 0.0
                    px, py = _toward_goal(s, t, f, iv, targets)
                else:
                    f[s, _B_T0], f[s, _B_SX], f[s, _B_SY] = t, hx, hy
                    f[s, _B_DX], f[s, _B_DY] = f[s, _GX] - hx, f[s, _GY] - hy
        if not astray:
            if inferred:
                rx, ry = px, py
            else:
                frac = _fraction(t, f[s, _B_T0], f[s, _DUR], iv[s, _COSINE])
                rx = f[s, _B_SX] + frac * f[s, _B_DX]
                ry = f[s, _B_SY] + frac * f[s, _B_DY]
        # ConditionedReference._perturb
        if iv[s, _NOISY]:
            j = iv[s, _NOISE_I]
            a, b = f[s, _NA], f[s, _NB]
            nx = f[s, _NX] * a
            ny = f[s, _NY] * a
            nx = nx + b * noise[s, j, 0]
            ny = ny + b * noise[s, j, 1]
            f[s, _NX], f[s, _NY] = nx, ny
            iv[s, _NOISE_I] = j + 1
            if j + 1 == block:
                refills += 1
        out[s, 0] = rx + f[s, _BX] + f[s, _NX]
        out[s, 1] = ry + f[s, _BY] + f[s, _NY]
    return refills


class BatchReferences:
    """The robot's conditioned references of a batch's slots (see the module docstring).

    Args:
        n_slots: the batch's slots.
    """

    def __init__(self, n_slots: int) -> None:
        self.f = np.zeros((n_slots, _NF))
        self.iv = np.zeros((n_slots, _NI), dtype=np.int64)
        self.noise = np.zeros((n_slots, NOISE_BLOCK, 2))
        self.rngs: list[np.random.Generator | None] = [None] * n_slots
        self.used = False  # some slot has held a reference
        self._grow(0)

    def _grow(self, n: int) -> None:
        """Room for ``n`` targets a slot (the rows kept)."""
        old: np.ndarray | None = getattr(self, "targets", None)
        B = self.f.shape[0]
        targets = np.zeros((B, n, 3))
        cost_start, mask, p = np.zeros((B, n)), np.zeros((B, n), dtype=np.int8), np.zeros((B, n))
        if old is not None:
            m = old.shape[1]
            targets[:, :m], cost_start[:, :m] = old, self.cost_start
            mask[:, :m], p[:, :m] = self.mask, self.p
        self.targets: np.ndarray = targets
        self.cost_start: np.ndarray = cost_start
        self.mask: np.ndarray = mask
        self.p: np.ndarray = p

    def load(self, s: int, ref: ConditionedReference) -> None:
        """Slot ``s`` takes the trial's reference ``ref`` as it stands after its set-up (its
        draws made, its first target activated)."""
        f, iv = self.f[s], self.iv[s]
        f[:] = 0.0
        iv[:] = 0
        iv[_ON] = 1
        self.used = True
        f[_DUR] = ref.duration_s
        iv[_COSINE] = ref.profile == "cosine"
        iv[_INFERRED] = ref.inferred
        f[_BX], f[_BY] = ref.bias
        f[_NX], f[_NY] = ref.noise
        f[_NA], f[_NB] = ref.noise_a, ref.noise_b
        iv[_NOISY] = ref.noise_sd > 0.0
        self.rngs[s] = ref.rng
        if ref.noise_sd > 0.0:
            self.noise[s] = ref.rng.standard_normal((NOISE_BLOCK, 2))
        if ref.inferred:
            inf = ref.inference
            n = inf.n
            if n > self.targets.shape[1]:
                self._grow(n)
            self.targets[s] = 0.0
            self.targets[s, :n] = inf._targets_np
            self.cost_start[s, :n] = inf._cost_start
            self.mask[s, :n] = inf._mask
            self.p[s, :n] = inf._p
            iv[_N], iv[_PREDICTED] = n, inf.predicted
            f[_BETA], f[_I_T0], f[_LAST_T], f[_CONF] = (
                inf.beta_per_m,
                inf.t0,
                inf._last_t,
                inf.confidence,
            )
            f[_RSX], f[_RSY], f[_RSZ] = inf._ref_start
            f[_SX], f[_SY], f[_SZ] = inf._start
            f[_H0X], f[_H0Y], f[_H0Z] = inf._uh0
        self.activated(s, ref)

    def clear(self, s: int) -> None:
        """Slot ``s`` holds no conditioned reference (its trial's is another)."""
        self.iv[s, _ON] = 0
        self.rngs[s] = None

    def activated(self, s: int, ref: ConditionedReference) -> None:
        """Slot ``s``'s reference after its ``activate`` (a new target): the fields it sets."""
        f, iv = self.f[s], self.iv[s]
        base, astray = ref.base, ref.astray
        f[_B_T0], (f[_B_SX], f[_B_SY]), (f[_B_DX], f[_B_DY]) = base._t0, base._start, base._delta
        f[_A_T0], (f[_A_SX], f[_A_SY]) = astray._t0, astray._start
        f[_A_DX], f[_A_DY] = astray._delta
        f[_GX], f[_GY] = ref.goal_2d
        f[_EPISODE_END] = ref.episode_end
        if ref.inferred:
            iv[_PENDING] = ref._pending
            iv[_PREVIOUS] = ref.step.previous
            if ref._pending:
                f[_PSX], f[_PSY] = ref._start[0], ref._start[1]

    def command(self, slots: np.ndarray, t_s: np.ndarray, uh: np.ndarray, out: np.ndarray) -> None:
        """The references of those of ``slots`` that hold one, at their times ``t_s``, from the
        human's commands ``uh`` (B, 2) into their rows of ``out`` (B, 2); the noise blocks used
        up are drawn again."""
        refills = _reference_rows(
            slots, t_s, uh, out, self.f, self.iv, self.targets, self.cost_start, self.mask,
            self.p, self.noise,
        )  # fmt: skip
        if refills:
            iv = self.iv
            for s in slots[iv[slots, _NOISE_I] == NOISE_BLOCK].tolist():
                rng = self.rngs[s]
                assert rng is not None
                self.noise[s] = rng.standard_normal((NOISE_BLOCK, 2))
                iv[s, _NOISE_I] = 0


@njit(cache=True, fastmath=False)
def delay_rows(
    slots: np.ndarray, value: np.ndarray, buffer: np.ndarray, at: np.ndarray, out: np.ndarray
) -> None:  # pragma: no cover - compiled
    """:meth:`DelayLine.push` for the rows ``slots``: each slot's ``value`` row stored in its
    ring ``buffer`` (B, steps + 1, 2) at its count ``at``, and the value of ``steps`` steps
    ago into its row of ``out``."""
    n = buffer.shape[1]
    for k in range(slots.shape[0]):
        s = slots[k]
        i = at[s]
        row = buffer[s, i % n]
        row[0], row[1] = value[s, 0], value[s, 1]
        old = buffer[s, (i + 1) % n]
        out[s, 0], out[s, 1] = old[0], old[1]
        at[s] = i + 1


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
