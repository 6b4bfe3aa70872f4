"""--resume is exact or refuses: every input pinned by content hash (scenario, population file,
robot model, code of the arbiters, the operator and the simulator, package versions), every part
checked against the trial the scenario expands to; damaged parts run again; every manifest value
round-trips."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from fittsbench.cli import app
from fittsbench.config.scenario import parse_scenario
from fittsbench.core.errors import ScenarioError
from fittsbench.runner.executor import SHIPPED_POPULATIONS
from fittsbench.runner.inputs import input_pins, robot_files
from fittsbench.runner.session import check_round_trip

from ..conftest import small_scenario_dict

runner = CliRunner()


@pytest.fixture(scope="module")
def complete(tmp_path_factory) -> tuple[Path, Path]:
    """A finished 2-participant run whose population is a file beside its scenario."""
    folder = tmp_path_factory.mktemp("exact")
    shutil.copy(SHIPPED_POPULATIONS / "min_jerk.yaml", folder / "people.yaml")
    data = small_scenario_dict(human={"participants": 2, "population": "people.yaml"})
    (folder / "scenario.yaml").write_text(yaml.safe_dump(data))
    out = folder / "run"
    result = runner.invoke(
        app, ["run", str(folder / "scenario.yaml"), "--out", str(out), "-q", "-j", "1"]
    )
    assert result.exit_code == 0, result.output
    return folder, out


def _interrupted_copy(complete, tmp_path: Path, drop: tuple[int, ...] = (1, 3)) -> Path:
    """The finished run as an interruption would leave it: some parts missing, no tables."""
    folder, out = complete
    work = tmp_path / "w"
    shutil.copytree(folder, work, ignore=shutil.ignore_patterns("run"))
    cut = Path(shutil.copytree(out, work / "run"))
    for t in drop:
        for f in (cut / "parts").glob(f"trial-{t:06d}.*"):
            f.unlink()
    for name in ("reaches.csv", "reaches.parquet", "trials.csv", "trials.parquet"):
        (cut / name).unlink()
    manifest = json.loads((cut / "manifest.json").read_text())
    manifest["status"] = "interrupted"
    manifest["base_dir"] = str(work)
    (cut / "manifest.json").write_text(json.dumps(manifest))
    return cut


def _resume(folder: Path):
    return runner.invoke(app, ["run", "--resume", str(folder), "-q", "-j", "1"])


def test_the_manifest_pins_every_input(complete) -> None:
    _, out = complete
    pins = json.loads((out / "manifest.json").read_text())["inputs"]
    assert set(pins) >= {"scenario", "population", "robot", "arbiters[0]", "human", "engine"}
    assert pins["population"]["file"] == "people.yaml"
    assert pins["robot"]["files"] > 10  # the MJCF and its meshes
    assert pins["arbiters[0]"]["class"].endswith("linear_blend:LinearBlend")


def test_an_untouched_interrupted_run_resumes_to_identical_tables(complete, tmp_path) -> None:
    cut = _interrupted_copy(complete, tmp_path)
    (cut / "parts" / ".trial-000001.json.abc.fbtmp.tmp").write_text("half")
    result = _resume(cut)
    assert result.exit_code == 0, result.output
    assert "2 run now" in result.output and "temporary file" in result.output
    assert (cut / "reaches.csv").read_bytes() == (complete[1] / "reaches.csv").read_bytes()
    assert not [p for p in cut.rglob("*") if ".fbtmp" in p.name]


def test_an_edited_population_file_is_refused(complete, tmp_path) -> None:
    cut = _interrupted_copy(complete, tmp_path)
    people = cut.parent / "people.yaml"
    data = yaml.safe_load(people.read_text())
    data["parameters"]["fitts_b_s"]["mean"] *= 1.1
    people.write_text(yaml.safe_dump(data))
    result = _resume(cut)
    assert result.exit_code == 2, result.output
    assert "cannot resume exactly" in result.output and "the population file" in result.output
    assert not (cut / "reaches.csv").exists()


def test_other_package_versions_are_refused(complete, tmp_path) -> None:
    cut = _interrupted_copy(complete, tmp_path)
    manifest = json.loads((cut / "manifest.json").read_text())
    manifest["versions"]["numpy"] = "0.0.1"
    (cut / "manifest.json").write_text(json.dumps(manifest))
    result = _resume(cut)
    assert result.exit_code == 2 and "package numpy: 0.0.1 then" in result.output


def test_changed_code_is_refused(complete, tmp_path) -> None:
    cut = _interrupted_copy(complete, tmp_path)
    manifest = json.loads((cut / "manifest.json").read_text())
    manifest["inputs"]["arbiters[0]"]["sha256"] = "0" * 64
    manifest["inputs"]["engine"]["sha256"] = "1" * 64
    (cut / "manifest.json").write_text(json.dumps(manifest))
    result = _resume(cut)
    assert result.exit_code == 2, result.output
    assert "the code of arbiters[0]" in result.output and "simulator code" in result.output


def test_a_manifest_without_pins_is_refused(complete, tmp_path) -> None:
    cut = _interrupted_copy(complete, tmp_path)
    manifest = json.loads((cut / "manifest.json").read_text())
    del manifest["inputs"]
    (cut / "manifest.json").write_text(json.dumps(manifest))
    result = _resume(cut)
    assert result.exit_code == 2 and "did not pin its inputs" in result.output


def test_a_part_of_another_trial_is_refused(complete, tmp_path) -> None:
    cut = _interrupted_copy(complete, tmp_path, drop=(1,))
    parts = cut / "parts"
    for suffix in (".json", ".reaches.parquet", ".traj.parquet"):
        shutil.copy(parts / f"trial-000002{suffix}", parts / f"trial-000000{suffix}")
    row = json.loads((parts / "trial-000000.json").read_text())
    row["trial"] = 0
    (parts / "trial-000000.json").write_text(json.dumps(row))
    result = _resume(cut)
    assert result.exit_code == 2, result.output
    assert "trial-000000: participant 2 in the part, 1 in the scenario" in result.output


def test_a_truncated_part_is_moved_aside_and_run_again(complete, tmp_path) -> None:
    cut = _interrupted_copy(complete, tmp_path, drop=(1,))
    part = cut / "parts" / "trial-000002.reaches.parquet"
    part.write_bytes(part.read_bytes()[:50])
    result = _resume(cut)
    assert result.exit_code == 0, result.output
    assert "2 run now" in result.output and "damaged part" in result.output
    assert (cut / "reaches.csv").read_bytes() == (complete[1] / "reaches.csv").read_bytes()
    assert list((cut / "parts").glob("damaged-*/trial-000002.reaches.parquet"))


@pytest.mark.parametrize(
    "change",
    [{"human": {"workspace_m": float("inf")}}, {"autonomy": {"duration_s": float("inf")}}],
    ids=["workspace", "duration"],
)
def test_infinite_values_never_reach_a_manifest(write_scenario, tmp_path, change) -> None:
    out = tmp_path / "never"
    result = runner.invoke(
        app, ["run", str(write_scenario(small_scenario_dict(**change))), "--out", str(out)]
    )
    assert result.exit_code == 2, result.output
    key = next(iter(change)) + "." + next(iter(next(iter(change.values()))))
    assert key in result.output
    assert not out.exists()


def test_non_finite_plugin_parameters_are_refused() -> None:
    sc = parse_scenario(
        small_scenario_dict(arbiters=[{"name": "linear_blend", "params": {"x": float("nan")}}])
    )
    with pytest.raises(ScenarioError, match=r"arbiters\[0\].params.x: nan is not a finite number"):
        check_round_trip(sc)


def test_every_shipped_scenario_round_trips() -> None:
    from fittsbench.config.scenario import load_scenario, shipped_scenarios

    for path in shipped_scenarios():
        check_round_trip(load_scenario(path))


def test_robot_files_of_fr3_are_its_mjcf_and_meshes(small_scenario) -> None:
    files = robot_files(small_scenario)
    assert files[0].name == "fr3.xml" and all(f.is_file() for f in files)
    assert any(f.suffix.lower() in (".stl", ".obj") for f in files)
    assert (
        input_pins(small_scenario)["robot"]["sha256"]
        == input_pins(small_scenario)["robot"]["sha256"]
    )


def test_plugin_parameters_json_cannot_hold_are_refused() -> None:
    sc = parse_scenario(
        small_scenario_dict(arbiters=[{"name": "linear_blend", "params": {"table": {1: 2.0}}}])
    )
    with pytest.raises(ScenarioError, match="does not read back the same"):
        check_round_trip(sc)


@pytest.mark.parametrize(
    ("key", "value"),
    [("scenario", 1e300), ("versions", 1.5), ("seed", "7"), ("status", ["x"]), ("inputs", 3)],
)
def test_a_manifest_value_of_the_wrong_kind_is_refused(complete, tmp_path, key, value) -> None:
    cut = _interrupted_copy(complete, tmp_path)
    manifest = json.loads((cut / "manifest.json").read_text())
    manifest[key] = value
    (cut / "manifest.json").write_text(json.dumps(manifest))
    for command in (["run", "--resume", str(cut)], ["compare", str(complete[1]), str(cut)]):
        result = runner.invoke(app, command)
        assert result.exit_code == 2, result.output
        assert f"'{key}' is" in result.output and "damaged" in result.output


def test_a_plugins_hash_covers_the_plugin_api_however_fittsbench_is_installed() -> None:
    """A shipped plug-in (a package of its own, fittsbench_arbiters) is hashed with the parts
    of fittsbench it imports whether fittsbench is an editable install (its sources in the
    tree) or a regular one (in site-packages, here: the folder holding it taken as installed)."""
    import numpy

    import fittsbench
    from fittsbench.runner.inputs import _followed

    installed = tuple(Path(m.__file__).resolve().parents[1] for m in (fittsbench, numpy))
    assert _followed("fittsbench.plugin.arbiter", "fittsbench_arbiters", installed)
    assert _followed("fittsbench_arbiters.qp_kernels", "fittsbench_arbiters", installed)
    assert not _followed("numpy.linalg", "fittsbench_arbiters", installed)
