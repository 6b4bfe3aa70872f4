"""The condition plug-in interface (fittsbench.plugin.Condition, a scenario's ``conditions:``):
names and parameters checked at load, the scenario's hash unchanged without conditions, the
hooks called where the loop promises (the operator's command on its way to the arbiter, what
the operator sees), a failing hook failing its trials only, and a plug-in condition from a
``--plugin-path`` folder whose code a resume checks."""

from __future__ import annotations

import json
import re
import shutil
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from fittsbench.cli import app
from fittsbench.config.scenario import load_scenario, parse_scenario, shipped_scenarios
from fittsbench.core.errors import ScenarioError
from fittsbench.plugin import HumanContext, HumanModel, Observation
from fittsbench.runner.executor import _error_result, expand_trials, preflight, trial_rng
from fittsbench.sim.batch import run_batched
from fittsbench.sim.trial import make_human, run_trial

from ..conftest import small_scenario_dict

runner = CliRunner()

#: A lab's conditions: the operator's command frozen at the trial's start (``command``), the
#: display shown at an offset (``observe``), and one that fails its trials after a time.
LAB = '''
import numpy as np
from pydantic import Field
from fittsbench.plugin import Condition, ConditionParams, TrialFault


class Frozen(Condition):
    """The operator's command never leaves where the trial started."""

    def __init__(self, name, params, state, dt_s):
        super().__init__(name, params, state, dt_s)
        self.start_2d = np.zeros((self.n_slots, 2))

    def start(self, slot, ctx):
        self.start_2d[slot] = ctx.start_2d

    def command(self, slots):
        self.state.u_h_2d[slots] = self.start_2d[slots]


class OffsetParams(ConditionParams):
    dx_m: float = Field(0.0, ge=-0.05, le=0.05)


class Offset(Condition):
    """The operator sees the arm's point shifted by dx_m."""

    Params = OffsetParams

    def observe(self, slots):
        self.state.seen_2d[slots, 0] += self.params.dx_m


class Tripping(Condition):
    """Ends the trials of even participants 0.5 s in."""

    def start(self, slot, ctx):
        self.even = getattr(self, "even", np.zeros(self.n_slots, dtype=bool))
        self.even[slot] = ctx.participant % 2 == 0

    def command(self, slots):
        t = self.state.t_s
        return {
            s: TrialFault("lab", f"tripped at t = {t[s]:.3f} s")
            for s in slots.tolist()
            if self.even[s] and t[s] >= 0.5
        }
'''


@pytest.fixture
def lab(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    folder = tmp_path / "lab"
    folder.mkdir()
    (folder / "lab_conditions.py").write_text(LAB)
    from fittsbench.core.registry import PLUGIN_PATH_ENV

    monkeypatch.setenv(PLUGIN_PATH_ENV, str(folder))
    yield folder
    sys.modules.pop("lab_conditions", None)


def _scenario(**overrides: Any):
    return parse_scenario(small_scenario_dict(**overrides))


def _run(sc: Any, size: int = 3) -> list[Any]:
    env = preflight(sc)
    trials = [(s, trial_rng(sc, s)) for s in expand_trials(sc)]
    return sorted(run_batched(env, trials, size, _error_result), key=lambda r: r.spec.trial)


def test_without_conditions_a_scenario_keeps_its_data_and_hash() -> None:
    for path in shipped_scenarios():
        sc = load_scenario(path)
        assert "conditions" not in sc.canonical() and "conditions" not in sc.model_dump()
    bench = load_scenario(Path(__file__).parents[2] / "scenarios" / "benchmark.yaml")
    assert bench.sha256() == "1f8be8d65a3595357d4b788baa365ea67edf3cc655071a187018d0687b38947f"
    plain = _scenario()
    assert _scenario(conditions={}).sha256() == plain.sha256()


@pytest.mark.parametrize(
    ("conditions", "words"),
    [
        ({"no_such": {}}, ["conditions.no_such: unknown condition 'no_such'", "Valid: "]),
        ({"lab_conditions:Offset": {"dx_m": 0.2}}, ["conditions.lab_conditions:Offset.dx_m"]),
        ({"lab_conditions:Offset": {"dx_m": 0.2}}, ["less than or equal to 0.05", "got 0.2"]),
        ({"lab_conditions:Offset": {"dy_m": 0}}, ["dy_m: unknown parameter; valid: dx_m"]),
        ({"lab_conditions:Frozen": {"x": 1}}, ["valid: none (it takes no parameters)"]),
        ({"lab_conditions:Offset": 3}, ["conditions.lab_conditions:Offset", "valid dictionary"]),
        ({"lab_conditions:Nothing": {}}, ["has no 'Nothing'"]),
    ],
)
def test_bad_names_and_parameters_are_refused_at_load(lab, conditions, words) -> None:
    with pytest.raises(ScenarioError) as err:
        _scenario(conditions=conditions)
    for w in words:
        assert w in str(err.value)


def test_parameters_are_stored_with_their_defaults_in_the_order_of_their_names(lab) -> None:
    sc = _scenario(conditions={"lab_conditions:Offset": None, "lab_conditions:Frozen": {}})
    assert list(sc.conditions.items()) == [
        ("lab_conditions:Frozen", {}),
        ("lab_conditions:Offset", {"dx_m": 0.0}),
    ]
    explicit = _scenario(conditions={"lab_conditions:Offset": {"dx_m": 0.0}})
    assert explicit.sha256() == _scenario(conditions={"lab_conditions:Offset": {}}).sha256()
    assert explicit.sha256() != _scenario().sha256()
    again = type(sc).model_validate_json(sc.model_dump_json())  # as a worker reads it
    assert again.conditions == sc.conditions


def test_the_command_hook_is_what_the_arbiter_gets(lab) -> None:
    """The frozen command reaches the arbiter: the logged human command stays on the start
    target and the blended one is the linear blend of it; at gamma = 0 the arm stays put."""
    sc = _scenario(conditions={"lab_conditions:Frozen": {}}, task={"trial_timeout_s": 2})
    for r in _run(sc):
        tr = r.trajectory
        start = tr["uh_y"][0], tr["uh_z"][0]
        assert np.all(tr["uh_y"] == start[0]) and np.all(tr["uh_z"] == start[1])
        gamma = sc.autonomy.levels[r.spec.gamma_index]
        blend = gamma * tr["ur_y"] + (1 - gamma) * tr["uh_y"]
        assert np.allclose(tr["u_y"], blend, atol=1e-12)
        assert r.status == "failed" and "timeout" in r.reason


class Recorder(HumanModel):
    """The scenario's operator, recording what it is shown each step (time, point)."""

    def __init__(self, inner: HumanModel) -> None:
        super().__init__()
        self.inner = inner
        self.seen: dict[float, tuple[float, float]] = {}

    def reset(self, ctx: HumanContext) -> None:
        super().reset(ctx)
        self.inner.reset(ctx)

    def step(self, obs: Observation) -> np.ndarray:
        self.seen[round(obs.t_s, 9)] = (float(obs.seen_2d[0]), float(obs.seen_2d[1]))
        return self.inner.step(obs)


def _recorded(sc: Any) -> tuple[Any, Recorder]:
    env = preflight(sc)
    spec = expand_trials(sc)[0]
    rec = Recorder(make_human(sc))
    return run_trial(env, spec, trial_rng(sc, spec), human=rec, replayable=True), rec


def test_the_observe_hook_is_what_the_operator_sees(lab) -> None:
    """The operator is shown the display (the blended command of the step before, as the
    log has it) shifted by the condition's dx; without a shift the trial is the plain one."""
    dx = 0.004
    result, rec = _recorded(_scenario(conditions={"lab_conditions:Offset": {"dx_m": dx}}))
    tr, dt = result.trajectory, 1.0 / 500
    assert len(tr["t_s"]) > 20
    for t, uy, uz in zip(tr["t_s"], tr["u_y"], tr["u_z"], strict=True):
        assert rec.seen[round(t + dt, 9)] == (uy + dx, uz)
    zero = _run(_scenario(conditions={"lab_conditions:Offset": {"dx_m": 0.0}}))
    assert [r.reaches for r in zero] == [r.reaches for r in _run(_scenario())]


def test_a_failing_hook_fails_its_trials_only(lab) -> None:
    sc = _scenario(conditions={"lab_conditions:Tripping": {}}, human={"participants": 2})
    plain = _run(_scenario(human={"participants": 2}))
    for r, p in zip(_run(sc), plain, strict=True):
        if r.spec.participant % 2 == 0:
            assert r.status == "failed" and r.reason == "lab: tripped at t = 0.500 s"
        else:
            assert r.reaches == p.reaches and r.status == p.status


def _write(tmp_path: Path, conditions: dict[str, Any]) -> Path:
    path = tmp_path / "s.yaml"
    data = small_scenario_dict(conditions=conditions, human={"participants": 2})
    path.write_text(yaml.safe_dump(data))
    return path


def test_a_plugin_condition_runs_from_the_plugin_path_and_its_code_is_pinned(
    lab, tmp_path, monkeypatch
) -> None:
    """Through ``fittsbench run --plugin-path``: the condition runs, its class and source hash
    are in the manifest, and a resume after its source changed is refused."""
    from fittsbench.core.registry import PLUGIN_PATH_ENV

    monkeypatch.delenv(PLUGIN_PATH_ENV)
    path = _write(tmp_path, {"lab_conditions:Offset": {"dx_m": 0.002}})
    out = tmp_path / "run"
    args = ["run", str(path), "--out", str(out), "-q", "-j", "1", "--plugin-path", str(lab)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    pins = json.loads((out / "manifest.json").read_text())["inputs"]
    assert pins["conditions.lab_conditions:Offset"]["class"] == "lab_conditions:Offset"
    cut = Path(shutil.copytree(out, tmp_path / "cut"))
    for f in (cut / "parts").glob("trial-000001.*"):
        f.unlink()
    manifest = json.loads((cut / "manifest.json").read_text())
    manifest["status"] = "interrupted"
    (cut / "manifest.json").write_text(json.dumps(manifest))
    (lab / "lab_conditions.py").write_text(LAB + "\n# edited\n")
    again = runner.invoke(app, ["run", "--resume", str(cut), "-q", "--plugin-path", str(lab)])
    assert again.exit_code == 2, again.output
    assert "the code of conditions.lab_conditions:Offset" in again.output


def test_a_bad_condition_is_exit_2_from_the_command_line(tmp_path) -> None:
    path = _write(tmp_path, {"frame_dropz": {}})
    result = runner.invoke(app, ["run", str(path), "--out", str(tmp_path / "o"), "-q"])
    assert result.exit_code == 2, result.output
    assert "conditions.frame_dropz: unknown condition 'frame_dropz'" in result.output
    assert "Traceback" not in result.output and not (tmp_path / "o").exists()


DOC = Path(__file__).parents[2] / "docs" / "conditions.md"


def _doc_sections() -> dict[str, str]:
    parts = re.split(r"^## `([a-z_]+)`\s*$", DOC.read_text(encoding="utf-8"), flags=re.M)
    return {parts[i]: parts[i + 1].split("\n## ", 1)[0] for i in range(1, len(parts), 2)}


def _doc_defaults(section: str) -> dict[str, str]:
    """The section's ``| parameter | default | valid |`` rows: parameter -> default cell."""
    table = section.split("| parameter | default | valid |", 1)[1]
    out = {}
    for line in table.splitlines()[2:]:
        if not line.startswith("|"):
            break
        name, default = (c.strip().strip("`") for c in line.strip("|").split("|")[:2])
        out[name] = default
    return out


def test_every_shipped_condition_is_documented_with_its_parameters() -> None:
    from fittsbench.conditions import CONDITIONS

    sections = _doc_sections()
    listed = DOC.read_text(encoding="utf-8").split("## The shipped conditions", 1)[1]
    for name in CONDITIONS._classes:
        assert f"| `{name}` |" in listed.split("\n## ", 1)[0], name
        params = CONDITIONS.get(name).Params()
        documented = _doc_defaults(sections[name])
        assert set(documented) == set(params.model_dump()), name
        for key, value in params.model_dump().items():
            assert float(documented[key]) == value, (name, key)


def test_the_documented_example_runs_from_a_plugin_path(tmp_path, monkeypatch) -> None:
    """The dead zone of docs/conditions.md, as a lab would save it: loaded from the plug-in
    path, it shrinks the operator's command by its radius (the start, 0.06 m above the
    centre, reaches the arbiter 0.056 m above it)."""
    from fittsbench.core.registry import PLUGIN_PATH_ENV

    text = DOC.read_text(encoding="utf-8").split("## Your own condition", 1)[1]
    code = text.split("```python\n", 1)[1].split("```", 1)[0]
    (tmp_path / "my_lab").mkdir()
    (tmp_path / "my_lab" / "__init__.py").write_text("")
    (tmp_path / "my_lab" / "conditions.py").write_text(code)
    monkeypatch.setenv(PLUGIN_PATH_ENV, str(tmp_path))
    try:
        sc = _scenario(conditions={"my_lab.conditions:DeadZone": {"radius_m": 0.004}})
        results = _run(sc)
    finally:
        for name in ("my_lab", "my_lab.conditions"):
            sys.modules.pop(name, None)
    for r in results:
        assert r.trajectory["uh_y"][0] == 0.0
        assert r.trajectory["uh_z"][0] == pytest.approx(0.056, abs=1e-12)
