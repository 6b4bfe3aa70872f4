"""compare answers both questions: arbiter against arbiter (simulated, known answers), and a
simulated run beside real data."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from fittsbench.analysis.compare import compare_paths
from fittsbench.analysis.verdicts import VerdictOptions, fit_verdict, verdict_from_folders
from fittsbench.cli import app
from fittsbench.config.scenario import parse_scenario
from fittsbench.core.errors import ResultsError
from fittsbench.core.registry import set_plugin_paths
from fittsbench.pipelines import score_file
from fittsbench.runner.executor import ExecutorOptions
from fittsbench.scored_run import run_scenario

from ..conftest import small_scenario_dict

REPO = Path(__file__).resolve().parents[2]

#: The known delay of the slower arbiter [s] (a whole number of 2 ms control steps).
DELAY_S = 0.1

KNOWN_ANSWER = {
    "name": "known_answer",
    "seed": 3,
    "task": {
        "rings": [
            {"radius_m": 0.06, "width_m": 0.02, "reference_duration_s": 0.8},
            {"radius_m": 0.12, "width_m": 0.01, "reference_duration_s": 1.3},
        ],
        "trial_timeout_s": 30,
    },
    # gamma 0: the operator alone (no difference); gamma 1: the robot's open-loop reference
    # alone (every movement exactly DELAY_S slower under the delayed arbiter)
    "autonomy": {"levels": [0.0, 1.0]},
    "arbiters": [
        {"name": "linear_blend"},
        {
            "name": "tests.plugins.delayed:DelayedRobot",
            "label": "delayed",
            "params": {"delay_s": DELAY_S},
        },
        # the linear blend, bit for bit (a contract of policy_blend)
        {
            "name": "policy_blend",
            "label": "same",
            "params": {"goal_known": True, "weight": "constant"},
        },
        # more of the robot's command: faster at gamma 0, the linear blend at gamma 1
        {"name": "tests.plugins.known_answers:MoreAssisted", "label": "assisted"},
        # gives up on any movement longer than 1 s: fails trials, its completed movements fast
        {"name": "tests.plugins.known_answers:GivesUp", "label": "gives_up"},
    ],
    "human": {"population": "min_jerk", "participants": 4},
}


def _run(root: Path, name: str, **changes) -> Path:
    data = {**KNOWN_ANSWER, **changes}
    out = root / name
    # The known-answer arbiter is a plug-in of this repository's tests: named on purpose.
    set_plugin_paths([REPO])
    try:
        run_scenario(parse_scenario(data), out, ExecutorOptions(jobs=1), progress=False)
    finally:
        set_plugin_paths([])
    return out


@pytest.fixture(scope="module")
def known_runs(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("verdict_runs")
    arbiters = KNOWN_ANSWER["arbiters"]
    return {
        "all": _run(root, "all"),
        "reference": _run(root, "reference", arbiters=arbiters[:1]),
        "delayed": _run(root, "delayed", arbiters=arbiters[1:2]),
    }


@pytest.mark.slow  # the known-answer runs take half a minute (`.ci/run` runs -m slow)
def test_delayed_arbiter_is_found_slower_by_the_known_constant(known_runs) -> None:
    verdict, _ = verdict_from_folders(
        [known_runs["all"]], VerdictOptions(random_effects="intercept+cell", margin_s=0.01)
    )
    assert verdict.arbiters == ["linear_blend", "delayed", "same", "assisted", "gives_up"]
    cells = verdict.cells[verdict.cells["arbiter"] == "delayed"]
    at_one = cells[cells["gamma"] == 1.0]
    assert np.allclose(at_one["diff"], DELAY_S, atol=1e-9)
    assert (at_one["ci_low"] <= DELAY_S + 1e-9).all() and (
        at_one["ci_high"] >= DELAY_S - 1e-9
    ).all()
    assert (cells[cells["gamma"] == 0.0]["diff"] == 0.0).all()
    diffs = verdict.differences.set_index(["arbiter", "term"])
    b2 = diffs.loc[("delayed", "b2")]
    assert b2["estimate"] == pytest.approx(DELAY_S, abs=1e-6)
    assert b2["ci_low"] - 1e-9 <= DELAY_S <= b2["ci_high"] + 1e-9
    for term in ("a", "b1", "b3"):
        row = diffs.loc[("delayed", term)]
        assert abs(row["estimate"]) < 1e-6 and row["ci_low"] - 1e-9 <= 0.0 <= row["ci_high"] + 1e-9
    mean = verdict.mean_mt.set_index("arbiter").loc["delayed"]  # over gamma 0 and 1: half
    assert mean["diff"] == pytest.approx(DELAY_S / 2, abs=1e-6)
    rank = verdict.ranking.set_index("arbiter")["rank"]
    assert rank["delayed"] > rank["linear_blend"] and rank["delayed"] > rank["same"]


@pytest.mark.parametrize("structure", ["paired", "intercept", "intercept+cell"])
@pytest.mark.slow  # the known-answer runs take half a minute (`.ci/run` runs -m slow)
def test_identical_arbiter_is_equivalent_within_a_small_margin(known_runs, structure) -> None:
    _, means = verdict_from_folders([known_runs["all"]], VerdictOptions())
    # the mixed models pool one residual variance over the arbiters compared: without the
    # failing arbiter's penalised cells, which would widen every interval
    verdict = fit_verdict(
        means,
        ["linear_blend", "delayed", "same"],
        VerdictOptions(random_effects=structure, margin_s=0.01),
    )
    same = verdict.cells[verdict.cells["arbiter"] == "same"]
    assert (same["diff"] == 0.0).all() and (same["p_tost"] < 0.05).all()
    b2 = verdict.differences.set_index(["arbiter", "term"]).loc[("delayed", "b2")]
    assert b2["ci_low"] - 1e-9 <= DELAY_S <= b2["ci_high"] + 1e-9  # the known constant
    mean = verdict.mean_mt.set_index("arbiter").loc["same"]
    assert abs(mean["diff"]) < 1e-9 and mean["diff_ci_low"] <= 0.0 <= mean["diff_ci_high"]
    if structure == "paired":  # the design's model: the mean difference is equivalent too
        assert mean["p_tost"] < 0.05 and mean["diff_se"] == 0.0


@pytest.mark.slow  # the known-answer runs take half a minute (`.ci/run` runs -m slow)
def test_known_answer_arbiters_get_the_verdicts_their_construction_implies(known_runs) -> None:
    verdict, means = verdict_from_folders([known_runs["all"]], VerdictOptions(margin_s=0.02))
    assert verdict.random_effects == "paired"
    mean = verdict.mean_mt.set_index("arbiter")
    labels = verdict.verdict_labels()
    rank = verdict.ranking.set_index("arbiter")["rank"]
    # identical: no difference at all, equivalent within 0.02 s, no failures
    assert mean.loc["same", "diff"] == 0.0 and mean.loc["same", "p_tost"] < 0.05
    assert set(labels["same"].values()) == {"n.s."}
    # slower by a known delay at gamma 1: half of it over gamma 0 and 1
    assert mean.loc["delayed", "diff"] == pytest.approx(DELAY_S / 2, abs=1e-6)
    assert rank["delayed"] > rank["linear_blend"]
    # more assisted: faster, its interval below zero
    assert mean.loc["assisted", "diff_ci_high"] < 0.0 and labels["assisted"]["mean_mt"] == "lower"
    assert rank["assisted"] < rank["linear_blend"]
    # failing: its failures counted and tested, never ranked ahead of the reference
    totals = verdict.outcome_totals().set_index("arbiter")
    assert totals.loc["gives_up", "failed"] > 0 and totals.loc["linear_blend", "failed"] == 0
    assert "error" in totals.loc["gives_up", "kinds"]
    success = verdict.success.set_index("arbiter")
    assert success.loc["gives_up", "only_arbiter_failed"] == totals.loc["gives_up", "failed"]
    assert rank["gives_up"] > rank["linear_blend"]
    assert verdict.ranking.set_index("arbiter").loc["gives_up", "p_best"] == 0.0
    assert mean.loc["gives_up", "diff"] > 0.0  # the penalty: it is not faster on time either
    failed_cells = means[means["failed"]]
    assert set(failed_cells["arbiter"]) == {"gives_up"}
    text = verdict.to_text()
    assert "failed only here vs only in reference" in text and "penalised" in text
    # completed movements alone would have made it look fast
    done = means[(means["arbiter"] == "gives_up") & ~means["failed"]]
    assert (done["mt_s"] < 1.0 + 1e-9).all()
    # shared-control measures beside time: more assistance is a larger robot share
    measures = verdict.measures.set_index(["arbiter", "measure"])
    assert measures.loc[("assisted", "robot_share"), "ci_low"] > 0.0
    assert measures.loc[("same", "robot_share"), "diff"] == 0.0
    assert measures.loc[("same", "path_efficiency"), "diff"] == 0.0
    efficiency = measures.xs("path_efficiency", level="measure")["value"]
    assert ((efficiency > 0.3) & (efficiency <= 1.0)).all()
    assert "Shared-control measures" in text and "disagreement_m" in text
    # no printed interval is wider than 100x the observed spread of the cell means
    spread = float(means["mt_s"].std())
    for frame in (verdict.differences, verdict.coefficients):
        assert ((frame["ci_high"] - frame["ci_low"]) < 100 * spread).all()


@pytest.mark.slow  # the known-answer runs take half a minute (`.ci/run` runs -m slow)
def test_runs_differing_only_in_arbiters_are_compared_paired(known_runs) -> None:
    together, _ = verdict_from_folders([known_runs["all"]], VerdictOptions())
    result = compare_paths([known_runs["reference"], known_runs["delayed"]], fmt="json")
    assert result.kind == "verdict"
    payload = json.loads(result.text)["verdict"]
    assert payload["arbiters"] == ["linear_blend", "delayed"]
    apart = pd.DataFrame(payload["differences"]).set_index("term")["estimate"]
    joint = together.differences.set_index(["arbiter", "term"])["estimate"]["delayed"]
    assert np.allclose(apart[["a", "b1", "b2", "b3"]], joint[["a", "b1", "b2", "b3"]], atol=1e-6)
    text = compare_paths([known_runs["reference"], known_runs["delayed"]]).text
    assert "Differences from the reference" in text and "Precision" in text


@pytest.mark.slow  # the known-answer runs take half a minute (`.ci/run` runs -m slow)
def test_other_differences_and_other_seeds_are_refused(known_runs, tmp_path) -> None:
    changed = tmp_path / "changed"
    shutil.copytree(known_runs["delayed"], changed)
    manifest = json.loads((changed / "manifest.json").read_text())
    manifest["scenario"]["rates"]["log_hz"] = 20.0
    (changed / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ResultsError, match=r"rates\.log_hz: 40\.0 \(reference\) vs 20\.0"):
        compare_paths([known_runs["reference"], changed])
    reseeded = tmp_path / "reseeded"
    shutil.copytree(known_runs["delayed"], reseeded)
    manifest = json.loads((reseeded / "manifest.json").read_text())
    manifest["seed"] = manifest["scenario"]["seed"] = 4
    (reseeded / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ResultsError, match="other seeds"):
        compare_paths([known_runs["reference"], reseeded])
    # the same arbiters at two seeds: still side by side, as before
    assert compare_paths([known_runs["delayed"], reseeded]).kind == "side_by_side"


@pytest.mark.slow  # long end-to-end check: `.ci/run` runs -m slow
def test_a_run_with_several_arbiters_reports_the_comparison(known_runs) -> None:
    report = (known_runs["all"] / "report.md").read_text()
    assert "## Arbiter comparison" in report and "### Paired contrasts" in report
    for name in ("verdict.json", "verdict_cells.csv", "plots/comparison_mt_vs_id.png"):
        assert (known_runs["all"] / name).is_file(), name
    assert "Arbiter comparison" in (known_runs["all"] / "report.html").read_text()
    assert not (known_runs["reference"] / "verdict.json").exists()  # one arbiter: no section


@pytest.mark.slow  # long end-to-end check: `.ci/run` runs -m slow
def test_cli_compare_out_writes_the_comparison_report(known_runs, tmp_path) -> None:
    out = tmp_path / "cmp"
    result = CliRunner().invoke(
        app,
        [
            "compare",
            str(known_runs["all"]),
            "--margin",
            "0.01",
            "--random-effects",
            "intercept+cell",
            "--out",
            str(out),
        ],
    )
    assert result.exit_code == 0, result.output
    assert "delayed" in result.output and "TOST" in result.output
    assert json.loads((out / "verdict.json").read_text())["random_effects"] == "intercept+cell"
    assert (out / "report.html").is_file() and (out / "plots" / "comparison_cells.png").is_file()
    bad = CliRunner().invoke(app, ["compare", str(known_runs["all"]), "--random-effects", "x"])
    assert bad.exit_code == 2 and "random effects 'x'" in bad.output


@pytest.fixture(scope="module")
def scored_study(study_data, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("study") / "scored"
    score_file(study_data / "all_data.csv", out)
    return out


@pytest.fixture(scope="module")
def small_run(tmp_path_factory) -> Path:
    """Two of the study's rings, gamma 0 and 0.8, two participants (8 trials)."""
    rings = [
        {"radius_m": 0.06, "width_m": 0.02, "reference_duration_s": 0.8},
        {"radius_m": 0.12, "width_m": 0.01, "reference_duration_s": 1.3},
    ]
    scenario = small_scenario_dict(
        name="two_rings", task={"rings": rings}, human={"participants": 2}
    )
    out = tmp_path_factory.mktemp("two_rings") / "run"
    run_scenario(parse_scenario(scenario), out, ExecutorOptions(jobs=1), progress=False)
    return out


def test_compare_run_with_scored_study_prints_the_simulation_beside_the_data(
    small_run, scored_study, tmp_path
) -> None:
    out = tmp_path / "beside"
    result = CliRunner().invoke(
        app, ["compare", str(small_run), str(scored_study), "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    text = result.output
    assert "beside the data" in text and "first movement: include" in text
    assert "R0.06-W0.02" in text  # the run's ring, matched by radius and width
    assert "b3" in text and "intercept+gamma+id" in text  # the study's fit structure
    cells = pd.read_csv(out / "data_cells.csv")
    assert set(cells["gamma"]) == {0.0, 0.8} and len(cells) == 4
    real = pd.read_csv(scored_study / "means.csv")
    real = real[(real["radius_m"] == 0.06) & (real["width_m"] == 0.02) & (real["gamma"] == 0.8)]
    assert cells.loc[cells["gamma"] == 0.8, "data_mt_s"].iloc[0] == pytest.approx(
        real["mt_s"].mean()
    )
    assert (out / "report.html").is_file()


def test_compare_run_with_a_lab_table_directly(small_run, study_data) -> None:
    result = compare_paths([small_run, study_data / "all_data.csv"])
    assert result.kind == "data"
    assert len(result.data.cells) == 4 and len(result.data.coefficients) == 4
    with pytest.raises(ResultsError, match="one to one"):
        compare_paths([small_run, small_run, study_data / "all_data.csv"])


@pytest.mark.slow  # long end-to-end check: `.ci/run` runs -m slow
def test_cli_power_finds_participants_by_simulation(write_scenario, tmp_path) -> None:
    scenario = write_scenario(
        small_scenario_dict(arbiters=[{"name": "linear_blend"}, {"name": "policy_blend"}])
    )
    out = tmp_path / "pool"
    args = ["power", str(scenario), "--arbiters", "linear_blend,policy_blend", "--effect"]
    args += ["mean_mt=0.5", "--participants", "2,3", "--draws", "2", "--out", str(out), "-j", "1"]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "Power to detect a difference of 0.5 s in mean_mt" in result.output
    assert "participants needed" in result.output or "no n up to 3" in result.output
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["scenario"]["human"]["participants"] == 6  # larger than the largest size
    bad = CliRunner().invoke(app, ["power", str(scenario), "--arbiters", "linear_blend"])
    assert bad.exit_code == 2 and "two arbiters" in bad.output
