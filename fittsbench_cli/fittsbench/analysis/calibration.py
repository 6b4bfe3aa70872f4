"""Calibrate a synthetic operator's population on real no-autonomy (gamma = 0) movements.

The data flow of ``fittsbench calibrate DATA --model NAME --out FILE.yaml``:

1. **Real targets.** :func:`load_gamma0_cells` reads any table ``fittsbench score`` reads (the
   study's ``all_times/``, ``all_data.csv``, a fittsbench reaches table) or the study's
   ``linreg_params.csv`` (per-participant Fitts lines), keeps the **gamma = 0 rows only** and
   averages each participant's movement times per ring. Assisted trials never enter: they are
   the held-out test of :mod:`fittsbench.analysis.validation`.
2. **A surrogate of the simulator.** With the linear blend, a reach rule and a view on the
   *command* (the study's set-up) the robot arm does not influence a movement time, so
   :func:`~fittsbench.sim.replay.kinematic_trial` replays the trial's step sequence
   (:mod:`fittsbench.sim.step`) without MuJoCo or IK (same operator, same device, same
   autonomous reference, same order of operations).
3. **Moments.** The model's two ``calibration_parameters`` are a per-participant one (its
   population mean and SD are fitted: the speed) and a population-level one (its value is
   fitted: the accuracy). :func:`fittsbench.analysis.moments.fit_moments` matches a simulated
   population's moments to the data's: the mean over participants of each ring's mean
   movement time, and the SD over participants of their mean over rings. The simulation has
   the data's trial layout (one trial per ring, the first movement dropped), so trial noise
   enters both sides alike instead of being subtracted by a model of it. Common random
   numbers and a fixed Jacobian make it a few Newton steps; the method's recovery is tested on
   data simulated from a known population (``tests/analysis/test_calibration.py``).
4. The population (means, SDs, bounds), every option, the data's sha256 and the fittsbench
   version are written as a YAML file that a scenario's ``human.population`` reads.
"""

from __future__ import annotations

import hashlib
import math
import shlex
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from fittsbench.analysis.moments import MomentFit, fit_moments
from fittsbench.analysis.scoring.readers import data_sha256
from fittsbench.config.scenario import SHIPPED_DIR, Scenario, load_scenario
from fittsbench.core.errors import DataError, PluginError, ScenarioError
from fittsbench.plugin import HumanModel, RingGeometry
from fittsbench.sim.replay import (
    KinematicSetup,
    ReplayResult,
    kinematic_supported,
    kinematic_trial,
)
from fittsbench.sim.task import build_ring, build_rings
from fittsbench_human_models import HUMAN_MODELS

__all__ = [
    "CalibrationResult",
    "KinematicSetup",
    "ReplayResult",
    "calibrate",
    "kinematic_supported",
    "kinematic_trial",
    "load_gamma0_cells",
    "write_population",
]

#: Columns of the study's per-participant Fitts-line file.
LINREG_COLUMNS = ("pid", "slope", "intercept")

#: Per-participant cell means the calibration works on.
CELL_COLUMNS = ("participant", "ring", "radius_m", "width_m", "id_bits", "mt_s")


# --- the surrogate simulator ---------------------------------------------------------------


def scored_mean(times: Sequence[float], first_movement: str = "exclude") -> float:
    """Mean of a trial's movement times with the first-movement rule applied [s]."""
    kept = list(times[1:]) if first_movement == "exclude" else list(times)
    return float(np.mean(kept)) if kept else math.nan


# --- real data -----------------------------------------------------------------------------


def calibration_scenario() -> Scenario:
    """The shipped study replica, whose rings, device and rates calibration replays."""
    return load_scenario(SHIPPED_DIR / "pan2025.yaml")


def load_gamma0_cells(
    path: Path | str,
    scenario: Scenario | None = None,
    first_movement: str = "exclude",
    *,
    column_map: Any = None,
    units: Any = None,
) -> tuple[pd.DataFrame, str]:
    """Each participant's mean movement time per ring, from the gamma = 0 rows only.

    Args:
        path: the study's ``all_times/`` (or one ``partN_all_times.csv``), ``all_data.csv``,
            ``linreg_params.csv``, or a fittsbench reaches table or result folder.
        scenario: gives the rings' IDs for ``linreg_params.csv`` (default: the study replica).
        first_movement: for reaches tables that flag first movements, ``exclude`` drops them.
        column_map, units: the column mapping and units of ``fittsbench score`` (see
            :func:`fittsbench.analysis.scoring.study_data.load_table`).

    Returns:
        ``(cells, note)``: a table with :data:`CELL_COLUMNS` and one sentence on the source.

    Raises:
        DataError: the file is unreadable, has no gamma = 0 rows, or lacks columns.
    """
    from fittsbench.analysis.scoring.study_data import load_table

    path = Path(path)
    if first_movement not in ("exclude", "include"):
        raise DataError(
            f"first movement rule {first_movement!r} is not valid; valid: exclude, include"
        )
    if path.is_file() and path.suffix.lower() == ".csv":
        head = pd.read_csv(path, nrows=1)
        if set(LINREG_COLUMNS) <= set(head.columns) and "move_time" not in head.columns:
            return _cells_from_lines(path, scenario or calibration_scenario())
    table, info = load_table(path, column_map, units=units)
    missing = [
        c for c in ("participant", "gamma", "mt_s", "id_bits", "ring") if c not in table.columns
    ]
    if missing:
        raise DataError(f"{path}: missing column(s) {missing} needed for calibration")
    gamma = pd.to_numeric(table["gamma"], errors="coerce")
    table = table[np.isclose(gamma, 0.0)]
    if table.empty:
        raise DataError(
            f"{path}: no gamma = 0 rows; calibration uses the no-autonomy movements only "
            f"(gamma values present: {sorted(set(gamma.dropna().round(3)))})"
        )
    if info.first_movement is None and first_movement == "exclude" and "excluded" in table.columns:
        table = table[~table["excluded"].fillna(False).astype(bool)]
    for col in ("radius_m", "width_m"):
        if col not in table.columns:
            table = table.assign(**{col: np.nan})
    cells = participant_ring_means(table)
    note = f"{info.note}; gamma = 0 rows only ({len(table)} rows, {cells['participant'].nunique()} participants)"
    return cells[list(CELL_COLUMNS)], note


def participant_ring_means(table: pd.DataFrame) -> pd.DataFrame:
    """Each participant's mean movement time per ring, with the ring's R, W and ID."""
    return (
        table.groupby(["participant", "ring"], sort=True)
        .agg(
            radius_m=("radius_m", "first"),
            width_m=("width_m", "first"),
            id_bits=("id_bits", "first"),
            mt_s=("mt_s", "mean"),
        )
        .reset_index()
    )


def _cells_from_lines(path: Path, scenario: Scenario) -> tuple[pd.DataFrame, str]:
    lines = pd.read_csv(path)
    rings = build_rings(scenario.task, scenario.ring, scenario.autonomy.duration_s)
    rows = [
        {
            "participant": int(r.pid),
            "ring": g.label,
            "radius_m": g.radius_m,
            "width_m": g.width_m,
            "id_bits": g.id_bits,
            "mt_s": float(r.intercept) + float(r.slope) * g.id_bits,
        }
        for r in lines.itertuples()
        for g in rings
    ]
    note = (
        f"{path.name}: each participant's gamma = 0 Fitts line evaluated at the rings of "
        f"scenario {scenario.name}"
    )
    return pd.DataFrame(rows, columns=list(CELL_COLUMNS)), note


def data_rings(cells: pd.DataFrame, scenario: Scenario) -> list[RingGeometry]:
    """The rings of the data: the scenario's ring of the same (R, W) (else of the same ID)
    where it has one, else a ring of the data's own R and W on the scenario's task (targets,
    visiting order, plane), so any design calibrates.

    Raises:
        DataError: a ring of the data that is not the scenario's and has no R and W (an ID
            alone does not say how far the hand travels, nor how wide the target is).
    """
    from fittsbench.config.scenario import Ring

    rings = build_rings(scenario.task, scenario.ring, scenario.autonomy.duration_s)
    out = []
    for label, grp in cells.groupby("ring", sort=True):
        r, w, idb = (grp[c].iloc[0] for c in ("radius_m", "width_m", "id_bits"))
        known_rw = pd.notna(r) and pd.notna(w)
        match = (
            [
                g
                for g in rings
                if math.isclose(g.radius_m, r, rel_tol=1e-3)
                and math.isclose(g.width_m, w, rel_tol=1e-3)
            ]
            if known_rw
            else [g for g in rings if math.isclose(g.id_bits, float(idb), abs_tol=5e-3)]
        )
        if match:
            out.append(match[0])
        elif known_rw:
            ring = Ring(radius_m=float(r), width_m=float(w))
            out.append(build_ring(ring, scenario.task, scenario.ring, scenario.autonomy.duration_s))
        else:
            raise DataError(
                f"ring {label} (ID = {idb}) of the data is not a ring of scenario "
                f"{scenario.name} ({[g.label for g in rings]}), and without its radius and "
                "target width it cannot be simulated: give radius_m and width_m (or "
                "amplitude_m and width_m) columns"
            )
    return out


# --- the fit -------------------------------------------------------------------------------


@dataclass(frozen=True)
class CalibrationOptions:
    """Settings of a calibration; every one is recorded in the population file.

    Attributes:
        design: simulated participants per population evaluation.
        iterations: moment-matching (Newton) iterations.
        seed: seed of every simulated draw and trial.
        trials: simulated trials per participant and ring (the study has 1).
        first_movement: ``exclude`` drops each trial's first movement, as the data does.
    """

    design: int = 48
    iterations: int = 3
    seed: int = 0
    trials: int = 1
    first_movement: str = "exclude"

    def __post_init__(self) -> None:
        if self.design < 8:
            raise ScenarioError(
                f"--design: {self.design} is too small; valid: 8 or more participants"
            )
        if not 1 <= self.iterations <= 20:
            raise ScenarioError(f"--iterations: {self.iterations} is not valid; valid: 1 to 20")
        if self.trials < 1:
            raise ScenarioError(f"--trials: {self.trials} is not valid; valid: 1 or more")
        if self.seed < 0:
            raise ScenarioError(f"--seed: {self.seed} is not valid; valid: 0 or more")
        if self.first_movement not in ("exclude", "include"):
            raise ScenarioError(
                f"--first-movement: {self.first_movement!r} is not valid; valid: exclude, include"
            )

    def command(self, data: str, model: str, reading: Sequence[str] = (), out: str = "") -> str:
        """The command that reproduces the calibration: ``reading`` are the data-reading
        options as given (``--mapping FILE``, ``--column``, ``--units``), ``out`` the file."""
        words = ["fittsbench", "calibrate", data, "--model", model]
        words += ["--design", str(self.design), "--iterations", str(self.iterations)]
        words += ["--seed", str(self.seed), "--trials", str(self.trials)]
        words += ["--first-movement", self.first_movement, *reading]
        words += ["--out", out] if out else []
        return shlex.join(words)


@dataclass
class CalibrationResult:
    """A calibrated population and how well it matches the data's moments.

    Attributes:
        model: registered model name.
        parameters: name -> {mean, sd, lower, upper} (the population).
        fit: the moment fit (ring means and spread, real beside simulated).
        options: the calibration's settings.
        participants: real participants used.
        rings: ring labels, in the order of ``fit``'s ring means.
        note: where the data came from.
        data_name: the data's file or folder name, as given.
        data_sha256: content hash of the data.
        data_arg: the data's path as given (for the recorded command; default: its name).
        reading: the data-reading options as given (``--mapping FILE``, ``--column OURS=THEIRS``,
            ``--units ...``), recorded in the command.
        out: the population file as given, recorded in the command.
    """

    model: str
    parameters: dict[str, dict[str, float]]
    fit: MomentFit
    options: CalibrationOptions
    participants: int
    rings: list[str]
    note: str
    data_name: str
    data_sha256: str
    data_arg: str = ""
    reading: list[str] = field(default_factory=list)
    out: str = ""

    def to_yaml(self) -> str:
        """The population file a scenario's ``human.population`` reads (byte-stable)."""
        from fittsbench.core.version import __version__

        fit = self.fit
        payload: dict[str, Any] = {
            "model": self.model,
            "calibration": {
                "method": "method of moments: ring means and the spread of participant means, "
                "gamma = 0 only",
                "command": self.options.command(
                    self.data_arg or self.data_name, self.model, self.reading, self.out
                ),
                "options": asdict(self.options),
                "data": self.data_name,
                "data_sha256": self.data_sha256,
                "source": self.note,
                "fittsbench_version": __version__,
                "participants": int(self.participants),
                "rings": list(self.rings),
                "ring_means_real_s": [_num(v) for v in fit.ring_means_real],
                "ring_means_sim_s": [_num(v) for v in fit.ring_means_sim],
                "spread_real_s": _num(fit.spread_real_s),
                "spread_sim_s": _num(fit.spread_sim_s),
            },
            "parameters": {
                k: {kk: _num(vv) for kk, vv in v.items()} for k, v in self.parameters.items()
            },
            "correlations": {},
        }
        header = (
            f"# Population of the {self.model} operator, calibrated by `fittsbench calibrate` on\n"
            "# gamma = 0 movements only. Read by a scenario's `human.population`.\n"
        )
        return header + yaml.safe_dump(payload, sort_keys=False, width=100)


def _num(v: float) -> float:
    """A float rounded to 6 significant digits (stable text in YAML)."""
    v = float(v)
    return float(f"{v:.6g}") if math.isfinite(v) else v


def model_class(name: str) -> type[HumanModel]:
    """The registered operator ``name`` that declares its calibration parameters."""
    try:
        cls = HUMAN_MODELS.get(name)
    except PluginError as err:
        raise ScenarioError(f"--model: {err}") from None
    names = getattr(cls, "calibration_parameters", None)
    if not names or len(names) != 2 or any(n not in cls.population_defaults for n in names):
        raise ScenarioError(
            f"--model: {name!r} does not declare two `calibration_parameters` among its "
            f"population parameters {sorted(cls.population_defaults)}"
        )
    return cls


def base_parameters(cls: type[HumanModel], base: dict[str, Any] | None = None) -> dict[str, float]:
    """Population means of every parameter, with ``base`` (a population file's entries) applied."""
    params = {k: float(v[0]) for k, v in cls.population_defaults.items()}
    for k, v in (base or {}).items():
        if k in params:
            params[k] = float(v["mean"] if isinstance(v, dict) else v)
    return params


def simulate_ring_means(
    cls: type[HumanModel],
    base: dict[str, float],
    names: Sequence[str],
    theta: np.ndarray,
    rings: Sequence[RingGeometry],
    setup: KinematicSetup,
    seed: int,
    trials: int = 1,
    first_movement: str = "exclude",
) -> np.ndarray:
    """Each simulated participant's mean scored MT per ring (arm-free replay at gamma = 0) [s].

    Args:
        cls: the operator.
        base: every parameter's value; ``theta`` overrides ``names``.
        names: the two calibration parameters.
        theta: (participants, 2) their values.
        rings: the rings.
        setup: device, rate, time-out.
        seed: trial ``(i, ring j, k)`` draws from ``default_rng([seed, i, j, k])``.
        trials: trials per participant and ring.
        first_movement: ``exclude`` drops each trial's first movement.
    """
    from fittsbench.sim.replay import ReplayTrial, replay_many

    theta = np.asarray(theta, dtype=float)
    out = np.full((len(theta), len(rings)), math.nan)
    keys = [(i, j, k) for i in range(len(theta)) for j in range(len(rings)) for k in range(trials)]
    # Every trial in lock step: bit for bit kinematic_trial with the same generator.
    results = replay_many(
        cls,
        [
            ReplayTrial(
                {**base, names[0]: float(theta[i, 0]), names[1]: float(theta[i, 1])},
                rings[j],
                0.0,
                np.random.default_rng([seed, i, j, k]),
            )
            for i, j, k in keys
        ],
        setup,
    )
    kept: dict[tuple[int, int], list[float]] = {}
    for (i, j, _), (res, _log) in zip(keys, results, strict=True):
        if res.completed:
            times = res.times_s[1:] if first_movement == "exclude" else res.times_s
            kept.setdefault((i, j), []).extend(times)
    for (i, j), times in kept.items():
        if times:
            out[i, j] = float(np.mean(times))
    return out


def cells_matrix(cells: pd.DataFrame, labels: Sequence[str]) -> np.ndarray:
    """(participants, rings) mean MT, participants with every ring only."""
    wide = cells.pivot_table(index="participant", columns="ring", values="mt_s", aggfunc="mean")
    wide = wide.reindex(columns=list(labels)).dropna()
    if len(wide) < 3:
        raise DataError(
            f"calibration needs at least 3 participants with every ring; got {len(wide)}"
        )
    return wide.to_numpy(float)


def calibrate(
    data: Path | str,
    model: str,
    options: CalibrationOptions = CalibrationOptions(),
    *,
    scenario: Scenario | None = None,
    cells: pd.DataFrame | None = None,
    column_map: Any = None,
    units: Any = None,
    base: dict[str, Any] | None = None,
) -> CalibrationResult:
    """Fit ``model``'s population to the gamma = 0 movements of ``data``.

    The first calibration parameter varies per participant (its mean and SD are fitted), the
    second is shared by the population (its value is fitted); see :func:`fit_moments`.

    Args:
        data: see :func:`load_gamma0_cells`.
        model: a registered operator declaring ``calibration_parameters``.
        options: the calibration's settings.
        scenario: rings, device and rates to replay (default: the study replica).
        cells: the gamma = 0 cells already loaded (``data`` is then only named and hashed).
        base: values of the other parameters (default: the model's population means), e.g.
            those a cross-validation fold fitted on assisted data.

    Raises:
        DataError: for unusable data; ScenarioError: for an unknown model or bad options.
    """
    cls = model_class(model)
    sc = scenario or calibration_scenario()
    cells, note, digest = _gamma0_cells(data, cells, sc, options, column_map, units)
    rings = data_rings(cells, sc)
    labels = [g.label for g in rings]
    if len(labels) < 2:
        raise DataError(
            f"{data}: gamma = 0 data of a single ring cannot set a Fitts line; need >= 2 rings"
        )
    data_labels = sorted(cells["ring"].unique())
    cells = cells.assign(ring=cells["ring"].map(dict(zip(data_labels, labels, strict=True))))
    real = cells_matrix(cells, labels)
    setup = KinematicSetup.from_scenario(sc)
    names = tuple(cls.calibration_parameters)  # type: ignore[attr-defined]
    base = base_parameters(cls, base)
    spec = {n: cls.population_defaults[n] for n in names}
    lo = np.array([spec[n][2] for n in names])
    hi = np.array([spec[n][3] for n in names])

    def simulate(theta: np.ndarray, seed: int) -> np.ndarray:
        return simulate_ring_means(
            cls, base, names, theta, rings, setup, seed, options.trials, options.first_movement
        )

    fit = fit_moments(
        real,
        simulate,
        (spec[names[0]][0], spec[names[0]][1], spec[names[1]][0]),
        lo,
        hi,
        design=options.design,
        iterations=options.iterations,
        seed=options.seed,
    )
    parameters = _population_parameters(cls, base, names, fit)
    return CalibrationResult(
        model, parameters, fit, options, len(real), labels, note, Path(data).name, digest
    )


def _gamma0_cells(
    data: Path | str,
    cells: pd.DataFrame | None,
    scenario: Scenario,
    options: CalibrationOptions,
    column_map: Any,
    units: Any,
) -> tuple[pd.DataFrame, str, str]:
    """The gamma = 0 cells to fit (read from ``data`` unless given), a note on how they were
    read, and the sha256 recorded with the population (of the file, or of the given cells)."""
    if cells is None:
        cells, note = load_gamma0_cells(
            data, scenario, options.first_movement, column_map=column_map, units=units
        )
        return cells, note, data_sha256(data)
    digest = hashlib.sha256(cells.to_csv(index=False).encode()).hexdigest()
    return cells, "cells given directly", digest


def _population_parameters(
    cls: type[HumanModel], base: dict[str, float], names: tuple[str, ...], fit: MomentFit
) -> dict[str, dict[str, float]]:
    """The population file's parameters: the fitted mean and SD of the per-participant
    parameter and the fitted value of the shared one; every other parameter at its value in
    ``base``, with the model's spread (none for the calibrated two) and bounds."""
    parameters: dict[str, dict[str, float]] = {}
    for k, v in cls.population_defaults.items():
        parameters[k] = {
            "mean": base[k],
            "sd": 0.0 if k in names else float(v[1]),
            "lower": float(v[2]),
            "upper": float(v[3]),
        }
    parameters[names[0]].update(mean=fit.speed_mean, sd=fit.speed_sd)
    parameters[names[1]].update(mean=fit.accuracy_mean, sd=0.0)
    return parameters


def write_population(result: CalibrationResult, out: Path | str) -> Path:
    """Write the population YAML (atomically) and return its path."""
    out = Path(out)
    if out.suffix.lower() not in (".yaml", ".yml"):
        raise ScenarioError(f"--out: {out} must be a .yaml file")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(out.suffix + ".tmp")
    tmp.write_text(result.to_yaml(), encoding="utf-8")
    tmp.replace(out)
    return out
