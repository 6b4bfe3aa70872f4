"""Dynamic arbitration, after Dragan & Srinivasa (IJRR 2013): the robot's share of a blend is a
function of how confident the goal prediction is, with an aggressive and a timid shape.

Written on the plug-in API only (``fittsbench.plugin``), as a plug-in author would write it.
"""

from __future__ import annotations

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
    confidence_ramp,
    confidence_ramp_c,
    operator_point_rows,
    posterior_rows,
    toward,
    toward_c,
)

#: The arbitration functions' ramps, (confidence_low, confidence_high): the robot takes a share
#: from ``low`` on and its full share gamma from ``high`` on. Aggressive trusts a prediction
#: that is barely above chance (1/8 with the study's ring of 9 targets); timid waits until it
#: is nearly sure.
PRESETS: dict[str, tuple[float, float]] = {"aggressive": (0.2, 0.45), "timid": (0.6, 0.9)}

# Columns of the batched form's per-slot floats, and its parameters.
_BETA, _GAMMA, _ALPHA, _MAX_STEP, _ROBOT_STEP, _STARTED = range(6)
_LOW, _HIGH = range(2)


@njit(cache=True, fastmath=False)
def _arbitration_rows(
    slots: np.ndarray,
    u_h: np.ndarray,
    u_r: np.ndarray,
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
    robot: np.ndarray,
    par: np.ndarray,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """:meth:`DynamicArbitration.command` for the rows ``slots``: the same operations in the
    same order (the inference's update, the robot's bounded command, the share, the blend)."""
    low, high = par[_LOW], par[_HIGH]
    for k in range(slots.shape[0]):
        s = slots[k]
        n = n_targets[s]
        x, y, z = operator_point_rows(
            s, u_h, start_u, previous, activated, n, start, uh0, targets, cost_start, mask
        )
        _, confidence = posterior_rows(s, x, y, z, f[s, _BETA], n, targets, cost_start, mask, p)
        step = f[s, _ROBOT_STEP]
        if f[s, _STARTED] == 0.0:
            f[s, _STARTED] = 1.0
            for c in range(3):
                robot[s, c] = u_r[s, c]
        else:
            for c in range(3):
                robot[s, c] = toward_c(u_r[s, c], robot[s, c], step)
        target = f[s, _GAMMA] * confidence_ramp_c(confidence, low, high)
        f[s, _ALPHA] = a = toward_c(target, f[s, _ALPHA], f[s, _MAX_STEP])
        b = 1.0 - a
        for c in range(3):
            out[s, c] = a * robot[s, c] + b * u_h[s, c]


class DynamicArbitrationBatch(BatchArbiter):
    """:class:`DynamicArbitration` for a lock-step batch: the inference, the robot's command
    and the blend of all its slots in one compiled call (:func:`_arbitration_rows`)."""

    output = "tcp"

    def __init__(self, prototype: Arbiter, state: BatchStepState) -> None:
        super().__init__(prototype, state)
        if not isinstance(prototype, DynamicArbitration):
            raise TypeError(
                f"DynamicArbitrationBatch needs a DynamicArbitration, got {type(prototype).__name__}"
            )
        self.arbiter = prototype
        self.par = np.array([prototype.low, prototype.high])
        self.f = np.zeros((self.n_slots, 6))
        self.robot = np.zeros((self.n_slots, 3))
        self.rows = InferenceRows(self.n_slots)

    def reset(self, slot: int, ctx: ArbiterContext) -> None:
        self.rows.reset(slot, ctx.targets_world)
        a = self.arbiter
        f = self.f[slot]
        f[_BETA] = a.rationality / max(ctx.ring.amplitude_m, 1e-9)
        f[_GAMMA], f[_ALPHA], f[_STARTED] = ctx.gamma, 0.0, 0.0
        f[_MAX_STEP] = a.rate * ctx.dt_s
        f[_ROBOT_STEP] = a.robot_speed * ctx.dt_s
        self.robot[slot] = 0.0

    def command(self, slots: np.ndarray, out: np.ndarray) -> Mapping[int, Exception] | None:
        st, r = self.state, self.rows
        _arbitration_rows(
            slots, st.u_h, st.u_r, st.start_u, st.previous, st.activated, r.n_targets, r.start,
            r.uh0, r.targets, r.cost_start, r.mask, r.p, self.f, self.robot, self.par, out,
        )  # fmt: skip
        return None

    def weight(self, slot: int) -> float:
        return float(self.f[slot, _ALPHA])


class DynamicArbitration(Arbiter):
    """Blend the human's command with the robot's, the robot's share a function of the goal
    prediction's confidence (Dragan & Srinivasa's arbitration function).

    The robot's command is the scenario's autonomous reference ``u_r`` (the one every arbiter
    meets: toward the active target, or under ``autonomy.goal: inferred`` toward the trial's
    inferred goal, with the scenario's autonomy errors), followed at no more than
    ``robot_speed_mps`` per axis so that a reference that switches goal does not make the
    command jump. The confidence c is that of the shared inference (:class:`fittsbench.plugin.
    GoalInference`: the largest posterior probability of the ring's targets from the
    operator's motion, the target just reached excluded). The robot's share is

        alpha -> gamma * clip((c - confidence_low) / (confidence_high - confidence_low), 0, 1)

    approached at no more than ``weight_rate_per_s`` per second, and the command is
    ``alpha * robot + (1 - alpha) * u_h``. gamma is the cap: gamma = 0 is the operator alone.

    Parameters:
        preset: the arbitration function, ``aggressive`` (the robot takes a share from
            c = 0.2 and all of gamma from 0.45) or ``timid`` (from 0.6, all from 0.9).
        confidence_low, confidence_high: the ramp's ends, confidences in [0, 1] [-] (default
            ``preset``: the preset's).
        rationality: the inference's inverse temperature per movement amplitude [-].
        weight_rate_per_s: largest change of alpha per second [1/s].
        robot_speed_mps: largest speed of the robot's command per axis [m/s].
    """

    output = "tcp"
    defaults: ClassVar[dict[str, Any]] = {
        "preset": "aggressive",
        "confidence_low": "preset",
        "confidence_high": "preset",
        "rationality": 12.0,
        "weight_rate_per_s": 5.0,
        "robot_speed_mps": 0.5,
    }
    batched = DynamicArbitrationBatch

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        p = self.params
        if p["preset"] not in PRESETS:
            raise ValueError(f"`preset` must be one of {sorted(PRESETS)}, got {p['preset']!r}")
        low, high = PRESETS[p["preset"]]
        for name in ("confidence_low", "confidence_high"):
            if isinstance(p[name], str) and p[name] != "preset":
                raise ValueError(
                    f"`{name}` must be 'preset' or a number in [0, 1], got {p[name]!r}"
                )
        if p["confidence_low"] != "preset":
            low = self.check_range("confidence_low", p["confidence_low"], 0.0, 1.0)
        if p["confidence_high"] != "preset":
            high = self.check_range("confidence_high", p["confidence_high"], 0.0, 1.0)
        if not low < high:
            raise ValueError(
                f"`confidence_low` must be below `confidence_high`, got {low} >= {high}"
            )
        self.low, self.high = low, high
        self.rationality = self.check_range("rationality", p["rationality"], 0.0, 1e6)
        self.rate = self.check_range("weight_rate_per_s", p["weight_rate_per_s"], 1e-3, 1e9)
        self.robot_speed = self.check_range("robot_speed_mps", p["robot_speed_mps"], 1e-3, 1e9)
        self.inference = GoalInference(self.rationality)

    def reset(self, ctx: ArbiterContext) -> None:
        super().reset(ctx)
        self.inference.reset(ctx)
        self._gamma = ctx.gamma
        self._alpha = 0.0
        self._max_step = self.rate * ctx.dt_s
        self._robot_step = self.robot_speed * ctx.dt_s
        self._robot: list[float] | None = None
        self._out = np.zeros(3)

    def command(self, state: StepState) -> np.ndarray:
        inf = self.inference
        inf.update(state)
        u_r, step = state.u_r, self._robot_step
        robot = self._robot
        if robot is None:
            robot = self._robot = [float(u_r[0]), float(u_r[1]), float(u_r[2])]
        else:
            for c in range(3):
                robot[c] = toward(float(u_r[c]), robot[c], step)
        target = self._gamma * confidence_ramp(inf.confidence, self.low, self.high)
        self._alpha = a = toward(target, self._alpha, self._max_step)
        b = 1.0 - a
        out, u_h = self._out, state.u_h
        for c in range(3):
            out[c] = a * robot[c] + b * u_h[c]
        return out

    def weight(self) -> float:
        return self._alpha


#: This module's arbiter (registered as the module's name: fittsbench_arbiters).
ARBITER = DynamicArbitration
