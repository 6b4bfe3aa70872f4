"""What the robot knows of the goal (``autonomy.goal``) and autonomy that errs
(``autonomy.errors``): the robot's reference under the scenario's conditions.

:class:`ConditionedReference` is the per-trial form: each trial makes one (its draws of the
wrong goals and the noise's start come from it, and its ``activate`` runs at every
activation); :class:`BatchReferences` the batched form, whose rows are loaded from each
trial's own and whose compiled call does what its ``command`` does.

The noise: the per-trial reference draws two standard normals a step from the errors'
generator; a slot draws them ``NOISE_BLOCK`` steps at a time from the same generator (NumPy
gives the same numbers either way, and nothing else draws from that generator).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from fittsbench.config.scenario import Scenario
from fittsbench.plugin import AutonomousReference, RingGeometry, StepState
from fittsbench.plugin.goal_inference import GoalInference, posterior_rows, start_rows

if TYPE_CHECKING:
    from fittsbench.sim.step import TrialStep

__all__ = ["NOISE_BLOCK", "BatchReferences", "ConditionedReference", "errors_rng"]


def errors_rng(scenario: Scenario, participant: int, ring_index: int, gamma_index: int):
    """The generator of a trial's autonomy errors: keyed like the trial's own generator (by
    seed, participant and condition, never by arbiter), on a stream of its own."""
    return np.random.default_rng(
        np.random.SeedSequence([scenario.seed, 3, participant, ring_index, gamma_index])
    )


class ConditionedReference:
    """The robot's autonomous command under the scenario's goal knowledge and errors; it has
    the interface of :class:`fittsbench.plugin.AutonomousReference` (``activate``,
    ``command``), so :class:`fittsbench.sim.step.TrialStep` uses it in its place.

    Args:
        scenario: the scenario (``autonomy.*``).
        ring: the ring's geometry.
        step: the trial's step (the operator's command ``uh_2d``, the sequence).
        rng: the errors' generator (:func:`errors_rng`).
        dt_s: control period [s].
    """

    def __init__(
        self,
        scenario: Scenario,
        ring: RingGeometry,
        step: TrialStep,
        rng: np.random.Generator,
        dt_s: float,
    ) -> None:
        autonomy = scenario.autonomy
        errors = autonomy.errors
        self.step = step
        self.targets_2d = ring.targets_2d
        self.profile = autonomy.profile
        self.duration_s = ring.reference_duration_s
        self.base = AutonomousReference(autonomy.profile, ring.reference_duration_s)
        self.astray = AutonomousReference(autonomy.profile, ring.reference_duration_s)
        self.inferred = autonomy.goal == "inferred"
        if self.inferred:
            self.inference = GoalInference(autonomy.rationality)
            targets3 = np.column_stack([ring.targets_2d, np.zeros(len(ring.targets_2d))])
            self.inference.reset_targets(
                targets3, ring.amplitude_m, autonomy.profile, ring.reference_duration_s
            )
            self.state = StepState()
            self._pending = False
        # Per movement k (1..n): a wrong target or -1; drawn once, whatever the arbiter.
        n_moves = len(ring.order) - 1
        self.wrong: list[int] = [-1] * (n_moves + 1)
        if errors.wrong_goal_probability > 0.0:
            draws = rng.random(n_moves)
            picks = rng.random(n_moves)
            order = ring.order
            for k in range(1, n_moves + 1):
                if draws[k - 1] < errors.wrong_goal_probability:
                    others = [
                        t for t in range(len(ring.targets_2d)) if t not in (order[k - 1], order[k])
                    ]
                    self.wrong[k] = others[min(int(picks[k - 1] * len(others)), len(others) - 1)]
        self.wrong_duration_s = errors.wrong_goal_duration_s
        self.bias = np.array(errors.bias_m, dtype=float)
        self.noise_sd = errors.noise_m
        self.noise = np.zeros(2)
        self.noise_a = math.exp(-dt_s / errors.noise_time_constant_s)
        self.noise_b = errors.noise_m * math.sqrt(1.0 - self.noise_a**2)
        self.rng = rng
        if self.noise_sd > 0.0:  # start in the stationary distribution
            self.noise = rng.normal(0.0, self.noise_sd, 2)
        self.episode_end = -1.0  # end of a wrong-goal episode [s]; < 0: none
        self.goal_2d = np.zeros(2)
        self.previous_2d = np.zeros(2)
        self.raw = np.zeros(2)  # the reference before bias and noise
        self.out = np.zeros(2)

    def activate(
        self,
        t_s: float,
        blended_2d: np.ndarray,
        previous_target_2d: np.ndarray,
        target_2d: np.ndarray,
    ) -> None:
        """A new target becomes active at ``t_s`` (movement ``step.k``)."""
        self.goal_2d[:] = target_2d
        self.previous_2d[:] = previous_target_2d
        wrong = self.wrong[self.step.k]
        if wrong >= 0:
            self.astray.activate(t_s, blended_2d, previous_target_2d, self.targets_2d[wrong])
            self.episode_end = t_s + self.wrong_duration_s
        else:
            self.episode_end = -1.0
        if self.inferred:
            self._pending = True
            self._start = np.asarray(blended_2d, dtype=float).copy()
        else:
            self.base.activate(t_s, blended_2d, previous_target_2d, target_2d)

    def command(self, t_s: float) -> np.ndarray:
        """The reference at ``t_s`` (a view reused between calls)."""
        raw = self.raw
        if self.inferred:
            p = self._infer(t_s)
        if self.episode_end >= 0.0:
            if t_s < self.episode_end:
                raw[:] = self.astray.command(t_s)
                return self._perturb(raw)
            # The episode ends: start afresh toward the goal from where the robot is.
            here = self.astray.command(t_s).copy()
            self.episode_end = -1.0
            if self.inferred:
                self.inference.restart(t_s, np.array([here[0], here[1], 0.0]))
                p = self.inference.robot_command(t_s)
            else:
                self.base.activate(t_s, here, here, self.goal_2d)
        if self.inferred:
            raw[0], raw[1] = p[0], p[1]
        else:
            raw[:] = self.base.command(t_s)
        return self._perturb(raw)

    def _infer(self, t_s: float) -> np.ndarray:
        """Fold in this step's operator command; the robot's command toward the predicted goal."""
        state, uh = self.state, self.step.uh_2d
        state.t_s = t_s
        state.u_h[0], state.u_h[1] = uh[0], uh[1]
        if self._pending:
            state.activated = True
            state.previous = int(self.step.previous)
            state.start_u[0], state.start_u[1] = self._start[0], self._start[1]
            self._pending = False
        else:
            state.activated = False
        self.inference.update(state)
        return self.inference.robot_command(t_s)

    def _perturb(self, raw: np.ndarray) -> np.ndarray:
        out = self.out
        if self.noise_sd > 0.0:
            self.noise *= self.noise_a
            self.noise += self.noise_b * self.rng.standard_normal(2)
        out[0] = raw[0] + self.bias[0] + self.noise[0]
        out[1] = raw[1] + self.bias[1] + self.noise[1]
        return out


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
def _infer_row(
    s: int,
    t: float,
    uh: np.ndarray,
    f: np.ndarray,
    iv: np.ndarray,
    targets: np.ndarray,
    cost_start: np.ndarray,
    mask: np.ndarray,
    p: np.ndarray,
) -> tuple[float, float]:  # pragma: no cover - compiled
    """ConditionedReference._infer for row ``s``: GoalInference.update (a new movement's start
    when the step's state says "activated"), then robot_command: the point toward the
    predicted goal."""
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
    return _toward_goal(s, t, f, iv, targets)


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
        if inferred:
            px, py = _infer_row(s, t, uh, f, iv, targets, cost_start, mask, p)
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
