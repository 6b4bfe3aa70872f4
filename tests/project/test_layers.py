"""The import graph, drawn from the code: imports go only downward and no subpackages cycle.

Layers, lowest first (a module may import its own subpackage and any lower layer):

    core          errors, registry, atomic I/O, Fitts facts, the result schema
    plugin        the plug-in API (core and NumPy only)
    arbiters, human_models, conditions   the shipped plug-ins: fittsbench.plugin only, like a
                  third party
    config        the scenario schema
    sim           robot, IK, task, the trial step, the MuJoCo loop, the arm-free replay
    runner        trial expansion, executors, the run session, result folders, manifest
    analysis      scoring statistics, compare, calibration, validation
    report        markdown and HTML reports, figures, rendering, trajectory plots, docgen
    pipelines     compositions that compute and write (scoring pipeline, validation)
    scored_run    run then score (the scoring stack imported while the trials run)
    api, live     the Python API; live sessions (a web server driving the trial loop)
    plugin.checks the contract checks shipped for plug-in authors (they run real trials)
    cli           the command line
    (package)     fittsbench/__init__.py

``fittsbench.scenarios`` is data (YAML files): any layer may read it.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
#: Subpackage (or top module) -> rank; equal ranks may not import each other.
LAYERS: dict[str, int] = {
    "core": 0,
    "scenarios": 0,
    "plugin": 1,
    "arbiters": 2,
    "human_models": 2,
    "conditions": 2,  # fittsbench.conditions: the shipped conditions (plug-ins)
    "config": 3,
    "sim": 4,
    "runner": 5,
    "analysis": 6,
    "report": 7,
    "pipelines": 8,
    "scored_run": 9,
    "api": 10,
    "live": 10,
    "checks": 10,  # fittsbench.plugin.checks: above the simulator it runs
    "cli": 11,
    "": 12,  # fittsbench/__init__.py
}
#: The plug-in checks: shipped beside the plug-in API, but they run the simulator.
CHECKS = "fittsbench.plugin.checks"
#: Source folder -> the package name it is installed as.
ROOTS = {
    "fittsbench_cli": "fittsbench",
    "arbiters": "fittsbench.arbiters",
    "human_models": "fittsbench.human_models",
    "scenarios": "fittsbench.scenarios",
}


def modules() -> dict[str, Path]:
    """Every module of the package: dotted name -> file."""
    out: dict[str, Path] = {}
    for folder, package in ROOTS.items():
        for path in sorted((REPO / folder).rglob("*.py")):
            rel = path.relative_to(REPO / folder).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            out[".".join([package, *parts])] = path
    return out


def imports_of(name: str, path: Path) -> set[str]:
    """Every fittsbench module ``name`` imports (lazy imports in functions included)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    is_package = path.name == "__init__.py"
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".")
                base = base if is_package else base[:-1]
                base = base[: len(base) - (node.level - 1)]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            found.add(module)
            found.update(f"{module}.{a.name}" for a in node.names)
    return {m for m in found if m == "fittsbench" or m.startswith("fittsbench.")}


def layer_of(module: str) -> str:
    """The layer a dotted fittsbench name belongs to."""
    if module == CHECKS or module.startswith(CHECKS + "."):
        return "checks"
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def graph() -> dict[str, set[str]]:
    """Layer -> the layers it imports (itself excluded)."""
    known = modules()
    edges: dict[str, set[str]] = {}
    for name, path in known.items():
        src = layer_of(name)
        for target in imports_of(name, path):
            if target not in known:  # ``from pkg import name`` where name is not a module
                continue
            dst = layer_of(target)
            if dst != src:
                edges.setdefault(src, set()).add(dst)
    return edges


def test_every_module_has_a_layer() -> None:
    for name in modules():
        assert layer_of(name) in LAYERS, f"{name}: add its subpackage to LAYERS"


@pytest.mark.parametrize("name", sorted(modules()))
def test_imports_go_only_downward(name: str) -> None:
    known = modules()
    src = layer_of(name)
    for target in sorted(imports_of(name, known[name])):
        if target not in known:
            continue
        dst = layer_of(target)
        if dst == src:
            continue
        assert LAYERS[dst] < LAYERS[src], (
            f"{name} imports {target}: layer {dst!r} is not below {src!r}"
        )


@pytest.mark.parametrize("package", ["arbiters", "human_models", "conditions"])
def test_plugins_use_only_the_plugin_api(package: str) -> None:
    for name, path in modules().items():
        if layer_of(name) != package:
            continue
        for target in imports_of(name, path):
            assert layer_of(target) in (package, "plugin"), (
                f"{name} imports {target}: plug-ins may import only fittsbench.plugin"
            )


@pytest.mark.parametrize("package", ["arbiters", "human_models", "conditions"])
def test_plugins_reach_the_robot_only_through_the_published_protocols(package: str) -> None:
    """No shipped plug-in imports the simulator's own libraries: the kinematics come through
    ``fittsbench.plugin.Kinematics`` (its Jacobian call bound by ``jacobian_at``)."""
    for name, path in modules().items():
        if layer_of(name) != package:
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            names = (
                [a.name for a in node.names]
                if isinstance(node, ast.Import)
                else [node.module or ""]
                if isinstance(node, ast.ImportFrom) and not node.level
                else []
            )
            for module in names:
                top = module.split(".")[0]
                assert top not in ("pinocchio", "mujoco"), f"{name} imports {module}"


def test_no_cycle_between_subpackages() -> None:
    edges = graph()
    state: dict[str, int] = {}  # 1: on the current path, 2: done

    def visit(node: str, path: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                raise AssertionError(f"import cycle: {' -> '.join([*path, node, nxt])}")
            if nxt not in state:
                visit(nxt, [*path, node])
        state[node] = 2

    for node in sorted(edges):
        if node not in state:
            visit(node, [])


def test_the_checker_sees_an_upward_import(tmp_path: Path) -> None:
    """The test above would fail on a plug-in importing the simulation."""
    bad = tmp_path / "bad.py"
    bad.write_text("from fittsbench.sim.trial import run_trial\nfrom . import base\n")
    found = imports_of("fittsbench.arbiters.bad", bad)
    assert "fittsbench.sim.trial" in found and "fittsbench.arbiters.base" in found
    assert LAYERS[layer_of("fittsbench.sim.trial")] > LAYERS[layer_of("fittsbench.arbiters.bad")]
