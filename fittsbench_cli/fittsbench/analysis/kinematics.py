"""Per-movement kinematics of the operator's command, computed one way for simulated and real logs.

A movement runs from the activation of a target to the activation of the next (the reach of
the active target). From a log of the human command (time, active target, two ring-plane
coordinates) every movement gets:

* ``n_peaks``: velocity peaks of the command's speed, counted with
  :func:`scipy.signal.find_peaks` as local maxima whose height *and* prominence are at least
  ``peak_fraction`` of the movement's peak speed (a dip of less than that between two maxima
  is one peak);
* ``peak_speed_mps``: the movement's peak speed [m/s];
* ``time_to_peak_frac``: time from the movement's start to its peak speed, over its duration;
* ``path_ratio``: length of the command's path over the straight distance from its start to
  its end point;
* ``time_to_start_s``: time from the movement's start until the command is 5 % of that
  straight distance away from where it started [s];
* ``reach_speed_frac``: the command's speed at the reach (the movement's last sample) over its
  peak speed.

The procedure, with its defaults (the settings of the study replica's validation):

1. resample each trial's log to a uniform ``rate_hz`` grid (linear interpolation; the active
   target is the one active at each grid time);
2. zero-phase low-pass: a Butterworth filter of order ``filter_order`` at ``cutoff_hz``, applied
   forward and backward (``scipy.signal.filtfilt``) to each coordinate;
3. speed by first differences of the filtered positions, times ``rate_hz``;
4. split at target changes; movements shorter than three samples are dropped.

``fittsbench validate`` applies it to a run's ``trajectories.parquet`` (columns ``uh_a``,
``uh_b`` or their older names) and to the study's ``raw_logs/`` (columns ``hy``, ``hz``,
``target_id``, ``times_from_start``); both are in metres of command.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.signal import butter, filtfilt, find_peaks

#: Columns of :func:`movement_kinematics`'s table, besides the caller's keys.
KINEMATIC_COLUMNS = (
    "movement",
    "target",
    "duration_s",
    "n_peaks",
    "peak_speed_mps",
    "time_to_peak_frac",
    "path_ratio",
    "time_to_start_s",
    "reach_speed_frac",
)
#: The measures compared between simulation and the study.
KINEMATIC_MEASURES = (
    "n_peaks",
    "single_peak",
    "peak_speed_mps",
    "time_to_peak_frac",
    "path_ratio",
    "time_to_start_s",
    "reach_speed_frac",
)
#: The fraction of a movement's straight distance that marks its start (``time_to_start_s``).
START_FRACTION = 0.05


@dataclass(frozen=True)
class KinematicsOptions:
    """Settings of the kinematics procedure.

    Attributes:
        rate_hz: resampling rate [Hz] (the study logged at about 40 Hz).
        cutoff_hz: low-pass cut-off [Hz]; 0 turns the filter off.
        filter_order: Butterworth order (applied twice: zero phase).
        peak_fraction: a velocity peak counts when its height and its prominence are both at
            least this fraction of the movement's peak speed [-].
    """

    rate_hz: float = 40.0
    cutoff_hz: float = 6.0
    filter_order: int = 2
    peak_fraction: float = 0.1

    def __post_init__(self) -> None:
        if not self.rate_hz > 0:
            raise ValueError(f"rate_hz must be > 0, got {self.rate_hz}")
        if not 0 <= self.cutoff_hz < 0.5 * self.rate_hz:
            raise ValueError(
                f"cutoff_hz must be in [0, {0.5 * self.rate_hz:g}) (below Nyquist), got {self.cutoff_hz}"
            )
        if not 0 < self.peak_fraction < 1:
            raise ValueError(f"peak_fraction must be in (0, 1), got {self.peak_fraction}")
        if self.filter_order < 1:
            raise ValueError(f"filter_order must be >= 1, got {self.filter_order}")

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def movement_kinematics(
    t_s: np.ndarray,
    target: np.ndarray,
    a_m: np.ndarray,
    b_m: np.ndarray,
    options: KinematicsOptions = KinematicsOptions(),
) -> pd.DataFrame:
    """Kinematics of every movement of one trial's log.

    Args:
        t_s: sample times [s], increasing.
        target: the active target at each sample.
        a_m, b_m: the command's two ring-plane coordinates [m].
        options: the procedure's settings.

    Returns:
        One row per movement (numbered from 1 in log order) with :data:`KINEMATIC_COLUMNS`.
    """
    t = np.asarray(t_s, dtype=float)
    a = np.asarray(a_m, dtype=float)
    b = np.asarray(b_m, dtype=float)
    tg = np.asarray(target)
    keep = np.isfinite(t) & np.isfinite(a) & np.isfinite(b)
    t, a, b, tg = t[keep], a[keep], b[keep], tg[keep]
    if len(t) < 2:
        return pd.DataFrame(columns=list(KINEMATIC_COLUMNS))
    step = 1.0 / options.rate_hz
    grid = np.arange(t[0], t[-1] + 0.5 * step, step)
    ai = np.interp(grid, t, a)
    bi = np.interp(grid, t, b)
    tgi = tg[np.clip(np.searchsorted(t, grid, side="right") - 1, 0, len(t) - 1)]
    n_pad = 3 * (options.filter_order + 1)
    if options.cutoff_hz > 0 and len(grid) > n_pad:
        num, den = butter(options.filter_order, options.cutoff_hz / (0.5 * options.rate_hz))
        ai = filtfilt(num, den, ai)
        bi = filtfilt(num, den, bi)
    speed = np.r_[0.0, np.hypot(np.diff(ai), np.diff(bi)) * options.rate_hz]
    cuts = np.flatnonzero(np.diff(tgi) != 0) + 1
    starts = np.r_[0, cuts]
    ends = np.r_[cuts, len(tgi)]
    rows = []
    for movement, (s, e) in enumerate(zip(starts, ends, strict=True), start=1):
        if e - s < 3:
            continue
        v = speed[s:e]
        peak = float(v.max())
        if peak > 0:
            floor = options.peak_fraction * peak
            peaks, _ = find_peaks(v, height=floor, prominence=floor)
            n_peaks = max(len(peaks), 1)
        else:
            n_peaks = 0
        stop = min(e, len(grid) - 1)  # the movement ends at the next one's first sample
        pa, pb = ai[s : stop + 1], bi[s : stop + 1]
        path = float(np.hypot(np.diff(pa), np.diff(pb)).sum())
        chord = float(np.hypot(pa[-1] - pa[0], pb[-1] - pb[0]))
        away = np.flatnonzero(np.hypot(pa - pa[0], pb - pb[0]) >= START_FRACTION * chord)
        started = grid[s + int(away[0])] - grid[s] if chord > 1e-9 and away.size else float("nan")
        rows.append(
            {
                "movement": movement,
                "target": int(tgi[s]),
                "duration_s": float(grid[stop] - grid[s]),
                "n_peaks": n_peaks,
                "peak_speed_mps": peak,
                "time_to_peak_frac": float(np.argmax(v)) / (e - s),
                "path_ratio": path / chord if chord > 1e-9 else float("nan"),
                "time_to_start_s": float(started),
                "reach_speed_frac": float(speed[stop]) / peak if peak > 0 else float("nan"),
            }
        )
    return pd.DataFrame(rows, columns=list(KINEMATIC_COLUMNS))


def summarize(kin: pd.DataFrame, by: Iterable[str]) -> pd.DataFrame:
    """Per group: mean peak count, single-peak fraction, mean peak speed, mean time to peak,
    median path ratio, and the number of movements."""
    keys = list(by)
    g = kin.groupby(keys, sort=True) if keys else kin.groupby(np.zeros(len(kin)))
    out = pd.DataFrame(
        {
            "movements": g.size(),
            "n_peaks": g["n_peaks"].mean(),
            "single_peak": g["n_peaks"].apply(lambda s: float((s == 1).mean())),
            "peak_speed_mps": g["peak_speed_mps"].mean(),
            "time_to_peak_frac": g["time_to_peak_frac"].mean(),
            "path_ratio": g["path_ratio"].median(),
            "time_to_start_s": g["time_to_start_s"].mean(),
            "reach_speed_frac": g["reach_speed_frac"].mean(),
        }
    )
    return out.reset_index()


# --- the study's raw logs --------------------------------------------------------------------

#: The study's ``ring_id`` -> (R, W) [m] (its files number rings unlike the paper).
STUDY_RINGS = {1: (0.06, 0.02), 2: (0.12, 0.02), 3: (0.06, 0.01), 4: (0.12, 0.01)}
#: The study's ``alpha_id`` (the human's share code) -> gamma.
STUDY_GAMMA = {5: 0.0, 3: 0.4, 1: 0.8}
#: Trials of the main phase in the raw logs (1-12 are training).
STUDY_MAIN_TRIALS = range(13, 25)


def study_raw_kinematics(
    folder: Path | str, options: KinematicsOptions = KinematicsOptions()
) -> pd.DataFrame:
    """Kinematics of the human command in the study's ``raw_logs/`` (main phase only).

    Args:
        folder: the ``raw_logs`` folder (``partN/partN_header.csv`` and ``partN/trialK.csv``).
        options: the procedure's settings.

    Returns:
        One row per movement with ``participant, gamma, radius_m, width_m, trial`` and
        :data:`KINEMATIC_COLUMNS`.

    Raises:
        ValueError: a folder without any readable participant.
    """
    folder = Path(folder)
    frames = []
    for part in sorted(folder.glob("part*"), key=lambda p: (len(p.name), p.name)):
        header = part / f"{part.name}_header.csv"
        if not header.is_file():
            continue
        pid = int(part.name.removeprefix("part"))
        head = pd.read_csv(header, usecols=["trial_number", "alpha_id", "ring_id"])
        for row in head.itertuples():
            if int(row.trial_number) not in STUDY_MAIN_TRIALS:
                continue
            path = part / f"trial{int(row.trial_number)}.csv"
            if not path.is_file():
                continue
            log = pd.read_csv(path, usecols=["target_id", "hy", "hz", "times_from_start"])
            kin = movement_kinematics(
                log["times_from_start"].to_numpy(),
                log["target_id"].to_numpy(),
                log["hy"].to_numpy(),
                log["hz"].to_numpy(),
                options,
            )
            radius, width = STUDY_RINGS[int(row.ring_id)]
            kin.insert(0, "trial", int(row.trial_number))
            kin.insert(0, "width_m", width)
            kin.insert(0, "radius_m", radius)
            kin.insert(0, "gamma", STUDY_GAMMA[int(row.alpha_id)])
            kin.insert(0, "participant", pid)
            frames.append(kin)
    if not frames:
        raise ValueError(f"{folder}: no partN/partN_header.csv with main-phase trial logs")
    return pd.concat(frames, ignore_index=True)


def trajectory_kinematics(
    trajectories: pd.DataFrame,
    trials: pd.DataFrame,
    options: KinematicsOptions = KinematicsOptions(),
) -> pd.DataFrame:
    """Kinematics of the human command in a run's ``trajectories.parquet``.

    Args:
        trajectories: the 40 Hz logs (``trial, t_s, target`` and the human command's two
            ring-plane coordinates, ``uh_a, uh_b`` or ``uh_y, uh_z``).
        trials: the run's trials table (``trial, participant, ring, gamma`` and ``radius_m``,
            ``width_m`` where present) to label each trial.
        options: the procedure's settings.
    """
    a_col, b_col = ("uh_a", "uh_b") if "uh_a" in trajectories.columns else ("uh_y", "uh_z")
    frames = []
    keys = [
        c for c in ("participant", "gamma", "radius_m", "width_m", "ring") if c in trials.columns
    ]
    labels = trials.set_index("trial")[keys]
    for trial, log in trajectories.groupby("trial", sort=True):
        kin = movement_kinematics(
            log["t_s"].to_numpy(),
            log["target"].to_numpy(),
            log[a_col].to_numpy(),
            log[b_col].to_numpy(),
            options,
        )
        for k in reversed(keys):
            kin.insert(0, k, labels.at[trial, k])
        kin.insert(0, "trial", trial)
        frames.append(kin)
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def movement_time_shape(mt: pd.DataFrame, by: Iterable[str]) -> pd.DataFrame:
    """Shape of the movement-time distribution per group: skewness (pooled over participants),
    fraction of movements longer than twice the group's median, mean within-participant CV,
    and the SDs between participants (of their means) and within them [s]."""
    from scipy.stats import skew

    keys = list(by)
    rows = []
    for key, g in mt.groupby(keys, sort=True):
        per = g.groupby("participant")["mt_s"]
        rows.append(
            {
                **dict(zip(keys, key if isinstance(key, tuple) else (key,), strict=True)),
                "skewness": float(skew(g["mt_s"])) if len(g) > 2 else float("nan"),
                "over_2x_median": float((g["mt_s"] > 2.0 * g["mt_s"].median()).mean()),
                "cv_within": float((per.std(ddof=1) / per.mean()).mean()),
                "sd_between_s": float(per.mean().std(ddof=1)),
                "sd_within_s": float(per.std(ddof=1).mean()),
            }
        )
    return pd.DataFrame(rows)
