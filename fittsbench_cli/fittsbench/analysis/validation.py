"""Validate a calibrated operator population against the study's real movement times.

``fittsbench validate [SCENARIO] --data DATA [--params FILE]`` runs the scenario (by default
the study replica) with the population, then compares, per (ring, gamma) cell, the simulated
and real means over participants of each participant's mean movement time. The gamma = 0
cells are the calibration's own data; the gamma > 0 cells are **held out** (calibration never
sees them) and are the test. It also compares the adapted-Fitts coefficients
(``MT = a + b1*ID + b2*gamma + b3*gamma*ID``) and the spread across participants of their own
gamma = 0 Fitts slopes, and writes a plot (MT against ID, one line per gamma, simulated dashed,
real solid), a markdown report, the cell table as CSV and a JSON summary.

Two engines: ``mujoco`` (the real simulator through :mod:`fittsbench.runner.executor`) and
``kinematic`` (the calibration's replay without the arm, exact when the movement time depends
on the commands only; see :func:`fittsbench.sim.replay.kinematic_supported`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from fittsbench.config.scenario import SHIPPED_DIR, Scenario, load_scenario
from fittsbench.core.errors import DataError, ScenarioError
from fittsbench.core.fitts import ring_label

#: Bars of the synthetic-operator issue.
BAR_GAMMA0_PCT = 5.0
BAR_EQUAL_ID_PCT = 5.0
BAR_HELD_OUT_MAPE_PCT = 15.0
BAR_B3_REL = 0.5
BAR_SLOPE_SPREAD_REL = 0.3


@dataclass
class ValidationResult:
    """What ``validate`` measured.

    Attributes:
        cells: one row per (ring, gamma): real and simulated mean and SD over participants [s],
            the error [%] and whether the cell is held out.
        coefficients: ``{"real": {...}, "simulated": {...}}`` adapted-Fitts estimates.
        slope_sd: ``{"real": sd, "simulated": sd}`` of per-participant gamma = 0 slopes [s/bit].
        bars: name -> {value, limit, pass, text}.
        n_failed: simulated trials that failed.
        note: engine, population and first-movement rule used.
        real_means: per-participant cell means of the real data [s].
        sim_means: per-participant cell means of the simulation [s].
        files: files written (by :func:`fittsbench.pipelines.validate`).
    """

    cells: pd.DataFrame
    coefficients: dict[str, dict[str, float | None]]
    slope_sd: dict[str, float]
    bars: dict[str, dict[str, Any]]
    n_failed: int
    note: str
    real_means: pd.DataFrame = field(default_factory=pd.DataFrame)
    sim_means: pd.DataFrame = field(default_factory=pd.DataFrame)
    files: list[Path] = field(default_factory=list)
    #: per (gamma, ring): movement-time shape, real beside simulated (skewness, long movements,
    #: within-participant CV, SDs between and within participants).
    shape: pd.DataFrame = field(default_factory=pd.DataFrame)
    #: per (gamma, ring): kinematics of the human command, real (the study's raw logs) beside
    #: simulated (see :mod:`fittsbench.analysis.kinematics`); empty without raw logs.
    kinematics: pd.DataFrame = field(default_factory=pd.DataFrame)
    seed: int = 0

    def table_text(self) -> str:
        """The cell table and the bars as plain text."""
        lines = [
            f"{'ring':<12} {'ID':>5} {'gamma':>5}  {'real MT':>8} {'SD':>6}  {'sim MT':>8} {'SD':>6}  {'err %':>6}",
        ]
        for r in self.cells.itertuples():
            mark = "  held out" if r.held_out else ""
            lines.append(
                f"{r.ring:<12} {r.id_bits:5.2f} {r.gamma:5.1f}  {r.real_mean_s:8.3f} {r.real_sd_s:6.3f}  "
                f"{r.sim_mean_s:8.3f} {r.sim_sd_s:6.3f}  {r.error_pct:+6.1f}{mark}"
            )
        if not self.kinematics.empty:
            lines += ["", "kinematics of the human command (real / simulated):"]
            for r in self.kinematics.itertuples():
                lines.append(
                    f"{r.ring:<12} gamma {r.gamma:3.1f}  peaks {r.n_peaks_real:4.2f}/{r.n_peaks_sim:4.2f}  "
                    f"single {r.single_peak_real:4.2f}/{r.single_peak_sim:4.2f}  peak speed "
                    f"{r.peak_speed_mps_real:5.3f}/{r.peak_speed_mps_sim:5.3f} m/s  t-peak "
                    f"{r.time_to_peak_frac_real:4.2f}/{r.time_to_peak_frac_sim:4.2f}  path "
                    f"{r.path_ratio_real:4.2f}/{r.path_ratio_sim:4.2f}  start "
                    f"{r.time_to_start_s_real:4.2f}/{r.time_to_start_s_sim:4.2f} s  reach speed "
                    f"{r.reach_speed_frac_real:4.2f}/{r.reach_speed_frac_sim:4.2f}"
                )
        if not self.shape.empty:
            lines += ["", "movement-time shape (real / simulated):"]
            for r in self.shape.itertuples():
                lines.append(
                    f"{r.ring:<12} gamma {r.gamma:3.1f}  skew {r.skewness_real:5.2f}/{r.skewness_sim:5.2f}  "
                    f">2x median {r.over_2x_median_real:5.3f}/{r.over_2x_median_sim:5.3f}  CV "
                    f"{r.cv_within_real:4.2f}/{r.cv_within_sim:4.2f}  SD between "
                    f"{r.sd_between_s_real:5.3f}/{r.sd_between_s_sim:5.3f} s  within "
                    f"{r.sd_within_s_real:5.3f}/{r.sd_within_s_sim:5.3f} s"
                )
        lines.append("")
        for name, b in self.bars.items():
            lines.append(f"{'PASS' if b['pass'] else 'FAIL'}  {name}: {b['text']}")
        return "\n".join(lines)


def _cell_means(reaches: pd.DataFrame) -> pd.DataFrame:
    """Per participant x ring x gamma mean MT."""
    return (
        reaches.groupby(["participant", "ring", "gamma"], sort=True)
        .agg(id_bits=("id_bits", "first"), mt_s=("mt_s", "mean"))
        .reset_index()
    )


def _slopes(means: pd.DataFrame) -> np.ndarray:
    out = []
    for _, d in means[np.isclose(means["gamma"], 0.0)].groupby("participant"):
        if d["id_bits"].nunique() >= 2:
            out.append(np.polyfit(d["id_bits"].to_numpy(float), d["mt_s"].to_numpy(float), 1)[0])
    return np.array(out)


def _coefficients(means: pd.DataFrame) -> dict[str, float | None]:
    from fittsbench.analysis.scoring.adapted_fitts import fit_adapted_fitts

    fit = fit_adapted_fitts(means.assign(arbiter="x"))
    return {k: (v.estimate if v is not None else None) for k, v in fit.coefficients.items()}


class _Movements:
    """The scored movements of a simulation as its trials end (and their kinematics)."""

    def __init__(
        self,
        scenario: Scenario,
        first_movement: str,
        total: int,
        progress: Callable[[int, int], None] | None,
        kinematics: list[pd.DataFrame] | None,
    ) -> None:
        from fittsbench.sim.task import build_rings

        self.scenario, self.first_movement, self.total = scenario, first_movement, total
        self.progress, self.kinematics = progress, kinematics
        self.rings = build_rings(scenario.task, scenario.ring, scenario.autonomy.duration_s)
        self.rows: list[dict[str, Any]] = []
        self.failed = 0
        self.done = 0

    def log(self, spec: Any, t: Any, target: Any, a: Any, b: Any) -> None:
        """A trial's per-movement kinematics of the human command, when they are kept."""
        from fittsbench.analysis.kinematics import movement_kinematics

        if self.kinematics is None:
            return
        kin = movement_kinematics(t, target, a, b)
        ring = self.rings[spec.ring_index]
        self.kinematics.append(
            kin.assign(
                participant=spec.participant,
                ring=ring.label,
                gamma=self.scenario.autonomy.levels[spec.gamma_index],
            )
        )

    def trial(self, spec: Any, times: list[float], ok: bool) -> None:
        """A trial's movement times (none kept from a failed trial)."""
        self.done += 1
        if self.progress:
            self.progress(self.done, self.total)
        if not ok:
            self.failed += 1
            return
        ring = self.rings[spec.ring_index]
        gamma = self.scenario.autonomy.levels[spec.gamma_index]
        for m, t in enumerate(times, start=1):
            if m == 1 and self.first_movement == "exclude":
                continue
            self.rows.append(
                {
                    "participant": spec.participant,
                    "ring": ring.label,
                    "gamma": gamma,
                    "id_bits": ring.id_bits,
                    "radius_m": ring.radius_m,
                    "width_m": ring.width_m,
                    "movement": m,
                    "mt_s": t,
                }
            )


def _simulate_kinematic(scenario: Scenario, specs: list[Any], out: _Movements) -> None:
    """Every trial in lock step, arm-free (bit for bit kinematic_trial / kinematic_log, one by
    one)."""
    from fittsbench.runner.executor import trial_rng
    from fittsbench.sim.replay import KinematicSetup, ReplayTrial, kinematic_supported, replay_many
    from fittsbench.sim.trial import make_human

    why = kinematic_supported(scenario)
    if why:
        raise ScenarioError(f"--engine kinematic: {why}; use --engine mujoco")
    setup = KinematicSetup.from_scenario(scenario)
    replays = replay_many(
        lambda: make_human(scenario),
        [
            ReplayTrial(
                dict(spec.params),
                out.rings[spec.ring_index],
                scenario.autonomy.levels[spec.gamma_index],
                trial_rng(scenario, spec),
            )
            for spec in specs
        ],
        setup,
        scenario.rates.log_hz if out.kinematics is not None else None,
    )
    for spec, (res, log) in zip(specs, replays, strict=True):
        if log is not None and res.completed:
            out.log(spec, log[:, 0], log[:, 1], log[:, 2], log[:, 3])
        out.trial(spec, res.times_s, res.completed)


def simulate(
    scenario: Scenario,
    engine: str = "mujoco",
    jobs: int = 1,
    first_movement: str = "exclude",
    progress: Callable[[int, int], None] | None = None,
    kinematics: list[pd.DataFrame] | None = None,
) -> tuple[pd.DataFrame, int]:
    """Run every trial of ``scenario``; return its scored movements and the failures.

    When ``kinematics`` is a list, each trial's per-movement kinematics of the human command
    (labelled with participant, ring and gamma) are appended to it.

    Returns:
        ``(reaches, n_failed)``: one row per kept movement with ``participant, ring, gamma,
        id_bits, mt_s`` (the first movement dropped when ``first_movement`` is ``exclude``).
    """
    from fittsbench.runner.executor import ExecutorOptions, expand_trials, preflight, run_trials

    specs = expand_trials(scenario)
    out = _Movements(scenario, first_movement, len(specs), progress, kinematics)
    if engine == "kinematic":
        _simulate_kinematic(scenario, specs, out)
    elif engine == "mujoco":
        preflight(scenario)

        def on_result(res: Any) -> None:
            ok = res.status == "ok"
            out.trial(res.spec, [r.mt_s for r in res.reaches], ok)
            if ok:
                tr = res.trajectory
                out.log(res.spec, tr["t_s"], tr["target"], tr["uh_y"], tr["uh_z"])

        run_trials(scenario, specs, ExecutorOptions(jobs=jobs), on_result)
    else:
        raise ScenarioError(f"--engine: {engine!r} is not valid; valid: mujoco, kinematic")
    return pd.DataFrame(out.rows), out.failed


def with_population(
    scenario: Scenario,
    params: Path | None,
    participants: int | None,
    sampling: str | None = None,
) -> Scenario:
    """``scenario`` with its operator population replaced by a calibrated file (and, when
    given, its number of participants and how they are drawn)."""
    human = scenario.human.model_copy()
    if params is not None:
        params = Path(params)
        try:
            loaded = yaml.safe_load(params.read_text(encoding="utf-8")) or {}
        except (OSError, yaml.YAMLError) as err:
            raise ScenarioError(f"--params: cannot read {params}: {err}") from None
        if not isinstance(loaded, dict) or not isinstance(loaded.get("parameters"), dict):
            raise ScenarioError(f"--params: {params} must map 'parameters' to a mapping")
        model = loaded.get("model")
        update: dict[str, Any] = {"population": str(params.resolve())}
        if isinstance(model, str) and model:
            update["name"] = model
            update["params"] = {}
        human = human.model_copy(update=update)
    if participants is not None:
        if participants < 1:
            raise ScenarioError(f"--participants: {participants} is not valid; valid: 1 or more")
        human = human.model_copy(update={"participants": participants})
    if sampling is not None:
        if sampling not in ("random", "stratified"):
            raise ScenarioError(f"--sampling: {sampling!r} is not valid; valid: random, stratified")
        human = human.model_copy(update={"sampling": sampling})
    return scenario.model_copy(update={"human": human})


def _real_movements(
    data: Path | str, column_map: Any, units: Any, scenario_first: str
) -> tuple[pd.DataFrame, Any, str]:
    """The real movements (first movements excluded as the data or the scenario say), the
    table's reading and the first-movement rule used."""
    from fittsbench.analysis.scoring.study_data import load_table

    real_rows, info = load_table(data, column_map, units=units)
    first = info.first_movement or scenario_first
    if info.first_movement is None and first == "exclude" and "excluded" in real_rows.columns:
        real_rows = real_rows[~real_rows["excluded"].fillna(False).astype(bool)]
    real_rows = real_rows.assign(
        gamma=real_rows["gamma"].astype(float).round(6), ring=real_rows["ring"].astype(str)
    )
    return real_rows, info, first


def _slope_sd(means: pd.DataFrame) -> float:
    """The between-participant SD of the MT-ID slopes."""
    slopes = _slopes(means)
    return float(np.std(slopes, ddof=1)) if len(slopes) > 1 else math.nan


def _simulated(
    sc: Scenario,
    engine: str,
    jobs: int,
    first: str,
    progress: Callable[[int, int], None] | None,
    logs: Path,
) -> tuple[pd.DataFrame, int, list[pd.DataFrame] | None]:
    """The simulated movements, the failed trials, and the simulated kinematics (only where
    there are real ones, ``logs``, to set them beside)."""
    sim_kin: list[pd.DataFrame] | None = [] if logs.is_dir() else None
    sim_rows, n_failed = simulate(sc, engine, jobs, first, progress, sim_kin)
    if sim_rows.empty:
        raise DataError("the simulation produced no movements (every trial failed)")
    sim_rows["gamma"] = sim_rows["gamma"].astype(float).round(6)
    return sim_rows, n_failed, sim_kin


def _gamma0_only(sc: Scenario, real_rows: pd.DataFrame) -> tuple[Scenario, pd.DataFrame]:
    """The scenario and the real movements cut to gamma = 0 (``--no-held-out``)."""
    levels = sc.autonomy.levels
    if not any(math.isclose(g, 0.0) for g in levels):
        raise ScenarioError(
            f"--no-held-out: scenario {sc.name} has no gamma = 0 level (levels {levels})"
        )
    autonomy = sc.autonomy.model_copy(update={"levels": [0.0]})
    sc = sc.model_copy(update={"autonomy": autonomy})
    return sc, real_rows[np.isclose(real_rows["gamma"], 0.0)]


def _validation_cells(
    real_m: pd.DataFrame, sim_m: pd.DataFrame, data: Path | str, name: str
) -> pd.DataFrame:
    """Per (ring, gamma) cell: the real and simulated mean and SD of the participants' means,
    the relative error, and whether the cell is held out (gamma > 0)."""

    def cell_stats(m: pd.DataFrame, tag: str) -> pd.DataFrame:
        g = m.groupby(["ring", "gamma"]).agg(
            id_bits=("id_bits", "first"), mean=("mt_s", "mean"), sd=("mt_s", "std")
        )
        return g.rename(
            columns={"mean": f"{tag}_mean_s", "sd": f"{tag}_sd_s", "id_bits": f"{tag}_id"}
        )

    cells = cell_stats(real_m, "real").join(cell_stats(sim_m, "sim"), how="inner").reset_index()
    if cells.empty:
        raise DataError(
            f"{data}: no (ring, gamma) cell in common with scenario {name}; real rings "
            f"{sorted(real_m['ring'].unique())}, simulated {sorted(sim_m['ring'].unique())}"
        )
    cells["id_bits"] = cells["sim_id"]
    cells["error_pct"] = 100.0 * (cells["sim_mean_s"] / cells["real_mean_s"] - 1.0)
    cells["held_out"] = ~np.isclose(cells["gamma"], 0.0)
    cells = cells.sort_values(["gamma", "id_bits", "ring"]).reset_index(drop=True)
    columns = ["ring", "id_bits", "gamma", "real_mean_s", "real_sd_s", "sim_mean_s", "sim_sd_s"]
    return cells[[*columns, "error_pct", "held_out"]]


def _kinematics_table(sim_kin: list[pd.DataFrame], logs: Path, first: str) -> pd.DataFrame:
    """Per (gamma, ring): the human command's kinematics, real beside simulated."""
    from fittsbench.analysis.kinematics import summarize

    keys = ["gamma", "ring"]
    real_kin = _real_kinematics(str(logs.resolve()))
    sim_all = pd.concat(sim_kin, ignore_index=True)
    if first == "exclude":
        real_kin = real_kin[real_kin["movement"] > 1]
        sim_all = sim_all[sim_all["movement"] > 1]
    return summarize(real_kin, keys).merge(
        summarize(sim_all, keys), on=keys, suffixes=("_real", "_sim")
    )


def validate(
    data: Path | str,
    scenario_path: Path | str | None = None,
    *,
    params: Path | str | None = None,
    participants: int | None = None,
    engine: str = "mujoco",
    jobs: int = 1,
    progress: Callable[[int, int], None] | None = None,
    seed: int | None = None,
    raw_logs: Path | str | None = None,
    column_map: Any = None,
    units: Any = None,
    held_out: bool = True,
    sampling: str | None = None,
) -> ValidationResult:
    """Simulate the scenario with the population and compare it with the real data.

    Besides the cells and coefficients it compares the movement-time distribution's shape per
    cell and, where the study's ``raw_logs/`` are found (``raw_logs``, or a ``raw_logs`` folder
    beside ``data``), the kinematics of the human command per cell.

    Args:
        data: real movements (any table ``fittsbench score`` reads: the study's ``all_times/``
            or ``all_data.csv``, a reaches table).
        scenario_path: the scenario (default: the shipped study replica).
        params: a population YAML from ``fittsbench calibrate`` (default: the scenario's).
        participants: override the number of synthetic participants.
        engine: ``mujoco`` or ``kinematic``.
        jobs: worker processes for the mujoco engine.
        progress: optional callable ``progress(done, total)``.
        seed: the scenario's seed replaced (default: the scenario's own).
        raw_logs: the study's raw logs for the kinematics (default: beside ``data``).
        column_map, units: the column mapping and units of ``fittsbench score``.
        sampling: how the participants are drawn (``random``, ``stratified``; default the
            scenario's).
        held_out: ``False`` simulates and compares the gamma = 0 cells only, so that a model
            can be developed without reading its held-out test: the gamma > 0 cells are
            neither simulated nor read. With gamma = 0 the scenario's first level (as in the
            study replica) the gamma = 0 figures are those of the full validation.

    Raises:
        DataError: unusable data; ScenarioError: bad scenario or options.
    """
    from fittsbench.analysis.kinematics import movement_time_shape

    sc = load_scenario(scenario_path if scenario_path is not None else SHIPPED_DIR / "pan2025.yaml")
    sc = with_population(sc, Path(params) if params is not None else None, participants, sampling)
    real_rows, info, first = _real_movements(data, column_map, units, sc.task.first_movement)
    if not held_out:
        sc, real_rows = _gamma0_only(sc, real_rows)
    if seed is not None:
        if seed < 0:
            raise ScenarioError(f"--seed: {seed} is not valid; valid: 0 or more")
        sc = sc.model_copy(update={"seed": int(seed)})
    logs = Path(raw_logs) if raw_logs is not None else Path(data).parent / "raw_logs"
    sim_rows, n_failed, sim_kin = _simulated(sc, engine, jobs, first, progress, logs)
    real_m = _cell_means(real_rows)
    sim_m = _cell_means(sim_rows)
    cells = _validation_cells(real_m, sim_m, data, sc.name)

    coefficients = {"real": _coefficients(real_m), "simulated": _coefficients(sim_m)}
    slope_sd = {"real": _slope_sd(real_m), "simulated": _slope_sd(sim_m)}
    keys = ["gamma", "ring"]
    shape = movement_time_shape(real_rows, keys).merge(
        movement_time_shape(sim_rows, keys), on=keys, suffixes=("_real", "_sim")
    )
    kin_table = _kinematics_table(sim_kin, logs, first) if sim_kin else pd.DataFrame()
    bars = _bars(cells, sim_m, coefficients, slope_sd)
    bars.update(_shape_bars(shape, kin_table))
    note = (
        f"engine {engine}; operator {sc.human.name}, {sc.human.participants} participants "
        f"({sc.human.sampling} sampling), "
        f"population {sc.human.population or 'model defaults'}; real data {info.path} "
        f"({info.note}); first movement: {first}"
    )
    return ValidationResult(
        cells, coefficients, slope_sd, bars, n_failed, note, real_m, sim_m,
        shape=shape, kinematics=kin_table, seed=sc.seed,
    )  # fmt: skip


@functools.lru_cache(maxsize=4)
def _real_kinematics(logs: str) -> pd.DataFrame:
    """The study's raw-log kinematics labelled with ring labels, read once per folder (a
    ``--seeds`` validation compares every seed with the same real movements). Callers filter,
    never modify it."""
    from fittsbench.analysis.kinematics import study_raw_kinematics

    kin = study_raw_kinematics(logs)
    return kin.assign(
        ring=[ring_label(r, w) for r, w in zip(kin["radius_m"], kin["width_m"], strict=True)]
    )


#: Kinematic figures of the gamma = 0 movements that must be within this fraction of the real.
BAR_KINEMATICS_REL = 0.2
#: Skewness of movement times that three of four gamma = 0 rings must reach.
BAR_SKEWNESS = 1.0


def _shape_bars(shape: pd.DataFrame, kin: pd.DataFrame) -> dict[str, dict[str, Any]]:
    """Bars on the gamma = 0 movement-time shape and kinematics."""
    bars: dict[str, dict[str, Any]] = {}
    g0 = shape[np.isclose(shape["gamma"], 0.0)]
    if len(g0):
        n_ok = int((g0["skewness_sim"] >= BAR_SKEWNESS).sum())
        need = math.ceil(0.75 * len(g0))
        bars["gamma0_skewness"] = {
            "value": float(g0["skewness_sim"].median()),
            "limit": BAR_SKEWNESS,
            "pass": n_ok >= need,
            "text": f"movement-time skewness >= {BAR_SKEWNESS:g} in {n_ok} of {len(g0)} gamma = 0 rings "
            f"(bar {need}; real {', '.join(f'{v:.2f}' for v in g0['skewness_real'])}; "
            f"simulated {', '.join(f'{v:.2f}' for v in g0['skewness_sim'])})",
        }
    k0 = kin[np.isclose(kin["gamma"], 0.0)] if not kin.empty else kin
    if len(k0):
        for measure in ("n_peaks", "single_peak", "peak_speed_mps"):
            w_real = np.average(k0[f"{measure}_real"], weights=k0["movements_real"])
            w_sim = np.average(k0[f"{measure}_sim"], weights=k0["movements_sim"])
            rel = w_sim / w_real - 1.0 if w_real else math.inf
            bars[f"gamma0_{measure}"] = {
                "value": float(w_sim),
                "limit": BAR_KINEMATICS_REL,
                "pass": abs(rel) <= BAR_KINEMATICS_REL,
                "text": f"gamma = 0 {measure} simulated {w_sim:.3f} vs real {w_real:.3f} "
                f"({100 * rel:+.0f} %; bar +/-{100 * BAR_KINEMATICS_REL:g} %)",
            }
    return bars


@dataclass
class SeedsResult:
    """``validate`` over several seeds: each seed's result and the distribution of every bar.

    Attributes:
        runs: one :class:`ValidationResult` per seed.
        bars: name -> {median, min, max, pass_fraction, passes, seeds}.
        cells: per (ring, gamma): the error's mean, median, min and max over seeds [%].
    """

    runs: list[ValidationResult]
    bars: dict[str, dict[str, float]]
    cells: pd.DataFrame

    def table_text(self) -> str:
        lines = [
            f"{len(self.runs)} seeds: {', '.join(str(r.seed) for r in self.runs)}",
            "",
            f"{'ring':<12} {'gamma':>5}  {'mean err %':>10} {'median':>7} {'min':>7} {'max':>7}",
        ]
        for r in self.cells.itertuples():
            lines.append(
                f"{r.ring:<12} {r.gamma:5.1f}  {r.mean_pct:+10.1f} {r.median_pct:+7.1f} "
                f"{r.min_pct:+7.1f} {r.max_pct:+7.1f}{'  held out' if r.held_out else ''}"
            )
        lines.append("")
        for name, b in self.bars.items():
            lines.append(
                f"{name}: passes in {b['passes']:.0f} of {b['seeds']:.0f} seeds "
                f"({100 * b['pass_fraction']:.0f} %); value median {b['median']:.4g}, "
                f"range {b['min']:.4g} to {b['max']:.4g}"
            )
            if "perfect_model_pass_fraction" in b:
                p = b["perfect_model_pass_fraction"]
                lines.append(
                    f"  a perfect model, random cohorts of {b['perfect_model_participants']:.0f} "
                    f"drawn from the real participants, passes it in {100 * p:.0f} % of seeds "
                    f"(expected {p * b['seeds']:.1f} of {b['seeds']:.0f})"
                )
        return "\n".join(lines)


def perfect_model_pass_rate(
    real_means: pd.DataFrame,
    n_participants: int,
    limit_pct: float | None = None,
    draws: int = 4000,
    seed: int = 0,
) -> float:
    """How often a model that *is* the real population passes the gamma = 0 cells bar with a
    random cohort: ``n_participants`` participants drawn with replacement from the real ones
    (their per-participant gamma = 0 cell means, ``real_means`` as in
    :attr:`ValidationResult.real_means`), every cell's cohort mean within ``limit_pct`` (default
    the bar's) of the real cohort's; the fraction of ``draws`` cohorts that pass. The ceiling of
    that bar's pass fraction for random cohorts of that size (stratified cohorts are not random
    draws). NaN without complete gamma = 0 participants."""
    limit = BAR_GAMMA0_PCT if limit_pct is None else limit_pct
    g0 = real_means[np.isclose(real_means["gamma"].astype(float), 0.0)]
    wide = g0.pivot_table(index="participant", columns="ring", values="mt_s").dropna()
    if wide.empty or n_participants < 1:
        return math.nan
    x = wide.to_numpy(float)
    real = x.mean(axis=0)
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, len(x), size=(draws, n_participants))
    cohort = x[idx].mean(axis=1)  # (draws, cells)
    within = np.abs(cohort / real - 1.0) * 100.0 <= limit
    return float(within.all(axis=1).mean())


def validate_seeds(
    data: Path | str, scenario_path: Path | str | None = None, *, seeds: list[int], **options: Any
) -> SeedsResult:
    """:func:`validate` at every seed of ``seeds``, with the distribution of each figure."""
    if not seeds:
        raise ScenarioError("--seeds: give at least 1 seed")
    runs = [validate(data, scenario_path, seed=s, **options) for s in seeds]
    bars: dict[str, dict[str, float]] = {}
    for name in runs[0].bars:
        vals = [r.bars[name]["value"] for r in runs if name in r.bars]
        passes = [bool(r.bars[name]["pass"]) for r in runs if name in r.bars]
        bars[name] = {
            "median": float(np.median(vals)),
            "min": float(np.min(vals)),
            "max": float(np.max(vals)),
            "passes": float(sum(passes)),
            "seeds": float(len(passes)),
            "pass_fraction": float(np.mean(passes)),
        }
    if "gamma0_cells" in bars and not runs[0].sim_means.empty:
        n_sim = int(runs[0].sim_means["participant"].nunique())
        bars["gamma0_cells"]["perfect_model_participants"] = float(n_sim)
        bars["gamma0_cells"]["perfect_model_pass_fraction"] = perfect_model_pass_rate(
            runs[0].real_means, n_sim
        )
    allc = pd.concat([r.cells.assign(seed=r.seed) for r in runs], ignore_index=True)
    cells = (
        allc.groupby(["ring", "gamma", "held_out"], sort=False)["error_pct"]
        .agg(mean_pct="mean", median_pct="median", min_pct="min", max_pct="max")
        .reset_index()
    )
    mean_abs = allc.groupby(["ring", "gamma"])["error_pct"].apply(lambda e: float(e.abs().mean()))
    cells["mean_abs_pct"] = [
        mean_abs[(r, g)] for r, g in zip(cells["ring"], cells["gamma"], strict=True)
    ]
    return SeedsResult(runs, bars, cells)


def _bars(
    cells: pd.DataFrame,
    sim_m: pd.DataFrame,
    coef: dict[str, dict[str, float | None]],
    slope_sd: dict[str, float],
) -> dict[str, dict[str, Any]]:
    bars: dict[str, dict[str, Any]] = {}
    g0 = cells[~cells["held_out"]]
    if len(g0):
        worst = float(g0["error_pct"].abs().max())
        bars["gamma0_cells"] = {
            "value": worst,
            "limit": BAR_GAMMA0_PCT,
            "pass": worst <= BAR_GAMMA0_PCT,
            "text": f"largest |error| of the gamma = 0 cells {worst:.1f} % (bar {BAR_GAMMA0_PCT:g} %)",
        }
        ids = g0.groupby(g0["id_bits"].round(3))
        diffs = [
            abs(d["sim_mean_s"].iloc[0] / d["sim_mean_s"].iloc[1] - 1) * 100
            for _, d in ids
            if len(d) == 2
        ]
        if diffs:
            v = float(max(diffs))
            bars["equal_id_rings"] = {
                "value": v,
                "limit": BAR_EQUAL_ID_PCT,
                "pass": v <= BAR_EQUAL_ID_PCT,
                "text": f"simulated gamma = 0 rings of equal ID differ by {v:.1f} % (bar {BAR_EQUAL_ID_PCT:g} %)",
            }
    held = cells[cells["held_out"]]
    if len(held):
        mape = float(held["error_pct"].abs().mean())
        bars["held_out_mape"] = {
            "value": mape,
            "limit": BAR_HELD_OUT_MAPE_PCT,
            "pass": mape <= BAR_HELD_OUT_MAPE_PCT,
            "text": f"MAPE of the held-out gamma > 0 cells {mape:.1f} % (bar {BAR_HELD_OUT_MAPE_PCT:g} %, aim 10 %)",
        }
    b3r, b3s = coef["real"].get("b3"), coef["simulated"].get("b3")
    if b3r is not None and b3s is not None:
        rel = b3s / b3r - 1.0 if b3r else math.inf
        ok = b3s < 0 and abs(rel) <= BAR_B3_REL
        bars["b3_interaction"] = {
            "value": b3s,
            "limit": BAR_B3_REL,
            "pass": bool(ok),
            "text": f"b3 simulated {b3s:+.3f} vs real {b3r:+.3f} s/bit ({100 * rel:+.0f} %; bar: negative, within +/-{100 * BAR_B3_REL:g} %)",
        }
    sr, ss = slope_sd["real"], slope_sd["simulated"]
    if math.isfinite(sr) and math.isfinite(ss) and sr > 0:
        rel = ss / sr - 1.0
        bars["slope_spread"] = {
            "value": ss,
            "limit": BAR_SLOPE_SPREAD_REL,
            "pass": abs(rel) <= BAR_SLOPE_SPREAD_REL,
            "text": f"SD of per-participant gamma = 0 slopes simulated {ss:.3f} vs real {sr:.3f} s/bit ({100 * rel:+.0f} %; bar +/-{100 * BAR_SLOPE_SPREAD_REL:g} %)",
        }
    return bars
