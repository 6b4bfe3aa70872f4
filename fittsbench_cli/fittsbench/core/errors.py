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


class EnvironmentProblem(FittsbenchError):
    """The machine stopped the command, not its inputs: a full disk or a file-size limit,
    missing permissions, a missing system library, an unreachable network service."""

    exit_code = 4


#: Longest piece of a user's value that a message quotes.
QUOTE_LIMIT = 200


def shorten(text: object, limit: int = QUOTE_LIMIT) -> str:
    """``text`` cut to ``limit`` characters, saying how long it was (messages never echo a
    whole hostile value)."""
    text = str(text)
    if len(text) <= limit:
        return text
    return f"{text[:limit]}... ({len(text):,} characters)"


_ENVIRONMENT_ERRNOS = {
    "ENOSPC": "no space left on the device",
    "EDQUOT": "disk quota exceeded",
    "EFBIG": "file too large for this process's file-size limit (ulimit -f)",
    "EACCES": "permission denied",
    "EPERM": "operation not permitted",
    "EROFS": "read-only file system",
    "EIO": "input/output error",
    "ENOMEM": "out of memory",
    "EMFILE": "too many open files",
    "ENFILE": "too many open files on the system",
    "ENETUNREACH": "network unreachable",
    "ECONNREFUSED": "connection refused",
    "EHOSTUNREACH": "host unreachable",
    "ETIMEDOUT": "timed out",
}
_PATH_ERRNOS = {
    "ENAMETOOLONG": "file name too long",
    "ENOTDIR": "a part of the path is a file, not a folder",
    "EISDIR": "is a folder, not a file",
    "ENOENT": "no such file or folder",
    "EEXIST": "already exists",
    "ENOTEMPTY": "folder not empty",
    "ELOOP": "too many symbolic links",
    "EXDEV": "on another file system",
    "EINVAL": "invalid path",
}


def os_problem(exc: OSError, what: str) -> FittsbenchError:
    """The error to raise for an ``OSError`` while doing ``what`` (e.g. "cannot write X"):
    an :class:`EnvironmentProblem` (exit 4) for the machine's limits, a :class:`ResultsError`
    (exit 2) for a path the user gave that cannot be used."""
    import errno as _errno

    name = _errno.errorcode.get(exc.errno or -1, "")
    if name in _PATH_ERRNOS:
        return ResultsError(f"{shorten(what, 400)}: {_PATH_ERRNOS[name]}")
    reason = _ENVIRONMENT_ERRNOS.get(name) or exc.strerror or type(exc).__name__
    return EnvironmentProblem(f"{shorten(what, 400)}: {reason}")
