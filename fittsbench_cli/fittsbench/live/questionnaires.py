"""The questionnaires asked after each condition, with the reference study's column names.

The study asked, after every condition: the six NASA-TLX items (raw, unweighted), the eight
items of the Multi-Dimensional Measure of Trust (MDMT), perceived autonomy and a single trust
item. Its data name them ``tlx_mental`` ... ``single_trust``; the answers here use the same
names, and the same derived means (``tlx_ave``: mean of the six TLX items, the raw TLX;
``mdmt_reliable_ave`` and ``mdmt_capable_ave``: means of the MDMT's two subscales;
``mdmt_ave``: mean of all eight), so a live study's table and the study's ``all_data.csv``
score with the same ``--measure`` names.

Scales: the TLX items 1-21 (the TLX's 21 gradations), the MDMT items 1-9, perceived autonomy
and single trust 1-10 -- the ranges the study's recorded answers span. The performance item
uses the TLX's own anchors (1 perfect, 21 failure), so a high value means a high load on every
TLX item and ``tlx_ave`` is the raw TLX.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

from fittsbench.core.errors import FittsbenchError


class AnswerError(FittsbenchError):
    """A questionnaire submission is incomplete or out of range."""


@dataclass(frozen=True)
class Item:
    """One rating item: its column, the question, the scale and its anchors."""

    column: str
    title: str
    question: str
    low: int
    high: int
    low_anchor: str
    high_anchor: str


@dataclass(frozen=True)
class Section:
    """A group of items shown together."""

    title: str
    note: str
    items: tuple[Item, ...]


def _tlx(
    column: str, title: str, question: str, low: str = "Very low", high: str = "Very high"
) -> Item:
    return Item(column, title, question, 1, 21, low, high)


def _mdmt(column: str, word: str) -> Item:
    return Item(column, word, "", 1, 9, "Not at all", "Very")


SECTIONS: tuple[Section, ...] = (
    Section(
        "Workload (NASA-TLX)",
        "Rate the condition you just finished.",
        (
            _tlx("tlx_mental", "Mental demand", "How mentally demanding was the task?"),
            _tlx("tlx_physical", "Physical demand", "How physically demanding was the task?"),
            _tlx(
                "tlx_hurried", "Temporal demand", "How hurried or rushed was the pace of the task?"
            ),
            _tlx(
                "tlx_successful",
                "Performance",
                "How successful were you in accomplishing what you were asked to do?",
                "Perfect",
                "Failure",
            ),
            _tlx(
                "tlx_hard",
                "Effort",
                "How hard did you have to work to accomplish your level of performance?",
            ),
            _tlx(
                "tlx_insecure",
                "Frustration",
                "How insecure, discouraged, irritated, stressed and annoyed were you?",
            ),
        ),
    ),
    Section(
        "Trust in the robot (MDMT)",
        "During this condition, the robot was ...",
        tuple(
            _mdmt(f"mdmt_{key}", word)
            for key, word in (
                ("reliable", "Reliable"),
                ("capable", "Capable"),
                ("predictable", "Predictable"),
                ("skilled", "Skilled"),
                ("counton", "Someone you can count on"),
                ("competent", "Competent"),
                ("consistent", "Consistent"),
                ("meticulous", "Meticulous"),
            )
        ),
    ),
    Section(
        "Autonomy and trust",
        "",
        (
            Item(
                "per_auto",
                "Perceived autonomy",
                "How much of the movement did the robot do on its own?",
                1,
                10,
                "None of it",
                "All of it",
            ),
            Item(
                "single_trust",
                "Trust",
                "How much did you trust the robot?",
                1,
                10,
                "Not at all",
                "Completely",
            ),
        ),
    ),
)

ITEMS: tuple[Item, ...] = tuple(item for section in SECTIONS for item in section.items)
#: The answered items' columns, in the order asked.
ITEM_COLUMNS: tuple[str, ...] = tuple(item.column for item in ITEMS)
#: Derived column -> the items it averages (the study's formulas).
DERIVED: dict[str, tuple[str, ...]] = {
    "tlx_ave": tuple(c for c in ITEM_COLUMNS if c.startswith("tlx_")),
    "mdmt_reliable_ave": ("mdmt_reliable", "mdmt_predictable", "mdmt_counton", "mdmt_consistent"),
    "mdmt_capable_ave": ("mdmt_capable", "mdmt_skilled", "mdmt_competent", "mdmt_meticulous"),
    "mdmt_ave": tuple(c for c in ITEM_COLUMNS if c.startswith("mdmt_")),
}
#: Every questionnaire column of the result folder's ``questionnaires`` table.
ANSWER_COLUMNS: tuple[str, ...] = (*ITEM_COLUMNS, *DERIVED)
#: The measures a report scores by default (one summary per questionnaire).
SUMMARY_MEASURES: tuple[str, ...] = ("tlx_ave", "mdmt_ave", "per_auto", "single_trust")


def definition() -> list[dict[str, Any]]:
    """The questionnaire as plain data for the page."""
    return [
        {"title": s.title, "note": s.note, "items": [asdict(i) for i in s.items]} for s in SECTIONS
    ]


def check_answers(raw: Any) -> dict[str, float]:
    """Every item answered with a whole number on its scale; returns the items and the
    derived means.

    Raises:
        AnswerError: naming the missing, unknown or out-of-range items.
    """
    if not isinstance(raw, dict):
        raise AnswerError("answers must be an object of item -> rating")
    unknown = sorted(set(raw) - set(ITEM_COLUMNS))
    missing = [c for c in ITEM_COLUMNS if c not in raw]
    problems = []
    if unknown:
        problems.append(f"unknown item(s) {unknown}")
    if missing:
        problems.append(f"unanswered item(s) {missing}")
    out: dict[str, float] = {}
    for item in ITEMS:
        if item.column not in raw:
            continue
        value = raw[item.column]
        ok = isinstance(value, int | float) and not isinstance(value, bool)
        if ok and math.isfinite(float(value)) and float(value) == int(value):
            number = int(value)
            if item.low <= number <= item.high:
                out[item.column] = float(number)
                continue
        problems.append(
            f"{item.column}: {value!r} is not a whole number in {item.low}..{item.high}"
        )
    if problems:
        raise AnswerError("; ".join(problems))
    for column, parts in DERIVED.items():
        out[column] = sum(out[c] for c in parts) / len(parts)
    return out
