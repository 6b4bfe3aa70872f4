"""Shared-control measures per movement, from the 40 Hz log: how the movement went and what the
operator and the robot each did. Path lengths are those of the sampled polyline."""

from __future__ import annotations

import numpy as np

from fittsbench.analysis.measures import Measure, Movement, register


def path_efficiency(m: Movement) -> float:
    """Straight-line distance between the TCP's start and end over its path's length."""
    tcp = m.tcp
    path = float(np.linalg.norm(np.diff(tcp, axis=0), axis=1).sum())
    chord = float(np.linalg.norm(tcp[-1] - tcp[0]))
    return chord / path if path > 0 else np.nan


def human_path(m: Movement) -> float:
    """Length of the operator's command path in the ring plane [m]."""
    return float(np.hypot(np.diff(m.uh_y), np.diff(m.uh_z)).sum())


def robot_share(m: Movement) -> float:
    """Mean weight of the robot's command in the blend."""
    return float(np.mean(m.alpha))


def disagreement(m: Movement) -> float:
    """Mean distance between the operator's and the robot's commands in the ring plane [m]."""
    return float(np.mean(np.hypot(m.uh_y - m.ur_y, m.uh_z - m.ur_z)))


register(
    Measure(
        "path_efficiency",
        "-",
        "path efficiency",
        "movement",
        "The TCP's path efficiency: straight line between its start and end over the path "
        "(1: a straight line).",
        compute=path_efficiency,
        verdict=True,
        rank=20,
    )
)
register(
    Measure(
        "human_path_m",
        "m",
        "operator's path [m]",
        "movement",
        "Length of the operator's command path in the ring plane (the operator's effort).",
        compute=human_path,
        verdict=True,
        rank=21,
    )
)
register(
    Measure(
        "robot_share",
        "-",
        "robot's share",
        "movement",
        "The robot's mean share of the blend (the logged weight alpha).",
        compute=robot_share,
        verdict=True,
        rank=22,
    )
)
register(
    Measure(
        "disagreement_m",
        "m",
        "disagreement [m]",
        "movement",
        "Mean distance between the operator's and the robot's commands in the ring plane.",
        compute=disagreement,
        verdict=True,
        rank=23,
    )
)
