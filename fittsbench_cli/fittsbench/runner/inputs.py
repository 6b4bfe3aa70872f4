"""Every input of a run pinned by content hash, so that ``--resume`` is exact or refuses.

A run depends on more than its scenario: the population file it names, the robot model's MJCF
and meshes, and the code of its arbiters, its human model and the simulator. The manifest
stores a sha256 of each (``inputs``) and the package versions; ``--resume`` recomputes them and
refuses, listing what changed, when any differs.
"""

from __future__ import annotations

import hashlib
import re
import sys
from pathlib import Path
from typing import Any

from fittsbench.config.scenario import Scenario

#: Packages whose sources make every trial's numbers (hashed together as ``engine``): core, the
#: plug-in API and the simulator. Plug-ins are hashed one by one (their module and every module
#: it imports, transitively, of its own package, of fittsbench (the plug-in API), or that is
#: not the standard library or an installed package of another name: helper modules beside it,
#: on a ``--plugin-path``). The shipped ones (``fittsbench_arbiters``,
#: ``fittsbench_human_models``) are hashed as any plug-in is.
ENGINE_PACKAGES = ("fittsbench.core", "fittsbench.plugin", "fittsbench.sim")
#: Modules of the runner that make numbers too (the trials' expansion and seeding, the parts).
ENGINE_MODULES = ("fittsbench.runner.executor", "fittsbench.runner.results")

_FILE_CACHE: dict[tuple[str, int, int], str] = {}


def file_sha256(path: Path) -> str:
    """sha256 of a file's bytes (cached per path, size and modification time)."""
    st = path.stat()
    key = (str(path.resolve()), st.st_size, st.st_mtime_ns)
    digest = _FILE_CACHE.get(key)
    if digest is None:
        h = hashlib.sha256()
        with path.open("rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                h.update(block)
        digest = _FILE_CACHE[key] = h.hexdigest()
    return digest


def _files_sha256(files: list[Path], root: Path | None = None) -> str:
    h = hashlib.sha256()
    for f in files:
        name = str(f.relative_to(root)) if root is not None and f.is_relative_to(root) else f.name
        h.update(name.encode() + b"\0" + file_sha256(f).encode() + b"\n")
    return h.hexdigest()


def _module_file(name: str) -> Path | None:
    module = sys.modules.get(name)
    path = getattr(module, "__file__", None)
    return Path(path) if path and Path(path).is_file() else None


def _installed_roots() -> tuple[Path, ...]:
    import sysconfig

    paths = sysconfig.get_paths()
    keys = ("stdlib", "platstdlib", "purelib", "platlib")
    return tuple(Path(paths[k]).resolve() for k in keys if k in paths)


def _imports(name: str, path: Path) -> list[str]:
    """The modules ``name``'s source imports (absolute names; ``from X import Y`` gives X and
    X.Y), whichever of them are loaded."""
    import ast

    is_package = path.name == "__init__.py"
    package = name if is_package else name.rpartition(".")[0]
    try:
        tree = ast.parse(path.read_text(encoding="utf-8"))
    except (OSError, SyntaxError, UnicodeDecodeError, ValueError):
        return []
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            target = node.module or ""
            if node.level:
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                target = f"{base}.{target}" if target else base
            found += [target, *(f"{target}.{a.name}" for a in node.names)]
        elif isinstance(node, ast.Import):
            found += [a.name for a in node.names]
    return [m for m in found if m and m != name and m in sys.modules]


def _followed(name: str, top: str, installed: tuple[Path, ...]) -> bool:
    """Whether a plug-in's hash covers module ``name``: its own package's modules, fittsbench's
    (the plug-in API and what it imports, installed or not, so that a plug-in's hash does not
    depend on how fittsbench was installed), and any module that is not the standard library or
    another installed package (whose versions the manifest records)."""
    if name.split(".")[0] in (top, "fittsbench"):
        return True
    path = _module_file(name)
    if path is None:
        return False
    resolved = path.resolve()
    return not any(resolved.is_relative_to(root) for root in installed)


def code_sha256(cls: type) -> str:
    """sha256 of the source of the module that defines ``cls`` (a plug-in's code) and of the
    modules of its own package that it imports (e.g. a kernels module beside it)."""
    h = hashlib.sha256()
    top, installed = cls.__module__.split(".")[0], _installed_roots()
    todo, seen = [cls.__module__], set()
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        path = _module_file(name)
        if path is None:
            if name == cls.__module__:
                return "unknown"
            continue
        h.update(name.encode() + b"\0" + file_sha256(path).encode() + b"\n")
        todo += [m for m in _imports(name, path) if _followed(m, top, installed)]
    return h.hexdigest()


def _package_files(package: str) -> tuple[list[Path], Path | None]:
    module = sys.modules.get(package)
    if module is None:
        import importlib

        module = importlib.import_module(package)
    roots = [Path(p) for p in getattr(module, "__path__", [])]
    files = sorted(f for r in roots for f in r.rglob("*.py"))
    return files, roots[0] if roots else None


def engine_sha256() -> str:
    """sha256 over the simulator's sources (the plug-in API, the trial loop, core)."""
    h = hashlib.sha256()
    for package in ENGINE_PACKAGES:
        files, root = _package_files(package)
        h.update(package.encode() + b"\0" + _files_sha256(files, root).encode())
    for module in ENGINE_MODULES:
        path = _module_file(module)
        h.update(module.encode() + b"\0" + (file_sha256(path) if path else "absent").encode())
    return h.hexdigest()


_FILE_ATTR = re.compile(r"""\bfile\s*=\s*["']([^"']+)["']""")


def robot_files(scenario: Scenario) -> list[Path]:
    """The robot model's MJCF and the files it references (meshes, textures, includes)."""
    if scenario.robot.model == "fr3":
        from fittsbench.sim.robot import franky_assets

        assets = franky_assets()
        mjcf, asset_dirs = assets / "fr3.xml", [assets / "meshes", assets]
    else:
        mjcf = scenario.resolve(scenario.robot.model)
        asset_dirs = [mjcf.parent]
        meshdir = re.search(r"""meshdir\s*=\s*["']([^"']+)["']""", _read(mjcf))
        if meshdir:
            asset_dirs.insert(0, mjcf.parent / meshdir.group(1))
    files = [mjcf] if mjcf.is_file() else []
    for ref in sorted(set(_FILE_ATTR.findall(_read(mjcf)))):
        for folder in asset_dirs:
            candidate = folder / ref
            if candidate.is_file():
                files.append(candidate)
                break
    return files


def _read(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return ""


def input_pins(scenario: Scenario) -> dict[str, Any]:
    """Content hashes of everything the run's numbers depend on besides package versions.

    Call after :func:`fittsbench.runner.executor.preflight` (the plug-ins resolve then).
    """
    from fittsbench.runner.executor import population_path
    from fittsbench_arbiters import ARBITERS
    from fittsbench_human_models import HUMAN_MODELS

    pins: dict[str, Any] = {"scenario": scenario.sha256()}
    if scenario.human.population:
        path = population_path(scenario)
        pins["population"] = {"file": path.name, "sha256": file_sha256(path)}
    files = robot_files(scenario)
    root = files[0].parent if files else None
    pins["robot"] = {
        "model": scenario.robot.model
        if scenario.robot.model == "fr3"
        else Path(scenario.robot.model).name,
        "files": len(files),
        "sha256": _files_sha256(files, root),
    }
    for i, spec in enumerate(scenario.arbiters):
        cls = ARBITERS.get(spec.name)
        pins[f"arbiters[{i}]"] = {
            "class": f"{cls.__module__}:{cls.__qualname__}",
            "sha256": code_sha256(cls),
        }
    if scenario.conditions:  # a scenario without conditions keeps an earlier version's pins
        from fittsbench.conditions import CONDITIONS

        for name in scenario.conditions:
            condition = CONDITIONS.get(name)
            pins[f"conditions.{name}"] = {
                "class": f"{condition.__module__}:{condition.__qualname__}",
                "sha256": code_sha256(condition),
            }
    human = HUMAN_MODELS.get(scenario.human.name)
    pins["human"] = {
        "class": f"{human.__module__}:{human.__qualname__}",
        "sha256": code_sha256(human),
    }
    pins["engine"] = {"sha256": engine_sha256()}
    from fittsbench.core.registry import plugin_paths

    if plugin_paths():  # where module-path plug-ins were imported from
        pins["plugin_paths"] = plugin_paths()
    return pins


def _short(value: Any) -> str:
    if isinstance(value, dict):
        if "sha256" in value:
            return f"sha256 {str(value['sha256'])[:12]}"
        return ", ".join(f"{k} {v}" for k, v in value.items())
    return str(value)


def pin_differences(before: dict[str, Any], now: dict[str, Any]) -> list[str]:
    """One line per input that differs between two pin sets."""
    out = []
    for key in sorted(set(before) | set(now)):
        a, b = before.get(key), now.get(key)
        if a != b:
            what = {
                "scenario": "the scenario",
                "population": "the population file",
                "robot": "the robot model files",
                "engine": "fittsbench's simulator code",
                "human": "the human model's code",
                "plugin_paths": "the --plugin-path folders",
            }.get(
                key, f"the code of {key}" if key.startswith(("arbiters[", "conditions.")) else key
            )
            out.append(
                f"{what}: {_short(a) if a is not None else 'absent'} then, "
                f"{_short(b) if b is not None else 'absent'} now"
            )
    return out
