"""The compiled-model cache: an entry is used only while everything it was compiled from is
unchanged, is rebuilt when stale or unreadable, and gives the same trials as compiling."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from fittsbench.config.scenario import RobotSpec, parse_scenario
from fittsbench.runner.executor import expand_trials, trial_rng
from fittsbench.sim.robot import build_robot, model_cache_dir, model_files
from fittsbench.sim.trial import TrialEnvironment, run_trial
from tests.conftest import small_scenario_dict

ARM = """<mujoco model="two-link">
  <compiler meshdir="parts"/>
  <asset><mesh name="block" file="block.obj"/></asset>
  <worldbody>
    <body name="link1" pos="0 0 0.3">
      <joint name="j1" type="hinge" axis="0 0 1" range="-2 2"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03"/>
      <body name="link2" pos="0.3 0 0">
        <joint name="j2" type="hinge" axis="0 1 0" range="-2 2"/>
        <geom type="mesh" mesh="block"/>
        <site name="tcp" pos="0.25 0 0"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position joint="j1" kp="50" kv="5"/>
    <position joint="j2" kp="50" kv="5"/>
  </actuator>
</mujoco>
"""


def _block(size: float) -> str:
    s = size
    verts = [(x, y, z) for x in (0.0, 0.25) for y in (-s, s) for z in (-s, s)]
    faces = [(1, 3, 4, 2), (5, 6, 8, 7), (1, 2, 6, 5), (3, 7, 8, 4), (1, 5, 7, 3), (2, 4, 8, 6)]
    return "".join(f"v {x} {y} {z}\n" for x, y, z in verts) + "".join(
        "f " + " ".join(map(str, f)) + "\n" for f in faces
    )


@pytest.fixture
def arm(tmp_path: Path) -> tuple[RobotSpec, Path]:
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "block.obj").write_text(_block(0.02))
    (tmp_path / "arm.xml").write_text(ARM)
    return RobotSpec(model="arm.xml"), tmp_path


def _edit(path: Path, text: str) -> None:
    """Rewrite a file as an editor would, a while later (MuJoCo's own in-process asset cache
    tells files apart by name and modification time)."""
    mtime = path.stat().st_mtime
    path.write_text(text)
    os.utime(path, (mtime + 10.0, mtime + 10.0))


def _entries(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def test_the_cache_serves_an_unchanged_model_and_rebuilds_a_stale_one(
    arm: tuple[RobotSpec, Path], tmp_path: Path
) -> None:
    spec, base = arm
    cache = tmp_path / "cache"
    assert model_files(base / "arm.xml") == [base / "arm.xml", base / "parts" / "block.obj"]
    first = build_robot(spec, base, cache=cache)
    assert first.model_source == "compiled"
    assert [n.rsplit(".", 1)[1] for n in _entries(cache)] == ["mjb", "xml"]
    again = build_robot(spec, base, cache=cache)
    assert again.model_source == "cache"
    assert np.array_equal(again.model.mesh_vert, first.model.mesh_vert)
    assert again.xml == first.xml
    # A mesh changed: the entry is stale, compiled again, and replaces the old one.
    old = _entries(cache)
    _edit(base / "parts" / "block.obj", _block(0.03))
    changed = build_robot(spec, base, cache=cache)
    assert changed.model_source == "compiled"
    assert np.abs(changed.model.mesh_vert[:, 1]).max() == pytest.approx(0.03)
    assert np.abs(first.model.mesh_vert[:, 1]).max() == pytest.approx(0.02)
    assert len(_entries(cache)) == 2 and set(_entries(cache)).isdisjoint(old)
    assert build_robot(spec, base, cache=cache).model_source == "cache"
    # The MJCF changed (the TCP site moved): compiled again.
    _edit(base / "arm.xml", ARM.replace('pos="0.25 0 0"', 'pos="0.2 0 0"'))
    moved = build_robot(spec, base, cache=cache)
    assert moved.model_source == "compiled" and moved.model.site_pos[0, 0] == 0.2
    # A truncated binary (a full disk, a killed writer of an older version): compiled again
    # and rewritten whole.
    binary = next(cache.glob("*.mjb"))
    binary.write_bytes(binary.read_bytes()[:100])
    assert build_robot(spec, base, cache=cache).model_source == "compiled"
    assert build_robot(spec, base, cache=cache).model_source == "cache"
    # Another robot block (a timestep) is another entry.
    other = build_robot(RobotSpec(model="arm.xml", timestep_s=0.001), base, cache=cache)
    assert other.model_source == "compiled" and other.model.opt.timestep == 0.001


def test_a_reference_that_cannot_be_found_is_never_cached(
    arm: tuple[RobotSpec, Path], tmp_path: Path
) -> None:
    spec, base = arm
    (base / "arm.xml").write_text(
        ARM.replace("<asset>", '<asset><texture name="t" type="2d" file="missing.png"/>')
    )
    assert model_files(base / "arm.xml") is None


def test_trials_are_the_same_with_and_without_the_cache(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    sc = parse_scenario(small_scenario_dict(autonomy={"levels": [0.8]}))
    cache = tmp_path / "cache"
    compiled = build_robot(sc.robot, sc.resolve("."), cache=False)
    assert build_robot(sc.robot, sc.resolve("."), cache=cache).model_source == "compiled"
    loaded = build_robot(sc.robot, sc.resolve("."), cache=cache)
    assert loaded.model_source == "cache"
    spec = expand_trials(sc)[0]
    a = run_trial(TrialEnvironment(sc, robot=compiled), spec, trial_rng(sc, spec))
    b = run_trial(TrialEnvironment(sc, robot=loaded), spec, trial_rng(sc, spec))
    assert a.status.value == "ok" and a.reaches == b.reaches and a.steps == b.steps
    assert all(np.array_equal(a.trajectory[c], b.trajectory[c]) for c in a.trajectory)
    # Where the cache lives: the environment's choice, else beside numba's kernels.
    monkeypatch.setenv("FITTSBENCH_MODEL_CACHE", "off")
    assert model_cache_dir() is None
    monkeypatch.setenv("FITTSBENCH_MODEL_CACHE", str(cache))
    assert model_cache_dir() == cache
    monkeypatch.delenv("FITTSBENCH_MODEL_CACHE")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba"))
    assert model_cache_dir() == tmp_path / "numba" / "fittsbench-models"
