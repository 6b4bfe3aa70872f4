"""Figures written atomically (the one place that saves matplotlib figures), and the styles
every plot shares: one colour per autonomy level, one marker per ring, labelled error bars.

A figure is saved as PNG (linked from the reports) and, on request, also as PDF and SVG beside
it (vector formats for a paper). :func:`render_figures` runs a plot function in a worker
process keeping the bytes it would write, and :func:`write_rendered` writes them in the main
process: the same files, byte for byte, as calling the plot function there.
"""

from __future__ import annotations

import io
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np
from scipy import stats

from fittsbench.core.errors import DataError
from fittsbench.core.io import write_with_atomic

#: Formats a figure can be written in; PNG is always written (the reports link it).
FIGURE_FORMATS = ("png", "pdf", "svg")
#: Error bars a plot can draw.
ERROR_BARS = ("se", "ci95")
#: Settings of every vector figure: fonts embedded as TrueType (PDF and PostScript).
VECTOR_RC: dict[str, Any] = {"pdf.fonttype": 42, "ps.fonttype": 42}
#: Markers of the rings, in order of (ID, R).
RING_MARKERS = "osD^v<>PX*"


def save_figure_atomic(
    path: Path, figure: Any, dpi: int = 110, formats: Sequence[str] = ("png",)
) -> Path:
    """Save a matplotlib figure as PNG atomically, and in every other of ``formats`` beside it.

    Args:
        path: destination file (``.png``); other formats get the same stem.
        figure: a matplotlib ``Figure``.
        dpi: resolution of the PNG [dots per inch].
        formats: among :data:`FIGURE_FORMATS`.
    """
    for fmt in dict.fromkeys(formats):
        if fmt == "png":
            continue

        def write(handle: Any, fmt: str = fmt) -> None:
            import matplotlib

            # TrueType (Type 42) fonts, not Type 3: publishers' PDF checks reject Type 3
            with matplotlib.rc_context(VECTOR_RC):  # type: ignore[arg-type]
                figure.savefig(handle, format=fmt, bbox_inches="tight")

        _save(path.with_suffix(f".{fmt}"), write)
    return _save(
        path, lambda handle: figure.savefig(handle, format="png", dpi=dpi, bbox_inches="tight")
    )


#: The files kept by :func:`render_figures` while it runs (``None``: write them).
_RENDERED: list[tuple[Path, bytes]] | None = None


def _save(path: Path, writer: Callable[[IO[bytes]], None]) -> Path:
    if _RENDERED is None:
        return write_with_atomic(path, writer)
    buffer = io.BytesIO()
    writer(buffer)
    _RENDERED.append((path, buffer.getvalue()))
    return path


def render_figures(
    plot: Callable[..., Any], *args: Any, **kwargs: Any
) -> tuple[Any, list[tuple[Path, bytes]]]:
    """Call a plot function that saves through :func:`save_figure_atomic`, keeping each file
    it would write as ``(path, bytes)`` instead (in order); returns its value and the files."""
    global _RENDERED
    previous, _RENDERED = _RENDERED, []
    try:
        value = plot(*args, **kwargs)
        return value, _RENDERED
    finally:
        _RENDERED = previous


def write_rendered(files: Sequence[tuple[Path, bytes]]) -> None:
    """Write the files of :func:`render_figures`, each atomically, in their order."""
    for path, data in files:

        def write(handle: IO[bytes], data: bytes = data) -> None:
            handle.write(data)

        write_with_atomic(path, write)


def parse_figure_formats(items: Sequence[str] | str | None) -> tuple[str, ...]:
    """``("png", ...)`` from ``"pdf,svg"`` or a list of such strings (PNG always included).

    Raises:
        DataError: an unknown format.
    """
    if items is None:
        return ("png",)
    values = [items] if isinstance(items, str) else list(items)
    out = ["png"]
    for item in values:
        for part in str(item).split(","):
            fmt = part.strip().lower().lstrip(".")
            if not fmt:
                continue
            if fmt not in FIGURE_FORMATS:
                raise DataError(
                    f"--figure-format: {fmt!r} is not valid; valid: {', '.join(FIGURE_FORMATS)}"
                )
            out.append(fmt)
    return tuple(dict.fromkeys(out))


def check_error_bars(kind: str) -> str:
    """``kind`` if it is one of :data:`ERROR_BARS`."""
    if kind not in ERROR_BARS:
        raise DataError(f"--error-bars: {kind!r} is not valid; valid: {', '.join(ERROR_BARS)}")
    return kind


def gamma_color(gamma: float) -> tuple[float, float, float, float]:
    """The colour of an autonomy level, the same in every plot (viridis at 0.9 gamma)."""
    from matplotlib import colormaps

    return colormaps["viridis"](0.9 * float(np.clip(gamma, 0.0, 1.0)))


def error_half_width(values: np.ndarray, kind: str) -> float:
    """Half-width of an error bar over participants: one SE, or the 95 % t interval."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    n = len(values)
    if n < 2:
        return 0.0
    se = float(np.std(values, ddof=1) / np.sqrt(n))
    return se if kind == "se" else se * float(stats.t.ppf(0.975, n - 1))


def error_label(kind: str) -> str:
    """What an error bar shows, for a legend or caption."""
    return (
        "error bars: ±1 SE over participants"
        if kind == "se"
        else "error bars: 95 % CI over participants (t)"
    )


#: Units of the measures fittsbench knows, by column name or suffix.
_UNITS = {"mt_s": "movement time [s]", "average_mt": "movement time [s]"}
_SUFFIX_UNITS = (("_mps", "m/s"), ("_s", "s"), ("_m", "m"), ("_bits", "bits"), ("_bps", "bits/s"))


def measure_label(measure: str) -> str:
    """Axis label of a measure with its unit where the name states it."""
    if measure in _UNITS:
        return _UNITS[measure]
    for suffix, unit in _SUFFIX_UNITS:
        if measure.endswith(suffix):
            return f"{measure} [{unit}]"
    return f"{measure} (units of the data)"


def ring_styles(rings: Any, span: float | None = None) -> tuple[dict[str, str], dict[str, float]]:
    """One marker per ring and a small offset along ID for rings of equal ID, so that every
    plot tells the equal-ID rings apart (the study's R0.06-W0.01 and R0.12-W0.02, 3.68 bits).

    Args:
        rings: a table with ``ring``, ``id_bits`` and optionally ``radius_m`` columns.
        span: the x range the offsets are a fraction of (default: the rings' ID range).

    Returns:
        ``(markers, offsets)``: ring label -> marker, ring label -> offset [bits].
    """
    import pandas as pd

    table = pd.DataFrame(rings)
    firsts = table.groupby("ring", sort=False).agg(
        id_bits=("id_bits", "first"),
        radius=("radius_m", "first") if "radius_m" in table.columns else ("id_bits", "first"),
    )
    order = sorted(
        firsts.index,
        key=lambda r: (
            float(firsts.loc[r, "id_bits"]),
            float(np.nan_to_num(float(firsts.loc[r, "radius"]))),
            str(r),
        ),
    )
    markers = {str(ring): RING_MARKERS[i % len(RING_MARKERS)] for i, ring in enumerate(order)}
    ids = firsts["id_bits"].astype(float)
    width = span if span is not None else (float(ids.max() - ids.min()) if len(ids) > 1 else 1.0)
    offsets: dict[str, float] = {}
    for _, same in ids.groupby(ids.round(3)):
        ordered = sorted(same.index, key=order.index)
        for k, ring in enumerate(ordered):
            offsets[str(ring)] = (k - (len(ordered) - 1) / 2) * 0.025 * (width or 1.0)
    return markers, offsets
