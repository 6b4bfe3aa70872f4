"""Path deviation: how far the TCP strays from the straight line of its movement.

Movement error after MacKenzie, Kauppinen & Silfverberg (CHI 2001), taken about the
movement's own chord: the mean distance of the TCP's samples from the straight line between
its first and last sample [m] (0: a straight path). Beside ``path_efficiency`` (a ratio of
lengths) it tells a wide detour from a wobble along the line.

This module is the whole of the measure: the package imports it, and scoring, the report,
``fittsbench compare`` and the verdict pick it up from the table.
"""

from __future__ import annotations

import numpy as np

from fittsbench.analysis.measures import Measure, Movement, register


def path_deviation(m: Movement) -> float:
    """Mean distance of the TCP's samples from its start-to-end line [m]."""
    offsets = m.tcp - m.tcp[0]
    squared = np.einsum("ij,ij->i", offsets, offsets)
    chord = offsets[-1]
    length = float(np.sqrt(chord @ chord))
    if length == 0.0:
        return float(np.mean(np.sqrt(squared)))
    along = offsets @ (chord / length)
    return float(np.mean(np.sqrt(np.maximum(squared - along * along, 0.0))))


register(
    Measure(
        "path_deviation_m",
        "m",
        "path deviation [m]",
        "movement",
        "Mean distance of the TCP's samples from the straight line between its start and end "
        "(movement error about the movement's chord).",
        compute=path_deviation,
        compare=True,
        verdict=True,
        rank=24,
    )
)
