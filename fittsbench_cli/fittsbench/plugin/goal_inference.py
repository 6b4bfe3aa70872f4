"""Goal inference from the operator's motion, after Dragan & Srinivasa (2013): the shared
inference of the plug-in API.

The robot's inferred goal of a scenario (``autonomy.goal: inferred``), ``policy_blend``,
``dynamic_arbitration`` and ``hindsight_optimization`` all use it, and so may a plug-in:
:class:`GoalInference` per trial, and :func:`start_rows` and :func:`posterior_rows`, its two
steps compiled for a batched form's rows (the same operations in the same order).

Minimum-cost / maximum-entropy inference with path length as the cost: given the operator's
trajectory from S (where the movement started) to U (where it is now),

    P(g | S -> U)  proportional to  P(g) exp(-beta C(S -> U) - beta C*(U -> g)) / exp(-beta C*(S -> g))

with C*(X -> g) = |g - X|, the straight-line distance, and a uniform prior P(g) over the
candidate targets. The path length so far, C(S -> U), is the same for every goal and cancels in
the normalisation, so

    P(g | S -> U) = softmax_g(-beta (|g - U| - |g - S|)).

A goal the operator heads straight for gains the full distance travelled; a goal off to the
side gains less. ``beta`` is the operator's rationality; here it is given per movement
amplitude (``rationality`` / A, with A the ring's chord between consecutive targets), so the
same relative motion gives the same confidence on a small and on a large ring.

Which trajectory: the operator steers the point they see (the blended command), by moving the
stick. Under assistance that point and the stick's own command drift apart, so the operator's
motion is taken as the displacement of their command since the target activated, applied from
the blended command at activation: S = ``start_u``, U = ``start_u + (u_h - u_h(activation))``.
With gamma = 0 this is the human's command itself.

Candidates: every target of the ring except the one just reached (``state.previous``: the
arbiter saw the command enter it, so it is no secret); the active target is never read.

The confidence is the largest posterior probability (Dragan & Srinivasa's "max" measure);
with n candidates it starts at 1/n when the movement starts.

The robot's command toward the predicted goal g^ follows the scenario's autonomous reference
profile and duration from where that reference starts (the blended command at activation for
the ``cosine`` profile, the previous target's centre for ``linear``): u_r = S_r + s(t) (g^ - S_r).
When the prediction is the active target, this is exactly the trial's ``u_r``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from fittsbench.plugin.arbiter import ArbiterContext, StepState
from fittsbench.plugin.geometry import AutonomousReference

__all__ = [
    "GoalInference",
    "InferenceRows",
    "confidence_ramp",
    "confidence_ramp_c",
    "operator_point_rows",
    "posterior_rows",
    "start_rows",
    "toward",
    "toward_c",
]


class GoalInference:
    """Posterior over the ring's targets and the robot's command toward the most likely one.

    Plain Python arithmetic on the few targets of a ring: several times cheaper than NumPy
    calls on arrays this small, and this runs every control step.

    Args:
        rationality: beta times the ring's movement amplitude [-]; larger values commit to a
            goal after less motion.
    """

    def __init__(self, rationality: float) -> None:
        self.rationality = rationality
        self.ctx: ArbiterContext | None = None

    def reset(self, ctx: ArbiterContext) -> None:
        """Start a trial: the candidates are ``ctx.targets_world``."""
        self.ctx = ctx
        self.reset_targets(
            ctx.targets_world,
            ctx.ring.amplitude_m,
            ctx.autonomy_profile,
            ctx.ring.reference_duration_s,
        )

    def reset_targets(
        self, targets: np.ndarray, amplitude_m: float, profile: str, duration_s: float
    ) -> None:
        """Start a trial with the candidates ``targets`` (n x 3 points [m]), the movement
        amplitude [m] and the robot's reference profile and duration [s] (what :meth:`reset`
        reads from the arbiter's context; the trial loop uses it for the robot's inferred
        goal, so every arbiter meets the same inference)."""
        self._targets_np = np.asarray(targets, dtype=float)
        self._targets = [tuple(map(float, t)) for t in self._targets_np]
        n = len(self._targets)
        self.n = n
        self.beta_per_m = self.rationality / max(amplitude_m, 1e-9)
        self.reference = AutonomousReference(profile, duration_s)
        # Only its time profile is used: fraction(t - t0), so it is activated once at t = 0.
        zero = np.zeros(2)
        self.reference.activate(0.0, zero, zero, zero)
        self._linear = profile == "linear"
        self._start = (0.0, 0.0, 0.0)  # S: blended command at activation [m]
        self._uh0 = (0.0, 0.0, 0.0)  # human's command at activation [m]
        self._ref_start: tuple[float, ...] = (
            0.0,
            0.0,
            0.0,
        )  # where the robot's reference starts [m]
        self._cost_start = [0.0] * n  # |g - S| [m]
        self._mask = [True] * n  # candidates
        self._p = [1.0 / n] * n
        self.predicted = 0
        self.confidence = 1.0 / n
        self.t0 = 0.0
        self._last_t = 0.0
        self._u_r = np.zeros(3)

    @property
    def probabilities(self) -> np.ndarray:
        """Posterior probability of each target (a new array)."""
        return np.array(self._p)

    def probability(self, goal: int) -> float:
        """Posterior probability of target ``goal``."""
        return self._p[goal]

    def update(self, state: StepState) -> None:
        """Fold in this step's human command (call once per step, before reading)."""
        if state.activated:
            # The trial activated the target while stepping at the previous step's time.
            self.t0 = self._last_t
            su = state.start_u
            sx, sy, sz = float(su[0]), float(su[1]), float(su[2])
            self._start = (sx, sy, sz)
            uh = state.u_h
            self._uh0 = (float(uh[0]), float(uh[1]), float(uh[2]))
            for k, (gx, gy, gz) in enumerate(self._targets):
                # Products, not ** 2: x ** 2 calls pow(), which rounds differently from x * x
                # now and then, and the batched form (policy_blend) is compiled.
                dx, dy, dz = gx - sx, gy - sy, gz - sz
                self._cost_start[k] = math.sqrt(dx * dx + dy * dy + dz * dz)
                self._mask[k] = k != state.previous
            self._ref_start = self._targets[state.previous] if self._linear else self._start
        self._last_t = state.t_s
        # U = S + (u_h - u_h0)
        uh = state.u_h
        h0, s0 = self._uh0, self._start
        x = s0[0] + (uh[0] - h0[0])
        y = s0[1] + (uh[1] - h0[1])
        z = s0[2] + (uh[2] - h0[2])
        beta = self.beta_per_m
        p, mask, cost_start = self._p, self._mask, self._cost_start
        best = -math.inf
        arg = 0
        for k, (gx, gy, gz) in enumerate(self._targets):
            if mask[k]:
                dx, dy, dz = gx - x, gy - y, gz - z
                logit = -beta * (math.sqrt(dx * dx + dy * dy + dz * dz) - cost_start[k])
                p[k] = logit
                if logit > best:
                    best, arg = logit, k
        total = 0.0
        for k in range(self.n):
            if mask[k]:
                w = math.exp(p[k] - best)
                p[k] = w
                total += w
            else:
                p[k] = 0.0
        inv = 1.0 / total
        for k in range(self.n):
            p[k] *= inv
        self.predicted = arg
        self.confidence = inv  # the most likely target's weight is exp(0) = 1

    def restart(self, t_s: float, start: np.ndarray) -> None:
        """Start the robot's reference afresh at ``t_s`` from ``start`` [m] (the posterior is
        kept): after the robot was led astray, it heads for its goal from where it is."""
        self.t0 = t_s
        self._ref_start = (float(start[0]), float(start[1]), float(start[2]))

    def robot_command(self, t_s: float, goal: int | None = None) -> np.ndarray:
        """The robot's reference toward ``goal`` (default: the predicted goal) at ``t_s``, base
        frame [m] (a view reused between calls)."""
        g = self._targets[self.predicted if goal is None else goal]
        s = self.reference.fraction(t_s - self.t0)
        r = self._ref_start
        out = self._u_r
        out[0] = r[0] + s * (g[0] - r[0])
        out[1] = r[1] + s * (g[1] - r[1])
        out[2] = r[2] + s * (g[2] - r[2])
        return out


# The inference's two steps for row ``s`` of a batch's arrays, compiled: the operations of
# GoalInference.update in its order, for the batched forms that run it (the arbiters' and the
# trial loop's inferred goal in a lock-step batch: fittsbench.sim.conditions.reference).


@njit(cache=True, fastmath=False)
def start_rows(
    s: int,
    sx: float,
    sy: float,
    sz: float,
    previous: int,
    n: int,
    targets: np.ndarray,
    cost_start: np.ndarray,
    mask: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """A target activated: row ``s``'s costs from the start ``(sx, sy, sz)`` to each of its
    ``n`` targets, and its candidates (all but ``previous``)."""
    for j in range(n):
        dx = targets[s, j, 0] - sx
        dy = targets[s, j, 1] - sy
        dz = targets[s, j, 2] - sz
        cost_start[s, j] = math.sqrt(dx * dx + dy * dy + dz * dz)
        mask[s, j] = 1 if j != previous else 0


@njit(cache=True, fastmath=False)
def posterior_rows(
    s: int,
    x: float,
    y: float,
    z: float,
    beta: float,
    n: int,
    targets: np.ndarray,
    cost_start: np.ndarray,
    mask: np.ndarray,
    p: np.ndarray,
) -> tuple[int, float]:  # pragma: no cover - compiled
    """Row ``s``'s posterior for the operator's point ``U = (x, y, z)`` into ``p[s]``; returns
    the most likely target and the confidence (its probability)."""
    best = -math.inf
    arg = 0
    for j in range(n):
        if mask[s, j]:
            dx = targets[s, j, 0] - x
            dy = targets[s, j, 1] - y
            dz = targets[s, j, 2] - z
            logit = -beta * (math.sqrt(dx * dx + dy * dy + dz * dz) - cost_start[s, j])
            p[s, j] = logit
            if logit > best:
                best, arg = logit, j
    total = 0.0
    for j in range(n):
        if mask[s, j]:
            w = math.exp(p[s, j] - best)
            p[s, j] = w
            total += w
        else:
            p[s, j] = 0.0
    inv = 1.0 / total
    for j in range(n):
        p[s, j] *= inv
    return arg, inv


def confidence_ramp(confidence: float, low: float, high: float) -> float:
    """Arbitration ramp: 0 up to ``low``, 1 from ``high`` on, linear in between.

    Args:
        confidence: the prediction's confidence, in [0, 1].
        low: confidence at which the robot starts to take a share.
        high: confidence from which the robot takes its full share.
    """
    if confidence <= low:
        return 0.0
    if confidence >= high:
        return 1.0
    return (confidence - low) / (high - low)


def toward(target: float, current: float, max_step: float) -> float:
    """``target``, or ``current`` moved toward it by at most ``max_step``."""
    return min(max(target, current - max_step), current + max_step)


@njit(cache=True, fastmath=False)
def confidence_ramp_c(confidence: float, low: float, high: float) -> float:  # pragma: no cover
    """:func:`confidence_ramp`, compiled for a batched form's loop (the same result)."""
    if confidence <= low:
        return 0.0
    if confidence >= high:
        return 1.0
    return (confidence - low) / (high - low)


@njit(cache=True, fastmath=False)
def toward_c(target: float, current: float, max_step: float) -> float:  # pragma: no cover
    """:func:`toward`, compiled for a batched form's loop: Python's ``max`` and ``min`` pick
    (the first argument unless the second is strictly greater, or strictly smaller)."""
    lo = current - max_step
    v = lo if lo > target else target
    hi = current + max_step
    return hi if hi < v else v


@njit(cache=True, fastmath=False)
def operator_point_rows(
    s: int,
    u_h: np.ndarray,
    start_u: np.ndarray,
    previous: np.ndarray,
    activated: np.ndarray,
    n: int,
    start: np.ndarray,
    uh0: np.ndarray,
    targets: np.ndarray,
    cost_start: np.ndarray,
    mask: np.ndarray,
) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """:meth:`GoalInference.update`'s first half for row ``s``: where a target activated, the
    start S (the blended command then), the operator's command then and the candidates
    (:func:`start_rows`); returns the operator's point U = S + (u_h - u_h at activation)."""
    if activated[s]:
        sx, sy, sz = start_u[s, 0], start_u[s, 1], start_u[s, 2]
        start[s, 0], start[s, 1], start[s, 2] = sx, sy, sz
        uh0[s, 0], uh0[s, 1], uh0[s, 2] = u_h[s, 0], u_h[s, 1], u_h[s, 2]
        start_rows(s, sx, sy, sz, previous[s], n, targets, cost_start, mask)
    x = start[s, 0] + (u_h[s, 0] - uh0[s, 0])
    y = start[s, 1] + (u_h[s, 1] - uh0[s, 1])
    z = start[s, 2] + (u_h[s, 2] - uh0[s, 2])
    return x, y, z


class InferenceRows:
    """The shared inference's rows for a batched form (one row per slot): each slot's targets,
    costs from the start, candidates, posterior, start and operator's command at activation.
    A form's compiled loop calls :func:`operator_point_rows` then :func:`posterior_rows` on
    them (what :meth:`GoalInference.update` does, bit for bit).

    Args:
        n_slots: the batch's slots.
    """

    def __init__(self, n_slots: int) -> None:
        self.n_slots = n_slots
        self.n_targets = np.zeros(n_slots, dtype=np.int64)
        self.start = np.zeros((n_slots, 3))
        self.uh0 = np.zeros((n_slots, 3))
        self._rows(0)

    def _rows(self, n: int) -> None:
        """Room for ``n`` targets a slot (the targets kept, zero-padded)."""
        B = self.n_slots
        old = getattr(self, "targets", None)
        self.targets = np.zeros((B, n, 3))
        self.cost_start = np.zeros((B, n))
        self.mask = np.zeros((B, n), dtype=np.int8)
        self.p = np.zeros((B, n))
        if old is not None:
            self.targets[:, : old.shape[1]] = old

    def reset(self, slot: int, targets_world: np.ndarray) -> None:
        """Slot ``slot`` starts a trial with the candidates ``targets_world`` (n x 3 [m])."""
        targets = np.asarray(targets_world, dtype=float)
        n = len(targets)
        if n > self.targets.shape[1]:
            self._rows(n)
        self.targets[slot] = 0.0
        self.targets[slot, :n] = targets
        self.cost_start[slot], self.mask[slot], self.p[slot] = 0.0, 0, 0.0
        self.n_targets[slot] = n
        self.start[slot] = self.uh0[slot] = 0.0
