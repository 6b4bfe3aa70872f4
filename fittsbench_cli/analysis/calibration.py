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
   Over a grid of the model's two *calibration parameters* (``calibration_parameters`` on the
   class: the ones that set the intercept and the slope of its Fitts line; every other
   parameter held at its population mean), it simulates every ring with common random numbers
   and fits each ring's mean MT with a cubic surface.
3. **Random effects.** Each real participant's four ring means are inverted through the
   surfaces (bounded least squares) into that participant's parameters. Their spread contains
   the trial-to-trial noise of seven movements per cell; the same inversion applied to
   simulated clones of one average participant measures that noise, and its covariance is
   subtracted (a method-of-moments deconvolution) so that a simulated population, which adds
   its own trial noise, shows the real between-participant spread.
4. The population (means, SDs, bounds and the correlation of the two parameters) is written as
   a YAML file that a scenario's ``human.population`` reads.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml
from fittsbench.config.scenario import SHIPPED_DIR, Scenario, load_scenario
from fittsbench.core.errors import DataError, PluginError, ScenarioError
from fittsbench.human_models import HUMAN_MODELS
from fittsbench.plugin import HumanModel, RingGeometry
from fittsbench.sim.replay import (
    KinematicSetup,
    ReplayResult,
    kinematic_supported,
    kinematic_trial,
)
from fittsbench.sim.task import build_rings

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
    path: Path | str, scenario: Scenario | None = None, first_movement: str = "exclude"
) -> tuple[pd.DataFrame, str]:
    """Each participant's mean movement time per ring, from the gamma = 0 rows only.

    Args:
        path: the study's ``all_times/`` (or one ``partN_all_times.csv``), ``all_data.csv``,
            ``linreg_params.csv``, or a fittsbench reaches table or result folder.
        scenario: gives the rings' IDs for ``linreg_params.csv`` (default: the study replica).
        first_movement: for reaches tables that flag first movements, ``exclude`` drops them.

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
    table, info = load_table(path)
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
    cells = (
        table.groupby(["participant", "ring"], sort=True)
        .agg(
            radius_m=("radius_m", "first"),
            width_m=("width_m", "first"),
            id_bits=("id_bits", "first"),
            mt_s=("mt_s", "mean"),
        )
        .reset_index()
    )
    note = f"{info.note}; gamma = 0 rows only ({len(table)} rows, {cells['participant'].nunique()} participants)"
    return cells[list(CELL_COLUMNS)], note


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
    """The scenario's rings that the data has, matched by (R, W); else by ID."""
    rings = build_rings(scenario.task, scenario.ring, scenario.autonomy.duration_s)
    out = []
    for label, grp in cells.groupby("ring", sort=True):
        r, w, idb = (grp[c].iloc[0] for c in ("radius_m", "width_m", "id_bits"))
        match = (
            [
                g
                for g in rings
                if math.isclose(g.radius_m, r, rel_tol=1e-3)
                and math.isclose(g.width_m, w, rel_tol=1e-3)
            ]
            if pd.notna(r)
            else []
        )
        if not match:
            match = [g for g in rings if math.isclose(g.id_bits, float(idb), abs_tol=5e-3)]
        if not match:
            raise DataError(
                f"ring {label} (R = {r}, W = {w}, ID = {idb}) of the data is not a ring of scenario "
                f"{scenario.name}; valid: {[g.label for g in rings]}"
            )
        out.append(match[0])
    return out


# --- the fit -------------------------------------------------------------------------------


@dataclass
class CalibrationResult:
    """A calibrated population and how well it fits.

    Attributes:
        model: registered model name.
        parameters: name -> {mean, sd, lower, upper} (the population).
        correlations: ``"a,b"`` -> rho.
        per_participant: each real participant's inverted calibration parameters.
        surface_rmse_s: RMS residual of the cubic surfaces over the grid [s].
        fit_rmse_s: RMS residual of the participants' four ring means after inversion [s].
        noise_sd: SD of each calibration parameter due to trial noise alone.
        note: where the data came from.
    """

    model: str
    parameters: dict[str, dict[str, float]]
    correlations: dict[str, float]
    per_participant: pd.DataFrame
    surface_rmse_s: float
    fit_rmse_s: float
    noise_sd: dict[str, float]
    note: str
    rings: list[str] = field(default_factory=list)

    def to_yaml(self) -> str:
        """The population file a scenario's ``human.population`` reads."""
        payload: dict[str, Any] = {
            "model": self.model,
            "calibration": {
                "source": self.note,
                "rings": self.rings,
                "participants": int(len(self.per_participant)),
                "surface_rmse_s": round(self.surface_rmse_s, 4),
                "fit_rmse_s": round(self.fit_rmse_s, 4),
                "trial_noise_sd": {k: round(v, 4) for k, v in self.noise_sd.items()},
            },
            "parameters": {
                k: {kk: round(float(vv), 5) for kk, vv in v.items()}
                for k, v in self.parameters.items()
            },
            "correlations": {k: round(float(v), 4) for k, v in self.correlations.items()},
        }
        header = (
            f"# Population of the {self.model} operator, calibrated by `fittsbench calibrate` on\n"
            "# gamma = 0 movements only. Read by a scenario's `human.population`.\n"
        )
        return header + yaml.safe_dump(payload, sort_keys=False)


def _features(p: np.ndarray) -> np.ndarray:
    """Cubic design in two (normalised) parameters."""
    x, y = p[..., 0], p[..., 1]
    return np.stack(
        [np.ones_like(x), x, y, x * x, x * y, y * y, x**3, x * x * y, x * y * y, y**3], axis=-1
    )


@dataclass(frozen=True)
class _Surface:
    lo: np.ndarray
    hi: np.ndarray
    coef: np.ndarray  # (10, n_rings)

    def norm(self, p: np.ndarray) -> np.ndarray:
        return (p - self.lo) / (self.hi - self.lo)

    def predict(self, p: np.ndarray) -> np.ndarray:
        return _features(self.norm(np.asarray(p, dtype=float))) @ self.coef

    def invert(self, y: np.ndarray, start: np.ndarray) -> np.ndarray:
        from scipy.optimize import least_squares

        ok = np.isfinite(y)
        res = least_squares(lambda p: (self.predict(p) - y)[ok], start, bounds=(self.lo, self.hi))
        return res.x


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


def _grid_bounds(cls: type[HumanModel], names: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    ranges = getattr(cls, "calibration_ranges", {})
    lo, hi = [], []
    for n in names:
        if n in ranges:
            a, b = ranges[n]
        else:
            mean, sd, lower, upper = cls.population_defaults[n]
            a, b = max(lower, mean - 3 * sd), min(upper, mean + 3 * sd)
        lo.append(a)
        hi.append(b)
    return np.array(lo, float), np.array(hi, float)


def simulate_cell_means(
    cls: type[HumanModel],
    params: dict[str, float],
    rings: Sequence[RingGeometry],
    gamma: float,
    seeds: Sequence[int],
    setup: KinematicSetup,
    first_movement: str = "exclude",
) -> np.ndarray:
    """Mean scored MT per ring over one trial per seed (kinematic replay) [s]."""
    human = cls()
    out = np.empty(len(rings))
    for j, ring in enumerate(rings):
        vals = []
        for s in seeds:
            times = kinematic_trial(
                human, params, ring, gamma, np.random.default_rng(s), setup
            ).times_s
            kept = times[1:] if first_movement == "exclude" else times
            vals.extend(kept)
        out[j] = float(np.mean(vals)) if vals else math.nan
    return out


def calibrate(
    data: Path | str,
    model: str,
    *,
    grid: int = 5,
    trials_per_point: int = 4,
    clones: int = 16,
    seed: int = 0,
    first_movement: str = "exclude",
    scenario: Scenario | None = None,
    refine: int = 2,
    refine_participants: int = 48,
    progress: Any = None,
) -> CalibrationResult:
    """Fit ``model``'s population to the gamma = 0 movements of ``data``.

    Args:
        data: see :func:`load_gamma0_cells`.
        model: a registered operator declaring ``calibration_parameters``.
        grid: grid points per calibration parameter (at least 3).
        trials_per_point: simulated trials per ring and grid point (common random numbers).
        clones: simulated copies of the average participant that measure the trial noise.
        seed: seed of the simulations.
        first_movement: the rule for reaches tables that flag first movements.
        scenario: rings, device and rates to replay (default: the study replica).
        refine: moment-matching iterations of the population means.
        refine_participants: simulated participants per moment-matching iteration.
        progress: optional callable ``progress(done, total)``.

    Returns:
        A :class:`CalibrationResult`.

    Raises:
        DataError: for unusable data; ScenarioError: for an unknown model or bad options.
    """
    if grid < 3:
        raise ScenarioError(f"--grid: {grid} is too small; valid: 3 or more points per parameter")
    if trials_per_point < 1 or clones < 2:
        raise ScenarioError("--trials must be >= 1 and the clones >= 2")
    cls = model_class(model)
    sc = scenario or calibration_scenario()
    cells, note = load_gamma0_cells(data, sc, first_movement)
    rings = data_rings(cells, sc)
    labels = [g.label for g in rings]
    wide = cells.assign(
        ring=cells["ring"].map(dict(zip(sorted(cells["ring"].unique()), labels, strict=True)))
    )
    y = wide.pivot(index="participant", columns="ring", values="mt_s").reindex(columns=labels)
    if len(labels) < 2:
        raise DataError(
            f"{data}: gamma = 0 data of a single ring cannot set a Fitts line; need >= 2 rings"
        )
    setup = KinematicSetup.from_scenario(sc)
    names = tuple(cls.calibration_parameters)  # type: ignore[attr-defined]
    base = base_parameters(cls)
    lo, hi = _grid_bounds(cls, names)

    axes = [np.linspace(lo[i], hi[i], grid) for i in range(2)]
    points = np.array([(a, b) for a in axes[0] for b in axes[1]])
    total = len(points) + clones + refine
    seeds = [seed * 1000 + s for s in range(trials_per_point)]
    means = np.empty((len(points), len(rings)))
    for n, p in enumerate(points):
        params = {**base, names[0]: float(p[0]), names[1]: float(p[1])}
        means[n] = simulate_cell_means(cls, params, rings, 0.0, seeds, setup)
        if progress:
            progress(n + 1, total)
    if not np.all(np.isfinite(means)):
        raise DataError(
            f"{model}: some grid points never reached a target; narrow its calibration ranges"
        )
    surface0 = _Surface(lo, hi, np.zeros((10, len(rings))))
    design = _features(surface0.norm(points))
    coef, *_ = np.linalg.lstsq(design, means, rcond=None)
    surface = _Surface(lo, hi, coef)
    surface_rmse = float(np.sqrt(np.mean((design @ coef - means) ** 2)))

    start = np.array([base[names[0]], base[names[1]]])
    start = np.clip(start, lo, hi)
    fitted = np.array([surface.invert(row, start) for row in y.to_numpy(float)])
    resid = np.array(
        [surface.predict(p) - row for p, row in zip(fitted, y.to_numpy(float), strict=True)]
    )
    fit_rmse = float(np.sqrt(np.nanmean(resid**2)))
    mean_p = fitted.mean(axis=0)

    # Trial noise: clones of the average participant, one trial per ring like the real data.
    mean_params = {**base, names[0]: float(mean_p[0]), names[1]: float(mean_p[1])}
    clone_p = []
    for c in range(clones):
        cm = simulate_cell_means(cls, mean_params, rings, 0.0, [seed * 1000 + 500 + c], setup)
        clone_p.append(surface.invert(cm, mean_p))
        if progress:
            progress(len(points) + c + 1, total)
    cov_noise = np.cov(np.array(clone_p).T)
    cov_obs = np.cov(fitted.T) if len(fitted) > 1 else np.zeros((2, 2))
    cov_pop = _psd(cov_obs - cov_noise, floor=0.05 * np.diag(cov_obs))
    sd = np.sqrt(np.diag(cov_pop))
    rho = float(cov_pop[0, 1] / (sd[0] * sd[1])) if sd[0] > 0 and sd[1] > 0 else 0.0

    # Moment matching: the mean of a nonlinear map is not the map of the mean, so shift the
    # population means until a simulated population matches the real ring means.
    target = np.nanmean(y.to_numpy(float), axis=0)
    for it in range(refine):
        sim = _population_ring_means(
            cls,
            base,
            names,
            mean_p,
            sd,
            rho,
            lo,
            hi,
            rings,
            setup,
            refine_participants,
            seed + 7 + it,
        )
        jac = _jacobian(surface, mean_p)
        step, *_ = np.linalg.lstsq(jac, target - sim, rcond=None)
        mean_p = np.clip(mean_p + step, lo, hi)
        if progress:
            progress(total - refine + it + 1, total)

    parameters: dict[str, dict[str, float]] = {}
    for k, v in cls.population_defaults.items():
        parameters[k] = {
            "mean": base[k],
            "sd": float(v[1]) if k not in names else 0.0,
            "lower": float(v[2]),
            "upper": float(v[3]),
        }
    for i, n in enumerate(names):
        lower, upper = cls.population_defaults[n][2], cls.population_defaults[n][3]
        parameters[n] = {
            "mean": float(mean_p[i]),
            "sd": float(sd[i]),
            "lower": float(max(lower, lo[i])),
            "upper": float(min(upper, hi[i])),
        }
    per = pd.DataFrame(fitted, columns=list(names))
    per.insert(0, "participant", y.index.to_numpy())
    return CalibrationResult(
        model=model,
        parameters=parameters,
        correlations={f"{names[0]},{names[1]}": rho},
        per_participant=per,
        surface_rmse_s=surface_rmse,
        fit_rmse_s=fit_rmse,
        noise_sd={n: float(math.sqrt(max(cov_noise[i, i], 0.0))) for i, n in enumerate(names)},
        note=note,
        rings=labels,
    )


def _jacobian(surface: _Surface, p: np.ndarray, rel: float = 1e-3) -> np.ndarray:
    """d(ring means)/d(parameters) of the surfaces at ``p`` (central differences)."""
    h = rel * (surface.hi - surface.lo)
    cols = []
    for i in range(len(p)):
        e = np.zeros(len(p))
        e[i] = h[i]
        cols.append((surface.predict(p + e) - surface.predict(p - e)) / (2 * h[i]))
    return np.column_stack(cols)


def _population_ring_means(
    cls: type[HumanModel],
    base: dict[str, float],
    names: Sequence[str],
    mean_p: np.ndarray,
    sd: np.ndarray,
    rho: float,
    lo: np.ndarray,
    hi: np.ndarray,
    rings: Sequence[RingGeometry],
    setup: KinematicSetup,
    n: int,
    seed: int,
) -> np.ndarray:
    """Ring means over ``n`` participants drawn from the population (one trial per ring)."""
    rng = np.random.default_rng(seed)
    cov = np.array([[sd[0] ** 2, rho * sd[0] * sd[1]], [rho * sd[0] * sd[1], sd[1] ** 2]])
    draws = np.clip(rng.multivariate_normal(mean_p, cov, size=n, method="eigh"), lo, hi)
    out = np.zeros(len(rings))
    for j, p in enumerate(draws):
        params = {**base, names[0]: float(p[0]), names[1]: float(p[1])}
        out += simulate_cell_means(cls, params, rings, 0.0, [seed * 100 + j], setup)
    return out / n


def _psd(cov: np.ndarray, floor: np.ndarray) -> np.ndarray:
    """Nearest covariance with each variance at least ``floor`` (eigenvalues clipped at 0)."""
    w, v = np.linalg.eigh(cov)
    out = (v * np.clip(w, 0.0, None)) @ v.T
    d = np.sqrt(np.maximum(np.diag(out), floor))
    # Keep the correlation of the clipped matrix, impose the (floored) SDs.
    sd0 = np.sqrt(np.maximum(np.diag(out), 1e-300))
    corr = out / np.outer(sd0, sd0)
    np.fill_diagonal(corr, 1.0)
    corr = np.clip(corr, -0.99, 0.99)
    np.fill_diagonal(corr, 1.0)
    return corr * np.outer(d, d)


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
