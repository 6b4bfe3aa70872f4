"""Fitts' law facts stated once: the Shannon index of difficulty and a ring's label."""

from __future__ import annotations

import math
from typing import Any, overload

import numpy as np

#: Decimals an autonomy level gamma is rounded to when movements are grouped into cells: two
#: levels equal at this resolution are one cell, so a scenario may not list both.
GAMMA_DECIMALS = 6


@overload
def shannon_id(amplitude_m: float, width_m: float) -> float: ...
@overload
def shannon_id(amplitude_m: Any, width_m: Any) -> Any: ...
def shannon_id(amplitude_m: Any, width_m: Any) -> Any:
    """Shannon index of difficulty ``ID = log2(A / W + 1)`` [bits].

    Args:
        amplitude_m: movement amplitude A [m] (a number, an array or a pandas Series).
        width_m: target width W [m], same shape or a number.

    Returns:
        A float for numbers, else an array (or Series) of the same shape.
    """
    if isinstance(amplitude_m, int | float) and isinstance(width_m, int | float):
        return math.log2(amplitude_m / width_m + 1.0)
    return np.log2(amplitude_m / width_m + 1.0)


def ring_label(radius_m: float, width_m: float) -> str:
    """Stable ring label, e.g. ``R0.06-W0.02``: rings are identified by (R, W), never a number.

    Args:
        radius_m: ring radius R [m].
        width_m: target width W [m].
    """
    return f"R{radius_m:.4g}-W{width_m:.4g}"
