"""`validate` and `compare` figures as `score`'s: every format asked (PDF with TrueType fonts),
error bars, and the study's two rings of equal ID (3.68 bits) told apart by marker and place."""

from __future__ import annotations

import re
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from fittsbench.cli import app
from fittsbench.report import comparison, validation_report
from tests.scoring.lab_tables import RINGS_M

runner = CliRunner()
EQUAL_ID = ("R0.06-W0.01", "R0.12-W0.02")


def study_cells(study_data) -> pd.DataFrame:
    """The study's participant x condition means, with ring labels as fittsbench writes them."""
    raw = pd.read_csv(study_data / "all_data.csv")
    return pd.DataFrame(
        {
            "participant": raw["part_id"],
            "ring": [f"R{RINGS_M[i][0]:g}-W{RINGS_M[i][1]:g}" for i in raw["ring_id"]],
            "gamma": raw["auto_num"],
            "id_bits": raw["fitts_id_num"],
            "mt_s": raw["average_mt"],
        }
    )


@pytest.fixture
def drawn(monkeypatch):
    """The figures the plot functions save, by file name (and still saved)."""
    figures = {}
    for module in (validation_report, comparison):
        original = module.save_figure_atomic

        def keep(path, figure, dpi=110, formats=("png",), original=original):
            figures[path.name] = figure
            return original(path, figure, dpi=dpi, formats=formats)

        monkeypatch.setattr(module, "save_figure_atomic", keep)
    return figures


def equal_id_points(ax) -> dict[str, set[float]]:
    """Marker -> x positions of the points drawn near ID 3.68."""
    points: dict[str, set[float]] = {}
    for line in ax.lines:
        x = line.get_xdata()
        if (
            len(x) == 1
            and abs(float(x[0]) - 3.68) < 0.1
            and line.get_marker() not in ("None", None, "_")
        ):
            points.setdefault(line.get_marker(), set()).add(round(float(x[0]), 4))
    return points


def assert_vector_files(folder, stem) -> None:
    pdf = (folder / f"{stem}.pdf").read_bytes()
    assert pdf.startswith(b"%PDF") and b"/FontFile2" in pdf
    assert not re.search(rb"/Subtype\s*/Type3", pdf)
    assert b"<svg" in (folder / f"{stem}.svg").read_bytes()[:2000]
    assert (folder / f"{stem}.png").is_file()


def test_validation_plot_has_error_bars_rings_apart_and_formats(study_data, tmp_path, drawn):
    real = study_cells(study_data)
    sim = real.assign(mt_s=real["mt_s"] * 1.05)
    validation_report.plot_mt_vs_id(
        real, sim, tmp_path / "v.png", error_bars="ci95", formats=("png", "pdf", "svg")
    )
    assert_vector_files(tmp_path, "v")
    ax = drawn["v.png"].axes[0]
    assert len(ax.containers) == 2 * 3 * 4  # real and simulated, 3 gammas x 4 rings
    bars = [c for c in ax.containers if c.has_yerr]
    assert len(bars) == len(ax.containers)
    points = equal_id_points(ax)
    assert len(points) == 2  # the two equal-ID rings have their own markers ...
    assert len(set.union(*points.values())) > 2  # ... and their own places along ID
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert set(EQUAL_ID) <= set(legend)
    assert "error bars: 95 % CI over participants (t)" in legend


def test_compare_plots_have_rings_apart_and_formats(study_data, tmp_path, drawn):
    real = study_cells(study_data)
    cells = (
        real.groupby(["ring", "gamma"])
        .agg(id_bits=("id_bits", "first"), data_mt_s=("mt_s", "mean"), sd=("mt_s", "std"))
        .reset_index()
    )
    half = 1.96 * cells["sd"] / np.sqrt(24)
    cells = cells.assign(
        arbiter="linear_blend",
        data_ci_low=cells["data_mt_s"] - half,
        data_ci_high=cells["data_mt_s"] + half,
        sim_mt_s=cells["data_mt_s"] * 1.1,
    )
    cells = cells.assign(sim_ci_low=cells["sim_mt_s"] - half, sim_ci_high=cells["sim_mt_s"] + half)
    result = SimpleNamespace(cells=cells, data="all_data.csv")
    comparison.plot_data_cells(result, tmp_path / "d.png", ("png", "pdf", "svg"))
    assert_vector_files(tmp_path, "d")
    for ax in drawn["d.png"].axes:
        assert all(c.has_yerr for c in ax.containers) and len(ax.containers) == 8
        points = equal_id_points(ax)
        assert len(points) == 2 and len(set.union(*points.values())) == 4
    verdict = SimpleNamespace(
        arbiters=["linear_blend", "other"],
        reference="linear_blend",
        gammas=[0.0, 0.4, 0.8],
        ids=sorted(real["id_bits"].unique()),
        coefficients=pd.DataFrame(
            {"arbiter": ["linear_blend"] * 2, "term": ["a", "b1"], "estimate": [-0.28, 0.53]}
        ),
        cells=cells.assign(arbiter="other", diff=0.1, ci_low=0.05, ci_high=0.15),
    )
    means = pd.concat([real.assign(arbiter="linear_blend"), real.assign(arbiter="other")])
    comparison.plot_mt_vs_id_by_gamma(verdict, means, tmp_path / "m.png", ("png", "pdf", "svg"))
    comparison.plot_cell_differences(verdict, tmp_path / "c.png", ("png", "pdf", "svg"))
    for stem in ("m", "c"):
        assert_vector_files(tmp_path, stem)
        for ax in drawn[f"{stem}.png"].axes:
            assert ax.containers and all(c.has_yerr for c in ax.containers)
            assert len(equal_id_points(ax)) == 2


def test_validate_and_compare_take_the_figure_formats(study_data, tmp_path) -> None:
    data = str(study_data / "all_times")
    for command in (["validate", "--data", data], ["compare", str(tmp_path), data]):
        out = tmp_path / command[0]
        result = runner.invoke(app, [*command, "--figure-format", "jpeg", "--out", str(out)])
        assert result.exit_code == 2, result.output
        assert "--figure-format: 'jpeg' is not valid; valid: png, pdf, svg" in result.output
        assert not out.exists()
