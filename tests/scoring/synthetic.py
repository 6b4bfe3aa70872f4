"""A synthetic reaches table that follows the adapted Fitts' law (no simulator needed)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

STUDY_RINGS = ((0.06, 0.02), (0.12, 0.02), (0.06, 0.01), (0.12, 0.01))

#: The columns of anova.csv, exactly as the scoring issue lists them (the schema under test).
ANOVA_COLUMNS = [
    "arbiter",
    "measure",
    "effect",
    "df_num",
    "df_den",
    "F",
    "p",
    "ges",
    "epsilon",
    "sphericity_p",
    "corrected",
    "SS",
    "SS_error",
    "MS",
    "MS_error",
    "ddof1",
    "ddof2",
    "p_unc",
    "p_GG_corr",
    "p_HF_corr",
    "eps_HF",
    "W_spher",
    "sphericity",
    "note",
]


def make_reaches(
    *,
    n_participants: int = 6,
    gammas: tuple[float, ...] = (0.0, 0.4, 0.8),
    rings: tuple[tuple[float, float], ...] = STUDY_RINGS,
    a: float = -0.28,
    b1: float = 0.54,
    b2: float = 0.10,
    b3: float = -0.18,
    noise_s: float = 0.05,
    participant_sd_s: float = 0.08,
    arbiter: str = "linear_blend",
    seed: int = 0,
    endpoint_sd_m: float | None = None,
) -> pd.DataFrame:
    """A reaches table following the adapted Fitts' law, 8 movements per trial.

    The first movement of each trial is flagged ``excluded`` and made 1 s slower, so tests can
    tell whether it was dropped.
    """
    rng = np.random.default_rng(seed)
    rows = []
    trial = 0
    for participant in range(1, n_participants + 1):
        offset = rng.normal(0.0, participant_sd_s)
        for order, (gamma, (radius, width)) in enumerate(
            [(g, r) for g in gammas for r in rings], start=1
        ):
            trial += 1
            amplitude = 2 * radius * math.sin(math.radians(80))
            id_bits = math.log2(amplitude / width + 1)
            for movement in range(1, 9):
                mt = a + b1 * id_bits + b2 * gamma + b3 * gamma * id_bits + offset
                mt += rng.normal(0.0, noise_s) + (1.0 if movement == 1 else 0.0)
                row = {
                    "scenario": "synthetic",
                    "arbiter": arbiter,
                    "human_model": "min_jerk",
                    "participant": participant,
                    "trial": trial,
                    "order": order,
                    "ring": f"R{radius:g}-W{width:g}",
                    "radius_m": radius,
                    "width_m": width,
                    "amplitude_m": amplitude,
                    "id_bits": id_bits,
                    "gamma": gamma,
                    "movement": movement,
                    "target": movement,
                    "t_start_s": 0.0,
                    "t_reach_s": mt,
                    "mt_s": mt,
                    "excluded": movement == 1,
                    "human_mean_speed_mps": 0.1 + 0.01 * gamma + rng.normal(0, 0.005),
                    "human_peak_speed_mps": 0.3 + rng.normal(0, 0.01),
                    "robot_lead_m": 0.03 + rng.normal(0, 0.002),
                    "endpoint_along_m": (
                        rng.normal(0.0, endpoint_sd_m) if endpoint_sd_m else np.nan
                    ),
                    "endpoint_across_m": (
                        rng.normal(0.0, endpoint_sd_m) if endpoint_sd_m else np.nan
                    ),
                    "actual_amplitude_m": amplitude
                    + (rng.normal(0, 0.002) if endpoint_sd_m else 0),
                }
                rows.append(row)
    return pd.DataFrame(rows)
