"""``--resume``: exact or refused.

A folder is resumed only when everything its finished trials were made from is unchanged: the
scenario (checked by the session), every pinned input (:mod:`fittsbench.runner.inputs`), the
package versions, and each part, which must be the trial the scenario says it is, made by this
run (its status file records the scenario's sha256 and seed) with the tables it was written with
(their sha256, recorded beside them). A part of another trial or another run refuses the resume;
a damaged part (a truncated, emptied or swapped table, an unreadable status file) is moved aside
and its trial run again; stray files in ``parts/`` are moved aside too, and temporary files a
killed run left behind are removed. The notes name each of them.
"""

from __future__ import annotations

import json
import re
from datetime import datetime
from pathlib import Path
from typing import Any

from fittsbench.config.scenario import Scenario
from fittsbench.core.errors import ResultsError, shorten
from fittsbench.core.io import stale_temps
from fittsbench.core.schema import TrialSpec
from fittsbench.plugin.geometry import RingGeometry
from fittsbench.runner import results
from fittsbench.runner.inputs import pin_differences
from fittsbench.runner.manifest import package_versions

#: Fields of a part's status file that must match the trial the scenario expands to.
_IDENTITY = ("arbiter", "participant", "order", "ring", "gamma")


def _expected(scenario: Scenario, spec: TrialSpec, rings: list[RingGeometry]) -> dict[str, Any]:
    return {
        "arbiter": scenario.arbiters[spec.arbiter_index].display,
        "participant": spec.participant,
        "order": spec.order,
        "ring": rings[spec.ring_index].label,
        "gamma": scenario.autonomy.levels[spec.gamma_index],
    }


def _part_problem(
    stem: Path, trial: int, expected: dict[str, Any], manifest: dict[str, Any]
) -> tuple[str, str] | None:
    """Why the part ``stem`` cannot be kept: ``("damaged", why)`` (moved aside and run again)
    or ``("foreign", why)`` (the resume is refused); ``None`` for a sound part."""
    try:
        row = json.loads(stem.with_suffix(".json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return "damaged", "its status file is unreadable"
    if not isinstance(row, dict) or row.get("trial") != trial:
        got = row.get("trial") if isinstance(row, dict) else None
        return "damaged", f"its status file is trial {shorten(repr(got), 40)}'s"
    for key in _IDENTITY:
        if row.get(key) != expected[key]:
            return "foreign", (
                f"{key} {shorten(repr(row.get(key)), 60)} in the part, "
                f"{expected[key]!r} in the scenario"
            )
    ident = row.get(results.PART_KEY)
    if not isinstance(ident, dict) or not isinstance(ident.get("sha256"), dict):
        return "damaged", "its status file does not say whose part it is"
    for key in ("scenario_sha256", "seed"):
        if ident.get(key) != manifest.get(key):
            return "foreign", (
                f"made by another run ({key} {shorten(repr(ident.get(key)), 70)}; the manifest "
                f"says {shorten(repr(manifest.get(key)), 70)})"
            )
    for suffix in results.PART_TABLES:
        path = stem.with_suffix(suffix)
        if not path.is_file():
            return "damaged", f"its {suffix[1:]} is missing"
        if results.part_sha256(path) != ident["sha256"].get(suffix):
            return "damaged", f"its {suffix[1:]} is not the one written with it (sha256 differs)"
    return None


_PART_NAME = re.compile(r"trial-(\d{6,})(\.json|\.reaches\.parquet|\.traj\.parquet)")


def _scan_parts(parts: Path) -> tuple[dict[int, set[str]], list[Path], list[Path]]:
    """The parts folder's files: suffixes per trial, fittsbench's stale temporary files, and
    anything else (stray files)."""
    by_trial: dict[int, set[str]] = {}
    stale = stale_temps(parts)
    stray: list[Path] = []
    if not parts.is_dir():
        return by_trial, stale, stray
    for path in sorted(parts.iterdir()):
        if path in stale or (path.is_dir() and path.name.startswith("damaged-")):
            continue
        match = _PART_NAME.fullmatch(path.name)
        if match and path.is_file():
            by_trial.setdefault(int(match.group(1)), set()).add(match.group(2))
        else:
            stray.append(path)
    return by_trial, stale, stray


def _move_aside(out_dir: Path, files: list[Path]) -> Path:
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    aside = out_dir / results.PARTS / f"damaged-{stamp}"
    aside.mkdir(parents=True, exist_ok=True)
    for f in files:
        if f.exists():
            f.rename(aside / f.name)
    return aside


def _trials_text(trials: list[int]) -> str:
    shown = ", ".join(str(t) for t in trials[:12])
    return shown + (f" and {len(trials) - 12} more" if len(trials) > 12 else "")


def _input_problems(
    out_dir: Path, manifest: dict[str, Any], pins: dict[str, Any], n_trials: int
) -> list[str]:
    before = manifest.get("inputs")
    if not isinstance(before, dict):
        raise ResultsError(
            f"{out_dir}: cannot resume exactly: the run was started by a fittsbench that did not "
            "pin its inputs (population, robot model, code); run the scenario into a new folder"
        )
    problems = pin_differences(before, pins)
    versions_then = manifest.get("versions") or {}
    versions_now = package_versions()
    for name in sorted(set(versions_then) | set(versions_now)):
        if versions_then.get(name) != versions_now.get(name):
            problems.append(
                f"package {name}: {versions_then.get(name, 'absent')} then, "
                f"{versions_now.get(name, 'absent')} now"
            )
    if manifest.get("n_trials") != n_trials:
        problems.append(
            f"trials: {manifest.get('n_trials')!r} in the manifest, {n_trials} in the scenario"
        )
    return problems


def check_resume(
    out_dir: Path,
    manifest: dict[str, Any],
    pins: dict[str, Any],
    scenario: Scenario,
    specs: list[TrialSpec],
    rings: list[RingGeometry],
) -> list[str]:
    """Check that ``out_dir`` can be resumed exactly; return notes on what was tidied: which
    parts were damaged (moved aside, their trials run again), which stray and temporary files
    were found.

    Raises:
        ResultsError: listing every input that changed and every part that is not the trial
            the scenario expands to or was made by another run.
    """
    problems = _input_problems(out_dir, manifest, pins, len(specs))
    by_spec = {s.trial: s for s in specs}
    by_trial, stale, stray = _scan_parts(out_dir / results.PARTS)
    damaged: dict[int, str] = {}
    for trial, suffixes in sorted(by_trial.items()):
        stem = results.part_stem(out_dir, trial)
        if trial not in by_spec:
            problems.append(f"{stem.name}: trial {trial} is not a trial of this scenario")
            continue
        if ".json" not in suffixes:
            damaged[trial] = "unfinished (no status file)"
            continue
        found = _part_problem(stem, trial, _expected(scenario, by_spec[trial], rings), manifest)
        if found is not None and found[0] == "foreign":
            problems.append(f"{stem.name}: {found[1]}")
        elif found is not None:
            damaged[trial] = found[1]
    if problems:
        shown = problems[:20] + (
            [f"... and {len(problems) - 20} more"] if len(problems) > 20 else []
        )
        raise ResultsError(
            f"{out_dir}: cannot resume exactly; since the run started:\n  "
            + "\n  ".join(shown)
            + "\nrun the scenario into a new folder instead"
        )
    return _tidy(out_dir, damaged, stale, stray)


def _tidy(
    out_dir: Path, damaged: dict[int, str], stale: list[Path], stray: list[Path]
) -> list[str]:
    """Move damaged parts and stray files aside, remove stale temporary files; the notes."""
    notes: list[str] = []
    files = [
        results.part_stem(out_dir, t).with_suffix(s)
        for t in damaged
        for s in (".json", *results.PART_TABLES)
    ]
    if damaged or stray:
        aside = _move_aside(out_dir, files + stray)
    if damaged:
        reasons = sorted({why for why in damaged.values()})
        notes.append(
            f"{len(damaged)} damaged part(s), of trial(s) {_trials_text(sorted(damaged))} "
            f"({'; '.join(reasons[:4])}), moved to {aside} and their trials run again"
        )
    if stray:
        names = ", ".join(p.name for p in stray[:6]) + (" ..." if len(stray) > 6 else "")
        notes.append(f"{len(stray)} stray file(s) in parts/ ({names}) moved to {aside}")
    stale += stale_temps(out_dir)
    for tmp in stale:
        tmp.unlink(missing_ok=True)
    if stale:
        names = ", ".join(p.name for p in stale[:6]) + (" ..." if len(stale) > 6 else "")
        notes.append(f"{len(stale)} temporary file(s) of the interrupted run removed ({names})")
    return notes
