"""What is installed: the arbiters and human models a scenario can name, with their parameters
(``fittsbench arbiters``, ``fittsbench human-models``)."""

from __future__ import annotations

import inspect
from typing import Any

from fittsbench.core.errors import PluginError


def _summary(cls: type) -> str:
    doc = inspect.getdoc(cls) or ""
    return doc.strip().splitlines()[0] if doc.strip() else ""


def _origin(registry: Any, name: str, cls: type) -> str:
    built_in = name in getattr(registry, "_classes", {})
    where = f"{cls.__module__}:{cls.__qualname__}"
    return f"built-in, {where}" if built_in else f"plug-in (entry point), {where}"


def _value(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else repr(value)


def arbiter_lines() -> list[str]:
    """One block per registered arbiter: name, origin, summary, parameters with defaults."""
    from fittsbench.arbiters import ARBITERS

    lines: list[str] = []
    for name in ARBITERS.names():
        try:
            cls = ARBITERS.get(name)
        except PluginError as err:
            lines += [f"{name}  (cannot be loaded: {err})", ""]
            continue
        lines.append(f"{name}  ({_origin(ARBITERS, name, cls)}; output: {cls.output})")
        if _summary(cls):
            lines.append(f"  {_summary(cls)}")
        defaults = getattr(cls, "defaults", {}) or {}
        if defaults:
            lines += [f"  {key} = {_value(value)}" for key, value in defaults.items()]
        else:
            lines.append("  (no parameters)")
        lines.append("")
    return lines


def human_model_lines() -> list[str]:
    """One block per registered human model: name, origin, summary, population parameters
    (mean, SD, bounds) and the two that calibration fits."""
    from fittsbench.human_models import HUMAN_MODELS

    lines: list[str] = []
    for name in HUMAN_MODELS.names():
        try:
            cls = HUMAN_MODELS.get(name)
        except PluginError as err:
            lines += [f"{name}  (cannot be loaded: {err})", ""]
            continue
        lines.append(f"{name}  ({_origin(HUMAN_MODELS, name, cls)})")
        if _summary(cls):
            lines.append(f"  {_summary(cls)}")
        population = getattr(cls, "population_defaults", {}) or {}
        for key, (mean, sd, low, high) in population.items():
            lines.append(
                f"  {key}: mean {_value(float(mean))}, SD {_value(float(sd))}, "
                f"bounds {_value(float(low))} to {_value(float(high))}"
            )
        if not population:
            lines.append("  (no population parameters)")
        calibrated = getattr(cls, "calibration_parameters", None)
        if calibrated:
            lines.append(f"  calibrated by `fittsbench calibrate`: {', '.join(calibrated)}")
        lines.append("")
    return lines
