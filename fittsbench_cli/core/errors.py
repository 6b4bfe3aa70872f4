"""The project's exceptions: one root, a few kinds, each carrying a readable message."""


class FittsbenchError(Exception):
    """Root of every error fittsbench raises on purpose."""

    exit_code = 2


class ScenarioError(FittsbenchError):
    """A scenario file or option is invalid (a user error)."""


class PluginError(FittsbenchError):
    """An arbiter or human model name or plugin path cannot be resolved."""


class DataError(FittsbenchError):
    """An input table (reaches, study files) is missing, unreadable or lacks columns."""


class ResultsError(FittsbenchError):
    """A result folder is missing files, corrupt, or of another schema version."""


class RunError(FittsbenchError):
    """A run stopped for a reason outside the scenario (a worker process died); the finished
    trials are saved and the run can be resumed."""

    exit_code = 3


class TrialFault(FittsbenchError):
    """A trial could not finish (instability, IK divergence, time-out).

    Caught by the runner and recorded with the trial; never reaches the user as a traceback.
    """

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(f"{kind}: {message}")
        self.kind = kind
