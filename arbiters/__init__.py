"""Pluggable arbitration schemes, one class per module, registered by name."""

from __future__ import annotations

from fittsbench.arbiters.linear_blend import LinearBlend
from fittsbench.arbiters.policy_blend import PolicyBlend
from fittsbench.arbiters.qp_arbitration import QPArbitration
from fittsbench.plugin import Arbiter, ArbiterContext, Registry, StepState

ARBITERS: Registry[Arbiter] = Registry("arbiter", "fittsbench.arbiters", Arbiter)  # type: ignore[type-abstract]
ARBITERS.register("linear_blend", LinearBlend)
ARBITERS.register("policy_blend", PolicyBlend)
ARBITERS.register("qp_arbitration", QPArbitration)

__all__ = [
    "ARBITERS",
    "Arbiter",
    "ArbiterContext",
    "LinearBlend",
    "PolicyBlend",
    "QPArbitration",
    "StepState",
]
