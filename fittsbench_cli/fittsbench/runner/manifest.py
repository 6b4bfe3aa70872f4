"""The manifest of a result folder: schema version, scenario and its hash, seed, versions.

Kept free of the simulator's imports, so that reading folders (``compare``, ``score``) is quick.
"""

from __future__ import annotations

import json
import platform
import subprocess
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path
from typing import Any

from fittsbench.config.scenario import Scenario
from fittsbench.core.errors import ResultsError, shorten
from fittsbench.core.schema import MANIFEST_SCHEMA_VERSION
from fittsbench.core.version import __version__

SCHEMA_VERSION = MANIFEST_SCHEMA_VERSION
MANIFEST = "manifest.json"


def _git_commit() -> str | None:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def package_versions() -> dict[str, str]:
    """Versions of fittsbench and the packages that shape its numbers."""
    out = {"fittsbench": __version__, "python": platform.python_version()}
    for dist in (
        "mujoco",
        "pin",
        "franky-sim",
        "numpy",
        "scipy",
        "pandas",
        "pyarrow",
        "statsmodels",
        "pingouin",
        "qpsolvers",
        "osqp",
    ):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


def new_manifest(scenario: Scenario, n_trials: int) -> dict[str, Any]:
    """The manifest of a run about to start."""
    return {
        "schema_version": SCHEMA_VERSION,
        "scenario": scenario.canonical(),
        "scenario_sha256": scenario.sha256(),
        "seed": scenario.seed,
        "n_trials": n_trials,
        "versions": package_versions(),
        "git_commit": _git_commit(),
        "platform": platform.platform(),
        "started": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "finished": None,
        "status": "running",
    }


def read_manifest(folder: Path) -> dict[str, Any]:
    """A result folder's manifest, checked.

    Raises:
        ResultsError: missing, unreadable, or of another schema version.
    """
    path = folder / MANIFEST
    if not folder.is_dir():
        raise ResultsError(f"{folder}: not a result folder (no such directory)")
    if not path.is_file():
        raise ResultsError(f"{folder}: not a result folder ({MANIFEST} is missing)")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ResultsError(f"{path}: unreadable manifest: not valid JSON ({err})") from None
    if not isinstance(data, dict):
        raise ResultsError(f"{path}: the manifest is not a JSON object")
    version = data.get("schema_version")
    if version != SCHEMA_VERSION:
        raise ResultsError(
            f"{path}: schema_version {version!r}, this fittsbench reads version {SCHEMA_VERSION}"
        )
    for key in ("scenario", "scenario_sha256", "seed"):
        if key not in data:
            raise ResultsError(f"{path}: the manifest lacks {key!r}")
    kinds: dict[str, type | tuple[type, ...]] = {
        "scenario": dict,
        "scenario_sha256": str,
        "seed": int,
        "versions": dict,
        "status": str,
        "n_trials": int,
        "n_failed": int,
        "inputs": dict,
        "base_dir": str,
    }
    for key, kind in kinds.items():
        value = data.get(key)
        required = key in ("scenario", "scenario_sha256", "seed")
        if (value is None and not required) or key not in data:
            continue
        if not isinstance(value, kind) or isinstance(value, bool):
            name = kind.__name__ if isinstance(kind, type) else "/".join(k.__name__ for k in kind)
            raise ResultsError(
                f"{path}: {key!r} is {shorten(repr(value), 60)}, not a {name}; the manifest was "
                "edited or damaged"
            )
    return data


#: Manifest keys that describe the machine a run happened on, not the run itself.
MACHINE_KEYS = ("base_dir", "platform", "started", "finished")


def write_baseline(run_dir: Path, out_dir: Path) -> Path:
    """Store a finished run's manifest and coefficients as a regression baseline, without the
    machine-specific keys (paths, platform, times), so the baseline can be committed.

    Raises:
        ResultsError: the run folder is not a finished, scored result folder.
    """
    from fittsbench.core.io import write_json_atomic

    manifest = read_manifest(run_dir)
    if manifest.get("status") != "complete":
        raise ResultsError(
            f"{run_dir}: the run is not complete (status {manifest.get('status')!r})"
        )
    coefficients = run_dir / "coefficients.json"
    try:
        coeffs = json.loads(coefficients.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ResultsError(f"{coefficients}: unreadable ({err})") from None
    slim = {k: v for k, v in manifest.items() if k not in MACHINE_KEYS}
    write_json_atomic(out_dir / MANIFEST, slim)
    write_json_atomic(out_dir / "coefficients.json", coeffs)
    return out_dir
