"""Policy blending with intent inference, after Dragan & Srinivasa (2013)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from numba import njit

from fittsbench.plugin import Arbiter, ArbiterContext, BatchArbiter, BatchStepState, StepState
from fittsbench.plugin.goal_inference import (
    GoalInference,
    confidence_ramp,
    confidence_ramp_c,
    posterior_rows,
    start_rows,
    toward,
    toward_c,
)

# Columns of the batched form's per-slot floats ...
_BETA, _T0, _LAST_T, _CONF, _DURATION, _ALPHA, _GAMMA, _MAX_STEP = range(8)
# ... its per-slot integers, its (3, B, 3) points and its parameters.
_PREDICTED, _LINEAR, _N = range(3)
_START, _UH0, _REF_START = range(3)
_LOW, _HIGH, _CONSTANT, _GOAL_KNOWN = range(4)


@njit(cache=True, fastmath=False)
def _start_movement(
    s: int,
    u_h: np.ndarray,
    start_u: np.ndarray,
    prev: int,
    targets: np.ndarray,
    cost_start: np.ndarray,
    mask: np.ndarray,
    f: np.ndarray,
    i: np.ndarray,
    pts: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Row ``s`` of :func:`_policy_rows` at a target's activation (as
    :meth:`GoalInference.update` restarts): the inference's start point and the operator's
    command there, each target's cost from it, and the autonomous reference's start (the
    previous target for a linear profile, else the start point)."""
    start, uh0, ref_start = pts[_START], pts[_UH0], pts[_REF_START]
    f[s, _T0] = f[s, _LAST_T]
    sx, sy, sz = start_u[s, 0], start_u[s, 1], start_u[s, 2]
    start[s, 0], start[s, 1], start[s, 2] = sx, sy, sz
    uh0[s, 0], uh0[s, 1], uh0[s, 2] = u_h[s, 0], u_h[s, 1], u_h[s, 2]
    start_rows(s, sx, sy, sz, prev, i[s, _N], targets, cost_start, mask)
    if i[s, _LINEAR]:
        for c in range(3):
            ref_start[s, c] = targets[s, prev, c]
    else:
        for c in range(3):
            ref_start[s, c] = start[s, c]


@njit(cache=True, fastmath=False)
def _reference_point(
    s: int,
    t_s: float,
    arg: int,
    f: np.ndarray,
    i: np.ndarray,
    ref_start: np.ndarray,
    targets: np.ndarray,
) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """The robot's command of row ``s`` at ``t_s`` (``robot_command``): the autonomous
    reference's point on its way from its start to the predicted target ``arg``."""
    mu = (t_s - f[s, _T0] - 0.0) / f[s, _DURATION]  # AutonomousReference.fraction
    if mu >= 1.0:
        frac = 1.0
    elif mu <= 0.0:
        frac = 0.0
    elif i[s, _LINEAR]:
        frac = mu
    else:
        frac = 0.5 * (1.0 - math.cos(math.pi * mu))
    r0, r1, r2 = ref_start[s, 0], ref_start[s, 1], ref_start[s, 2]
    rx = r0 + frac * (targets[s, arg, 0] - r0)
    ry = r1 + frac * (targets[s, arg, 1] - r1)
    rz = r2 + frac * (targets[s, arg, 2] - r2)
    return rx, ry, rz


@njit(cache=True, fastmath=False)
def _policy_rows(
    slots: np.ndarray,
    t_s: np.ndarray,
    u_h: np.ndarray,
    u_r: np.ndarray,
    start_u: np.ndarray,
    active: np.ndarray,
    previous: np.ndarray,
    activated: np.ndarray,
    targets: np.ndarray,
    cost_start: np.ndarray,
    mask: np.ndarray,
    p: np.ndarray,
    f: np.ndarray,
    i: np.ndarray,
    pts: np.ndarray,
    par: np.ndarray,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """:meth:`PolicyBlend.command` (with :meth:`GoalInference.update` and ``robot_command``)
    for the rows ``slots``: the same operations in the same order."""
    low, high = par[_LOW], par[_HIGH]
    constant, goal_known = par[_CONSTANT] != 0.0, par[_GOAL_KNOWN] != 0.0
    start, uh0, ref_start = pts[_START], pts[_UH0], pts[_REF_START]
    for k in range(slots.shape[0]):
        s = slots[k]
        if goal_known and constant:
            a = f[s, _GAMMA]
            b = 1.0 - a
            for c in range(3):
                out[s, c] = a * u_r[s, c] + b * u_h[s, c]
            continue
        n = i[s, _N]
        # GoalInference.update
        if activated[s]:
            _start_movement(s, u_h, start_u, previous[s], targets, cost_start, mask, f, i, pts)
        f[s, _LAST_T] = t_s[s]
        x = start[s, 0] + (u_h[s, 0] - uh0[s, 0])
        y = start[s, 1] + (u_h[s, 1] - uh0[s, 1])
        z = start[s, 2] + (u_h[s, 2] - uh0[s, 2])
        arg, inv = posterior_rows(s, x, y, z, f[s, _BETA], n, targets, cost_start, mask, p)
        i[s, _PREDICTED] = arg
        f[s, _CONF] = inv
        # The robot's command and the confidence.
        if goal_known:
            rx, ry, rz = u_r[s, 0], u_r[s, 1], u_r[s, 2]
            confidence = p[s, active[s]]
        else:
            rx, ry, rz = _reference_point(s, t_s[s], arg, f, i, ref_start, targets)
            confidence = inv
        if not constant:
            target = f[s, _GAMMA] * confidence_ramp_c(confidence, low, high)
            f[s, _ALPHA] = toward_c(target, f[s, _ALPHA], f[s, _MAX_STEP])
        a = f[s, _ALPHA]
        b = 1.0 - a
        out[s, 0] = a * rx + b * u_h[s, 0]
        out[s, 1] = a * ry + b * u_h[s, 1]
        out[s, 2] = a * rz + b * u_h[s, 2]


class PolicyBlendBatch(BatchArbiter):
    """:class:`PolicyBlend` for a lock-step batch: the goal inference, the robot's command
    and the blend of all its slots in one compiled call (:func:`_policy_rows`)."""

    output = "tcp"

    def __init__(self, prototype: Arbiter, state: BatchStepState) -> None:
        super().__init__(prototype, state)
        pb = cast_policy(prototype)
        self.rationality = pb.rationality
        self.rate = pb.rate
        self.constant = pb.constant
        self.par = np.array([pb.low, pb.high, float(pb.constant), float(pb.goal_known)])
        B = self.n_slots
        self.f = np.zeros((B, 8))
        self.i = np.zeros((B, 3), dtype=np.int64)
        self.pts = np.zeros((3, B, 3))
        self._grow(0)

    def _grow(self, n: int) -> None:
        """Room for ``n`` targets a slot (the arrays kept, zero-padded)."""
        B = self.n_slots
        self.targets = np.zeros((B, n, 3))
        self.cost_start = np.zeros((B, n))
        self.mask = np.zeros((B, n), dtype=np.int8)
        self.p = np.zeros((B, n))

    def reset(self, slot: int, ctx: ArbiterContext) -> None:
        # GoalInference.reset_targets and PolicyBlend.reset, for the slot.
        targets = np.asarray(ctx.targets_world, dtype=float)
        n = len(targets)
        if n > self.targets.shape[1]:
            old = (self.targets, self.cost_start, self.mask, self.p)
            m = old[0].shape[1]
            self._grow(n)
            self.targets[:, :m], self.cost_start[:, :m], self.mask[:, :m], self.p[:, :m] = old
        self.targets[slot, :n] = targets
        self.cost_start[slot] = 0.0
        self.mask[slot] = 0
        self.mask[slot, :n] = 1
        self.p[slot] = 0.0
        self.p[slot, :n] = 1.0 / n
        f, i = self.f[slot], self.i[slot]
        f[_BETA] = self.rationality / max(ctx.ring.amplitude_m, 1e-9)
        f[_T0] = f[_LAST_T] = 0.0
        f[_CONF] = 1.0 / n
        f[_DURATION] = ctx.ring.reference_duration_s
        f[_GAMMA] = ctx.gamma
        f[_ALPHA] = ctx.gamma if self.constant else 0.0
        f[_MAX_STEP] = self.rate * ctx.dt_s
        i[_PREDICTED], i[_LINEAR], i[_N] = 0, ctx.autonomy_profile == "linear", n
        self.pts[:, slot] = 0.0

    def command(self, slots: np.ndarray, out: np.ndarray) -> Mapping[int, Exception] | None:
        st = self.state
        _policy_rows(
            slots,
            st.t_s,
            st.u_h,
            st.u_r,
            st.start_u,
            st.active,
            st.previous,
            st.activated,
            self.targets,
            self.cost_start,
            self.mask,
            self.p,
            self.f,
            self.i,
            self.pts,
            self.par,
            out,
        )
        return None

    def weight(self, slot: int) -> float:
        return float(self.f[slot, _ALPHA])

    def probabilities(self, slot: int) -> np.ndarray:
        """The slot's posterior over its targets (a new array)."""
        return self.p[slot, : self.i[slot, _N]].copy()


def cast_policy(arbiter: Arbiter) -> PolicyBlend:
    """``arbiter`` as a :class:`PolicyBlend` (the batched form's prototype)."""
    if not isinstance(arbiter, PolicyBlend):
        raise TypeError(f"PolicyBlendBatch needs a PolicyBlend, got {type(arbiter).__name__}")
    return arbiter


class PolicyBlend(Arbiter):
    """Blend the human's command with a robot that infers the goal and heads for it.

    Every step the robot updates a posterior over the ring's targets from the human's motion
    (``fittsbench.plugin.goal_inference``: minimum-cost / maximum-entropy inference with path length as
    the cost); it is not told the active target. Its command follows the scenario's autonomous
    reference toward the most likely target, and the robot's share of the command is

        alpha = gamma * ramp(c),  ramp(c) = clip((c - confidence_low) / (confidence_high -
        confidence_low), 0, 1),

    with c the prediction's confidence (its largest posterior probability), and alpha follows
    that target at a bounded rate (``weight_rate_per_s``). The study's gamma is the cap: a fully
    confident robot takes the share the linear blend gives it, so gamma = 0 is the human alone
    and the conditions stay comparable with ``linear_blend``; below ``confidence_low`` the
    human alone drives.

    Continuity: when the most likely goal changes, two goals tie, so c <= 1/2; with
    ``confidence_low`` >= 0.5 (the default) the robot's share is then 0 and its switch to the
    other goal does not move the command. When a target lights up the confidence falls back to
    1/n at once; the rate bound lets the robot hand the command back over gamma / rate seconds
    instead of in one step (the command would jump by the robot's lead, centimetres).

    Parameters:
        rationality: inverse temperature of the inference per movement amplitude [-] (default
            12: heading straight at one of two goals 20 degrees apart, the study's nearest
            neighbours of the next target, gives odds of about e^0.7 per amplitude travelled).
        confidence_low: confidence at which the robot starts to take a share, in [0, 1).
        confidence_high: confidence from which it takes its full share gamma, in (low, 1].
        weight: ``"ramp"`` (the function above) or ``"constant"`` (alpha = gamma).
        weight_rate_per_s: largest change of alpha per second [1/s] (default 5).
        goal_known: ``true`` gives the robot the active target (the oracle): its command is the
            trial's ``u_r`` and its confidence the posterior of the active target. With
            ``weight: constant`` this reproduces ``linear_blend`` exactly.
    """

    output = "tcp"
    defaults: ClassVar[dict[str, Any]] = {
        "rationality": 12.0,
        "confidence_low": 0.5,
        "confidence_high": 0.8,
        "weight": "ramp",
        "weight_rate_per_s": 5.0,
        "goal_known": False,
    }
    batched = PolicyBlendBatch

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        p = self.params
        self.rationality = self.check_range("rationality", p["rationality"], 0.0, 1e6)
        self.low = self.check_range("confidence_low", p["confidence_low"], 0.0, 1.0)
        self.high = self.check_range("confidence_high", p["confidence_high"], 0.0, 1.0)
        if not self.low < self.high:
            raise ValueError(
                f"`confidence_low` must be below `confidence_high`, got {self.low} >= {self.high}"
            )
        if p["weight"] not in ("ramp", "constant"):
            raise ValueError(f"`weight` must be 'ramp' or 'constant', got {p['weight']!r}")
        self.constant = p["weight"] == "constant"
        self.rate = self.check_range("weight_rate_per_s", p["weight_rate_per_s"], 1e-3, 1e9)
        if not isinstance(p["goal_known"], bool):
            raise ValueError(f"`goal_known` must be true or false, got {p['goal_known']!r}")
        self.goal_known = p["goal_known"]
        self.inference = GoalInference(self.rationality)

    def reset(self, ctx: ArbiterContext) -> None:
        super().reset(ctx)
        self.inference.reset(ctx)
        self._gamma = ctx.gamma
        self._alpha = ctx.gamma if self.constant else 0.0
        self._out = np.zeros(3)
        self._max_step = self.rate * ctx.dt_s

    def command(self, state: StepState) -> np.ndarray:
        if self.goal_known and self.constant:
            # The oracle at a constant weight: the linear blend, with no inference to pay for.
            return self.blend(self._gamma, state.u_r, state.u_h, self._out)
        inf = self.inference
        inf.update(state)
        if self.goal_known:
            u_r = state.u_r
            confidence = inf.probability(state.active)
        else:
            u_r = inf.robot_command(state.t_s)
            confidence = inf.confidence
        if not self.constant:
            target = self._gamma * confidence_ramp(confidence, self.low, self.high)
            # The share moves toward its target at a bounded rate, so the command does not jump
            # when the confidence collapses as a new target lights up.
            self._alpha = toward(target, self._alpha, self._max_step)
        return self.blend(self._alpha, u_r, state.u_h, self._out)

    def weight(self) -> float:
        return self._alpha


#: This module's arbiter (registered as the module's name: fittsbench_arbiters).
ARBITER = PolicyBlend
