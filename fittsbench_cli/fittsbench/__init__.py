"""fittsbench: benchmark shared-control arbiters with the adapted Fitts' law.

The Python API (``docs/api.md``)::

    import fittsbench

    summary = fittsbench.run("quick", out="runs/q1")      # a scored result folder
    result = fittsbench.load("runs/q1")                    # manifest, reaches, trials, coefficients
    fittsbench.score(result.reaches, out="runs/q1-rescored")
    fittsbench.compare(["runs/q1", "runs/q2"])             # a DataFrame, one row per arbiter

Importing the package is cheap: the simulation and the statistics load when first used.

Layers (imports only downward; ``tests/project/test_layers.py`` checks it): ``core`` -> ``plugin`` ->
(``arbiters``, ``human_models``) -> ``config`` -> ``sim`` -> ``runner`` -> ``analysis`` ->
``report`` -> ``pipelines``, ``api``, ``cli``. See ``docs/architecture.md``.
"""

import sys as _sys

if _sys.argv and _sys.argv[0].replace("\\", "/").rsplit("/", 1)[-1] in (
    "fittsbench",
    "fittsbench.exe",
):
    # The command line: handle Ctrl-C and SIGTERM from the first moment (an interrupt while
    # the rest is imported is then one message, not a traceback). Never for the Python API.
    from fittsbench.core import interrupt as _interrupt

    _interrupt.install(startup=True)

from fittsbench.api import Result, compare, load, load_scenario, run, score  # noqa: E402
from fittsbench.core.errors import (  # noqa: E402
    DataError,
    EnvironmentProblem,
    FittsbenchError,
    PluginError,
    ResultsError,
    RunError,
    ScenarioError,
    TrialFault,
)
from fittsbench.core.schema import ReachRecord, TrialResult, TrialSpec, TrialStatus  # noqa: E402
from fittsbench.core.version import __version__  # noqa: E402

__all__ = [
    "DataError",
    "EnvironmentProblem",
    "FittsbenchError",
    "PluginError",
    "ReachRecord",
    "Result",
    "ResultsError",
    "RunError",
    "ScenarioError",
    "TrialFault",
    "TrialResult",
    "TrialSpec",
    "TrialStatus",
    "__version__",
    "compare",
    "load",
    "load_scenario",
    "run",
    "score",
]
