"""Figures for a paper: PDF and SVG beside every PNG, units on the axes, labelled error bars,
one colour per gamma across plots, the equal-ID rings told apart (on the study's data)."""

from __future__ import annotations

import numpy as np
import pytest
from lab_tables import LAB_COLUMNS, lab_column_options, lab_conditions
from matplotlib.colors import to_rgba
from typer.testing import CliRunner

from fittsbench.cli import app
from fittsbench.pipelines import score_file
from fittsbench.report import markdown
from fittsbench.report.figures import gamma_color, measure_label

runner = CliRunner()


@pytest.mark.slow  # long end-to-end check: `.ci/run` runs -m slow
def test_every_plot_also_as_pdf_and_svg(study_data, tmp_path) -> None:
    path = tmp_path / "lab.csv"
    lab_conditions(study_data).to_csv(path, index=False)
    out = tmp_path / "out"
    result = runner.invoke(
        app,
        ["score", str(path), "--out", str(out), *lab_column_options(), "--measure", "TLX"]
        + ["--figure-format", "pdf,svg", "--error-bars", "ci95"],
    )
    assert result.exit_code == 0, result.output
    for stem in ("mt_vs_id", "box_data_mt_s", "box_data_TLX"):
        assert (out / "plots" / f"{stem}.png").is_file()
        assert (out / "plots" / f"{stem}.pdf").read_bytes().startswith(b"%PDF")
        assert b"<svg" in (out / "plots" / f"{stem}.svg").read_bytes()[:2000]
    report = (out / "report.md").read_text()
    assert "error bars: 95 % CI over participants (t)" in report
    assert "also as PDF, SVG beside each PNG" in report
    bad = runner.invoke(
        app,
        ["score", str(path), "--out", str(tmp_path / "o2"), *lab_column_options()]
        + ["--figure-format", "jpeg"],
    )
    assert bad.exit_code == 2 and "valid: png, pdf, svg" in bad.output


@pytest.fixture
def figures(monkeypatch):
    """Every figure the report draws, by file name, instead of saved."""
    drawn: dict[str, object] = {}

    def keep(path, figure, dpi=110, formats=("png",)):
        drawn[path.name] = figure
        return path

    monkeypatch.setattr(markdown, "save_figure_atomic", keep)
    return drawn


def test_axes_units_error_bars_colours_and_rings(study_data, tmp_path, figures) -> None:
    path = tmp_path / "lab.csv"
    lab_conditions(study_data).to_csv(path, index=False)
    score_file(path, tmp_path / "out", ["TLX"], column_map=dict(LAB_COLUMNS))
    mt = figures["mt_vs_id.png"].axes[0]
    assert mt.get_xlabel() == "index of difficulty ID [bits]"
    assert mt.get_ylabel() == "movement time [s]"
    legend = [t.get_text() for t in mt.get_legend().get_texts()]
    assert "error bars: ±1 SE over participants" in legend
    assert {"γ = 0", "γ = 0.4", "γ = 0.8"} <= set(legend)
    assert {"R0.06-W0.01", "R0.12-W0.02"} <= set(legend)
    # The two rings of equal ID (3.68 bits) have their own markers and x positions.
    points = {}
    for line in mt.lines:
        x = line.get_xdata()
        if (
            len(x) == 1
            and abs(float(x[0]) - 3.68) < 0.1
            and line.get_marker() not in ("None", None, "_")
        ):
            points.setdefault(line.get_marker(), set()).add(round(float(x[0]), 4))
    assert len(points) == 2
    assert all(len(xs) == 1 for xs in points.values()) and len(set.union(*points.values())) == 2
    box = figures["box_data_mt_s.png"].axes[0]
    assert box.get_ylabel() == "movement time [s]"
    assert figures["box_data_TLX.png"].axes[0].get_ylabel() == "TLX (units of the data)"
    # One colour per gamma in both plots.
    for gamma in (0.0, 0.4, 0.8):
        colour = np.array(to_rgba(gamma_color(gamma)))
        in_mt = [ln for ln in mt.lines if np.allclose(to_rgba(ln.get_color()), colour)]
        in_box = [p for p in box.patches if np.allclose(p.get_facecolor()[:3], colour[:3])]
        assert in_mt and len(in_box) == 4, gamma


def test_measure_labels_carry_units() -> None:
    assert measure_label("mt_s") == "movement time [s]"
    assert measure_label("human_mean_speed_mps") == "human_mean_speed_mps [m/s]"
    assert measure_label("robot_lead_m") == "robot_lead_m [m]"
