"""The plug-in API: everything an arbiter or a synthetic operator may import from fittsbench.

Depends only on :mod:`fittsbench.core` and NumPy (and numba for :mod:`.linalg`). The shipped
arbiters (``fittsbench_arbiters``) and operators (``fittsbench_human_models``) import nothing
else from fittsbench, exactly like a third-party package.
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
