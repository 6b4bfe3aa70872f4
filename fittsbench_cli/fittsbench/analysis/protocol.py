"""The pre-registered cross-validation of a synthetic operator (``fittsbench validate --protocol``).

The protocol was stated before any fitting (``docs/human_models.md``, "The protocol"):

* ``leave-one-gamma-out``: for each assisted level in turn, fit on the other levels (movement
  times of every participant, raw-log kinematics of those levels) and predict the left-out one;
* ``participants``: ``splits`` random halves of the participants (one seed per split): fit on
  one half at every gamma, predict the other half;
* ``all``: the population fitted on everything, its figures beside the cross-validated ones.

A fold's fit (:func:`fit_fold`) has two stages, both on the fold's training data only:

1. the gamma = 0 calibration of :mod:`fittsbench.analysis.calibration` (the per-participant
   speed's mean and SD and the shared accuracy, method of moments on the training
   participants' gamma = 0 cell means);
2. the operator's ``assistance_parameters`` (shared by the population), jointly with the
   population values of the two calibration parameters, by Gauss-Newton on the training
   levels' cell means (relative errors; gamma = 0 included) and, where the training data has
   raw logs, the ratio of the hand's peak speed at that level to its peak speed at gamma = 0
   (median over participants) and the fraction of single-peaked movements; the simulated population is the stage-1 fit with fixed draws
   (common random numbers).

Stage 1's per-participant spread of the speed is kept.
Every fold's population is written as a population file a scenario can name.

Prediction simulates the fitted population with the arm-free replay
(:func:`fittsbench.analysis.validation.simulate`, ``engine="kinematic"``) at every seed and
computes, per test level, the figures the issue's bars are about (:func:`fold_figures`), each
beside the **noise floor**: what a model that *is* the real population would get from sampling
alone (:func:`noise_floor`: cohorts of the simulated size drawn with replacement from the real
participants, or, for a participants split, the real training half against the real test
half).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from fittsbench.config.scenario import Scenario
from fittsbench.core.errors import DataError, ScenarioError
from fittsbench.core.fitts import ring_label

PROTOCOLS = ("leave-one-gamma-out", "participants", "all")

#: Bars of the operators issue (each reported over seeds: median and pass fraction).
BAR_TEST_MAPE_PCT = 5.0
BAR_SPLIT_MAPE_PCT = 5.5
BAR_KIN_REL = 0.2
BAR_SD_RATIO = (0.6, 1.6)
#: A stochastic bar passes when it holds in at least this many of 16 seeds (14 of 16).
BAR_SEED_FRACTION = 14 / 16


@dataclass(frozen=True)
class Fold:
    """One fold of a protocol: who and which gamma levels it fits on and predicts."""

    name: str
    train_participants: tuple[int, ...]
    test_participants: tuple[int, ...]
    train_gammas: tuple[float, ...]
    test_gammas: tuple[float, ...]
    #: The seed of the fold's prediction (participant splits: one per split); None: every seed.
    seed: int | None = None


def make_folds(
    protocol: str,
    participants: Sequence[int],
    gammas: Sequence[float],
    *,
    splits: int = 20,
    seed: int = 0,
) -> list[Fold]:
    """The folds of ``protocol`` over the real ``participants`` and ``gammas``.

    Raises:
        ScenarioError: an unknown protocol, no assisted level, or too few participants.
    """
    people = tuple(sorted(int(p) for p in participants))
    levels = tuple(sorted(float(g) for g in gammas))
    assisted = [g for g in levels if not math.isclose(g, 0.0)]
    if protocol == "all":
        return [Fold("all", people, people, levels, levels)]
    if protocol == "leave-one-gamma-out":
        if len(assisted) < 2 or not any(math.isclose(g, 0.0) for g in levels):
            raise ScenarioError(
                f"--protocol leave-one-gamma-out needs gamma = 0 and at least two assisted "
                f"levels in the data; found {list(levels)}"
            )
        return [
            Fold(
                f"test gamma {g:g}",
                people,
                people,
                tuple(x for x in levels if x != g),
                (g,),
            )
            for g in sorted(assisted, reverse=True)
        ]
    if protocol == "participants":
        if len(people) < 4:
            raise ScenarioError(
                f"--protocol participants needs at least 4 participants; found {len(people)}"
            )
        if splits < 1:
            raise ScenarioError(f"--splits: {splits} is not valid; valid: 1 or more")
        out = []
        for k in range(splits):
            rng = np.random.default_rng(np.random.SeedSequence([seed, 7, k]))
            order = rng.permutation(len(people))
            half = len(people) // 2
            train = tuple(sorted(people[i] for i in order[:half]))
            test = tuple(sorted(people[i] for i in order[half:]))
            out.append(Fold(f"split {k + 1}", train, test, levels, levels, seed=seed + k))
        return out
    raise ScenarioError(f"--protocol: {protocol!r} is not valid; valid: {', '.join(PROTOCOLS)}")


# --- real data --------------------------------------------------------------------------------


@dataclass
class RealData:
    """The study's scored movements and, where found, the raw-log kinematics.

    Attributes:
        movements: one row per scored movement (``participant, ring, gamma, id_bits, radius_m,
            width_m, mt_s``).
        kinematics: one row per scored movement of the raw logs (``participant, gamma, ring``
            and the measures of :mod:`fittsbench.analysis.kinematics`); empty without logs.
        note: where it came from.
    """

    movements: pd.DataFrame
    kinematics: pd.DataFrame
    note: str


def load_real(
    data: Path | str,
    raw_logs: Path | str | None = None,
    first_movement: str = "exclude",
    column_map: Any = None,
    units: Any = None,
) -> RealData:
    """The real movements of ``data`` and the raw logs beside it (or ``raw_logs``)."""
    from fittsbench.analysis.scoring.study_data import load_table
    from fittsbench.analysis.validation import _real_kinematics

    rows, info = load_table(data, column_map, units=units)
    first = info.first_movement or first_movement
    if info.first_movement is None and first == "exclude" and "excluded" in rows.columns:
        rows = rows[~rows["excluded"].fillna(False).astype(bool)]
    rows = rows.assign(gamma=rows["gamma"].astype(float).round(6), ring=rows["ring"].astype(str))
    logs = Path(raw_logs) if raw_logs is not None else Path(data).parent / "raw_logs"
    kin = pd.DataFrame()
    if logs.is_dir():
        kin = _real_kinematics(str(logs.resolve()))
        if first == "exclude":
            kin = kin[kin["movement"] > 1]
        kin = kin.assign(gamma=kin["gamma"].astype(float).round(6))
    return RealData(rows.reset_index(drop=True), kin.reset_index(drop=True), info.note)


# --- figures ----------------------------------------------------------------------------------


def _participant_cells(rows: pd.DataFrame) -> pd.DataFrame:
    return (
        rows.groupby(["participant", "ring", "gamma"], sort=True)
        .agg(id_bits=("id_bits", "first"), mt_s=("mt_s", "mean"))
        .reset_index()
    )


def peak_speed_ratio(kin: pd.DataFrame, gamma: float) -> float:
    """Median over participants of (mean peak speed of the hand at ``gamma``) / (at gamma 0)."""
    if kin.empty:
        return math.nan
    per = kin.groupby(["participant", "gamma"])["peak_speed_mps"].mean().unstack()
    g0 = [c for c in per.columns if math.isclose(c, 0.0)]
    gg = [c for c in per.columns if math.isclose(c, gamma)]
    if not g0 or not gg:
        return math.nan
    ratio = (per[gg[0]] / per[g0[0]]).dropna()
    return float(ratio.median()) if len(ratio) else math.nan


def _single_peak(kin: pd.DataFrame, gamma: float) -> float:
    """The fraction of movements at ``gamma`` with one velocity peak."""
    k = kin[np.isclose(kin["gamma"], gamma)]
    return float((k["n_peaks"] == 1).mean()) if len(k) else math.nan


def fold_figures(
    sim_rows: pd.DataFrame,
    sim_kin: pd.DataFrame,
    real: RealData,
    fold: Fold,
) -> dict[str, Any]:
    """Every figure of one simulated cohort against the fold's real test data.

    Returns a mapping with ``cells`` (a table: per (ring, gamma), real and simulated mean and
    SD between participants, the real mean's 95 % interval, the error), ``levels`` (per gamma:
    MAPE, every test cell inside its interval, kinematics real and simulated, SD ratios) and
    ``b3`` (real estimate with its interval, simulated estimate).
    """
    from fittsbench.analysis.kinematics import summarize

    test_people = set(fold.test_participants)
    real_rows = real.movements[real.movements["participant"].isin(test_people)]
    real_c = _participant_cells(real_rows)
    sim_c = _participant_cells(sim_rows)
    cells = _fold_cells(real_c, sim_c, fold)
    real_kin = real.kinematics
    if not real_kin.empty:
        real_kin = real_kin[real_kin["participant"].isin(test_people)]
    from fittsbench.analysis.kinematics import movement_time_shape

    cv = {
        tag: movement_time_shape(r, ["gamma", "ring"]).groupby("gamma")["cv_within"].mean()
        for tag, r in (("real", real_rows), ("sim", sim_rows))
    }
    levels: dict[float, dict[str, Any]] = {}
    for g, grp in cells.groupby("gamma"):
        entry: dict[str, Any] = {
            "test": bool(grp["test"].iloc[0]),
            "mape_pct": float(grp["error_pct"].abs().mean()),
            "worst_pct": float(grp["error_pct"].abs().max()),
            "all_inside_ci": bool(grp["inside_ci"].all()),
            "sd_ratio_min": float(grp["sd_ratio"].min()),
            "sd_ratio_max": float(grp["sd_ratio"].max()),
        }
        for tag, series in cv.items():
            hit = [v for k, v in series.items() if math.isclose(float(k), float(g))]
            entry[f"cv_within_{tag}"] = float(hit[0]) if hit else math.nan
        for tag, kin in (("real", real_kin), ("sim", sim_kin)):
            k = kin[np.isclose(kin["gamma"], g)] if not kin.empty else kin
            if k.empty:
                continue
            s = summarize(k, []).iloc[0]
            for m in ("n_peaks", "single_peak", "peak_speed_mps", "time_to_start_s"):
                entry[f"{m}_{tag}"] = float(s[m])
            entry[f"reach_speed_frac_{tag}"] = float(s["reach_speed_frac"])
            entry[f"peak_speed_ratio_{tag}"] = peak_speed_ratio(kin, float(g))
        levels[float(g)] = entry
    return {"cells": cells, "levels": levels, "b3": _fold_b3(real, real_rows, sim_c, fold)}


def _fold_cells(real_c: pd.DataFrame, sim_c: pd.DataFrame, fold: Fold) -> pd.DataFrame:
    """Per (ring, gamma): real and simulated mean and SD between participants, the real
    mean's 95 % interval, the relative error, the SD ratio, whether the cell is a test one."""
    from scipy.stats import t as student_t

    rs = real_c.groupby(["ring", "gamma"])["mt_s"].agg(["mean", "std", "count"])
    ss = sim_c.groupby(["ring", "gamma"])["mt_s"].agg(["mean", "std", "count"])
    cells = rs.join(ss, lsuffix="_real", rsuffix="_sim", how="inner").reset_index()
    half = (
        student_t.ppf(0.975, cells["count_real"] - 1)
        * cells["std_real"]
        / np.sqrt(cells["count_real"])
    )
    cells["ci_low"] = cells["mean_real"] - half
    cells["ci_high"] = cells["mean_real"] + half
    cells["error_pct"] = 100.0 * (cells["mean_sim"] / cells["mean_real"] - 1.0)
    cells["inside_ci"] = (cells["mean_sim"] >= cells["ci_low"]) & (
        cells["mean_sim"] <= cells["ci_high"]
    )
    cells["sd_ratio"] = cells["std_sim"] / cells["std_real"]
    cells["test"] = [any(math.isclose(g, x) for x in fold.test_gammas) for g in cells["gamma"]]
    return cells


def _fold_b3(
    real: RealData, real_rows: pd.DataFrame, sim_c: pd.DataFrame, fold: Fold
) -> dict[str, float]:
    """The real b3 with its interval beside the simulated one (empty without test gammas)."""
    from fittsbench.analysis.validation import _coefficients

    if not (len(fold.test_gammas) and real.movements["gamma"].nunique() > 1):
        return {}
    from fittsbench.analysis.scoring.adapted_fitts import fit_adapted_fitts

    fit = fit_adapted_fitts(_participant_cells(real_rows).assign(arbiter="x"))
    c = fit.coefficients.get("b3")
    sim_b3 = _coefficients(sim_c).get("b3")
    if c is None or sim_b3 is None:
        return {}
    return {"real": c.estimate, "ci_low": c.ci_low, "ci_high": c.ci_high, "sim": float(sim_b3)}


def noise_floor(
    real: RealData,
    fold: Fold,
    n_sim: int,
    draws: int = 2000,
    seed: int = 0,
) -> dict[float, dict[str, float]]:
    """What a model that *is* the real population gets from sampling alone, per gamma level.

    For a fold whose training and test participants are the same (leave one gamma out, all):
    the real participants stand for the population; each draw takes two independent cohorts
    from them with replacement, one of the real sample's size (the population's draw that the
    study happened to get) and one of ``n_sim`` (the simulated cohort), and compares the
    second's cell means with the first's: the median MAPE, the fraction of draws with every
    cell inside the first cohort's 95 % interval, and the 5-95 % range of the SD ratio.
    For a participants split: the real training half's cell means against the real test
    half's (a model that reproduced its training data exactly), MAPE only.
    """
    from scipy.stats import t as student_t

    cells = _participant_cells(real.movements)
    out: dict[float, dict[str, float]] = {}
    for g, grp in cells.groupby("gamma"):
        wide = grp.pivot_table(index="participant", columns="ring", values="mt_s")
        test = wide.loc[wide.index.isin(fold.test_participants)].dropna()
        if test.empty:
            continue
        x = test.to_numpy(float)
        real_mean = x.mean(axis=0)
        if set(fold.train_participants) != set(fold.test_participants):
            train = wide.loc[wide.index.isin(fold.train_participants)].dropna().to_numpy(float)
            mape = float(np.mean(np.abs(train.mean(axis=0) / real_mean - 1.0)) * 100.0)
            out[float(g)] = {"mape_pct": mape}
            continue
        rng = np.random.default_rng(np.random.SeedSequence([seed, 11, int(round(1000 * g))]))
        # Two independent cohorts per draw: one stands for the real sample (the population's
        # own draw of len(x) participants), one for the simulated cohort of n_sim.
        real_c = x[rng.integers(0, len(x), size=(draws, len(x)))]
        sim_c = x[rng.integers(0, len(x), size=(draws, n_sim))]
        r_mean, s_mean = real_c.mean(axis=1), sim_c.mean(axis=1)
        mape = np.mean(np.abs(s_mean / r_mean - 1.0), axis=1) * 100.0
        half = student_t.ppf(0.975, len(x) - 1) * real_c.std(axis=1, ddof=1) / math.sqrt(len(x))
        inside = (np.abs(s_mean - r_mean) <= half).all(axis=1)
        sd_ratio = sim_c.std(axis=1, ddof=1) / real_c.std(axis=1, ddof=1)
        worst = np.max(np.abs(s_mean / r_mean - 1.0), axis=1) * 100.0
        out[float(g)] = {
            "mape_pct": float(np.median(mape)),
            "all_within_5pct": float((worst <= BAR_TEST_MAPE_PCT).mean()),
            "all_inside_ci": float(inside.mean()),
            "sd_ratio_p05": float(np.quantile(sd_ratio, 0.05)),
            "sd_ratio_p95": float(np.quantile(sd_ratio, 0.95)),
        }
    return out


# --- the fit ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class FitOptions:
    """Settings of a fold's fit (recorded in each fold's population file).

    Attributes:
        design: simulated participants of stage 2's population.
        stage1_design: simulated participants of stage 1's (the gamma = 0 calibration's):
            its between-participant SD is a moment of their spread, which 48 draws leave
            unstable (see docs/human_models.md).
        iterations: Newton iterations of stage 1 and Gauss-Newton iterations of stage 2.
        seed: seed of the fits' draws and trials (common random numbers).
        kinematics_weight: weight of a kinematic moment's relative error (the peak-speed ratio,
            the single-peak fraction) against one cell mean's.
    """

    design: int = 48
    stage1_design: int = 384
    iterations: int = 4
    seed: int = 0
    kinematics_weight: float = 1.0


@dataclass
class FoldFit:
    """A fold's fitted population and how it matches its training moments."""

    fold: Fold
    parameters: dict[str, dict[str, float]]
    stage2: dict[str, Any] = field(default_factory=dict)
    path: Path | None = None


def _train_cells(real: RealData, fold: Fold, gamma: float) -> pd.DataFrame:
    rows = real.movements[
        real.movements["participant"].isin(fold.train_participants)
        & np.isclose(real.movements["gamma"], gamma)
    ]
    from fittsbench.analysis.calibration import participant_ring_means

    return participant_ring_means(rows)


def _stage1(
    model: str,
    real: RealData,
    fold: Fold,
    scenario: Scenario,
    options: FitOptions,
    base: dict[str, Any] | None,
) -> dict[str, dict[str, float]]:
    from fittsbench.analysis.calibration import CalibrationOptions, calibrate

    cells = _train_cells(real, fold, 0.0)
    res = calibrate(
        "training fold",
        model,
        CalibrationOptions(
            design=options.stage1_design, iterations=options.iterations, seed=options.seed
        ),
        scenario=scenario,
        cells=cells[["participant", "ring", "radius_m", "width_m", "id_bits", "mt_s"]],
        base=base,
    )
    return res.parameters


def _stage2_targets(
    real: RealData, fold: Fold, assisted: list[float], labels: list[str], spread: tuple[str, ...]
) -> tuple[np.ndarray, list[str], bool]:
    """Stage 2's training moments: the cell means at gamma 0 and the assisted training levels,
    the between-participant SD per assisted level (when the model has a spread) and the
    kinematics per assisted level (when the real data have them). Returns the moments, their
    names, and whether kinematics are among them."""
    targets: list[float] = []
    kinds: list[str] = []
    for g in [0.0, *assisted]:
        tc = _train_cells(real, fold, g)
        for lab in labels:
            v = tc.loc[tc["ring"] == lab, "mt_s"]
            targets.append(float(v.mean()))
            kinds.append(f"MT {lab} gamma {g:g}")
    for g in assisted if spread else []:
        tc = _train_cells(real, fold, g)
        targets.append(float(tc.groupby("participant")["mt_s"].mean().std(ddof=1)))
        kinds.append(f"SD of participant means gamma {g:g}")
    kin_train = real.kinematics
    if not kin_train.empty:
        kin_train = kin_train[kin_train["participant"].isin(fold.train_participants)]
    use_ratio = not kin_train.empty
    if use_ratio:
        for g in assisted:
            targets.append(peak_speed_ratio(kin_train, g))
            kinds.append(f"peak-speed ratio gamma {g:g}")
            targets.append(_single_peak(kin_train, g))
            kinds.append(f"single-peak fraction gamma {g:g}")
    return np.array(targets), kinds, use_ratio


class _Stage2Moments:
    """The simulated counterparts of :func:`_stage2_targets` for a parameter vector: a fixed
    design of participants (common random numbers across calls) replayed arm-free."""

    def __init__(
        self,
        cls: Any,
        names: tuple[str, ...],
        parameters: dict[str, dict[str, float]],
        scenario: Scenario,
        rings: list[Any],
        levels: list[float],
        options: FitOptions,
        use_ratio: bool,
    ) -> None:
        from fittsbench.sim.replay import KinematicSetup

        self.cls, self.names, self.parameters = cls, names, parameters
        self.rings, self.labels, self.levels = rings, [g.label for g in rings], levels
        self.options, self.use_ratio = options, use_ratio
        self.spread = tuple(getattr(cls, "assistance_spread", ()))
        self.speed = tuple(getattr(cls, "calibration_parameters", ()))[0]
        self.setup = KinematicSetup.from_scenario(scenario)
        z = np.random.default_rng(options.seed).standard_normal(options.design)
        self.z = (z - z.mean()) / z.std(ddof=1)
        z_spread = np.random.default_rng([options.seed, 3]).standard_normal(
            (options.design, len(self.spread))
        )
        if len(self.spread):
            z_spread = (z_spread - z_spread.mean(axis=0)) / z_spread.std(axis=0, ddof=1)
        self.z_spread = z_spread

    def people(self, x: np.ndarray) -> list[dict[str, float]]:
        """The design's participants at parameter vector ``x``."""
        names, speed = self.names, self.speed
        over = {n: float(v) for n, v in zip(names, x, strict=True) if not n.endswith(".sd")}
        base = {k: float(v["mean"]) for k, v in self.parameters.items()}
        sp = self.parameters[speed]
        people = []
        for i, zi in enumerate(self.z):
            p = {**base, **over}
            p[speed] = float(np.clip(over[speed] + sp["sd"] * zi, sp["lower"], sp["upper"]))
            for m, n in enumerate(self.spread):
                d = self.cls.population_defaults[n]
                sd = float(x[names.index(f"{n}.sd")])
                p[n] = float(np.clip(over[n] + sd * self.z_spread[i, m], d[2], d[3]))
            people.append(p)
        return people

    def __call__(self, x: np.ndarray) -> np.ndarray:
        from fittsbench.analysis.kinematics import movement_kinematics
        from fittsbench.sim.replay import ReplayTrial, replay_many

        seed = self.options.seed
        trials, keys = [], []
        for i, p in enumerate(self.people(x)):
            for j, ring in enumerate(self.rings):
                for k, g in enumerate(self.levels):
                    rng = np.random.default_rng([seed, 5, i, j, k])
                    trials.append(ReplayTrial(p, ring, g, rng))
                    keys.append((i, self.labels[j], g))
        res = replay_many(self.cls, trials, self.setup, 40.0 if self.use_ratio else None)
        rows, kins = [], []
        for (i, lab, g), (r, log) in zip(keys, res, strict=True):
            times = r.times_s[1:]
            rows += [{"participant": i, "ring": lab, "gamma": g, "mt_s": t} for t in times]
            if self.use_ratio and log is not None and r.completed:
                kin = movement_kinematics(log[:, 0], log[:, 1], log[:, 2], log[:, 3])
                kins.append(kin[kin["movement"] > 1].assign(participant=i, gamma=g))
        return self._summary(pd.DataFrame(rows), kins)

    def _summary(self, df: pd.DataFrame, kins: list[pd.DataFrame]) -> np.ndarray:
        assisted = self.levels[1:]
        means = df.groupby(["participant", "ring", "gamma"])["mt_s"].mean().reset_index()
        out = []
        for g in self.levels:
            for lab in self.labels:
                sel = means[(means["ring"] == lab) & np.isclose(means["gamma"], g)]
                out.append(float(sel["mt_s"].mean()))
        for g in assisted if self.spread else []:
            sel = means[np.isclose(means["gamma"], g)]
            out.append(float(sel.groupby("participant")["mt_s"].mean().std(ddof=1)))
        if self.use_ratio:
            kin_all = pd.concat(kins, ignore_index=True)
            for g in assisted:
                out.append(peak_speed_ratio(kin_all, g))
                out.append(_single_peak(kin_all, g))
        return np.array(out)


def _stage2_start(
    cls: Any, names: tuple[str, ...], parameters: dict[str, dict[str, float]]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Stage 2's start (stage 1's values), bounds and finite-difference steps."""

    def bounds(n: str) -> tuple[float, float]:
        if n.endswith(".sd"):
            d = cls.population_defaults[n[:-3]]
            return 0.0, 0.5 * (d[3] - d[2])
        d = cls.population_defaults[n]
        return d[2], d[3]

    lo = np.array([bounds(n)[0] for n in names])
    hi = np.array([bounds(n)[1] for n in names])
    x = np.array(
        [
            float(parameters[n[:-3]]["sd"]) if n.endswith(".sd") else float(parameters[n]["mean"])
            for n in names
        ]
    )
    h = np.array([max(0.05 * (b - a), 0.1 * abs(v)) for v, a, b in zip(x, lo, hi, strict=True)])
    h = np.minimum(h, 0.1 * np.maximum(np.abs(x), 0.1 * (hi - lo)))
    return x, lo, hi, h


def _levenberg_marquardt(
    moments: Callable[[np.ndarray], np.ndarray],
    resid: Callable[[np.ndarray], np.ndarray],
    start: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    iterations: int,
    progress: Callable[[int], None] | None = None,
) -> tuple[np.ndarray, np.ndarray, list[dict[str, Any]]]:
    """Box-bounded Levenberg-Marquardt on finite differences; the final point, its moments and
    every accepted step."""
    x, lo, hi, h = start
    y = moments(x)
    history = [{"x": x.tolist(), "moments": y.tolist()}]
    damping = 0.1
    n = len(x)
    for it in range(iterations):
        if progress:
            progress(it)
        r0 = resid(y)
        jac = np.column_stack(
            [(resid(moments(x + h[j] * np.eye(n)[j])) - r0) / h[j] for j in range(n)]
        )
        jtj, jtr = jac.T @ jac, jac.T @ r0
        scale = np.maximum(np.diag(jtj), 1e-12)
        for _ in range(3):  # Levenberg-Marquardt: damp more until the step helps
            step = np.linalg.solve(jtj + damping * np.diag(scale), -jtr)
            new = np.clip(x + step, lo, hi)
            y_new = moments(new)
            if np.sum(resid(y_new) ** 2) < np.sum(r0**2):
                x, y = new, y_new
                damping = max(damping / 3.0, 1e-4)
                history.append({"x": x.tolist(), "moments": y.tolist()})
                break
            damping *= 4.0
        else:
            break
    return x, y, history


def _stage2(
    model: str,
    real: RealData,
    fold: Fold,
    scenario: Scenario,
    options: FitOptions,
    parameters: dict[str, dict[str, float]],
    progress: Callable[[str], None] | None = None,
) -> tuple[dict[str, dict[str, float]], dict[str, Any]]:
    from fittsbench.analysis.calibration import data_rings, model_class

    cls = model_class(model)
    assistance = tuple(getattr(cls, "assistance_parameters", ()))
    assisted = [g for g in fold.train_gammas if not math.isclose(g, 0.0)]
    if not assistance or not assisted:
        return parameters, {}
    # The calibration parameters' population values are refitted jointly (the assistance
    # parameters act at gamma = 0 too); the per-participant spread stays stage 1's.
    spread = tuple(getattr(cls, "assistance_spread", ()))
    calibrated = tuple(getattr(cls, "calibration_parameters", ()))
    names = (*calibrated, *assistance, *(f"{n}.sd" for n in spread))
    rings = data_rings(_train_cells(real, fold, 0.0), scenario)
    target, kinds, use_ratio = _stage2_targets(
        real, fold, assisted, [g.label for g in rings], spread
    )
    moments = _Stage2Moments(
        cls, names, parameters, scenario, rings, [0.0, *assisted], options, use_ratio
    )
    weights = np.array(
        [options.kinematics_weight if not k.startswith("MT") else 1.0 for k in kinds], dtype=float
    )

    def resid(y: np.ndarray) -> np.ndarray:
        return weights * (y / target - 1.0)

    def tell(it: int) -> None:
        if progress:
            progress(f"{fold.name}: stage 2, iteration {it + 1} of {options.iterations}")

    x, y, history = _levenberg_marquardt(
        moments, resid, _stage2_start(cls, names, parameters), options.iterations, tell
    )
    speed = calibrated[0]
    out = {k: dict(v) for k, v in parameters.items()}
    for n, v in zip(names, x, strict=True):
        if n.endswith(".sd"):
            continue
        out[n]["mean"] = float(v)
        out[n]["sd"] = (
            float(x[names.index(f"{n}.sd")])
            if n in spread
            else (out[n]["sd"] if n == speed else 0.0)
        )
    info = {
        "parameters": list(names),
        "moments": kinds,
        "real": target.tolist(),
        "simulated": y.tolist(),
        "history": history,
    }
    return out, info


def fit_fold(
    model: str,
    real: RealData,
    fold: Fold,
    scenario: Scenario,
    options: FitOptions = FitOptions(),
    progress: Callable[[str], None] | None = None,
) -> FoldFit:
    """Fit ``model``'s population on the fold's training data (see the module docstring)."""
    if progress:
        progress(f"{fold.name}: stage 1 (gamma = 0)")
    p1 = _stage1(model, real, fold, scenario, options, None)
    p2, info = _stage2(model, real, fold, scenario, options, p1, progress)
    return FoldFit(fold, p2, info)


def calibrate_all_levels(data: Path | str, model: str, options: FitOptions) -> str:
    """The cross-validation's ``all`` fold fitted (every participant, every level): the text of
    its population file (``fittsbench calibrate --assisted``)."""
    from fittsbench.analysis.calibration import calibration_scenario, model_class
    from fittsbench.analysis.scoring.readers import data_sha256

    cls = model_class(model)
    if not getattr(cls, "assistance_parameters", None):
        raise ScenarioError(
            f"--assisted: operator {model!r} declares no `assistance_parameters`; calibrate it "
            "on gamma = 0 without --assisted"
        )
    real = load_real(data)
    people = sorted(int(p) for p in real.movements["participant"].unique())
    gammas = sorted(float(g) for g in real.movements["gamma"].unique())
    fold = make_folds("all", people, gammas)[0]
    fit = fit_fold(model, real, fold, calibration_scenario(), options)
    text = population_text(fit, model, options)
    extra = (
        f"# Command: fittsbench calibrate {Path(data).name} --model {model} --assisted "
        f"--design {options.design} --iterations {options.iterations} --seed {options.seed}\n"
        f"# Data sha256: {data_sha256(data)}\n"
    )
    return extra + text


def write_fold_population(fit: FoldFit, model: str, options: FitOptions, path: Path) -> Path:
    """The fold's population as a file a scenario's ``human.population`` reads."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(population_text(fit, model, options), encoding="utf-8")
    fit.path = path
    return path


def population_text(fit: FoldFit, model: str, options: FitOptions) -> str:
    """The text of the fold's population file."""
    from fittsbench.core.version import __version__

    f = fit.fold
    payload = {
        "model": model,
        "calibration": {
            "method": "fittsbench validate --protocol: stage 1 gamma = 0 method of moments, "
            "stage 2 assistance parameters on the training assisted levels",
            "fold": f.name,
            "train_participants": list(f.train_participants),
            "train_gammas": list(f.train_gammas),
            "test_participants": list(f.test_participants),
            "test_gammas": list(f.test_gammas),
            "options": {
                "design": options.design,
                "stage1_design": options.stage1_design,
                "iterations": options.iterations,
                "seed": options.seed,
                "kinematics_weight": options.kinematics_weight,
            },
            "stage2": _plain(fit.stage2),
            "fittsbench_version": __version__,
        },
        "parameters": {
            k: {kk: _num(vv) for kk, vv in v.items()} for k, v in fit.parameters.items()
        },
        "correlations": {},
    }
    header = f"# Population of the {model} operator fitted on one fold's training data only.\n"
    return header + yaml.safe_dump(payload, sort_keys=False, width=100)


def _num(v: float) -> float:
    v = float(v)
    return float(f"{v:.6g}") if math.isfinite(v) else v


def _plain(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return _num(float(x))
    if isinstance(x, (np.integer,)):
        return int(x)
    return x


__all__ = [
    "PROTOCOLS",
    "FitOptions",
    "Fold",
    "FoldFit",
    "RealData",
    "fit_fold",
    "fold_figures",
    "load_real",
    "make_folds",
    "noise_floor",
    "peak_speed_ratio",
    "ring_label",
    "write_fold_population",
    "DataError",
]


# --- the protocol run -------------------------------------------------------------------------


@dataclass
class ProtocolResult:
    """What :func:`run_protocol` measured.

    Attributes:
        protocols: the protocols run, in order.
        folds: name -> the fold.
        populations: fold name -> its population file (the ``all`` fold: the scenario's).
        runs: one entry per (fold, seed): the fold, the seed and :func:`fold_figures`' levels,
            cells (records) and b3.
        floors: fold name -> :func:`noise_floor`.
        bars: name -> {value (median over seeds), passes, seeds, pass (the bar), text, floor}.
        note: the model, the data, the options.
    """

    protocols: list[str]
    folds: dict[str, Fold]
    populations: dict[str, str]
    runs: list[dict[str, Any]]
    floors: dict[str, dict[float, dict[str, float]]]
    bars: dict[str, dict[str, Any]]
    note: str
    files: list[Path] = field(default_factory=list)

    def table_text(self) -> str:
        """The bars, each with its distribution and its noise floor, as plain text."""
        lines = [self.note, ""]
        for name, b in self.bars.items():
            lines.append(f"{'PASS' if b['pass'] else 'FAIL'}  {name}: {b['text']}")
        return "\n".join(lines)


def _evaluate(task: tuple[Any, ...]) -> dict[str, Any]:
    """One (fold, seed): simulate the fold's population, compute its figures."""
    from fittsbench.analysis.kinematics import movement_time_shape
    from fittsbench.analysis.validation import simulate, with_population

    scenario, population, fold, seed, n_sim, sampling, real = task
    sc = with_population(scenario, Path(population), n_sim, sampling)
    sc = sc.model_copy(update={"seed": int(seed)})
    kin: list[pd.DataFrame] = []
    rows, failed = simulate(sc, "kinematic", kinematics=kin)
    if rows.empty:
        raise DataError(f"{fold.name}, seed {seed}: every simulated trial failed")
    rows["gamma"] = rows["gamma"].astype(float).round(6)
    sim_kin = pd.concat(kin, ignore_index=True) if kin else pd.DataFrame()
    if not sim_kin.empty:
        sim_kin = sim_kin[sim_kin["movement"] > 1].assign(
            gamma=sim_kin["gamma"].astype(float).round(6)
        )
    fig = fold_figures(rows, sim_kin, real, fold)
    shape = movement_time_shape(rows, ["gamma", "ring"])
    for g, entry in fig["levels"].items():
        sk = shape[np.isclose(shape["gamma"], g)]["skewness"]
        entry["skew_rings_ge1"] = int((sk >= 1.0).sum())
        entry["skew_rings"] = int(len(sk))
    return {
        "fold": fold.name,
        "seed": int(seed),
        "failed": int(failed),
        "levels": fig["levels"],
        "cells": fig["cells"].to_dict(orient="records"),
        "b3": fig["b3"],
    }


def _fit_task(task: tuple[Any, ...]) -> tuple[str, str]:
    model, real, fold, scenario, options, path = task
    fit = fit_fold(model, real, fold, scenario, options)
    write_fold_population(fit, model, options, Path(path))
    return fold.name, str(path)


def _pool_map(
    fn: Callable[[Any], Any], tasks: list[Any], jobs: int, tick: Callable[[], None]
) -> list[Any]:
    """``fn`` over ``tasks`` in order (in ``jobs`` forked processes when more than 1)."""
    if jobs <= 1 or len(tasks) <= 1:
        out = []
        for t in tasks:
            out.append(fn(t))
            tick()
        return out
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    results: list[Any] = [None] * len(tasks)
    with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("fork")) as pool:
        futures = {pool.submit(fn, t): i for i, t in enumerate(tasks)}
        from concurrent.futures import as_completed

        for fut in as_completed(futures):
            results[futures[fut]] = fut.result()
            tick()
    return results


def run_protocol(
    data: Path | str,
    scenario: Scenario,
    protocols: Sequence[str],
    *,
    out: Path,
    population: Path | None = None,
    seeds: int = 16,
    first_seed: int = 0,
    participants: int | None = None,
    splits: int = 20,
    options: FitOptions = FitOptions(),
    jobs: int = 1,
    progress: Callable[[int, int, str], None] | None = None,
    raw_logs: Path | str | None = None,
) -> ProtocolResult:
    """Run the pre-registered protocols on the scenario's operator (see the module docstring).

    Args:
        data: the real movements (the study's ``all_times/``).
        scenario: rings, device, rates, operator and its population (the ``all`` fold's).
        protocols: any of :data:`PROTOCOLS`.
        out: folder for every fold's population file.
        population: the ``all`` fold's population file (default: the scenario's).
        seeds: seeds per fold (leave one gamma out, all); a participants split has its own.
        first_seed: the first seed.
        participants: simulated participants per cohort (default: the fold's test participants).
        splits: participant splits.
        options: the folds' fits.
        jobs: worker processes.
        progress: ``progress(done, total, what)``.
    """
    model = scenario.human.name
    _check_assistance(model, protocols)
    real = load_real(data, raw_logs, scenario.task.first_movement)
    folds = _protocol_folds(real, protocols, splits, first_seed)
    out.mkdir(parents=True, exist_ok=True)
    pops = _all_fold_population(scenario, population, folds)
    fit_tasks = [
        (model, real, f, scenario, options, out / "populations" / f"{_slug(f.name)}.yaml")
        for f in folds
        if f.name != "all"
    ]
    eval_seeds = {
        f.name: [f.seed] if f.seed is not None else [first_seed + k for k in range(seeds)]
        for f in folds
    }
    total = len(fit_tasks) + sum(len(v) for v in eval_seeds.values())
    done = 0

    def tick(what: str) -> Callable[[], None]:
        def _t() -> None:
            nonlocal done
            done += 1
            if progress:
                progress(done, total, what)

        return _t

    for name, path in _pool_map(_fit_task, fit_tasks, jobs, tick("fitting folds")):
        pops[name] = path
    eval_tasks = []
    for f in folds:
        n_sim = participants or len(f.test_participants)
        for s in eval_seeds[f.name]:
            eval_tasks.append((scenario, pops[f.name], f, s, n_sim, None, real))
    runs = _pool_map(_evaluate, eval_tasks, jobs, tick("simulating"))
    floors = {f.name: noise_floor(real, f, participants or len(f.test_participants)) for f in folds}
    bars = _protocol_bars(folds, runs, floors)
    note = (
        f"operator {model}; protocols {', '.join(protocols)}; {seeds} seeds from {first_seed} "
        f"(a participants split: one seed each); simulated participants per cohort: "
        f"{participants or 'the fold test participants'}; {_fit_note(options)}; "
        f"real data {real.note}"
    )
    return ProtocolResult(
        list(protocols), {f.name: f for f in folds}, pops, runs, floors, bars, note
    )


def _check_assistance(model: str, protocols: Sequence[str]) -> None:
    from fittsbench.analysis.calibration import model_class

    cls = model_class(model)
    if not getattr(cls, "assistance_parameters", None) and any(p != "all" for p in protocols):
        raise ScenarioError(
            f"--protocol: operator {model!r} declares no `assistance_parameters` to fit on "
            "assisted training data; run --protocol all, or an operator that declares them"
        )


def _protocol_folds(
    real: RealData, protocols: Sequence[str], splits: int, first_seed: int
) -> list[Fold]:
    people = sorted(int(p) for p in real.movements["participant"].unique())
    gammas = sorted(float(g) for g in real.movements["gamma"].unique())
    folds: list[Fold] = []
    for p in protocols:
        folds += make_folds(p, people, gammas, splits=splits, seed=first_seed)
    return folds


def _all_fold_population(
    scenario: Scenario, population: Path | None, folds: list[Fold]
) -> dict[str, str]:
    """fold name -> population file, with the ``all`` fold's (given, or the scenario's)."""
    from fittsbench.runner.executor import population_path

    if population is not None:
        return {"all": str(Path(population).resolve())}
    if scenario.human.population:
        return {"all": str(population_path(scenario))}
    if any(f.name == "all" for f in folds):
        raise ScenarioError("--protocol all: the scenario names no population; give --params")
    return {}


def _fit_note(options: FitOptions) -> str:
    return (
        f"fit design {options.stage1_design} (stage 1) / {options.design} (stage 2), "
        f"{options.iterations} iterations, seed {options.seed}"
    )


def _slug(name: str) -> str:
    return "".join(c if c.isalnum() or c in ".-" else "-" for c in name).strip("-")


def _dist(values: Sequence[float]) -> str:
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if not v.size:
        return "n/a"
    return f"median {np.median(v):.3g} (range {v.min():.3g} to {v.max():.3g})"


class _Bars:
    """The bars as they are added: name -> distribution over seeds, passes and text."""

    def __init__(self) -> None:
        self.bars: dict[str, dict[str, Any]] = {}

    def add(
        self,
        name: str,
        values: list[float],
        passes: list[bool],
        rule: str,
        floor: str,
        frac: float = BAR_SEED_FRACTION,
    ) -> None:
        n = len(passes)
        k = int(sum(passes))
        self.bars[name] = {
            "median": float(np.median(values)) if values else math.nan,
            "min": float(np.min(values)) if values else math.nan,
            "max": float(np.max(values)) if values else math.nan,
            "passes": k,
            "seeds": n,
            "pass_fraction": k / n if n else math.nan,
            "pass": bool(n and k >= math.ceil(frac * n - 1e-9)),
            "text": f"{rule}: {_dist(values)}; passes in {k} of {n} seeds{floor}",
        }

    def b3(self, name: str, rs: list[dict[str, Any]], real: str = "real estimate's") -> None:
        """b3 inside the real estimate's 95 % interval, when the runs estimated it."""
        b3 = [r["b3"] for r in rs if r["b3"]]
        if b3:
            self.add(
                name,
                [b["sim"] for b in b3],
                [b["ci_low"] <= b["sim"] <= b["ci_high"] for b in b3],
                f"b3 inside the {real} 95 % interval [{b3[0]['ci_low']:.3f}, "
                f"{b3[0]['ci_high']:.3f}] (real {b3[0]['real']:.3f})",
                "",
            )

    def held_out(
        self, f: Fold, rs: list[dict[str, Any]], fl: dict[float, dict[str, float]]
    ) -> None:
        """The bars of a leave-one-gamma-out fold, on its held-out gamma."""
        g = f.test_gammas[0]
        lv = [r["levels"][g] for r in rs]
        fg = fl.get(g, {})
        tag = f"gamma {g:g} held out"
        mape = [e["mape_pct"] for e in lv]
        self.add(
            f"{tag}: MAPE",
            mape,
            [m <= BAR_TEST_MAPE_PCT for m in mape],
            f"MAPE of the 4 cell means <= {BAR_TEST_MAPE_PCT:g} %",
            f"; noise floor (a perfect model) {fg.get('mape_pct', math.nan):.2f} %",
            0.5,
        )
        self.bars[f"{tag}: MAPE"]["pass"] = bool(np.median(mape) <= BAR_TEST_MAPE_PCT)
        inside = [bool(e["all_inside_ci"]) for e in lv]
        self.add(
            f"{tag}: cells inside the real 95 % interval",
            [float(x) for x in inside],
            inside,
            "every test cell inside its real mean's 95 % interval, in >= 14 of 16 seeds",
            f"; a perfect model does so in {100 * fg.get('all_inside_ci', math.nan):.0f} % of cohorts",
        )
        for m, label in (
            ("peak_speed_ratio", "hand peak-speed ratio to gamma 0"),
            ("single_peak", "single-peak fraction"),
        ):
            vals = [e.get(f"{m}_sim", math.nan) for e in lv]
            real_v = lv[0].get(f"{m}_real", math.nan) if lv else math.nan
            rel = [abs(v / real_v - 1.0) <= BAR_KIN_REL for v in vals]
            self.add(
                f"{tag}: {label}",
                vals,
                rel,
                f"{label} within {100 * BAR_KIN_REL:g} % of the real {real_v:.3f}",
                "",
            )
        lo = [e["sd_ratio_min"] for e in lv]
        hi = [e["sd_ratio_max"] for e in lv]
        ok = [BAR_SD_RATIO[0] <= a and b <= BAR_SD_RATIO[1] for a, b in zip(lo, hi, strict=True)]
        self.add(
            f"{tag}: between-participant SD",
            lo,
            ok,
            f"SD of participant means / real in {BAR_SD_RATIO[0]:g}-{BAR_SD_RATIO[1]:g} for every "
            f"test cell (value: the lowest ratio; highest {_dist(hi)})",
            f"; a perfect model's ratios span {fg.get('sd_ratio_p05', math.nan):.2f}-"
            f"{fg.get('sd_ratio_p95', math.nan):.2f} (5-95 %)",
        )
        self.b3(f"{tag}: b3", rs)

    def all_fold(self, rs: list[dict[str, Any]], fl: dict[float, dict[str, float]]) -> None:
        """The bars of the ``all`` fold: the gamma 0 cells and kinematics, each gamma's MAPE."""
        lv0 = [r["levels"].get(0.0) for r in rs if 0.0 in r["levels"]]
        if lv0:
            self._gamma0(lv0, fl.get(0.0, {}))
        for g in sorted(set().union(*[r["levels"].keys() for r in rs])) if rs else []:
            if math.isclose(g, 0.0):
                continue
            lv = [r["levels"][g] for r in rs if g in r["levels"]]
            mape = [e["mape_pct"] for e in lv]
            self.add(
                f"all: gamma {g:g} MAPE",
                mape,
                [m <= BAR_TEST_MAPE_PCT for m in mape],
                f"MAPE <= {BAR_TEST_MAPE_PCT:g} %",
                f"; noise floor {fl.get(g, {}).get('mape_pct', math.nan):.2f} %",
                0.5,
            )
        self.b3("all: b3", rs, "real")

    def _gamma0(self, lv0: list[dict[str, Any]], fl0: dict[str, float]) -> None:
        worst = [e["worst_pct"] for e in lv0]
        self.add(
            "all: gamma 0 cells",
            worst,
            [w <= 5.0 for w in worst],
            "every gamma = 0 cell within 5 % (value: the worst cell)",
            f"; noise floor MAPE {fl0.get('mape_pct', math.nan):.2f} %, a "
            f"perfect model passes in "
            f"{100 * fl0.get('all_within_5pct', math.nan):.0f} % of cohorts",
        )
        for m in ("n_peaks", "single_peak", "peak_speed_mps"):
            vals = [e.get(f"{m}_sim", math.nan) for e in lv0]
            real_v = lv0[0].get(f"{m}_real", math.nan)
            self.add(
                f"all: gamma 0 {m}",
                vals,
                [abs(v / real_v - 1.0) <= BAR_KIN_REL for v in vals],
                f"within {100 * BAR_KIN_REL:g} % of the real {real_v:.3f}",
                "",
            )
        sk = [e["skew_rings_ge1"] for e in lv0]
        self.add(
            "all: gamma 0 skewness",
            [float(x) for x in sk],
            [x >= 3 for x in sk],
            "movement-time skewness >= 1.0 in 3 of 4 rings (value: rings)",
            "",
        )

    def splits(
        self,
        folds: list[Fold],
        by_fold: dict[str, list[dict[str, Any]]],
        floors: dict[str, dict[float, dict[str, float]]],
    ) -> None:
        """The participants-split bar: the median over splits of the test half's MAPE."""
        bars = self.bars
        splits = [f for f in folds if f.name.startswith("split")]
        if splits:
            mapes, floor_v = [], []
            for f in splits:
                for r in by_fold.get(f.name, []):
                    cells = pd.DataFrame(r["cells"])
                    mapes.append(float(cells["error_pct"].abs().mean()))
                fl = floors.get(f.name, {})
                per = [v["mape_pct"] for v in fl.values()]
                if per:
                    floor_v.append(float(np.mean(per)))
            bars["participants split: MAPE"] = {
                "median": float(np.median(mapes)),
                "min": float(np.min(mapes)),
                "max": float(np.max(mapes)),
                "passes": int(sum(m <= BAR_SPLIT_MAPE_PCT for m in mapes)),
                "seeds": len(mapes),
                "pass_fraction": float(np.mean([m <= BAR_SPLIT_MAPE_PCT for m in mapes])),
                "pass": bool(np.median(mapes) <= BAR_SPLIT_MAPE_PCT),
                "floor_median": float(np.median(floor_v)) if floor_v else math.nan,
                "text": f"median MAPE of the 12 test-half cells over {len(mapes)} splits <= "
                f"{BAR_SPLIT_MAPE_PCT:g} %: {_dist(mapes)}; noise floor (the real training half "
                f"against the real test half) {_dist(floor_v)}",
            }


def _protocol_bars(
    folds: list[Fold], runs: list[dict[str, Any]], floors: dict[str, dict[float, dict[str, float]]]
) -> dict[str, dict[str, Any]]:
    """The issue's bars over the runs, each with its distribution and its noise floor."""
    bars = _Bars()
    by_fold: dict[str, list[dict[str, Any]]] = {}
    for r in runs:
        by_fold.setdefault(r["fold"], []).append(r)
    for f in folds:
        rs = by_fold.get(f.name, [])
        fl = floors.get(f.name, {})
        if f.name.startswith("test gamma"):
            bars.held_out(f, rs, fl)
        elif f.name == "all":
            bars.all_fold(rs, fl)
    bars.splits(folds, by_fold, floors)
    return bars.bars
