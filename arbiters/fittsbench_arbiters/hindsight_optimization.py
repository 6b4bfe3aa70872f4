"""Shared autonomy by hindsight optimisation, after Javdani, Srinivasa & Bagnell (RSS 2015) and
Javdani et al. (IJRR 2018): the robot acts to minimise the expected cost-to-go under its belief
over the goals, and its action is added to the operator's.

Written on the plug-in API only (``fittsbench.plugin``), as a plug-in author would write it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from numba import njit

from fittsbench.plugin import (
    Arbiter,
    ArbiterContext,
    BatchArbiter,
    BatchStepState,
    GoalInference,
    StepState,
)
from fittsbench.plugin.goal_inference import (
    InferenceRows,
    operator_point_rows,
    posterior_rows,
)

# Columns of the batched form's per-slot floats, its (2, B, 3) points and its parameters.
_BETA, _GDT, _ALPHA, _STARTED = range(4)
_OFFSET, _UH_PREV = range(2)
_GAIN, _V_MAX = range(2)


@njit(cache=True, fastmath=False)
def _hindsight_rows(
    slots: np.ndarray,
    u_h: np.ndarray,
    start_u: np.ndarray,
    previous: np.ndarray,
    activated: np.ndarray,
    n_targets: np.ndarray,
    start: np.ndarray,
    uh0: np.ndarray,
    targets: np.ndarray,
    cost_start: np.ndarray,
    mask: np.ndarray,
    p: np.ndarray,
    f: np.ndarray,
    pts: np.ndarray,
    par: np.ndarray,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """:meth:`HindsightOptimization.command` for the rows ``slots``: the same operations in the
    same order (the belief's update, the expected goal, the robot's bounded action, the sum)."""
    gain, v_max = par[_GAIN], par[_V_MAX]
    offset, uh_prev = pts[_OFFSET], pts[_UH_PREV]
    for k in range(slots.shape[0]):
        s = slots[k]
        n = n_targets[s]
        x, y, z = operator_point_rows(
            s, u_h, start_u, previous, activated, n, start, uh0, targets, cost_start, mask
        )
        posterior_rows(s, x, y, z, f[s, _BETA], n, targets, cost_start, mask, p)
        mx = 0.0
        my = 0.0
        mz = 0.0
        for j in range(n):
            w = p[s, j]
            mx += w * targets[s, j, 0]
            my += w * targets[s, j, 1]
            mz += w * targets[s, j, 2]
        ax = gain * (mx - (u_h[s, 0] + offset[s, 0]))
        ay = gain * (my - (u_h[s, 1] + offset[s, 1]))
        az = gain * (mz - (u_h[s, 2] + offset[s, 2]))
        speed = math.sqrt(ax * ax + ay * ay + az * az)
        if speed > v_max:
            scale = v_max / speed
            ax, ay, az = ax * scale, ay * scale, az * scale
            speed = v_max
        gdt = f[s, _GDT]
        offset[s, 0] += gdt * ax
        offset[s, 1] += gdt * ay
        offset[s, 2] += gdt * az
        if f[s, _STARTED] == 0.0:
            f[s, _STARTED] = 1.0
            for c in range(3):
                uh_prev[s, c] = u_h[s, c]
        hx = u_h[s, 0] - uh_prev[s, 0]
        hy = u_h[s, 1] - uh_prev[s, 1]
        hz = u_h[s, 2] - uh_prev[s, 2]
        human = math.sqrt(hx * hx + hy * hy + hz * hz)
        robot = gdt * speed
        f[s, _ALPHA] = robot / (robot + human) if robot + human > 0.0 else 0.0
        for c in range(3):
            uh_prev[s, c] = u_h[s, c]
            out[s, c] = u_h[s, c] + offset[s, c]


class HindsightOptimizationBatch(BatchArbiter):
    """:class:`HindsightOptimization` for a lock-step batch: the belief, the robot's action and
    the command of all its slots in one compiled call (:func:`_hindsight_rows`)."""

    output = "tcp"

    def __init__(self, prototype: Arbiter, state: BatchStepState) -> None:
        super().__init__(prototype, state)
        if not isinstance(prototype, HindsightOptimization):
            raise TypeError(
                "HindsightOptimizationBatch needs a HindsightOptimization, got "
                f"{type(prototype).__name__}"
            )
        self.arbiter = prototype
        self.par = np.array([prototype.gain, prototype.v_max])
        self.f = np.zeros((self.n_slots, 4))
        self.pts = np.zeros((2, self.n_slots, 3))
        self.rows = InferenceRows(self.n_slots)

    def reset(self, slot: int, ctx: ArbiterContext) -> None:
        self.rows.reset(slot, ctx.targets_world)
        f = self.f[slot]
        f[_BETA] = self.arbiter.rationality / max(ctx.ring.amplitude_m, 1e-9)
        f[_GDT] = ctx.gamma * ctx.dt_s
        f[_ALPHA] = f[_STARTED] = 0.0
        self.pts[:, slot] = 0.0

    def command(self, slots: np.ndarray, out: np.ndarray) -> Mapping[int, Exception] | None:
        st, r = self.state, self.rows
        _hindsight_rows(
            slots, st.u_h, st.start_u, st.previous, st.activated, r.n_targets, r.start, r.uh0,
            r.targets, r.cost_start, r.mask, r.p, self.f, self.pts, self.par, out,
        )  # fmt: skip
        return None

    def weight(self, slot: int) -> float:
        return float(self.f[slot, _ALPHA])


class HindsightOptimization(Arbiter):
    """The robot minimises the expected cost-to-go over its goal belief; its action is added to
    the operator's (Javdani et al.'s shared autonomy by hindsight optimisation).

    **Belief.** b(g) is the posterior of the shared inference (:class:`fittsbench.plugin.
    GoalInference`: maximum-entropy inverse optimal control with path length as the cost, as in
    the papers; uniform prior over the ring's targets, the one just reached excluded), updated
    every step from the operator's motion.

    **Action.** With a quadratic cost-to-go per goal, V_g(x) = w |x - g|^2, and an action cost
    c |a|^2, the hindsight (QMDP) action minimises sum_g b(g) [c |a|^2 dt + V_g(x + a dt)]; to
    first order in dt it is

        a* = K (x_bar - x),   x_bar = sum_g b(g) g,   K = w / c,

    so the robot heads for the point its likely goals share (the belief's mean) before it is
    sure of any one, and for the goal once the belief has settled. The action's speed is
    bounded by ``max_speed_mps``.

    **The operator's command added.** As in the papers the robot's action is added to the
    operator's: the command is the operator's u_h plus the robot's accumulated displacement,
    ``u = u_h + offset``, ``offset += gamma * a* * dt``, with x = u_h + offset the command before
    this step's action. gamma scales the assistance (the benchmark's autonomy level): gamma = 0
    is the operator alone. The logged weight is the robot's share of the step's motion,
    |gamma a* dt| / (|gamma a* dt| + |du_h|).

    Parameters:
        rationality: the belief's inverse temperature per movement amplitude [-].
        gain_per_s: K, the cost-to-go's weight over the action cost [1/s].
        max_speed_mps: the largest speed of the robot's action [m/s].
    """

    output = "tcp"
    defaults: ClassVar[dict[str, Any]] = {
        "rationality": 12.0,
        "gain_per_s": 4.0,
        "max_speed_mps": 0.3,
    }
    batched = HindsightOptimizationBatch

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        p = self.params
        self.rationality = self.check_range("rationality", p["rationality"], 0.0, 1e6)
        self.gain = self.check_range("gain_per_s", p["gain_per_s"], 0.0, 1e6)
        self.v_max = self.check_range("max_speed_mps", p["max_speed_mps"], 1e-6, 1e3)
        self.inference = GoalInference(self.rationality)

    def reset(self, ctx: ArbiterContext) -> None:
        super().reset(ctx)
        self.inference.reset(ctx)
        self._targets = [tuple(map(float, t)) for t in np.asarray(ctx.targets_world, float)]
        self._gdt = ctx.gamma * ctx.dt_s
        self._offset = [0.0, 0.0, 0.0]
        self._uh_prev: list[float] | None = None
        self._alpha = 0.0
        self._out = np.zeros(3)

    def command(self, state: StepState) -> np.ndarray:
        inf = self.inference
        inf.update(state)
        mx = my = mz = 0.0
        for k, (gx, gy, gz) in enumerate(self._targets):
            w = inf.probability(k)
            mx += w * gx
            my += w * gy
            mz += w * gz
        u_h, off, gain = state.u_h, self._offset, self.gain
        ax = gain * (mx - (u_h[0] + off[0]))
        ay = gain * (my - (u_h[1] + off[1]))
        az = gain * (mz - (u_h[2] + off[2]))
        speed = math.sqrt(ax * ax + ay * ay + az * az)
        if speed > self.v_max:
            scale = self.v_max / speed
            ax, ay, az = ax * scale, ay * scale, az * scale
            speed = self.v_max
        gdt = self._gdt
        off[0] += gdt * ax
        off[1] += gdt * ay
        off[2] += gdt * az
        prev = self._uh_prev
        if prev is None:
            prev = self._uh_prev = [float(u_h[0]), float(u_h[1]), float(u_h[2])]
        hx, hy, hz = u_h[0] - prev[0], u_h[1] - prev[1], u_h[2] - prev[2]
        human = math.sqrt(hx * hx + hy * hy + hz * hz)
        robot = gdt * speed
        self._alpha = robot / (robot + human) if robot + human > 0.0 else 0.0
        out = self._out
        for c in range(3):
            prev[c] = float(u_h[c])
            out[c] = u_h[c] + off[c]
        return out

    def weight(self) -> float:
        return self._alpha


#: This module's arbiter (registered as the module's name: fittsbench_arbiters).
ARBITER = HindsightOptimization
