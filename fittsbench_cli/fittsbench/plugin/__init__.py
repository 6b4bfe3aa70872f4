"""The plug-in API: everything an arbiter, a synthetic operator or a condition may import from
fittsbench.

Depends only on :mod:`fittsbench.core` and NumPy (and numba for :mod:`.linalg`; pydantic for a
condition's parameters, :mod:`.condition`). The shipped arbiters (``fittsbench_arbiters``),
operators (``fittsbench_human_models``) and conditions (``fittsbench.conditions``) import
nothing else from fittsbench, exactly like a third-party package.
"""

from __future__ import annotations

from fittsbench.core.errors import PluginError, TrialFault
from fittsbench.core.registry import Registry
from fittsbench.plugin.arbiter import Arbiter, ArbiterContext, StepState
from fittsbench.plugin.batch import (
    BatchArbiter,
    BatchHumanModel,
    BatchObservation,
    BatchStepState,
    PerTrialArbiters,
    batch_form,
    human_batch_form,
)
from fittsbench.plugin.condition import (
    Condition,
    ConditionContext,
    ConditionParams,
    ConditionState,
)
from fittsbench.plugin.geometry import AutonomousReference, RingGeometry
from fittsbench.plugin.goal_inference import GoalInference
from fittsbench.plugin.human import HumanContext, HumanModel, InputDevice, Observation
from fittsbench.plugin.kinematics import IKSettings, Kinematics, Pose, hand_down_rotation

__all__ = [
    "Arbiter",
    "ArbiterContext",
    "AutonomousReference",
    "BatchArbiter",
    "BatchHumanModel",
    "BatchObservation",
    "BatchStepState",
    "Condition",
    "ConditionContext",
    "ConditionParams",
    "ConditionState",
    "GoalInference",
    "HumanContext",
    "HumanModel",
    "IKSettings",
    "InputDevice",
    "Kinematics",
    "Observation",
    "PerTrialArbiters",
    "PluginError",
    "Pose",
    "Registry",
    "RingGeometry",
    "StepState",
    "TrialFault",
    "batch_form",
    "hand_down_rotation",
    "human_batch_form",
]
