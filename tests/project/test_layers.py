"""The import graph, drawn from the source tree by grimp: imports go only downward, the shipped
plug-ins are reached only through their registries, and no layers cycle.

The packages are the ones in pyproject's source roots (``[tool.setuptools.packages.find]``
``where``): ``fittsbench_cli/fittsbench``, ``arbiters/fittsbench_arbiters`` and
``human_models/fittsbench_human_models``. grimp reads them where they are, in the source tree
(it runs with the roots first on its import path, so an installed copy is not what it reads).

Layers, lowest first (a module may import its own layer and any lower layer):

    core          errors, registry, atomic I/O, Fitts facts, the result schema
    plugin        the plug-in API (core and NumPy only)
    fittsbench_arbiters, fittsbench_human_models
                  the shipped plug-ins: packages of their own that use the published plug-in
                  API (fittsbench.plugin) and nothing else of fittsbench, as a lab's would; the
                  layers above reach them only through their registries (``ARBITERS``,
                  ``HUMAN_MODELS`` in the package itself), never a module of theirs
    conditions    fittsbench.conditions, the shipped condition plug-ins: the same rules (the
                  plug-in API only; reached only through ``fittsbench.conditions.CONDITIONS``)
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

The shipped scenarios (``fittsbench/scenarios``, YAML files) hold no module.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from functools import cache
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
#: Layer -> rank; equal ranks may not import each other. A layer is a subpackage (or top
#: module) of fittsbench, or a shipped plug-in package.
LAYERS: dict[str, int] = {
    "core": 0,
    "plugin": 1,
    "fittsbench_arbiters": 2,
    "fittsbench_human_models": 2,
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
#: The application; the other packages of the source roots are its shipped plug-ins.
APP = "fittsbench"
#: The plug-in checks: shipped beside the plug-in API, but they run the simulator.
CHECKS = "fittsbench.plugin.checks"
#: The shipped plug-ins inside fittsbench (the others are packages of the source roots).
INNER_PLUGINS = ("fittsbench.conditions",)
#: What the simulator is made of; plug-ins reach the robot only through ``Kinematics``.
SIMULATOR_LIBRARIES = ("pinocchio", "mujoco")

#: Run by grimp in a child process whose import path starts with the source roots.
_GRAPH = r"""
import json, sys
import grimp
packages = sys.argv[1:]
g = grimp.build_graph(*packages, include_external_packages=True, cache_dir=None)
internal = sorted(m for m in g.modules if m.split(".")[0] in packages)
print(json.dumps({m: sorted(g.find_modules_directly_imported_by(m)) for m in internal}))
"""


def source_roots(repo: Path = REPO) -> list[Path]:
    """pyproject's ``[tool.setuptools.packages.find]`` ``where``: the folders holding packages."""
    text = (repo / "pyproject.toml").read_text(encoding="utf-8")
    section = text.split("[tool.setuptools.packages.find]", 1)[1].split("\n[", 1)[0]
    where = re.search(r"^where\s*=\s*\[([^\]]*)\]", section, flags=re.M)
    assert where, "pyproject.toml: [tool.setuptools.packages.find] has no where"
    return [repo / name for name in re.findall(r'"([^"]+)"', where.group(1))]


def packages_in(roots: list[Path]) -> list[str]:
    """The top-level packages of the source roots."""
    return sorted(p.parent.name for root in roots for p in root.glob("*/__init__.py"))


def import_graph(repo: Path = REPO) -> dict[str, list[str]]:
    """Module -> the modules it imports (lazy imports in functions included; an imported
    package outside the source roots appears as its top-level name)."""
    roots = source_roots(repo)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([*map(str, roots), *filter(None, [env.get("PYTHONPATH")])])
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    done = subprocess.run(
        [sys.executable, "-c", _GRAPH, *packages_in(roots)],
        cwd=repo,
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


@cache
def tree_graph() -> dict[str, list[str]]:
    return import_graph(REPO)


def layer_of(module: str) -> str | None:
    """The layer of a module of the source roots (``None`` for anything else)."""
    if module == CHECKS or module.startswith(CHECKS + "."):
        return "checks"
    top, *rest = module.split(".")
    if top == APP:
        return rest[0] if rest else ""
    return top if top in LAYERS else None


def upward_imports(graph: dict[str, list[str]]) -> list[str]:
    """Every import of a module of a layer that is not below the importer's."""
    found = []
    for name, targets in graph.items():
        src = layer_of(name)
        for target in targets:
            dst = layer_of(target)
            if dst is None or dst == src or src is None:
                continue
            if LAYERS[dst] >= LAYERS[src]:
                found.append(f"{name} imports {target}: layer {dst!r} is not below {src!r}")
    return found


def test_every_module_has_a_layer() -> None:
    graph = tree_graph()
    assert {APP, "fittsbench_arbiters", "fittsbench_human_models"} <= set(graph)
    missing = [name for name in graph if layer_of(name) not in LAYERS]
    assert not missing, f"add their layer to LAYERS: {missing}"


def test_imports_go_only_downward() -> None:
    assert not upward_imports(tree_graph())


def plugin_packages(graph: dict[str, list[str]]) -> list[str]:
    """The shipped plug-in packages: the packages of the source roots besides fittsbench."""
    return sorted({name.split(".")[0] for name in graph} - {APP})


def plugin_root(module: str, packages: list[str]) -> str | None:
    """The shipped plug-in package ``module`` belongs to (its registry module), if any."""
    top = module.split(".")[0]
    if top in packages:
        return top
    for inner in INNER_PLUGINS:
        if module == inner or module.startswith(inner + "."):
            return inner
    return None


def plugin_api_bypasses(graph: dict[str, list[str]]) -> list[str]:
    """Imports by a shipped plug-in of anything of fittsbench but the plug-in API, or of the
    simulator's own libraries."""
    packages = plugin_packages(graph)
    found = []
    for name, targets in graph.items():
        own = plugin_root(name, packages)
        if own is None:
            continue
        for target in targets:
            if target.split(".")[0] in SIMULATOR_LIBRARIES:
                found.append(
                    f"{name} imports {target}: a plug-in reaches the robot only through "
                    "fittsbench.plugin.Kinematics"
                )
            elif plugin_root(target, packages) != own and layer_of(target) not in (None, "plugin"):
                found.append(f"{name} imports {target}: plug-ins may import only fittsbench.plugin")
    return found


def test_the_shipped_plugins_use_only_the_plugin_api() -> None:
    graph = tree_graph()
    assert plugin_packages(graph) == ["fittsbench_arbiters", "fittsbench_human_models"]
    assert not plugin_api_bypasses(graph)


def registry_bypasses(graph: dict[str, list[str]]) -> list[str]:
    """Imports of a shipped plug-in's module (not its package, which holds the registry) from
    outside that plug-in package."""
    packages = plugin_packages(graph)
    found = []
    for name, targets in graph.items():
        for target in targets:
            root = plugin_root(target, packages)
            if root is not None and root != plugin_root(name, packages) and target != root:
                found.append(f"{name} imports {target}: use the registry in {root}")
    return found


def test_the_core_layers_reach_the_shipped_plugins_only_through_the_registries() -> None:
    graph = tree_graph()
    assert not registry_bypasses(graph)
    users = {n for n, targets in graph.items() if "fittsbench_arbiters" in targets}
    assert "fittsbench.sim.trial_setup" in users  # the checks above see the registries' users
    users = {n for n, targets in graph.items() if "fittsbench.conditions" in targets}
    assert "fittsbench.sim.conditions.plugged" in users


def test_no_cycle_between_layers() -> None:
    edges: dict[str, set[str]] = {}
    for name, targets in tree_graph().items():
        src = layer_of(name)
        for target in targets:
            dst = layer_of(target)
            if dst is not None and src is not None and dst != src:
                edges.setdefault(src, set()).add(dst)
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


def _copy_tree(tmp_path: Path) -> Path:
    """The source roots and pyproject.toml, copied (the scenarios link not followed)."""
    import shutil

    copy = tmp_path / "repo"
    copy.mkdir()
    shutil.copy2(REPO / "pyproject.toml", copy / "pyproject.toml")
    for root in source_roots(REPO):
        shutil.copytree(
            root,
            copy / root.name,
            symlinks=True,
            ignore=shutil.ignore_patterns("__pycache__"),
        )
    return copy


@pytest.mark.parametrize(
    ("module", "line", "caught_by"),
    [
        # a lower layer importing a higher one
        ("fittsbench_cli/fittsbench/core/io.py", "import fittsbench.sim.trial", upward_imports),
        # a shipped plug-in importing the simulation
        (
            "arbiters/fittsbench_arbiters/linear_blend.py",
            "from fittsbench.sim.trial import run_trial",
            upward_imports,
        ),
        # a shipped plug-in importing fittsbench beyond the plug-in API (a lower layer)
        (
            "human_models/fittsbench_human_models/min_jerk.py",
            "from fittsbench.core.io import atomic_write",
            plugin_api_bypasses,
        ),
        # a shipped plug-in importing the simulator's library
        ("arbiters/fittsbench_arbiters/policy_blend.py", "import pinocchio", plugin_api_bypasses),
        # a shipped condition importing the simulation, and the simulation one of its modules
        (
            "fittsbench_cli/fittsbench/conditions/frame_drops.py",
            "from fittsbench.sim.step import Step",
            plugin_api_bypasses,
        ),
        (
            "fittsbench_cli/fittsbench/sim/batch.py",
            "from fittsbench.conditions.frame_drops import FrameDrops",
            registry_bypasses,
        ),
        # the simulation importing a plug-in's module instead of its registry
        (
            "fittsbench_cli/fittsbench/sim/batch.py",
            "from fittsbench_arbiters.linear_blend import LinearBlend",
            registry_bypasses,
        ),
    ],
)
def test_the_checks_see_a_bad_import_in_the_source_tree(
    tmp_path: Path, module: str, line: str, caught_by
) -> None:
    """The tests above fail on a copy of the source tree with one bad import added."""
    copy = _copy_tree(tmp_path)
    path = copy / module
    path.write_text(path.read_text(encoding="utf-8") + f"\n\ndef _bad():\n    {line}\n")
    bad = caught_by(import_graph(copy))
    name = module.split("/", 1)[1].removesuffix(".py").replace("/", ".")
    assert bad and all(b.startswith(name + " imports ") for b in bad), bad
    assert not caught_by(tree_graph())
