"""Plugins: a user's own arbiter by `package.module:Class` and by entry point, in real trials.

The plugin is the worked example of ``docs/arbiters.md``, written into a temporary folder as
a package with a ``.dist-info`` (``entry_points.txt``) on ``sys.path``, as pip would install it.
"""

from __future__ import annotations

import importlib
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from fittsbench.core.errors import PluginError, ScenarioError
from fittsbench.runner.executor import expand_trials, preflight, trial_rng
from fittsbench.sim.trial import run_trial
from fittsbench_arbiters import ARBITERS
from fittsbench_human_models import HUMAN_MODELS

from .helpers import scenario

DOC = Path(__file__).resolve().parents[2] / "docs" / "arbiters.md"

HUMAN_PLUGIN = '''
from fittsbench_human_models.min_jerk import MinJerk


class SteadyMinJerk(MinJerk):
    """The shipped operator, under another name (enough to prove the entry point)."""
'''


def example_source() -> str:
    """The first Python block of the arbiters guide: the 30-line arbiter."""
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(encoding="utf-8"), flags=re.S)
    source = next(b for b in blocks if "class RampBlend" in b)
    return source


def test_the_documented_example_is_about_30_lines() -> None:
    lines = [ln for ln in example_source().splitlines() if ln.strip()]
    assert len(lines) <= 35


@pytest.fixture
def installed_plugin(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """`my_arbiters` installed in a temporary site folder, with entry points in both groups."""
    pkg = tmp_path / "my_arbiters"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("", encoding="utf-8")
    (pkg / "ramp_blend.py").write_text(example_source(), encoding="utf-8")
    (pkg / "steady.py").write_text(HUMAN_PLUGIN, encoding="utf-8")
    dist = tmp_path / "my_arbiters-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: my-arbiters\nVersion: 0.1\n", encoding="utf-8"
    )
    (dist / "entry_points.txt").write_text(
        "[fittsbench.arbiters]\nramp_blend = my_arbiters.ramp_blend:RampBlend\n\n"
        "[fittsbench.human_models]\nsteady_min_jerk = my_arbiters.steady:SteadyMinJerk\n",
        encoding="utf-8",
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.invalidate_caches()
    yield tmp_path
    for mod in [m for m in sys.modules if m == "my_arbiters" or m.startswith("my_arbiters.")]:
        del sys.modules[mod]


def _run_one(sc) -> list:
    env = preflight(sc)
    spec = expand_trials(sc)[0]
    result = run_trial(env, spec, trial_rng(sc, spec))
    assert result.status == "ok", result.reason
    assert len(result.reaches) == 8
    return result


def test_module_class_path_in_a_scenario_runs_a_real_trial(installed_plugin: Path) -> None:
    sc = scenario(
        0.8, arbiters=[{"name": "my_arbiters.ramp_blend:RampBlend", "params": {"ramp_s": 0.2}}]
    )
    result = _run_one(sc)
    alpha = result.trajectory["alpha"]
    assert alpha.min() == 0.0 and alpha.max() == pytest.approx(0.8)


def test_entry_point_names_resolve_list_and_run(installed_plugin: Path) -> None:
    assert "ramp_blend" in ARBITERS.names()
    assert ARBITERS.get("ramp_blend").__name__ == "RampBlend"
    assert "steady_min_jerk" in HUMAN_MODELS.names()
    sc = scenario(0.4, arbiters=[{"name": "ramp_blend"}], human={"name": "steady_min_jerk"})
    _run_one(sc)


def test_plugin_parameters_are_validated_before_any_trial(installed_plugin: Path) -> None:
    sc = scenario(0.4, arbiters=[{"name": "ramp_blend", "params": {"ramp_s": -1}}])
    with pytest.raises(
        ScenarioError, match=r"`ramp_s` must be in the range \[0.001, 10.0\], got -1.0"
    ):
        preflight(sc)


def test_a_typo_suggests_the_nearest_name() -> None:
    with pytest.raises(PluginError, match="Did you mean 'policy_blend'"):
        ARBITERS.get("policy_blnd")
    with pytest.raises(PluginError, match="Did you mean 'qp_arbitration'"):
        ARBITERS.get("qp_arbitation")


@pytest.mark.parametrize(
    ("path", "match"),
    [
        ("no_such_pkg.mod:Cls", "cannot import module 'no_such_pkg.mod'"),
        ("fittsbench_arbiters.linear_blend:Nope", "has no 'Nope'"),
        ("numpy:ndarray", "is not a subclass of Arbiter"),
    ],
)
def test_bad_plugin_paths_are_plugin_errors(path: str, match: str) -> None:
    with pytest.raises(PluginError, match=match):
        ARBITERS.get(path)


def test_the_example_equals_linear_blend_once_ramped(installed_plugin: Path) -> None:
    """A tiny ramp makes the example the linear blend after the first step of each movement."""
    from my_arbiters.ramp_blend import RampBlend  # type: ignore[import-not-found]

    from fittsbench.plugin import StepState

    arb = RampBlend(ramp_s=0.001)
    sc = scenario(0.4)
    env = preflight(sc)
    from fittsbench.plugin import ArbiterContext

    ring = env.rings[0]
    arb.reset(
        ArbiterContext(
            gamma=0.4,
            ring=ring,
            targets_world=np.zeros((9, 3)),
            kinematics=env.kin,
            dt_s=0.002,
            q_lower=env.robot.q_lower,
            q_upper=env.robot.q_upper,
            v_max=env.robot.v_max,
            rng=np.random.default_rng(0),
            q_start=env.robot.home_q,
        )
    )
    state = StepState(t_s=0.0, activated=True)
    state.u_h[:] = [0.5, 0.0, 0.4]
    state.u_r[:] = [0.5, 0.1, 0.5]
    assert np.array_equal(arb.command(state), state.u_h)
    state.t_s, state.activated = 0.002, False
    assert np.allclose(arb.command(state), 0.4 * state.u_r + 0.6 * state.u_h)


# --- where `package.module:Class` plug-ins come from --------------------------------------

RAISING = "raise RuntimeError('the plug-in is broken')\n"
EXITING = "import sys\nsys.exit(42)\n"


@pytest.fixture
def plugin_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A folder of plug-in modules that is not installed, used as the current folder."""
    folder = tmp_path / "lab"
    folder.mkdir()
    (folder / "lab_arbiters.py").write_text(example_source(), encoding="utf-8")
    (folder / "lab_raising.py").write_text(RAISING, encoding="utf-8")
    (folder / "lab_exiting.py").write_text(EXITING, encoding="utf-8")
    monkeypatch.chdir(folder)
    monkeypatch.syspath_prepend(str(folder))  # as `python -m` puts the current folder first
    monkeypatch.delenv("PYTHONPATH", raising=False)
    importlib.invalidate_caches()
    yield folder
    for mod in [m for m in sys.modules if m.startswith("lab_")]:
        del sys.modules[mod]


def test_the_current_folder_is_never_imported_from(plugin_folder: Path) -> None:
    with pytest.raises(PluginError, match="in the current folder.*--plugin-path"):
        ARBITERS.get("lab_arbiters:RampBlend")
    assert "lab_arbiters" not in sys.modules


def test_a_plugin_path_allows_the_import(plugin_folder: Path) -> None:
    from fittsbench.core.registry import set_plugin_paths

    set_plugin_paths([plugin_folder])
    try:
        assert ARBITERS.get("lab_arbiters:RampBlend").__name__ == "RampBlend"
    finally:
        set_plugin_paths([])


@pytest.mark.parametrize(
    ("name", "match"),
    [
        ("lab_raising:X", r"importing it raised RuntimeError: the plug-in is broken"),
        ("lab_exiting:X", r"importing it called sys.exit\(42\)"),
    ],
)
def test_an_import_that_raises_or_exits_is_a_plugin_error(plugin_folder, name, match) -> None:
    from fittsbench.core.registry import set_plugin_paths

    set_plugin_paths([plugin_folder])
    try:
        with pytest.raises(PluginError, match=match):
            ARBITERS.get(name)
    finally:
        set_plugin_paths([])


@pytest.mark.parametrize(
    ("name", "match"),
    [
        ("venv:EnvBuilder", "part of Python"),
        ("venv.__main__:X", "part of Python"),
        ("my.pkg:__class__.mro", "not 'package.module:Class'"),
        ("os;rm:X", "not 'package.module:Class'"),
    ],
)
def test_python_itself_and_odd_names_are_not_plugins(name, match) -> None:
    with pytest.raises(PluginError, match=match):
        ARBITERS.get(name)


def test_the_command_line_reports_a_plugin_error_with_exit_2(plugin_folder, tmp_path) -> None:
    import yaml
    from typer.testing import CliRunner

    from fittsbench.cli import app

    from ..conftest import small_scenario_dict

    runner = CliRunner()
    path = tmp_path / "s.yaml"
    for arbiter, code, words in [
        ("lab_exiting:X", 2, "current folder"),
        ("lab_arbiters:RampBlend", 2, "current folder"),
    ]:
        path.write_text(yaml.safe_dump(small_scenario_dict(arbiters=[{"name": arbiter}])))
        result = runner.invoke(app, ["run", str(path), "--out", str(tmp_path / "o"), "-q"])
        assert result.exit_code == code, result.output
        assert words in result.output and "Traceback" not in result.output
    path.write_text(yaml.safe_dump(small_scenario_dict(arbiters=[{"name": "lab_exiting:X"}])))
    result = runner.invoke(
        app,
        ["--plugin-path", str(plugin_folder), "run", str(path), "--out", str(tmp_path / "o")],
    )
    assert result.exit_code == 2 and "sys.exit(42)" in result.output
    assert not (tmp_path / "o").exists()


def test_the_documented_example_passes_the_shipped_checks_from_the_command_line(
    installed_plugin: Path,
) -> None:
    """`fittsbench check` as a plug-in author runs it: every check passes (exit 0); a broken
    parameter is reported as a failed check (exit 1)."""
    from typer.testing import CliRunner

    from fittsbench.cli import app

    name = "my_arbiters.ramp_blend:RampBlend"
    args = ["check", name, "--plugin-path", str(installed_plugin), "--params"]
    ok = CliRunner().invoke(app, [*args, '{"ramp_s": 0.3}'])
    assert ok.exit_code == 0, ok.output
    assert "RampBlend: all checks pass" in ok.output
    assert ok.output.count("PASS") == 7
    # The guide shows this very output.
    shown = DOC.read_text(encoding="utf-8").split("## Check your plug-in", 1)[1]
    block = re.search(r"```console\n\$ (.*?)\n(.*?)```", shown, flags=re.S)
    assert block is not None
    assert block.group(1).startswith(f"fittsbench check {name} --params '{{\"ramp_s\": 0.3}}'")
    assert ok.output.strip().splitlines() == block.group(2).strip().splitlines()
    bad = CliRunner().invoke(app, [*args, '{"ramp_s": 30}'])
    assert bad.exit_code == 1, bad.output
    assert "FAIL  declaration" in bad.output and "ramp_s" in bad.output
