"""How a message about reading a table names the declaration that would fix it.

The same reader serves the command line (``--units mt=ms``, ``--column OURS=THEIRS``) and the
Python API (``units={"mt": "ms"}``, ``column_map={"OURS": "THEIRS"}``): a message tells the user
what to write where they are. The command line's words are the default; the API's functions
read tables inside :func:`api_wording`.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar

_API: ContextVar[bool] = ContextVar("fittsbench_api_wording", default=False)


@contextmanager
def api_wording() -> Iterator[None]:
    """Within this block, messages name the API's arguments instead of the options."""
    token = _API.set(True)
    try:
        yield
    finally:
        _API.reset(token)


def units_option() -> str:
    """``--units`` or ``units``: the name of the declaration."""
    return "units" if _API.get() else "--units"


def units_declaration(quantity: str, unit: str) -> str:
    """``--units mt=ms`` or ``units={'mt': 'ms'}``."""
    return f"units={{{quantity!r}: {unit!r}}}" if _API.get() else f"--units {quantity}={unit}"


def column_option() -> str:
    """``--column`` or ``column_map``."""
    return "column_map" if _API.get() else "--column"


def column_declaration(ours: str = "OURS", theirs: str = "THEIRS") -> str:
    """``--column OURS=THEIRS`` or ``column_map={'OURS': 'THEIRS'}``."""
    return f"column_map={{{ours!r}: {theirs!r}}}" if _API.get() else f"--column {ours}={theirs}"


def column_pair(ours: str, theirs: str) -> str:
    """``ours=theirs`` or ``{'ours': 'theirs'}``: one entry of a mapping, for a hint."""
    return f"{{{ours!r}: {theirs!r}}}" if _API.get() else f"{ours}={theirs}"


def random_effects_option() -> str:
    """``--random-effects`` or ``random_effects``."""
    return "random_effects" if _API.get() else "--random-effects"
