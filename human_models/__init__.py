"""Pluggable synthetic operators, one class per module, registered by name."""

from __future__ import annotations

from fittsbench.human_models.intermittent import Intermittent
from fittsbench.human_models.min_jerk import MinJerk
from fittsbench.human_models.speed_accuracy import SpeedAccuracy
from fittsbench.human_models.visual_feedback import VisualFeedback
from fittsbench.plugin import HumanContext, HumanModel, InputDevice, Observation, Registry

HUMAN_MODELS: Registry[HumanModel] = Registry("human model", "fittsbench.human_models", HumanModel)  # type: ignore[type-abstract]
HUMAN_MODELS.register("intermittent", Intermittent)
HUMAN_MODELS.register("min_jerk", MinJerk)
HUMAN_MODELS.register("speed_accuracy", SpeedAccuracy)
HUMAN_MODELS.register("visual_feedback", VisualFeedback)

__all__ = [
    "HUMAN_MODELS",
    "HumanContext",
    "HumanModel",
    "InputDevice",
    "Intermittent",
    "MinJerk",
    "Observation",
    "SpeedAccuracy",
    "VisualFeedback",
]
