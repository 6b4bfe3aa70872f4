"""Trajectory plots of one trial: the commands and the TCP in the ring plane, speeds over time.

Drawn from the folder's ``trajectories.parquet`` alone (no simulation, no OpenGL): the left panel
shows the human's command ``u_h``, the robot's command ``u_r``, the blended command ``u`` and the
TCP (projected on the ring plane) with the ring's targets; the right panel shows their speeds in
the ring plane [m/s] with the moments a target was reached.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # files only: never needs a display

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pyarrow.parquet as pq
from matplotlib.patches import Circle

from fittsbench.core.errors import ResultsError, os_problem
from fittsbench.runner import results
from fittsbench.sim.task import RingGeometry, build_rings

#: Line colours, the same as the rendered markers.
PLOT_COLORS = {
    "human": "#2a6bf2",
    "robot": "#1ab34d",
    "blended": "#e51f26",
    "tcp": "#333333",
    "active": "#ff9e0d",
    "target": "#8c8c99",
}


@dataclass(frozen=True)
class TrialTrajectory:
    """A trial's log and what is needed to draw it.

    Attributes:
        trial: the trial number.
        info: the trial's row of ``trials.parquet``.
        ring: the trial's ring geometry (from the folder's scenario).
        log: the 40 Hz samples, sorted by time.
        tcp_2d: (n, 2) TCP projected on the ring plane, offsets from the ring origin [m].
    """

    trial: int
    info: dict
    ring: RingGeometry
    log: pd.DataFrame
    tcp_2d: np.ndarray


def load_trajectory(folder: Path, trial: int) -> TrialTrajectory:
    """Read one trial's trajectory and ring from a result folder.

    Raises:
        ResultsError: a missing or unreadable folder, table or trial.
    """
    from fittsbench.runner.session import scenario_from_manifest

    scenario = scenario_from_manifest(folder)
    trials = results.read_table(folder, "trials.parquet")
    rows = trials[trials["trial"] == trial]
    if rows.empty:
        lo, hi = int(trials["trial"].min()), int(trials["trial"].max())
        raise ResultsError(f"--trial: {folder} has no trial {trial}; valid: {lo}..{hi}")
    info = rows.iloc[0].to_dict()
    path = folder / "trajectories.parquet"
    if not path.is_file():
        raise ResultsError(f"{folder}: trajectories.parquet is missing")
    try:
        log = pq.read_table(path, filters=[("trial", "=", trial)]).to_pandas()
    except Exception as err:  # noqa: BLE001 - pyarrow raises several kinds for corrupt files
        raise ResultsError(f"{path}: unreadable ({type(err).__name__}: {err})") from None
    if log.empty:
        raise ResultsError(f"{path}: no samples for trial {trial}")
    log = log.sort_values("t_s", kind="stable").reset_index(drop=True)
    rings = build_rings(scenario.task, scenario.ring, scenario.autonomy.duration_s)
    ring = next((r for r in rings if r.label == info["ring"]), None)
    if ring is None:
        raise ResultsError(f"{folder}: trial {trial}'s ring {info['ring']} is not in the scenario")
    tcp = log[["tcp_x", "tcp_y", "tcp_z"]].to_numpy()
    tcp_2d = (tcp - ring.origin) @ ring.basis
    return TrialTrajectory(trial, info, ring, log, tcp_2d)


def planar_speed(t_s: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Speed [m/s] of a ring-plane path ``xy`` (n, 2) sampled at ``t_s`` [s] (central
    differences; one-sided at the ends)."""
    if len(t_s) < 2:
        return np.zeros(len(t_s))
    vx = np.gradient(xy[:, 0], t_s)
    vy = np.gradient(xy[:, 1], t_s)
    return np.hypot(vx, vy)


def plot_trial(
    folder: Path,
    trial: int,
    out: Path,
    *,
    dpi: int = 120,
    make_room: Callable[[], None] | None = None,
) -> Path:
    """Write the trajectory figure of ``trial`` to ``out`` (PNG), through a file beside it that
    takes ``out``'s name once written; ``make_room`` is called just before (``plot-trial
    --force`` moves an old image aside there, so a plot that fails leaves it where it was).

    Raises:
        ResultsError: a folder or trial that cannot be read, or an ``out`` that is not a PNG.
    """
    if out.suffix.lower() != ".png":
        raise ResultsError(f"--out: {out.name!r} must be a .png file")
    if not out.parent.exists():
        raise ResultsError(f"--out: folder {out.parent} does not exist")
    tr = load_trajectory(folder, trial)
    fig = trajectory_figure(tr)
    tmp = out.with_name(f".{out.name}.tmp.png")
    try:
        fig.savefig(tmp, dpi=dpi, format="png")
        if make_room is not None:
            make_room()
        os.replace(tmp, out)
    except OSError as err:
        raise os_problem(err, f"--out: cannot write {out}") from None
    finally:
        plt.close(fig)
        if tmp.exists():
            tmp.unlink()
    return out


def trajectory_figure(tr: TrialTrajectory) -> plt.Figure:
    """The two-panel figure (ring plane, speeds) of a loaded trajectory."""
    log, ring = tr.log, tr.ring
    t = log["t_s"].to_numpy()
    paths = {
        "human": ("u_h (human)", log[["uh_y", "uh_z"]].to_numpy()),
        "robot": ("u_r (robot)", log[["ur_y", "ur_z"]].to_numpy()),
        "blended": ("u (blended)", log[["u_y", "u_z"]].to_numpy()),
        "tcp": ("TCP", tr.tcp_2d),
    }
    fig, (ax_xy, ax_v) = plt.subplots(
        1, 2, figsize=(11, 4.6), width_ratios=(1, 1.35), layout="constrained"
    )
    for k, p in enumerate(ring.targets_2d):
        ax_xy.add_patch(
            Circle((p[0], p[1]), 0.5 * ring.width_m, fill=False, ec=PLOT_COLORS["target"], lw=1.0)
        )
        ax_xy.annotate(
            str(k), (p[0], p[1]), ha="center", va="center", fontsize=7, color=PLOT_COLORS["target"]
        )
    styles: dict[str, dict[str, Any]] = {
        key: {"lw": 1.0, "ls": "--"}
        if key == "tcp"
        else {"lw": 1.6}
        if key == "blended"
        else {"lw": 1.0, "alpha": 0.85}
        for key in paths
    }
    for key, (label, xy) in paths.items():
        ax_xy.plot(xy[:, 0], xy[:, 1], color=PLOT_COLORS[key], label=label, **styles[key])
    ax_xy.set_aspect("equal", adjustable="datalim")
    ax_xy.set_xlabel("ring horizontal [m]")
    ax_xy.set_ylabel("ring vertical [m]")
    ax_xy.set_title("ring plane (offsets from the ring centre)")
    ax_xy.legend(loc="upper right", fontsize=8, framealpha=0.85)
    ax_xy.grid(alpha=0.3)

    for key, (label, xy) in paths.items():
        ax_v.plot(t, planar_speed(t, xy), color=PLOT_COLORS[key], label=label, **styles[key])
    # A target is reached where the active target changes.
    target = log["target"].to_numpy()
    for tc in t[1:][np.diff(target) != 0]:
        ax_v.axvline(tc, color=PLOT_COLORS["active"], lw=0.8, alpha=0.7)
    ax_v.set_xlabel("time [s]")
    ax_v.set_ylabel("speed in the ring plane [m/s]")
    ax_v.set_title("speeds (orange: next target activated)")
    ax_v.set_xlim(t[0], t[-1] if t[-1] > t[0] else t[0] + 1.0)
    ax_v.set_ylim(bottom=0.0)
    ax_v.grid(alpha=0.3)
    info = tr.info
    fig.suptitle(
        f"trial {tr.trial}: {info['arbiter']}, gamma = {float(info['gamma']):g}, ring {info['ring']} "
        f"(ID {float(info['id_bits']):.2f} bits), participant {int(info['participant'])}, "
        f"{info['status']}",
        fontsize=10,
    )
    return fig
