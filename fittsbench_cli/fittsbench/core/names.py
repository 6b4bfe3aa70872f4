"""Names a user gives that end up in file names and table cells: scenario names, arbiter and
human-model labels. A name must survive both: no path separators or NUL, no control or
non-UTF-8 characters, and no cell text that a CSV reader turns into an empty cell."""

from __future__ import annotations

import re

from fittsbench.core.errors import shorten

#: Cell texts pandas' ``read_csv`` reads as missing (its default ``na_values``), compared
#: case-insensitively: a label spelt so would come back from ``reaches.csv`` as an empty cell.
NA_TOKENS = frozenset(
    t.lower()
    for t in (
        "",
        "#N/A",
        "#N/A N/A",
        "#NA",
        "-1.#IND",
        "-1.#QNAN",
        "-NaN",
        "-nan",
        "1.#IND",
        "1.#QNAN",
        "<NA>",
        "N/A",
        "NA",
        "NULL",
        "NaN",
        "None",
        "n/a",
        "nan",
        "null",
    )
)
#: Longest scenario name (it is part of the default output folder's name).
MAX_NAME_LENGTH = 120
_CONTROL = re.compile(r"[\x00-\x1f\x7f]")


def slug(text: str) -> str:
    """File-name-safe form of a label."""
    return re.sub(r"[^A-Za-z0-9._-]+", "_", str(text)).strip("_") or "x"


def encoding_problem(text: str) -> str | None:
    """Why ``text`` cannot be passed to the system or written as UTF-8 (a NUL byte, a byte
    that is not UTF-8, as a command line's argument decodes it), or ``None``."""
    if "\x00" in text:
        return "contains a null byte (NUL)"
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return "contains bytes that are not UTF-8"
    return None


def text_problem(text: str) -> str | None:
    """Why ``text`` cannot be stored as a name or a cell (NUL, a control character, a byte
    that is not UTF-8), or ``None``."""
    problem = encoding_problem(text)
    if problem:
        return problem
    if _CONTROL.search(text):
        return "contains a control character (a newline, a tab, ...)"
    return None


def label_problem(label: str) -> str | None:
    """Why ``label`` (an arbiter's or operator's name in the result tables) would not survive
    the CSV round trip, or ``None``."""
    problem = text_problem(label)
    if problem:
        return problem
    if label.strip().lower() in NA_TOKENS:
        return "reads back from a CSV file as an empty cell"
    if label != label.strip():
        return "starts or ends with white space"
    return None


def scenario_name_problem(name: str) -> str | None:
    """Why ``name`` cannot name a scenario (it becomes part of a folder name), or ``None``."""
    problem = text_problem(name)
    if problem:
        return problem
    if "/" in name or "\\" in name:
        return "is a path (contains / or \\)"
    if name.strip() in (".", ".."):
        return "is a path (. or ..)"
    if len(name) > MAX_NAME_LENGTH:
        return f"is {len(name):,} characters long (at most {MAX_NAME_LENGTH})"
    return label_problem(name)


def quoted(text: str) -> str:
    """``text`` as a message shows it: repr, cut to a few hundred characters."""
    return shorten(repr(text))
