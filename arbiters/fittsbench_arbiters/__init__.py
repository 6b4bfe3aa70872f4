"""Pluggable arbitration schemes, one module per arbiter, registered by the module's name.

A module of this package that names its class in ``ARBITER`` is the arbiter of that name
(``linear_blend.py`` is ``linear_blend``): adding an arbiter is adding its module (and its
section in ``docs/arbiters.md``, whose parameter table a test reads).
"""

from __future__ import annotations

import importlib
import pkgutil

from fittsbench.plugin import Arbiter, ArbiterContext, Registry, StepState

#: The shipped ones by module name; an installed package publishes its own under the
#: entry-point group fittsbench.arbiters (a group name, not this package's import name).
ARBITERS: Registry[Arbiter] = Registry(
    "arbiter",
    group="fittsbench.arbiters",
    base=Arbiter,  # type: ignore[type-abstract]
)

for _module in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
    _arbiter = getattr(importlib.import_module(f"{__name__}.{_module.name}"), "ARBITER", None)
    if _arbiter is not None:
        ARBITERS.register(_module.name, _arbiter)

__all__ = ["ARBITERS", "Arbiter", "ArbiterContext", "StepState"]
