"""The page's messages, checked before the session acts on them.

Everything the page sends is one JSON object per text frame, with a kind ``k`` and the kind's
fields (see :mod:`fittsbench.live.server`). Anything else -- a binary frame, a frame larger than
:data:`MAX_CHARS`, text that is not JSON, JSON nested deeper than :data:`MAX_DEPTH`, a number
too large for a float (``1e400``), ``NaN`` or ``Infinity``, an unknown kind, a field of the
wrong type -- is a :class:`BadMessage`: the server closes that connection with the close code
it carries and logs one line naming what was wrong (a page that does it is not the page the
server serves). The page reconnects; the trial in progress, if any, runs again.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any

#: Largest text frame accepted [characters] (a questionnaire's answers are about 600).
MAX_CHARS = 16_384
#: Deepest nesting of objects and arrays accepted (the answers are two levels deep).
MAX_DEPTH = 4
#: Close codes (RFC 6455): binary frame, invalid payload, too large.
UNSUPPORTED, INVALID, TOO_BIG = 1003, 1007, 1009
#: The fields each kind must carry: name -> "int" | "num" | "obj".
FIELDS: dict[str, dict[str, str]] = {
    "s": {"tr": "int", "s": "int", "t": "num", "x": "num", "y": "num"},
    "lat": {"tr": "int", "ms": "num"},
    "ready": {},
    "consent": {},
    "answers": {"values": "obj"},
    "info": {},
}
_INT_LIMIT = 2**53


class BadMessage(Exception):
    """A message the session does not act on: ``code`` to close with, ``reason`` to log."""

    def __init__(self, code: int, reason: str) -> None:
        super().__init__(reason)
        self.code = code
        self.reason = reason


def _finite(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise BadMessage(INVALID, f"the number {text[:40]} is too large for a float")
    return value


def _constant(text: str) -> float:
    raise BadMessage(INVALID, f"{text} is not a number JSON allows")


def _depth(text: str) -> int:
    """How deep the text's brackets nest (outside strings)."""
    depth = deepest = 0
    in_string = escaped = False
    for ch in text:
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth -= 1
    return deepest


def _check_field(kind: str, name: str, want: str, value: Any) -> None:
    ok = {
        "int": isinstance(value, int) and not isinstance(value, bool) and abs(value) < _INT_LIMIT,
        "num": isinstance(value, (int, float)) and not isinstance(value, bool),
        "obj": isinstance(value, dict),
    }[want]
    if not ok:
        shown = json.dumps(value)[:40] if value is not None else "missing"
        what = {"int": "an integer", "num": "a number", "obj": "an object"}[want]
        raise BadMessage(INVALID, f"message {kind!r}: field {name!r} is {shown}, not {what}")


def decode(frame: Mapping[str, Any]) -> dict[str, Any]:
    """The message of one received WebSocket frame (the ASGI ``websocket.receive`` event).

    Raises:
        BadMessage: the frame is not a message the page sends.
    """
    text = frame.get("text")
    if text is None:
        size = len(frame.get("bytes") or b"")
        raise BadMessage(UNSUPPORTED, f"a binary frame ({size} bytes); the page sends JSON text")
    if len(text) > MAX_CHARS:
        raise BadMessage(TOO_BIG, f"a frame of {len(text)} characters (at most {MAX_CHARS})")
    depth = _depth(text)
    if depth > MAX_DEPTH:
        raise BadMessage(INVALID, f"JSON nested {depth} deep (at most {MAX_DEPTH})")
    try:
        message = json.loads(text, parse_float=_finite, parse_constant=_constant)
    except ValueError as err:
        raise BadMessage(INVALID, f"not JSON ({err})") from None
    except RecursionError:
        raise BadMessage(INVALID, "JSON nested too deep") from None
    if not isinstance(message, dict):
        raise BadMessage(INVALID, f"a JSON {type(message).__name__}, not an object")
    kind = message.get("k")
    if kind not in FIELDS:
        valid = ", ".join(FIELDS)
        raise BadMessage(INVALID, f"kind {json.dumps(kind)[:40]} is not valid; valid: {valid}")
    for name, want in FIELDS[kind].items():
        _check_field(kind, name, want, message.get(name))
    for name in ("s", "n") if kind == "lat" else ():
        if name in message:
            _check_field(kind, name, "int", message[name])
    return message
