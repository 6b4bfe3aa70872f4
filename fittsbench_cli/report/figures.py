"""Figures written atomically (the one place that saves matplotlib figures)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fittsbench.core.io import write_with_atomic


def save_figure_atomic(path: Path, figure: Any, dpi: int = 110) -> Path:
    """Save a matplotlib figure as PNG atomically.

    Args:
        path: destination file.
        figure: a matplotlib ``Figure``.
        dpi: resolution [dots per inch].
    """
    return write_with_atomic(
        path, lambda handle: figure.savefig(handle, format="png", dpi=dpi, bbox_inches="tight")
    )
