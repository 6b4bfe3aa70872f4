"""The study's human-effort measures: human input speed and the robot's lead.

Per reach: the mean and peak speed of the human command in the ring plane [m/s], and the mean
distance by which the robot's autonomous command is closer to the active target than the
human's [m] (positive: the robot leads). ``fittsbench run`` writes them in the reaches table;
:func:`effort_from_trajectories` recomputes them from the 40 Hz trajectories for tables that
lack them.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

EFFORT_MEASURES = ("human_mean_speed_mps", "human_peak_speed_mps", "robot_lead_m")

#: Targets on the study's ring.
N_TARGETS = 9


def target_offset_m(target: np.ndarray, radius_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Ring-plane offset (y, z) of target ``k`` at angle ``2*pi*k/9`` from +z [m]."""
    angle = 2.0 * math.pi * np.asarray(target, dtype=float) / N_TARGETS
    radius = np.asarray(radius_m, dtype=float)
    return radius * np.sin(angle), radius * np.cos(angle)


def effort_from_trajectories(reaches: pd.DataFrame, trajectories: pd.DataFrame) -> pd.DataFrame:
    """Fill the effort columns of ``reaches`` from the trajectories table.

    Args:
        reaches: Needs ``trial, target, t_start_s, t_reach_s, radius_m``.
        trajectories: Needs ``trial, t_s, uh_y, uh_z, ur_y, ur_z`` (ring-plane offsets [m]).

    Returns:
        A copy of ``reaches`` with :data:`EFFORT_MEASURES` columns (NaN for reaches with fewer
        than two samples). Existing non-missing values are kept.
    """
    needed_r = ["trial", "target", "t_start_s", "t_reach_s", "radius_m"]
    needed_t = ["trial", "t_s", "uh_y", "uh_z", "ur_y", "ur_z"]
    out = reaches.copy()
    for column in EFFORT_MEASURES:
        if column not in out.columns:
            out[column] = np.nan
    if any(c not in reaches.columns for c in needed_r) or any(
        c not in trajectories.columns for c in needed_t
    ):
        return out
    traj = trajectories.sort_values(["trial", "t_s"])
    by_trial = {trial: block for trial, block in traj.groupby("trial")}
    for index, reach in out.iterrows():
        if all(pd.notna(reach[c]) for c in EFFORT_MEASURES):
            continue
        block = by_trial.get(reach["trial"])
        if block is None:
            continue
        window = block[(block["t_s"] >= reach["t_start_s"]) & (block["t_s"] <= reach["t_reach_s"])]
        if len(window) < 2:
            continue
        t = window["t_s"].to_numpy(float)
        hy, hz = window["uh_y"].to_numpy(float), window["uh_z"].to_numpy(float)
        ry, rz = window["ur_y"].to_numpy(float), window["ur_z"].to_numpy(float)
        dt = np.diff(t)
        good = dt > 0
        speed = np.hypot(np.diff(hy), np.diff(hz))[good] / dt[good]
        ty, tz = target_offset_m(np.array([reach["target"]]), np.array([reach["radius_m"]]))
        lead = np.hypot(hy - ty, hz - tz) - np.hypot(ry - ty, rz - tz)
        if pd.isna(reach["human_mean_speed_mps"]) and speed.size:
            out.at[index, "human_mean_speed_mps"] = float(np.mean(speed))
        if pd.isna(reach["human_peak_speed_mps"]) and speed.size:
            out.at[index, "human_peak_speed_mps"] = float(np.max(speed))
        if pd.isna(reach["robot_lead_m"]):
            out.at[index, "robot_lead_m"] = float(np.mean(lead))
    return out


def effort_summary(means: pd.DataFrame, group: str) -> dict[str, dict[str, float]]:
    """Mean of each available movement and trial measure (:data:`fittsbench.analysis.measures.
    MEASURES`) per gamma for one group."""
    from fittsbench.analysis.measures import MEASURES
    from fittsbench.analysis.scoring.means import gamma_key

    block = means[means["group"] == group]
    summary: dict[str, dict[str, float]] = {}
    for column in MEASURES.names("movement") + MEASURES.names("trial"):
        if column in block.columns and block[column].notna().any():
            per_gamma = block.groupby("gamma")[column].mean()
            summary[column] = {gamma_key(g): float(v) for g, v in per_gamma.items()}
    return summary
