"""Pluggable synthetic operators, one module per operator, registered by the module's name.

A module of this package that names its class in ``HUMAN_MODEL`` is the operator of that name
(``min_jerk.py`` is ``min_jerk``): adding an operator is adding its module.
"""

from __future__ import annotations

import importlib
import pkgutil

from fittsbench.plugin import HumanContext, HumanModel, InputDevice, Observation, Registry

#: The shipped ones by module name; an installed package publishes its own under the
#: entry-point group fittsbench.human_models (a group name, not this package's import name).
HUMAN_MODELS: Registry[HumanModel] = Registry(
    "human model",
    group="fittsbench.human_models",
    base=HumanModel,  # type: ignore[type-abstract]
)

for _module in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
    _model = getattr(importlib.import_module(f"{__name__}.{_module.name}"), "HUMAN_MODEL", None)
    if _model is not None:
        HUMAN_MODELS.register(_module.name, _model)

__all__ = ["HUMAN_MODELS", "HumanContext", "HumanModel", "InputDevice", "Observation"]
