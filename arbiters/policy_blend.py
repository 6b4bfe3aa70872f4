"""Policy blending with intent inference, after Dragan & Srinivasa (2013)."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from fittsbench.arbiters.goal_inference import GoalInference, confidence_ramp, toward
from fittsbench.plugin import Arbiter, ArbiterContext, StepState


class PolicyBlend(Arbiter):
    """Blend the human's command with a robot that infers the goal and heads for it.

    Every step the robot updates a posterior over the ring's targets from the human's motion
    (``arbiters.goal_inference``: minimum-cost / maximum-entropy inference with path length as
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
