"""Shared-control measures per movement, from a run's 40 Hz trajectories.

Papers on shared control report beside the movement time how the movement went and what the
operator and the robot each did. Per movement (from the target's activation to its reach):

* ``path_efficiency``: straight-line distance between the TCP's start and end points over the
  length of the TCP's path (1: a straight line) [-];
* ``human_path_m``: length of the operator's command path in the ring plane, the operator's
  effort [m] (its mean speed is ``human_mean_speed_mps`` of the reaches table);
* ``robot_share``: mean weight of the robot's command in the blend, the logged ``alpha`` [-];
* ``disagreement_m``: mean distance between the operator's and the robot's commands in the
  ring plane [m].

Samples are the log's (40 Hz by default), so path lengths are those of the sampled polyline.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

SHARED_CONTROL_MEASURES = ("path_efficiency", "human_path_m", "robot_share", "disagreement_m")

MEASURE_UNITS = {
    "path_efficiency": "-",
    "human_path_m": "m",
    "robot_share": "-",
    "disagreement_m": "m",
}

#: Trajectory columns the measures need.
TRAJECTORY_NEEDS = (
    "trial",
    "t_s",
    "uh_y",
    "uh_z",
    "ur_y",
    "ur_z",
    "tcp_x",
    "tcp_y",
    "tcp_z",
    "alpha",
)


def shared_control_measures(reaches: pd.DataFrame, trajectories: pd.DataFrame) -> pd.DataFrame:
    """A copy of ``reaches`` with the :data:`SHARED_CONTROL_MEASURES` columns (NaN where a
    movement has fewer than two samples, or the trajectories lack a column)."""
    out = reaches.copy()
    values = {m: np.full(len(out), np.nan) for m in SHARED_CONTROL_MEASURES}
    if any(c not in trajectories.columns for c in TRAJECTORY_NEEDS) or out.empty:
        return out.assign(**values)
    traj = trajectories.sort_values(["trial", "t_s"], kind="stable")
    trial_col = traj["trial"].to_numpy()
    bounds = np.flatnonzero(np.diff(trial_col)) + 1
    starts = np.concatenate([[0], bounds])
    ends = np.concatenate([bounds, [len(trial_col)]])
    span = {int(trial_col[s]): (s, e) for s, e in zip(starts, ends, strict=True)}
    cols = {c: traj[c].to_numpy(float) for c in TRAJECTORY_NEEDS if c != "trial"}
    t_all = cols["t_s"]
    for i, (trial, t0, t1) in enumerate(
        zip(
            out["trial"].to_numpy(),
            out["t_start_s"].to_numpy(float),
            out["t_reach_s"].to_numpy(float),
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
        tcp = np.column_stack([cols["tcp_x"][lo:hi], cols["tcp_y"][lo:hi], cols["tcp_z"][lo:hi]])
        path = float(np.linalg.norm(np.diff(tcp, axis=0), axis=1).sum())
        chord = float(np.linalg.norm(tcp[-1] - tcp[0]))
        values["path_efficiency"][i] = chord / path if path > 0 else np.nan
        hy, hz = cols["uh_y"][lo:hi], cols["uh_z"][lo:hi]
        values["human_path_m"][i] = float(np.hypot(np.diff(hy), np.diff(hz)).sum())
        values["robot_share"][i] = float(np.mean(cols["alpha"][lo:hi]))
        values["disagreement_m"][i] = float(
            np.mean(np.hypot(hy - cols["ur_y"][lo:hi], hz - cols["ur_z"][lo:hi]))
        )
    return out.assign(**values)
