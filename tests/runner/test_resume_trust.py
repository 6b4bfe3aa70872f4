"""--resume trusts nothing it has not checked: each part records its run (scenario sha256 and
seed) and its tables' sha256; swapped, emptied or foreign parts and stray files are found (the
note names them) and refused or run again; a plug-in's helper modules, the --plugin-path and
the runner's seeding are pinned."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from fittsbench.cli import app
from fittsbench.config.scenario import parse_scenario
from fittsbench.runner import inputs

from ..conftest import small_scenario_dict

runner = CliRunner()


@pytest.fixture(scope="module")
def complete(tmp_path_factory) -> Path:
    """A finished 2-participant run (4 trials)."""
    folder = tmp_path_factory.mktemp("trust")
    (folder / "scenario.yaml").write_text(
        yaml.safe_dump(small_scenario_dict(human={"participants": 2}))
    )
    out = folder / "run"
    result = runner.invoke(
        app, ["run", str(folder / "scenario.yaml"), "--out", str(out), "-q", "-j", "1"]
    )
    assert result.exit_code == 0, result.output
    return out


def _cut(complete: Path, tmp_path: Path, drop: tuple[int, ...] = (3,)) -> Path:
    cut = Path(shutil.copytree(complete, tmp_path / "cut"))
    for t in drop:
        for f in (cut / "parts").glob(f"trial-{t:06d}.*"):
            f.unlink()
    for name in ("reaches.csv", "reaches.parquet", "trials.csv", "trials.parquet"):
        (cut / name).unlink()
    manifest = json.loads((cut / "manifest.json").read_text())
    manifest["status"] = "interrupted"
    (cut / "manifest.json").write_text(json.dumps(manifest))
    return cut


def _resume(folder: Path, *extra: str):
    return runner.invoke(app, ["run", "--resume", str(folder), "-q", "-j", "1", *extra])


def _same_as(cut: Path, complete: Path) -> None:
    assert (cut / "reaches.csv").read_bytes() == (complete / "reaches.csv").read_bytes()
    assert (cut / "trials.csv").read_text().count("\n") == 5


def test_a_part_records_its_run_and_its_tables(complete) -> None:
    row = json.loads((complete / "parts" / "trial-000002.json").read_text())
    manifest = json.loads((complete / "manifest.json").read_text())
    assert row["part"]["scenario_sha256"] == manifest["scenario_sha256"]
    assert row["part"]["seed"] == manifest["seed"]
    assert set(row["part"]["sha256"]) == {".reaches.parquet", ".traj.parquet"}


def test_swapped_tables_are_found_and_run_again(complete, tmp_path) -> None:
    cut = _cut(complete, tmp_path)
    parts = cut / "parts"
    a, b = parts / "trial-000000.traj.parquet", parts / "trial-000002.traj.parquet"
    a_bytes = a.read_bytes()
    a.write_bytes(b.read_bytes())
    b.write_bytes(a_bytes)
    result = _resume(cut)
    assert result.exit_code == 0, result.output
    assert "2 damaged part(s), of trial(s) 0, 2" in result.output
    assert "sha256 differs" in result.output
    assert "3 run now" in result.output
    _same_as(cut, complete)


def test_an_emptied_status_file_is_named_and_run_again(complete, tmp_path) -> None:
    cut = _cut(complete, tmp_path)
    (cut / "parts" / "trial-000001.json").write_bytes(b"")
    result = _resume(cut)
    assert result.exit_code == 0, result.output
    assert "of trial(s) 1 (its status file is unreadable)" in result.output
    _same_as(cut, complete)


def test_a_swapped_status_file_is_found(complete, tmp_path) -> None:
    cut = _cut(complete, tmp_path)
    parts = cut / "parts"
    shutil.copy(parts / "trial-000002.json", parts / "trial-000000.json")
    result = _resume(cut)
    assert result.exit_code == 0, result.output
    assert "trial(s) 0 (its status file is trial 2's)" in result.output
    _same_as(cut, complete)


def test_a_part_of_another_run_is_refused(complete, tmp_path) -> None:
    other = tmp_path / "other"
    (tmp_path / "s.yaml").write_text(
        yaml.safe_dump(small_scenario_dict(seed=99, human={"participants": 2}))
    )
    result = runner.invoke(app, ["run", str(tmp_path / "s.yaml"), "--out", str(other), "-q"])
    assert result.exit_code == 0, result.output
    cut = _cut(complete, tmp_path)
    for f in (other / "parts").glob("trial-000003.*"):
        shutil.copy(f, cut / "parts" / f.name)
    result = _resume(cut)
    assert result.exit_code == 2, result.output
    assert "trial-000003: made by another run (scenario_sha256" in result.output
    assert not (cut / "reaches.csv").exists()


def test_a_manifest_whose_seed_and_hashes_were_edited_together_is_refused(complete, tmp_path):
    cut = _cut(complete, tmp_path)
    manifest = json.loads((cut / "manifest.json").read_text())
    manifest["scenario"]["seed"] = manifest["seed"] = 99
    sha = parse_scenario(manifest["scenario"], base_dir=manifest.get("base_dir", ".")).sha256()
    manifest["scenario_sha256"] = manifest["inputs"]["scenario"] = sha
    (cut / "manifest.json").write_text(json.dumps(manifest))
    result = _resume(cut)
    assert result.exit_code == 2, result.output
    assert "made by another run" in result.output


def test_stray_and_temporary_files_are_named(complete, tmp_path) -> None:
    cut = _cut(complete, tmp_path)
    parts = cut / "parts"
    (parts / "trial-000003.json.tmp").write_text("{}")
    (parts / ".trial-000003.reaches.parquet.k2j1.fbtmp.tmp").write_bytes(b"half")
    result = _resume(cut)
    assert result.exit_code == 0, result.output
    assert "1 stray file(s) in parts/ (trial-000003.json.tmp) moved to" in result.output
    assert "1 temporary file(s)" in result.output and "k2j1" in result.output
    assert list(parts.glob("damaged-*/trial-000003.json.tmp"))
    assert not list(parts.glob("*.fbtmp*"))
    _same_as(cut, complete)


HELPER = "GAIN = 1.0\n"
PLUGIN = """
import numpy as np
import trust_helper
from fittsbench.plugin import Arbiter, StepState


class Helped(Arbiter):
    def command(self, state: StepState) -> np.ndarray:
        return trust_helper.GAIN * state.u_h
"""


@pytest.fixture
def lab(tmp_path: Path):
    folder = tmp_path / "lab"
    folder.mkdir()
    (folder / "trust_plugin.py").write_text(PLUGIN)
    (folder / "trust_helper.py").write_text(HELPER)
    yield folder
    for name in ("trust_plugin", "trust_helper"):
        sys.modules.pop(name, None)


def _plugin_run(lab: Path, tmp_path: Path) -> Path:
    scenario = tmp_path / "p.yaml"
    scenario.write_text(
        yaml.safe_dump(
            small_scenario_dict(
                arbiters=[{"name": "trust_plugin:Helped"}], human={"participants": 2}
            )
        )
    )
    out = tmp_path / "prun"
    result = runner.invoke(
        app, ["run", str(scenario), "--out", str(out), "-q", "-j", "1", "--plugin-path", str(lab)]
    )
    assert result.exit_code == 0, result.output
    return _cut(out, tmp_path / "c")


def test_an_edited_helper_module_of_a_plugin_is_refused(lab, tmp_path) -> None:
    cut = _plugin_run(lab, tmp_path)
    (lab / "trust_helper.py").write_text("GAIN = 0.5\n")
    result = _resume(cut, "--plugin-path", str(lab))
    assert result.exit_code == 2, result.output
    assert "the code of arbiters[0]" in result.output


def test_another_plugin_path_is_refused(lab, tmp_path) -> None:
    cut = _plugin_run(lab, tmp_path)
    elsewhere = Path(shutil.copytree(lab, tmp_path / "elsewhere"))
    result = _resume(cut, "--plugin-path", str(elsewhere))
    assert result.exit_code == 2, result.output
    assert "the --plugin-path folders" in result.output


def test_the_runners_trial_seeding_is_pinned(monkeypatch, tmp_path) -> None:
    before = inputs.engine_sha256()
    source = inputs._module_file("fittsbench.runner.executor")
    edited = tmp_path / "executor.py"
    edited.write_text(
        source.read_text().replace("key = [scenario.seed, 2,", "key = [scenario.seed, 3,")
    )
    real = inputs._module_file
    monkeypatch.setattr(
        inputs,
        "_module_file",
        lambda name: edited if name == "fittsbench.runner.executor" else real(name),
    )
    assert inputs.engine_sha256() != before
