"""Plug-in code may not end the process: while it runs, ``os._exit``, ``sys.exit``, ``exit``
and ``quit`` raise :class:`PluginExit` instead, which fails the trial with a plug-in error (a
plug-in that calls ``os._exit(0)`` would otherwise end a run with success, its trials unrun).
fittsbench's own immediate exits (a second Ctrl-C, a worker whose parent died) call
:data:`REAL_EXIT`, the function as it was at import.
"""

from __future__ import annotations

import builtins
import os
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

#: ``os._exit`` itself, for fittsbench's own immediate exits.
REAL_EXIT = os._exit


class PluginExit(Exception):
    """A plug-in tried to end the process."""


def _refuse(what: str, real: Any) -> Any:
    pid = os.getpid()

    def refused(code: Any = None, *args: Any, **kwargs: Any) -> None:
        if os.getpid() != pid:  # a process forked inside the block (a pool's worker): its own
            return real(code, *args, **kwargs)
        shown = "" if code is None else repr(code)[:80]
        raise PluginExit(f"the plug-in called {what}({shown}); a plug-in may not end the process")

    return refused


_LOCK = threading.Lock()
_DEPTH = [0]
_SAVED: dict[str, Any] = {}


@contextmanager
def guarded() -> Iterator[None]:
    """A block running plug-in code: calls that would end the process raise
    :class:`PluginExit` (re-entrant; the functions are restored when the last block ends)."""
    with _LOCK:
        if not _DEPTH[0]:
            _SAVED.update(
                os_exit=os._exit,
                sys_exit=sys.exit,
                exit=getattr(builtins, "exit", None),
                quit=getattr(builtins, "quit", None),
            )
            os._exit = _refuse("os._exit", _SAVED["os_exit"])  # type: ignore[assignment]
            sys.exit = _refuse("sys.exit", _SAVED["sys_exit"])  # type: ignore[assignment]
            builtins.exit = _refuse("exit", _SAVED["exit"])  # type: ignore[assignment]
            builtins.quit = _refuse("quit", _SAVED["quit"])  # type: ignore[assignment]
        _DEPTH[0] += 1
    try:
        yield
    finally:
        with _LOCK:
            _DEPTH[0] -= 1
            if not _DEPTH[0] and _SAVED:
                os._exit = _SAVED["os_exit"]
                sys.exit = _SAVED["sys_exit"]
                for name in ("exit", "quit"):
                    if _SAVED[name] is not None:
                        setattr(builtins, name, _SAVED[name])


def unguard() -> None:
    """In a process forked inside a :func:`guarded` block (a pool's worker): the real
    functions back, until this process guards plug-in code of its own."""
    with _LOCK:
        if _DEPTH[0] and _SAVED:
            os._exit = _SAVED["os_exit"]
            sys.exit = _SAVED["sys_exit"]
            for name in ("exit", "quit"):
                if _SAVED[name] is not None:
                    setattr(builtins, name, _SAVED[name])
        _DEPTH[0] = 0
