"""Units of a lab's table, declared once, and plausibility checks against Fitts-task ranges.

fittsbench computes in seconds, metres, bits and gamma as a fraction in [0, 1]. Another lab's
table may hold milliseconds, centimetres or percent: the units are declared with ``--units``
(``mt=ms,radius=cm,width=cm,gamma=percent``) or in a mapping file, and every column is converted
once, when the table is read. The table is then checked against the ranges of a Fitts task;
one that looks like it is in another unit stops with a message naming the unit it looks like and
how to declare it, instead of being scored as if it were in seconds and metres.

Quantities and the columns they convert (fittsbench's names, after any column mapping):

=============  =====================================================  ========================
quantity       columns                                                units
=============  =====================================================  ========================
``mt``         ``mt_s``                                               ``s``, ``ms``, ``min``
``radius``     ``radius_m``                                           ``m``, ``cm``, ``mm``, ``in``
``width``      ``width_m``                                            as ``radius``
``amplitude``  ``amplitude_m``, ``actual_amplitude_m``                as ``radius``
``endpoint``   ``endpoint_along_m``, ``endpoint_across_m``            as ``radius``
``length``     every length column not declared on its own            as ``radius``
``gamma``      ``gamma``                                              ``fraction``, ``percent``
``id``         ``id_bits``                                            ``bits``
=============  =====================================================  ========================
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from fittsbench.analysis.scoring.wording import units_declaration, units_option
from fittsbench.core.errors import DataError

#: Unit name -> factor to the unit fittsbench computes in, per kind of quantity.
UNIT_FACTORS: dict[str, dict[str, float]] = {
    "time": {"s": 1.0, "ms": 1e-3, "min": 60.0},
    "length": {"m": 1.0, "cm": 1e-2, "mm": 1e-3, "in": 0.0254},
    "fraction": {"fraction": 1.0, "percent": 1e-2},
    "information": {"bits": 1.0},
}

#: Words for the units in messages.
UNIT_WORDS = {
    "s": "seconds",
    "ms": "milliseconds",
    "min": "minutes",
    "m": "metres",
    "cm": "centimetres",
    "mm": "millimetres",
    "in": "inches",
    "fraction": "a fraction in [0, 1]",
    "percent": "percent",
    "bits": "bits",
}

#: Quantity -> (kind, columns it converts, the unit fittsbench stores it in).
QUANTITIES: dict[str, tuple[str, tuple[str, ...], str]] = {
    "mt": ("time", ("mt_s",), "s"),
    "radius": ("length", ("radius_m",), "m"),
    "width": ("length", ("width_m",), "m"),
    "amplitude": ("length", ("amplitude_m", "actual_amplitude_m"), "m"),
    "endpoint": ("length", ("endpoint_along_m", "endpoint_across_m"), "m"),
    "gamma": ("fraction", ("gamma",), "fraction"),
    "id": ("information", ("id_bits",), "bits"),
}
#: ``length=UNIT`` applies to every length quantity not declared on its own.
LENGTH_QUANTITIES = ("radius", "width", "amplitude", "endpoint")

#: Plausible ranges of a Fitts task, in fittsbench's units (inclusive).
PLAUSIBLE: dict[str, tuple[float, float]] = {
    "mt_s": (0.05, 30.0),
    "radius_m": (0.0025, 1.5),
    "width_m": (0.0005, 1.0),
    "amplitude_m": (0.005, 3.0),
    "id_bits": (0.5, 12.0),
    "gamma": (0.0, 1.0),
}
#: Where the bulk (median) of a column usually lies; used to guess the unit of a table.
TYPICAL: dict[str, tuple[float, float]] = {
    "mt_s": (0.1, 10.0),
    "radius_m": (0.01, 0.6),
    "width_m": (0.001, 0.2),
    "amplitude_m": (0.01, 1.0),
}
#: Column -> quantity named in ``--units``.
COLUMN_QUANTITY = {c: q for q, (_, cols, _) in QUANTITIES.items() for c in cols}


def describe_units(units: Mapping[str, str]) -> str:
    """One line for the report: the unit every quantity was read in."""
    parts = []
    for quantity, (_, _cols, stored) in QUANTITIES.items():
        if quantity == "endpoint":
            continue
        declared = units.get(quantity, stored)
        label = {"mt": "movement time", "id": "ID"}.get(quantity, quantity)
        if declared == stored:
            parts.append(f"{label} {stored}")
        else:
            parts.append(f"{label} {declared} (declared, converted to {stored})")
    return "; ".join(parts)


def parse_units(items: Mapping[str, str] | Sequence[str] | str | None) -> dict[str, str]:
    """``{quantity: unit}`` from ``"mt=ms,radius=cm"``, a list of such strings, or a mapping.

    ``length=UNIT`` is expanded to every length quantity not named on its own. Declarations of
    the unit fittsbench already uses are kept (the report states them).

    Raises:
        DataError: an unknown quantity or unit (with the valid ones and the nearest match).
    """
    if items is None:
        return {}
    pairs: list[tuple[str, str]] = []
    if isinstance(items, Mapping):
        pairs = [(str(k), str(v)) for k, v in items.items()]
    else:
        for item in [items] if isinstance(items, str) else items:
            for part in str(item).split(","):
                if not part.strip():
                    continue
                quantity, sep, unit = part.partition("=")
                if not sep or not quantity.strip() or not unit.strip():
                    raise DataError(
                        f"{units_option()}: {part.strip()!r} must look like QUANTITY=UNIT, "
                        "e.g. mt=ms"
                    )
                pairs.append((quantity, unit))
    out: dict[str, str] = {}
    length_unit = None
    for quantity, unit in pairs:
        quantity, unit = quantity.strip().lower(), unit.strip()
        if quantity == "length":
            _check_unit("length", "length", unit)
            length_unit = unit
            continue
        if quantity not in QUANTITIES:
            valid = [*QUANTITIES, "length"]
            close = difflib.get_close_matches(quantity, valid, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise DataError(
                f"{units_option()}: unknown quantity {quantity!r}{hint}; valid: {', '.join(valid)}"
            )
        kind = QUANTITIES[quantity][0]
        out[quantity] = _check_unit(quantity, kind, unit)
    if length_unit is not None:
        for quantity in LENGTH_QUANTITIES:
            out.setdefault(quantity, length_unit)
    return out


def _check_unit(quantity: str, kind: str, unit: str) -> str:
    valid = UNIT_FACTORS[kind]
    if unit in valid:
        return unit
    lowered = unit.lower()
    aliases = {"pct": "percent", "%": "percent", "sec": "s", "msec": "ms", "bit": "bits"}
    lowered = aliases.get(lowered, lowered)
    if lowered in valid:
        return lowered
    raise DataError(
        f"{units_option()}: {quantity}={unit!r} is not a unit of {kind}; valid: {', '.join(valid)}"
    )


def convert_units(table: pd.DataFrame, units: Mapping[str, str], source: str) -> pd.DataFrame:
    """``table`` with every declared quantity's columns converted to fittsbench's units.

    Non-numeric cells are left for the schema check to name.
    """
    out = table.copy()
    for quantity, unit in units.items():
        kind, columns, _ = QUANTITIES[quantity]
        factor = UNIT_FACTORS[kind][unit]
        if factor == 1.0:
            continue
        for column in columns:
            if column in out.columns:
                numbers = pd.to_numeric(out[column], errors="coerce")
                if numbers.notna().sum() < out[column].notna().sum():
                    continue  # text cells: the schema check names the first one
                out[column] = _scaled(numbers, factor)
    return out


def _scaled(numbers: pd.Series, factor: float) -> pd.Series:
    """``numbers * factor``, as a division by an integer where the factor is one's inverse
    (1234 ms / 1000 is the nearest double to 1.234 s; 1234 * 0.001 need not be)."""
    inverse = 1.0 / factor
    if abs(inverse - round(inverse)) < 1e-9:
        return numbers.astype(float) / round(inverse)
    return numbers.astype(float) * factor


#: Units never suggested from a table's values (declarable, but rarely meant).
_NOT_GUESSED = ("in", "min")


@dataclass(frozen=True)
class _Guess:
    unit: str
    factor: float


def _guess_unit(
    column: str, median: float, declared: str, table: pd.DataFrame | None = None
) -> _Guess | None:
    """The unit in which ``median`` (read in ``declared``) would be a typical value.

    Where several units would (15 could be 15 cm or 15 mm of target width), the one whose
    implied index of difficulty ``log2(A/W + 1)``, with the table's other length, is nearest the
    table's own ``id_bits`` (or a typical 3.5 bits) is named.
    """
    quantity = COLUMN_QUANTITY[column]
    kind, _, stored = QUANTITIES[quantity]
    low, high = TYPICAL[column]
    declared_factor = UNIT_FACTORS[kind][declared]
    raw = median / declared_factor  # the value as written in the file
    candidates = [
        _Guess(unit, factor)
        for unit, factor in UNIT_FACTORS[kind].items()
        if unit != declared and unit not in _NOT_GUESSED and low <= raw * factor <= high
    ]
    if len(candidates) > 1 and table is not None and kind == "length":
        return min(candidates, key=lambda g: _id_mismatch(table, column, raw * g.factor))
    return candidates[0] if candidates else None


def _id_mismatch(table: pd.DataFrame, column: str, value_m: float) -> float:
    """How far the ID implied by ``column`` = ``value_m`` lies from the table's ID."""

    def median_of(name: str) -> float:
        if name not in table.columns:
            return float("nan")
        values = pd.to_numeric(table[name], errors="coerce").astype(float)
        values = values[np.isfinite(values)]
        return float(values.median()) if len(values) else float("nan")

    chord = 2.0 * np.sin(np.radians(80.0))  # amplitude of the 160-degree ring per radius
    amplitude = median_of("amplitude_m")
    if not np.isfinite(amplitude):
        amplitude = median_of("radius_m") * chord
    width = median_of("width_m")
    for name, value in (("width_m", width), ("amplitude_m", amplitude)):
        low, high = PLAUSIBLE[name]
        if name != column and np.isfinite(value) and not low <= value <= high:
            return 0.0  # the other length is in an unknown unit too: no information
    if column == "width_m":
        width = value_m
    elif column == "radius_m":
        amplitude = value_m * chord
    else:
        amplitude = value_m
    if not (np.isfinite(amplitude) and np.isfinite(width)) or width <= 0 or amplitude <= 0:
        return 0.0
    implied = float(np.log2(amplitude / width + 1.0))
    target = median_of("id_bits")
    return abs(implied - (target if np.isfinite(target) else 3.5))


def _length_guesses(table: pd.DataFrame, units: Mapping[str, str]) -> dict[str, str]:
    """Column -> the unit each implausible length column looks like."""
    out = {}
    for column in ("radius_m", "width_m", "amplitude_m"):
        if column not in table.columns:
            continue
        values = pd.to_numeric(table[column], errors="coerce").astype(float)
        values = values[np.isfinite(values)]
        low, high = PLAUSIBLE[column]
        if values.empty or low <= float(values.median()) <= high:
            continue
        declared = units.get(COLUMN_QUANTITY[column], "m")
        guess = _guess_unit(column, float(values.median()), declared, table)
        if guess is not None:
            out[column] = guess.unit
    return out


def gamma_percent_problem(values: pd.Series, source: str) -> str:
    """A message when a gamma column looks like percent ("" otherwise)."""
    numbers = pd.to_numeric(values, errors="coerce").astype(float)
    finite = numbers[np.isfinite(numbers)]
    if finite.empty or not (finite > 1).any() or float(finite.max()) > 100:
        return ""
    if (finite > 1).mean() < 0.25:
        return ""
    return (
        f"{source}: column 'gamma' holds values up to {float(finite.max()):g}, which looks like "
        f"percent: declare {units_declaration('gamma', 'percent')} (gamma must lie in [0, 1])"
    )


def check_plausible(table: pd.DataFrame, units: Mapping[str, str], source: str) -> None:
    """Refuse values outside the ranges of a Fitts task, naming the unit they look like.

    Args:
        table: reaches-schema table, already converted to fittsbench's units.
        units: the declared units (``{quantity: unit}``).
        source: for messages (the file).

    Raises:
        DataError: a column whose values look like another unit (with the ``--units``
            declaration that reads them), or a single value out of range (with its row; rows
            flagged ``excluded`` are checked for their unit only).
    """
    for column, (low, high) in PLAUSIBLE.items():
        if column not in table.columns:
            continue
        values = pd.to_numeric(table[column], errors="coerce").astype(float)
        finite = values[np.isfinite(values)]
        if finite.empty:
            continue
        quantity = COLUMN_QUANTITY[column]
        kind, _, stored = QUANTITIES[quantity]
        declared = units.get(quantity, stored)
        bad = (values < low) | (values > high)
        if column == "gamma":
            problem = gamma_percent_problem(values, source)
            if problem:
                raise DataError(problem)
            continue  # single values out of [0, 1] are named by the schema check
        median = float(finite.median())
        if not low <= median <= high:
            guess = _guess_unit(column, median, declared, table) if column in TYPICAL else None
            unit_word = UNIT_WORDS[stored]
            if guess is not None and kind == "length":
                others = _length_guesses(table, units)
                if len(others) > 1 and set(others.values()) == {guess.unit}:
                    quantity = "length"  # every length column looks like the same unit
            if guess is not None:
                raise DataError(
                    f"{source}: column {column!r} has a median of {median:g} {stored} (read as "
                    f"{UNIT_WORDS[declared]}), outside the plausible range {low:g}-{high:g} "
                    f"{stored} of a Fitts task; it looks like {UNIT_WORDS[guess.unit]}: declare "
                    f"{units_declaration(quantity, guess.unit)}"
                )
            raise DataError(
                f"{source}: column {column!r} has a median of {median:g} {stored}, outside the "
                f"plausible range {low:g}-{high:g} {stored} ({unit_word}) of a Fitts task; "
                f"check the column mapping and declare its unit with "
                f"{units_declaration(quantity, 'UNIT')}"
            )
        if "excluded" in table.columns:  # rows the lab flagged as not counting
            bad &= ~table["excluded"].fillna(False).astype(bool)
        rows = np.flatnonzero(bad.to_numpy())
        if len(rows):
            row = int(rows[0])
            raise DataError(
                f"{source}: column {column!r} = {float(values.iloc[row]):g} {stored} (row "
                f"{row + 1}) is outside the plausible range {low:g}-{high:g} {stored} of a Fitts "
                f"task ({int(bad.sum())} row(s) in all); remove such rows or check the unit"
            )
