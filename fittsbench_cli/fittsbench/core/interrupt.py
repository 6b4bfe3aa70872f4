"""Ctrl-C and SIGTERM: one handler, two modes.

Outside a run the handler raises :class:`Interrupt` at once (a ``KeyboardInterrupt`` that knows
its signal; atomic writes remove their temporary files on the way out). During a run
(:func:`deferred`) the first signal only sets a flag, which the trial loop checks between control
steps and the runner between trials, so an interrupt never lands inside compiled code; the run
then saves what finished and raises :class:`Interrupt` itself. A second signal while the first is
being handled exits at once (exit code 128 + signal): the hooks registered with
:func:`on_hard_exit` mark the folder resumable, stop the workers and remove temporary files.

Two places never see the exception raised: a fork (:func:`holding` around a pool's submit: an
exception raised inside the interpreter's fork hooks would be printed as "Exception ignored" and
lost), and a worker between its fork and :func:`in_worker` (it still has the parent's handler;
a SIGTERM there kills it when :func:`in_worker` runs, as it would have once reset).
"""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from types import FrameType
from typing import Any

from fittsbench.core.exits import REAL_EXIT

#: The signals handled like Ctrl-C.
SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Interrupt(KeyboardInterrupt):
    """Ctrl-C or SIGTERM, with the exit code a shell expects (130 or 143)."""

    def __init__(self, signum: int = signal.SIGINT) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = int(signum)
        _STATE.raised = True  # the signal is being acted on (deferred() need not raise it)

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


class _State:
    signum = 0  # the first signal received while deferring, not acted on yet (0: none)
    seen = 0  # a signal was received (the next one exits at once)
    startup = False  # installed before the command line's main(): record, never raise
    deferring = 0  # depth of nested deferred() and holding() blocks
    pid = 0  # the process install() ran in (a forked child before in_worker() is another)
    child_signum = 0  # a signal a forked child received before in_worker()
    raised = (
        False  # an Interrupt was raised the pending signal (deferred() does not raise it again)
    )
    hooks: list[Callable[[], None]] = []


_STATE = _State()
#: The flag the trial loop reads every control step (``FLAG.signum``: 0 or the signal).
FLAG = _STATE


def exit_code(exc: BaseException) -> int:
    """The exit code of an interrupt (130 for a plain ``KeyboardInterrupt``)."""
    return exc.exit_code if isinstance(exc, Interrupt) else 130


def requested() -> int:
    """The signal waiting to be acted on (0: none)."""
    return _STATE.signum


def check() -> None:
    """Raise :class:`Interrupt` when a signal arrived (the check between steps and trials)."""
    if _STATE.signum:
        raise Interrupt(_STATE.signum)


def _hard_exit(signum: int) -> None:
    for hook in list(reversed(_STATE.hooks)):
        try:
            hook()
        except BaseException:  # noqa: BLE001 - leaving now whatever a hook does
            pass
    try:
        os.write(2, b"interrupted twice: stopped at once\n")
    finally:
        REAL_EXIT(128 + signum)


def _handler(signum: int, frame: FrameType | None) -> None:
    if _STATE.pid and os.getpid() != _STATE.pid:  # a forked child, not reset yet
        _STATE.child_signum = _STATE.child_signum or signum
        return
    if _STATE.seen:  # a second signal, while the first is being handled: stop now
        _hard_exit(signum)
    _STATE.seen = signum
    if _STATE.deferring or _STATE.startup:
        _STATE.signum = signum
        return
    raise Interrupt(signum)


def install(startup: bool = False) -> None:
    """Handle SIGINT and SIGTERM in this process (raise :class:`Interrupt`, or set the flag in
    a :func:`deferred` block). ``startup``: only record a signal (while the command line is
    still being imported); the next :func:`install` keeps it for :func:`received`. A no-op
    outside the main thread."""
    if threading.current_thread() is not threading.main_thread():
        return
    if not _STATE.startup:
        _STATE.seen = 0
    _STATE.startup = startup
    _STATE.pid = os.getpid()
    for sig in SIGNALS:
        signal.signal(sig, _handler)


@contextmanager
def deferred() -> Iterator[None]:
    """A block in which the first signal only sets the flag (see :func:`check`); a signal not
    acted on by the block's end is raised there as :class:`Interrupt`."""
    in_main = threading.current_thread() is threading.main_thread()
    previous: dict[signal.Signals, Any] = {}
    if in_main:
        for sig in SIGNALS:
            previous[sig] = signal.getsignal(sig)
            signal.signal(sig, _handler)
    if not _STATE.deferring:
        _STATE.signum = _STATE.seen = 0
        _STATE.raised = False
    _STATE.deferring += 1
    pending = 0
    try:
        yield
    finally:
        _STATE.deferring -= 1
        if not _STATE.deferring:
            pending, _STATE.signum = _STATE.signum, 0
        if in_main:
            for sig, old in previous.items():
                signal.signal(sig, old if old is not None else signal.SIG_DFL)
    if pending and not _STATE.raised:  # a signal after the block's last check: never dropped
        raise Interrupt(pending)


@contextmanager
def holding() -> Iterator[None]:
    """A block that may fork (a process pool's submit): a first signal inside it only sets the
    flag; it is raised as :class:`Interrupt` when the block ends (or left to the enclosing
    :func:`deferred` block's checks)."""
    outer = _STATE.deferring or _STATE.startup
    _STATE.deferring += 1
    try:
        yield
    finally:
        _STATE.deferring -= 1
    if not outer and _STATE.signum:
        signum, _STATE.signum = _STATE.signum, 0
        raise Interrupt(signum)


@contextmanager
def on_hard_exit(hook: Callable[[], None]) -> Iterator[None]:
    """Run ``hook`` if a second signal makes the process exit at once inside this block."""
    _STATE.hooks.append(hook)
    try:
        yield
    finally:
        _STATE.hooks.remove(hook)


def add_permanent_hook(hook: Callable[[], None]) -> None:
    """A hook kept for the life of the process (the temporary-file clean-up)."""
    _STATE.hooks.insert(0, hook)


def in_worker() -> None:
    """Reset a forked worker: Ctrl-C belongs to the main process, SIGTERM kills, no hooks (a
    SIGTERM received since the fork kills it now)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    received_since_fork, _STATE.child_signum = _STATE.child_signum, 0
    _STATE.hooks = []
    _STATE.signum = _STATE.seen = 0
    _STATE.deferring = 0
    _STATE.pid = os.getpid()
    if received_since_fork == signal.SIGTERM:
        os.kill(os.getpid(), signal.SIGTERM)


def received() -> int:
    """The first signal received since :func:`install` (0: none)."""
    return _STATE.seen


def ignore_from_now_on() -> None:
    """Ignore SIGINT and SIGTERM from now on (the command has ended; Python shuts down)."""
    if threading.current_thread() is threading.main_thread():
        for sig in SIGNALS:
            signal.signal(sig, signal.SIG_IGN)
