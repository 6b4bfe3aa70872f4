"""The installed distribution exposes its three import names (``fittsbench``, the shipped plug-ins
``fittsbench_arbiters`` and ``fittsbench_human_models``) and imports cheaply."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

#: Run outside the repository, so the installed distribution is found, not the source tree.
_TOP_LEVEL = r"""
import json
from importlib.metadata import distribution

dist = distribution("fittsbench")
names = set()
for f in dist.files or []:
    first = f.parts[0]
    if first == ".." or first.endswith((".dist-info", ".egg-info")) or first == "__pycache__":
        continue  # scripts outside site-packages, metadata
    if first.startswith("__editable__"):
        continue  # the editable install's finder and .pth file (mapping checked below)
    names.add(first.removesuffix(".py"))
mapping = {}
for f in dist.files or []:
    if f.name.startswith("__editable__") and f.name.endswith("finder.py"):
        text = f.read_text()
        start = text.index("MAPPING")
        line = text[start:text.index("\n", start)]
        mapping = eval(line.split("=", 1)[1])
names.update(k.split(".")[0] for k in mapping)
top = (dist.read_text("top_level.txt") or "").split()
print(json.dumps({"names": sorted(names), "top_level": top}))
"""


def _installed(code: str, tmp_path: Path) -> str:
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=False
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


#: The packages the distribution installs at the top level, each from its source root.
TOP_LEVEL = ["fittsbench", "fittsbench_arbiters", "fittsbench_human_models"]


def test_only_the_three_packages_are_installed_at_the_top_level(tmp_path: Path) -> None:
    found = json.loads(_installed(_TOP_LEVEL, tmp_path))
    assert found["names"] == TOP_LEVEL, found
    assert set(found["top_level"]) <= set(TOP_LEVEL), found


def test_import_fittsbench_is_cheap(tmp_path: Path) -> None:
    code = (
        "import sys, fittsbench; heavy = ('mujoco', 'pinocchio', 'pandas', 'statsmodels', "
        "'matplotlib', 'pingouin', 'numba'); print([m for m in heavy if m in sys.modules])"
    )
    assert _installed(code, tmp_path).strip() == "[]"
    assert callable(__import__("fittsbench").run)


def test_result_folders_do_not_load_the_statistics_or_the_simulator(tmp_path: Path) -> None:
    """Writing a result part must not import scoring or MuJoCo (workers stay light)."""
    code = (
        "import sys, fittsbench.runner.results; heavy = ('statsmodels', 'pingouin', "
        "'matplotlib', 'mujoco'); print([m for m in heavy if m in sys.modules])"
    )
    assert _installed(code, tmp_path).strip() == "[]"


def test_shipped_data_is_installed() -> None:
    from fittsbench.config.scenario import SHIPPED_DIR
    from fittsbench.runner.executor import SHIPPED_POPULATIONS

    assert (SHIPPED_DIR / "pan2025.yaml").is_file()
    assert (SHIPPED_POPULATIONS / "min_jerk.yaml").is_file()


@pytest.mark.slow
def test_the_wheel_ships_every_module_and_data_file(tmp_path: Path) -> None:
    """A wheel built from the tree holds every module of the three source roots, the live
    page's static files, the populations and the scenarios (which reach the package through
    the link fittsbench/scenarios -> ../../scenarios)."""
    repo = Path(__file__).resolve().parents[2]
    src = tmp_path / "src"  # the files git tracks, copied: no build/ folder of an earlier build
    listing = subprocess.run(
        ["git", "-C", str(repo), "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    for rel in filter(None, listing.split("\0")):
        path, target = repo / rel, src / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        if path.is_symlink():
            target.symlink_to(os.readlink(path))
        elif path.is_file():
            shutil.copy2(path, target)
    done = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", str(src), "--no-deps", "-q", "-w", str(tmp_path)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    (wheel,) = tmp_path.glob("fittsbench-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    want = {"fittsbench/scenarios/" + p.name for p in (repo / "scenarios").glob("*.yaml")}
    for root in ("fittsbench_cli", "arbiters", "human_models"):
        for path in (repo / root).rglob("*"):
            rel = path.relative_to(repo / root)
            if (
                path.is_file()
                and "__pycache__" not in rel.parts
                and rel.parts[:2]
                != (
                    "fittsbench",
                    "scenarios",
                )
            ):
                want.add(rel.as_posix())
    assert len(want) > 140 and "fittsbench/live/static/live.js" in want
    assert "fittsbench_human_models/populations/min_jerk.yaml" in want
    assert not sorted(want - names)
