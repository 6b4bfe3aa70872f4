"""The work after the trials in worker processes writes the same files, byte for byte, as in
the main process: the per-arbiter mixed models, the plots, the verdict, the trajectories."""

from __future__ import annotations

import json
import shutil
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import matplotlib
import pandas as pd
import pytest
from matplotlib.figure import Figure

from fittsbench.config.scenario import parse_scenario
from fittsbench.pipelines import ScoreOptions, score_tables
from fittsbench.report.figures import render_figures, save_figure_atomic, write_rendered
from fittsbench.runner.executor import ExecutorOptions, worker_pool
from fittsbench.scored_run import run_scenario

from ..conftest import small_scenario_dict
from ..scoring.synthetic import make_reaches


def _files(folder: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(folder)): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and p.parts[len(folder.parts)] != "parts"
    }


def _assert_same_files(a: Path, b: Path, skip: tuple[str, ...] = ()) -> None:
    fa, fb = _files(a), _files(b)
    assert sorted(fa) == sorted(fb)
    different = [name for name in fa if name not in skip and fa[name] != fb[name]]
    assert not different, f"differ between {a.name} and {b.name}: {different}"


def _fixed_vector_files(monkeypatch: pytest.MonkeyPatch) -> None:
    """PDF and SVG bytes that do not change from one drawing to the next (their creation date
    and SVG's random id salt fixed; forked workers inherit both)."""
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "0")
    monkeypatch.setitem(matplotlib.rcParams, "svg.hashsalt", "fittsbench-test")


def _two_arbiters() -> pd.DataFrame:
    first = make_reaches(arbiter="linear_blend", seed=1, n_participants=5)
    second = make_reaches(arbiter="policy_blend", seed=2, n_participants=5, b3=-0.05)
    second["trial"] += int(first["trial"].max())
    return pd.concat([first, second], ignore_index=True)


@pytest.mark.slow  # long end-to-end: `.ci/run` runs it (`-m slow`)
def test_score_tables_in_workers_writes_the_same_files(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _fixed_vector_files(monkeypatch)
    reaches = _two_arbiters()
    options = ScoreOptions(
        figure_formats=("png", "svg", "pdf"), measures=("mt_s", "human_peak_speed_mps")
    )
    here = score_tables(reaches, tmp_path / "here", options)
    with ProcessPoolExecutor(max_workers=2) as pool:
        there = score_tables(reaches, tmp_path / "workers", options, executor=pool)
    assert here.files == there.files
    assert json.dumps(here.coefficients, default=str) == json.dumps(there.coefficients, default=str)
    assert any(name.endswith(".svg") for name in here.files)
    _assert_same_files(tmp_path / "here", tmp_path / "workers")


def test_rendered_figures_are_the_bytes_save_writes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _fixed_vector_files(monkeypatch)

    def plot(path: Path) -> str:
        figure = Figure(figsize=(3, 2))
        figure.add_subplot().plot([0, 1, 2], [1, 0, 2], label="γ = 0.4")
        save_figure_atomic(path, figure, formats=("png", "pdf", "svg"))
        return "drawn"

    plot(tmp_path / "direct" / "a.png")
    value, files = render_figures(plot, tmp_path / "kept" / "a.png")
    assert value == "drawn"
    assert [p.name for p, _ in files] == ["a.pdf", "a.svg", "a.png"]
    assert not (tmp_path / "kept").exists()  # nothing written while rendering
    write_rendered(files)
    _assert_same_files(tmp_path / "direct", tmp_path / "kept")


def test_worker_pool_of_one_job_is_this_process() -> None:
    with worker_pool(1) as pool:
        assert pool is None


def _resume_copy(source: Path, target: Path) -> None:
    """The finished trials of ``source`` as a folder whose tail has not run."""
    target.mkdir()
    shutil.copytree(source / "parts", target / "parts")
    manifest = json.loads((source / "manifest.json").read_text(encoding="utf-8"))
    manifest["status"] = "interrupted"
    for key in ("finished", "n_failed"):
        manifest.pop(key, None)
    (target / "manifest.json").write_text(json.dumps(manifest, indent=2), encoding="utf-8")


@pytest.mark.slow  # long end-to-end: `.ci/run` runs it (`-m slow`)
def test_run_tail_in_workers_matches_serial(tmp_path: Path) -> None:
    """Tables, scoring, verdict, plots and reports of a run: the same bytes with 1 and 2 jobs."""
    sc = parse_scenario(
        small_scenario_dict(
            human={"participants": 3},
            arbiters=[{"name": "linear_blend"}, {"name": "policy_blend"}],
        )
    )
    first = tmp_path / "first"
    run_scenario(sc, first, ExecutorOptions(jobs=1), progress=False)
    assert (first / "verdict.json").is_file() and (first / "plots").is_dir()
    for jobs in (1, 2):
        folder = tmp_path / f"tail{jobs}"
        _resume_copy(first, folder)
        summary = run_scenario(sc, folder, ExecutorOptions(jobs=jobs), resume=True, progress=False)
        assert summary.n_run == 0  # only the tail ran
        # manifest.json: the time the tail finished
        _assert_same_files(first, folder, skip=("manifest.json",))
