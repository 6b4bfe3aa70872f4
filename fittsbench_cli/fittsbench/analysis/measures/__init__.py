"""Measures as a declared table: every number fittsbench reports beside the adapted Fitts'
law's coefficients is one :class:`Measure`, registered in :data:`MEASURES`.

A measure names itself, its unit and its column label, its *level* and how it is computed:

* ``"movement"``: one value per movement, from the movement's samples of the 40 Hz log
  (:class:`Movement`), or read from the reaches table where the simulation writes it
  (``compute=None``); averaged per participant x ring x gamma like the movement time;
* ``"trial"``: one value per trial, from its row of the trials table, on each of its
  movements;
* ``"coefficient"``: one value per arbiter, from the arbiter's fit and condition means
  (:class:`ArbiterScores`).

Scoring computes every measure of the table (``coefficients.json``: a movement or trial
measure per gamma under ``effort`` and overall under its name; a coefficient measure under its
name), the report lists them with their descriptions (``section``), ``fittsbench compare``
shows each one with ``compare=True`` and the baseline gate checks each one with a
``tolerance``; the arbiter verdict compares each one with ``verdict=True``.

Adding a measure is one module in this folder (it is imported with the package): build a
:class:`Measure` and :func:`register` it. ``path_deviation.py`` is the example.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Literal

import numpy as np
import pandas as pd

Level = Literal["movement", "trial", "coefficient"]
LEVELS: tuple[Level, ...] = ("movement", "trial", "coefficient")

__all__ = [
    "LEVELS",
    "MEASURES",
    "MOVEMENT_COLUMNS",
    "ArbiterScores",
    "Measure",
    "MeasureTable",
    "Movement",
    "movement_measures",
    "register",
]


@dataclass(frozen=True)
class Movement:
    """One movement's samples of the log, from its target's activation to its reach
    (ring-plane commands [m]: the operator's ``uh``, the robot's ``ur``; the TCP [m], base
    frame; the blend weight ``alpha``), and its row of the reaches table (``reach``)."""

    reach: Mapping[str, Any]
    t_s: np.ndarray
    uh_y: np.ndarray
    uh_z: np.ndarray
    ur_y: np.ndarray
    ur_z: np.ndarray
    tcp_x: np.ndarray
    tcp_y: np.ndarray
    tcp_z: np.ndarray
    alpha: np.ndarray

    @cached_property
    def tcp(self) -> np.ndarray:
        """(n, 3) TCP positions [m] (made once per movement)."""
        return np.column_stack([self.tcp_x, self.tcp_y, self.tcp_z])


#: The log's columns a :class:`Movement` holds (with ``trial``, to find them).
MOVEMENT_COLUMNS = ("t_s", "uh_y", "uh_z", "ur_y", "ur_z", "tcp_x", "tcp_y", "tcp_z", "alpha")


@dataclass(frozen=True)
class ArbiterScores:
    """What a coefficient-level measure is computed from, for one arbiter.

    Attributes:
        fit: The adapted Fitts' law fit (:class:`fittsbench.analysis.scoring.AdaptedFitts`).
        means: The arbiter's condition means (participant x ring x gamma).
        movements: The arbiter's scored movements (first movements excluded by the rule).
        iso: The ISO 9241-411 throughput result (:class:`~fittsbench.analysis.scoring.iso.IsoResult`).
    """

    fit: Any
    means: pd.DataFrame
    movements: pd.DataFrame
    iso: Any


@dataclass(frozen=True)
class Measure:
    """One measure of the table.

    Attributes:
        name: Its key (a reaches column, a ``coefficients.json`` key, a compare column).
        unit: Its unit (``"s"``, ``"m"``, ``"-"``, ...).
        label: Its column header (with the unit).
        level: ``"movement"``, ``"trial"`` or ``"coefficient"``.
        description: One sentence for the report.
        compute: Movement level: ``Movement -> float`` (``None``: the reaches table has the
            column); trial level: ``trial row -> float``; coefficient level:
            ``ArbiterScores -> float | None``.
        standard_error: Coefficient level: ``ArbiterScores -> float``, its SE (stored under
            ``se_key``), which the baseline gate uses.
        se_key: Where the SE is stored.
        section: The report section that lists it: a movement or trial measure's own heading
            (measures that share one share a table); a coefficient measure's names the
            section of the coefficient tables where it is shown.
        compare: ``fittsbench compare`` shows it.
        tolerance: ``(abs_tol, rel_tol)`` of the baseline gate (``None``: not gated).
        verdict: The arbiter verdict compares it beside the time (movement and trial level).
        rank: Its place in tables (lower first).
    """

    name: str
    unit: str
    label: str
    level: Level
    description: str
    compute: Callable[[Any], Any] | None = None
    standard_error: Callable[[ArbiterScores], float] | None = None
    se_key: str | None = None
    section: str = "Human effort and shared control"
    compare: bool = False
    tolerance: tuple[float, float] | None = None
    verdict: bool = False
    rank: float = 100.0

    def __post_init__(self) -> None:
        if self.level not in LEVELS:
            raise ValueError(f"measure {self.name!r}: level {self.level!r}; valid: {LEVELS}")
        if self.level != "movement" and self.compute is None:
            raise ValueError(f"measure {self.name!r}: a {self.level} measure needs compute")


class MeasureTable:
    """The registered measures, in their ``rank`` order (then registration order)."""

    def __init__(self) -> None:
        self._items: dict[str, Measure] = {}

    def register(self, measure: Measure) -> Measure:
        if measure.name in self._items and self._items[measure.name] != measure:
            raise ValueError(f"measure {measure.name!r} is registered twice")
        self._items[measure.name] = measure
        return measure

    @contextmanager
    def temporarily(self, measure: Measure) -> Iterator[Measure]:
        """``measure`` registered inside the ``with`` block only (to try one out)."""
        self.register(measure)
        try:
            yield measure
        finally:
            self._items.pop(measure.name, None)

    def __iter__(self) -> Iterator[Measure]:
        order = {name: i for i, name in enumerate(self._items)}
        return iter(sorted(self._items.values(), key=lambda m: (m.rank, order[m.name])))

    def __contains__(self, name: object) -> bool:
        return name in self._items

    def get(self, name: str) -> Measure:
        return self._items[name]

    def names(self, level: Level | None = None) -> list[str]:
        return [m.name for m in self if level is None or m.level == level]

    def of_level(self, *levels: Level) -> list[Measure]:
        return [m for m in self if m.level in levels]


#: Every measure fittsbench reports.
MEASURES = MeasureTable()


def register(measure: Measure) -> Measure:
    """Add ``measure`` to :data:`MEASURES` (once; returns it)."""
    return MEASURES.register(measure)


def movement_measures(
    reaches: pd.DataFrame,
    trajectories: pd.DataFrame | None,
    trials: pd.DataFrame | None = None,
) -> pd.DataFrame:
    """A copy of ``reaches`` with, where there are ``trajectories``, a column for every movement
    measure computed from the log (NaN where a movement has fewer than two samples, or the log
    lacks a column), and every trial measure (a trial's value on each of its movements, where
    ``trials`` has what it needs)."""
    out = reaches.copy()
    if trajectories is not None:
        computed = [m for m in MEASURES.of_level("movement") if m.compute is not None]
        values = {m.name: np.full(len(reaches), np.nan) for m in computed}
        if not reaches.empty and _has_log(trajectories):
            for i, movement in _movements(reaches, trajectories):
                for m in computed:
                    assert m.compute is not None
                    values[m.name][i] = m.compute(movement)
        out = out.assign(**values)
    if trials is not None and len(trials) and "trial" in trials.columns:
        for m in MEASURES.of_level("trial"):
            assert m.compute is not None
            try:
                per_trial = trials.set_index("trial").apply(m.compute, axis=1).astype(float)
            except KeyError:  # the trials table lacks what the measure reads
                continue
            out[m.name] = out["trial"].map(per_trial)
    return out


def _has_log(trajectories: pd.DataFrame) -> bool:
    return all(c in trajectories.columns for c in ("trial", *MOVEMENT_COLUMNS))


def _movements(reaches: pd.DataFrame, trajectories: pd.DataFrame) -> Iterator[tuple[int, Movement]]:
    """Each movement of ``reaches`` (its position) with at least two samples in the log."""
    traj = trajectories.sort_values(["trial", "t_s"], kind="stable")
    trial_col = traj["trial"].to_numpy()
    bounds = np.flatnonzero(np.diff(trial_col)) + 1
    starts = np.concatenate([[0], bounds])
    ends = np.concatenate([bounds, [len(trial_col)]])
    span = {int(trial_col[s]): (s, e) for s, e in zip(starts, ends, strict=True)}
    cols = {c: traj[c].to_numpy(float) for c in MOVEMENT_COLUMNS}
    t_all = cols["t_s"]
    rows = reaches.to_dict("records")
    for i, (row, trial, t0, t1) in enumerate(
        zip(
            rows,
            reaches["trial"].to_numpy(),
            reaches["t_start_s"].to_numpy(float),
            reaches["t_reach_s"].to_numpy(float),
            strict=True,
        )
    ):
        where = span.get(int(trial))
        if where is None:
            continue
        s, e = where
        lo = s + int(np.searchsorted(t_all[s:e], t0, side="left"))
        hi = s + int(np.searchsorted(t_all[s:e], t1, side="right"))
        if hi - lo < 2:
            continue
        yield i, Movement(row, **{c: cols[c][lo:hi] for c in MOVEMENT_COLUMNS})


def _load_measure_modules() -> None:
    """Import every module of this folder: each registers its measures."""
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        importlib.import_module(f"{__name__}.{info.name}")


_load_measure_modules()
