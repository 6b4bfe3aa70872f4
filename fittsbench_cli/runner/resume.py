"""``--resume``: exact or refused.

A folder is resumed only when everything its finished trials were made from is unchanged: the
scenario (checked by the session), every pinned input (:mod:`fittsbench.runner.inputs`), the
package versions, and each part, which must be the trial the scenario says it is. Damaged parts
(a truncated table) are moved aside and their trials run again; temporary files a killed run left
behind are removed.
"""

from __future__ import annotations

import json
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


def _readable(path: Path) -> bool:
    import pyarrow.parquet as pq

    try:
        pq.read_metadata(path)
    except Exception:  # noqa: BLE001 - any failure to read the footer is damage
        return False
    return True


def check_resume(
    out_dir: Path,
    manifest: dict[str, Any],
    pins: dict[str, Any],
    scenario: Scenario,
    specs: list[TrialSpec],
    rings: list[RingGeometry],
) -> list[str]:
    """Check that ``out_dir`` can be resumed exactly; return notes on what was tidied.

    Raises:
        ResultsError: listing every input that changed and every part that is not the trial
            the scenario expands to.
    """
    problems: list[str] = []
    before = manifest.get("inputs")
    if not isinstance(before, dict):
        raise ResultsError(
            f"{out_dir}: cannot resume exactly: the run was started by a fittsbench that did not "
            "pin its inputs (population, robot model, code); run the scenario into a new folder"
        )
    problems += pin_differences(before, pins)
    versions_then = manifest.get("versions") or {}
    versions_now = package_versions()
    for name in sorted(set(versions_then) | set(versions_now)):
        if versions_then.get(name) != versions_now.get(name):
            problems.append(
                f"package {name}: {versions_then.get(name, 'absent')} then, "
                f"{versions_now.get(name, 'absent')} now"
            )
    if manifest.get("n_trials") != len(specs):
        problems.append(
            f"trials: {manifest.get('n_trials')!r} in the manifest, {len(specs)} in the scenario"
        )
    notes: list[str] = []
    by_trial = {s.trial: s for s in specs}
    damaged: list[int] = []
    for trial in sorted(results.finished_trials(out_dir)):
        stem = results.part_stem(out_dir, trial)
        if trial not in by_trial:
            problems.append(f"{stem.name}: trial {trial} is not a trial of this scenario")
            continue
        try:
            row = json.loads(stem.with_suffix(".json").read_text(encoding="utf-8"))
        except (OSError, ValueError):
            damaged.append(trial)
            continue
        expected = _expected(scenario, by_trial[trial], rings)
        if not isinstance(row, dict) or row.get("trial") != trial:
            damaged.append(trial)
            continue
        for key in _IDENTITY:
            if row.get(key) != expected[key]:
                problems.append(
                    f"{stem.name}: {key} {shorten(repr(row.get(key)), 60)} in the part, "
                    f"{expected[key]!r} in the scenario"
                )
                break
        else:
            if not all(
                _readable(stem.with_suffix(s)) for s in (".reaches.parquet", ".traj.parquet")
            ):
                damaged.append(trial)
    if problems:
        shown = problems[:20] + (
            [f"... and {len(problems) - 20} more"] if len(problems) > 20 else []
        )
        raise ResultsError(
            f"{out_dir}: cannot resume exactly; since the run started:\n  "
            + "\n  ".join(shown)
            + "\nrun the scenario into a new folder instead"
        )
    if damaged:
        stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
        aside = out_dir / results.PARTS / f"damaged-{stamp}"
        aside.mkdir(parents=True, exist_ok=True)
        for trial in damaged:
            stem = results.part_stem(out_dir, trial)
            for suffix in (".json", ".reaches.parquet", ".traj.parquet"):
                f = stem.with_suffix(suffix)
                if f.exists():
                    f.rename(aside / f.name)
        notes.append(f"{len(damaged)} damaged part(s) moved to {aside} and their trials run again")
    stale = stale_temps(out_dir) + stale_temps(out_dir / results.PARTS)
    for tmp in stale:
        tmp.unlink(missing_ok=True)
    if stale:
        notes.append(f"{len(stale)} temporary file(s) of the interrupted run removed")
    return notes
