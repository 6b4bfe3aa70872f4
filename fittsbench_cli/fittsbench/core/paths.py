"""Paths a user gives, checked before anything opens them: a NUL byte or a byte that is not
UTF-8 is a clear error (not a ``ValueError`` from the system call), and a FIFO, a device or a
socket is refused where a file or a folder is meant (reading a FIFO blocks for ever, a device
never ends)."""

from __future__ import annotations

import os
import stat
from pathlib import Path

from fittsbench.core.names import encoding_problem

_SPECIAL = (
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def special_kind(path: str | os.PathLike[str]) -> str | None:
    """What ``path`` is when it is not a regular file, a folder or missing, else ``None``.
    ``stat`` follows links and never opens the file (a FIFO does not block it)."""
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError):
        return None
    return next((name for test, name in _SPECIAL if test(mode)), None)


def path_problem(path: str | os.PathLike[str]) -> str | None:
    """Why ``path`` cannot be used as a file or folder name, or ``None``."""
    problem = encoding_problem(str(path))
    if problem:
        return problem
    kind = special_kind(path)
    if kind:
        return f"is {kind}, not a regular file or folder"
    return None


def check_path(option: str, path: str | os.PathLike[str], kind: type[Exception]) -> Path:
    """``path`` as a :class:`Path`, or ``kind`` naming ``option``, the path and what is valid."""
    from fittsbench.core.errors import shorten

    problem = path_problem(path)
    if problem:
        raise kind(
            f"{option}: {shorten(repr(str(path)))} {problem}; valid: a regular file or folder "
            "whose name is UTF-8 text"
        )
    return Path(path)
