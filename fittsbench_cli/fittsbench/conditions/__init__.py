"""Pluggable trial conditions, one module per condition, registered by the module's name.

A module of this package that names its class in ``CONDITION`` is the condition of that name
(``frame_drops.py`` is ``frame_drops``): adding a condition is adding its module (and its
section in ``docs/conditions.md``, whose parameter table a test reads). A scenario names the
conditions it runs in its ``conditions:`` mapping (name -> parameters); a condition of your own
is named ``package.module:Class`` there, imported like a plug-in arbiter (from an installed
package or a ``--plugin-path`` folder), or published by an installed package under the
entry-point group ``fittsbench.conditions``.

Each module imports the plug-in API (:mod:`fittsbench.plugin`) only, as a third-party package
would; see :mod:`fittsbench.plugin.condition` for the interface and its contract.
"""

from __future__ import annotations

import importlib
import pkgutil

from fittsbench.plugin import Condition, ConditionContext, ConditionState, Registry

CONDITIONS: Registry[Condition] = Registry("condition", "fittsbench.conditions", Condition)

for _module in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
    _condition = getattr(importlib.import_module(f"{__name__}.{_module.name}"), "CONDITION", None)
    if _condition is not None:
        CONDITIONS.register(_module.name, _condition)

__all__ = ["CONDITIONS", "Condition", "ConditionContext", "ConditionState"]
