"""The Python API's promise: only the project's own exceptions reach the caller.

:func:`project_errors` wraps a public function so an error of the usual kinds (a bad value,
a missing key, a file the system refuses, a pydantic model that does not validate, memory that
runs out) becomes a :class:`~fittsbench.core.errors.FittsbenchError` naming the function and
what went wrong; the original stays as ``__cause__``. An interrupt (Ctrl-C) passes through.
Errors of other kinds are bugs and are not disguised.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, TypeVar

from fittsbench.core.errors import EnvironmentProblem, FittsbenchError, os_problem, shorten

F = TypeVar("F", bound=Callable[..., Any])

#: Exceptions a public function turns into its error kind.
_USER_ERRORS = (KeyError, ValueError, TypeError, IndexError, LookupError, UnicodeError)


def _validation_text(exc: Exception) -> str | None:
    """A pydantic ``ValidationError`` as field, value and message per problem, else ``None``."""
    errors = getattr(exc, "errors", None)
    if not callable(errors) or type(exc).__name__ != "ValidationError":
        return None
    lines = []
    for e in errors()[:10]:
        loc = ".".join(str(p) for p in e.get("loc", ())) or "<root>"
        lines.append(f"{loc}: {e.get('msg')} (got {shorten(repr(e.get('input')))})")
    return "; ".join(lines)


def translate(exc: BaseException, kind: type[FittsbenchError], where: str) -> FittsbenchError:
    """The project's error for ``exc`` raised inside the public function ``where``."""
    if isinstance(exc, MemoryError):
        return EnvironmentProblem(f"{where}: out of memory")
    if isinstance(exc, OSError):
        target = exc.filename if exc.filename is not None else exc.strerror or ""
        return os_problem(exc, f"{where}: {target}")
    text = _validation_text(exc)  # type: ignore[arg-type]
    if text is None:
        detail = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        text = f"{type(exc).__name__}: {shorten(detail, 400)}"
    return kind(f"{where}: {text}")


def project_errors(kind: type[FittsbenchError]) -> Callable[[F], F]:
    """Decorate a public function: its user and environment errors become ``kind`` (or
    :class:`EnvironmentProblem` for the machine's limits); a ``FittsbenchError`` passes as is."""

    def decorate(function: F) -> F:
        where = f"fittsbench.{function.__qualname__}"

        @functools.wraps(function)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            try:
                return function(*args, **kwargs)
            except FittsbenchError:
                raise
            except (MemoryError, OSError, *_USER_ERRORS) as exc:
                raise translate(exc, kind, where) from exc

        return wrapper  # type: ignore[return-value]

    return decorate
