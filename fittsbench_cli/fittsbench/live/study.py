"""A live study's result folder: the simulated run's layout, plus what only people give.

The measured trials land in ``parts/`` exactly as a simulated run's do
(:func:`fittsbench.runner.results.write_part`: atomic, the status file last), so the assembled
``reaches``, ``trials`` and ``trajectories`` tables and everything that reads them are the
same. Beside them::

    practice/parts/        the practice trials (same layout; not scored)
    timing/trial-N.json    a trial's timing summary; timing/trial-N.steps.parquet its steps
    questionnaires/trial-N.json   the answers given after the condition of measured trial N
    participants/participant-P.json   device, gain, browser, start and end of each session
    questionnaires.parquet/.csv   one row per participant x condition (joined onto the reaches
                                  when the folder is scored, so the answers are measures)
    timing.parquet/.csv    one row per measured trial: missed deadlines, sample age, latency
    participants.csv       one row per participant

Several participants append to one folder (one ``--participant`` each, the same scenario), and
it scores as one data set.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa

from fittsbench.analysis.scoring.conditions import merge_condition_columns
from fittsbench.config.scenario import Scenario, parse_scenario
from fittsbench.core.errors import DataError, ResultsError
from fittsbench.core.schema import TrialResult, TrialStatus
from fittsbench.live.protocol import Condition
from fittsbench.live.questionnaires import ANSWER_COLUMNS, SUMMARY_MEASURES
from fittsbench.live.timing import SUMMARY_COLUMNS
from fittsbench.plugin.geometry import RingGeometry
from fittsbench.runner import results

#: The ``human_model`` of a live study's rows (one label for every participant and device, so
#: the study scores as one group per arbiter).
LIVE_HUMAN_LABEL = "person"
PRACTICE = "practice"
TIMING = "timing"
ATTEMPTS = "attempts"
QUESTIONNAIRES = "questionnaires"
PARTICIPANTS = "participants"
TIMING_ID_COLUMNS = ("participant", "trial", "order", "arbiter", "ring", "gamma", "status")
#: What the session adds to a trial's timing: samples received, those that came after their
#: instant was reconstructed, display frames published and sent (the page's pace), latency
#: warnings during the trial, pointer lock, thread policy.
TIMING_EXTRA_COLUMNS = (
    "samples",
    "late_samples",
    "frames_published",
    "frames_sent",
    "latency_warnings",
    "pointer",
    "scheduling",
)
QUESTIONNAIRE_ID_COLUMNS = ("participant", "trial", "order", "arbiter", "ring", "gamma")


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def live_scenario(scenario: Scenario) -> Scenario:
    """The scenario the trials run with: the same, its rows labelled ``person``."""
    human = scenario.human.model_copy(update={"label": LIVE_HUMAN_LABEL})
    return scenario.model_copy(update={"human": human})


def _read_json(path: Path) -> dict[str, Any] | None:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    return data if isinstance(data, dict) else None


def _trial_of(path: Path) -> int | None:
    """The trial number of ``trial-NNNNNN.json`` (None for other names)."""
    stem = path.name[: -len(".json")] if path.name.endswith(".json") else ""
    number = stem[len("trial-") :] if stem.startswith("trial-") else ""
    return int(number) if number.isdigit() else None


@dataclass(frozen=True)
class Finished:
    """What :meth:`Study.finalize` wrote."""

    n_trials: int
    n_failed: int
    n_marked: int
    participants: tuple[int, ...]
    scored: bool
    note: str


class Study:
    """A live study's result folder.

    Use :meth:`open`; it checks the folder against the scenario and the participant.
    """

    def __init__(self, folder: Path, scenario: Scenario, manifest: dict[str, Any]) -> None:
        self.folder = folder
        self.scenario = scenario
        self.manifest = manifest
        self.live = live_scenario(scenario)

    # --- opening ---------------------------------------------------------------------------

    @staticmethod
    def scenario_of(folder: Path) -> Scenario | None:
        """The scenario of an existing live study folder (None when ``folder`` is not one)."""
        if not (folder / results.MANIFEST).is_file():
            return None
        manifest = results.read_manifest(folder)
        if manifest.get("kind") != "live":
            return None
        return parse_scenario(
            dict(manifest["scenario"]),
            source=str(folder / results.MANIFEST),
            base_dir=manifest.get("base_dir", "."),
        )

    @classmethod
    def open(cls, folder: Path, scenario: Scenario, participant: int, resume: bool) -> Study:
        """Open (or create) the study folder for ``participant``.

        Raises:
            ResultsError: the folder is not a live study of this scenario, the participant
                already has data without ``--resume``, or has none to resume.
        """
        manifest_path = folder / results.MANIFEST
        if manifest_path.is_file():
            manifest = results.read_manifest(folder)
            if manifest.get("kind") != "live":
                raise ResultsError(
                    f"{folder}: holds a simulated run, not a live study; choose another --out"
                )
            if manifest["scenario_sha256"] != scenario.sha256():
                raise ResultsError(
                    f"{folder}: its live study runs another scenario "
                    f"({manifest['scenario'].get('name')!r}, sha256 "
                    f"{manifest['scenario_sha256'][:12]}); give that scenario, or none (the "
                    "folder's is used), or choose another --out"
                )
        elif folder.exists() and any(folder.iterdir()):
            raise ResultsError(
                f"output folder {folder} exists, is not empty and holds no live study; choose "
                "another --out"
            )
        else:
            manifest = results.new_manifest(scenario, 0)
            manifest.update({"kind": "live", "base_dir": scenario.base_dir, "live": {}})
        study = cls(folder, scenario, manifest)
        record = study.participant_record(participant)
        if record is not None and not resume:
            raise ResultsError(
                f"{folder}: participant {participant} has already started "
                f"({record.get('status', 'unknown')}); continue with: fittsbench live --resume "
                f"--participant {participant} --out {folder}, or give another --participant"
            )
        if record is None and resume:
            raise ResultsError(
                f"{folder}: participant {participant} has nothing to resume; start the "
                "participant without --resume"
            )
        return study

    # --- records ---------------------------------------------------------------------------

    def participant_path(self, participant: int) -> Path:
        return self.folder / PARTICIPANTS / f"participant-{participant:04d}.json"

    def participant_record(self, participant: int) -> dict[str, Any] | None:
        path = self.participant_path(participant)
        return _read_json(path) if path.is_file() else None

    def write_participant(self, participant: int, record: dict[str, Any]) -> None:
        results.write_json(self.participant_path(participant), record)

    def write_manifest(self, status: str) -> None:
        self.manifest["status"] = status
        participants = sorted(self._participants())
        self.manifest["live"] = {
            "human_model": LIVE_HUMAN_LABEL,
            "participants": participants,
        }
        results.write_json(self.folder / results.MANIFEST, self.manifest)

    def _participants(self) -> list[int]:
        out = []
        for path in (self.folder / PARTICIPANTS).glob("participant-*.json"):
            record = _read_json(path)
            if record is not None and isinstance(record.get("participant"), int):
                out.append(record["participant"])
        return out

    # --- what is done ------------------------------------------------------------------------

    def trials_done(self) -> set[int]:
        return results.finished_trials(self.folder)

    def practice_done(self) -> set[int]:
        return results.finished_trials(self.folder / PRACTICE)

    def answered(self) -> set[int]:
        out = set()
        for path in (self.folder / QUESTIONNAIRES).glob("trial-*.json"):
            trial = _trial_of(path)
            if trial is not None and _read_json(path) is not None:
                out.add(trial)
        return out

    # --- writing -----------------------------------------------------------------------------

    def write_trial(
        self,
        result: TrialResult,
        rings: list[RingGeometry],
        practice: bool,
        timing: dict[str, Any],
        steps: dict[str, np.ndarray],
        condition: Condition,
        samples: dict[str, np.ndarray] | None = None,
    ) -> None:
        """Store one finished trial: its timing and input samples first, then its part (whose
        status file, written last, marks it complete)."""
        base = self.folder / PRACTICE if practice else self.folder
        trial = result.spec.trial
        stem = base / TIMING / f"trial-{trial:06d}"
        results.write_parquet(stem.with_suffix(".steps.parquet"), pa.table(steps))
        if samples is not None:
            results.write_parquet(stem.with_suffix(".samples.parquet"), pa.table(samples))
        ident = {
            "participant": result.spec.participant,
            "trial": trial,
            "order": result.spec.order,
            "arbiter": condition.arbiter,
            "ring": condition.ring,
            "gamma": condition.gamma,
            "status": result.status.value,
        }
        results.write_json(stem.with_suffix(".json"), {**ident, **timing})
        results.write_part(base, self.live, rings, result)

    def set_aside(self, trial: int) -> Path:
        """Move a failed measured trial's files to ``attempts/`` (its part's status file
        first, so the trial no longer counts as done), before it runs again; returns the
        attempt's stem there (``attempts/trial-N.attempt-K``)."""
        attempts = self.folder / ATTEMPTS
        attempts.mkdir(parents=True, exist_ok=True)
        earlier = attempts.glob(f"trial-{trial:06d}.attempt-*.json")
        k = 1 + sum(not p.name.endswith(".timing.json") for p in earlier)
        stem = attempts / f"trial-{trial:06d}.attempt-{k}"
        part = results.part_stem(self.folder, trial)
        timing = self.folder / TIMING / f"trial-{trial:06d}"
        moves = [(part.with_suffix(".json"), ".json")]
        moves += [(part.with_suffix(s), s) for s in (".reaches.parquet", ".traj.parquet")]
        moves += [
            (timing.with_suffix(s), ".timing" + s)
            for s in (".json", ".steps.parquet", ".samples.parquet")
        ]
        for source, suffix in moves:
            if source.is_file():
                os.replace(source, stem.with_name(stem.name + suffix))
        return stem

    def write_answers(self, condition: Condition, answers: dict[str, float]) -> None:
        spec = condition.spec
        record = {
            "participant": spec.participant,
            "trial": spec.trial,
            "order": spec.order,
            "arbiter": condition.arbiter,
            "ring": condition.ring,
            "gamma": condition.gamma,
            "answered": _now(),
            **answers,
        }
        results.write_json(self.folder / QUESTIONNAIRES / f"trial-{spec.trial:06d}.json", record)

    # --- tables ------------------------------------------------------------------------------

    def _records(self, folder: Path, columns: tuple[str, ...]) -> pd.DataFrame:
        rows = []
        for path in sorted(folder.glob("trial-*.json")):
            record = _read_json(path)
            if record is not None and _trial_of(path) is not None:
                rows.append(record)
        table = pd.DataFrame(rows)
        for c in columns:
            if c not in table.columns:
                table[c] = pd.Series(dtype=float)
        return table[list(columns)].sort_values("trial").reset_index(drop=True)

    def questionnaire_table(self) -> pd.DataFrame:
        return self._records(
            self.folder / QUESTIONNAIRES, (*QUESTIONNAIRE_ID_COLUMNS, *ANSWER_COLUMNS)
        )

    def timing_table(self, trials: set[int]) -> pd.DataFrame:
        columns = (*TIMING_ID_COLUMNS, *SUMMARY_COLUMNS, *TIMING_EXTRA_COLUMNS)
        table = self._records(self.folder / TIMING, columns)
        return table[table["trial"].isin(trials)].reset_index(drop=True)

    def participants_table(self) -> pd.DataFrame:
        rows = []
        for path in sorted((self.folder / PARTICIPANTS).glob("participant-*.json")):
            record = _read_json(path)
            if record is not None:
                rows.append({k: v for k, v in record.items() if not isinstance(v, dict | list)})
        return pd.DataFrame(rows)

    # --- the end of a session ------------------------------------------------------------------

    def finalize(self, status: str, planned: int) -> Finished:
        """Assemble every finished trial of every participant into the folder's tables, write
        the questionnaires, timing and participants tables, score and report.

        Args:
            status: the manifest's status (``complete`` or ``interrupted``).
            planned: measured trials planned for every participant started so far.
        """
        from fittsbench.pipelines import ScoreOptions, score_tables
        from fittsbench.report.html_report import write_html_report

        folder = self.folder
        done = self.trials_done()
        reaches, trials = results.assemble(folder, sorted(done))
        practice = self.practice_done()
        if practice:
            results.assemble(folder / PRACTICE, sorted(practice))
        answers = self.questionnaire_table()
        timing = self.timing_table(done)
        people = self.participants_table()
        for name, table in (("questionnaires", answers), ("timing", timing)):
            results.write_parquet(
                folder / f"{name}.parquet", pa.Table.from_pandas(table, preserve_index=False)
            )
            results.write_csv(folder / f"{name}.csv", table)
        results.write_csv(folder / "participants.csv", people)
        self.manifest["n_trials"] = planned
        self.manifest["finished"] = _now()
        n_failed = int((trials["status"] != TrialStatus.OK.value).sum()) if len(trials) else 0
        self.manifest["n_failed"] = n_failed
        scored, note = True, ""
        sc = self.scenario
        preamble = report_preamble(self, trials, timing, people, answers, len(practice))
        try:
            table, added = merge_condition_columns(reaches, answers, "questionnaires.parquet")
            measures = [m for m in SUMMARY_MEASURES if m in added and table[m].notna().any()]
            options = ScoreOptions(
                first_movement=sc.task.first_movement,
                measures=("mt_s", *measures),
                reach_rule=sc.task.reach_rule,
                title=f"{sc.name} (live)",
                preamble=preamble,
            )
            score_tables(table, folder, options, trials=trials, conditions=answers)
        except DataError as err:
            scored, note = False, str(err)
            text = f"# {sc.name} (live)\n\n{preamble}\n## Scoring\n\nNot scored: {err}\n"
            results.write_text(folder / "report.md", text)
        write_html_report(folder)
        self.write_manifest(status)
        marked = int((~timing["timing_ok"].astype(bool)).sum()) if len(timing) else 0
        return Finished(
            n_trials=len(trials),
            n_failed=n_failed,
            n_marked=marked,
            participants=tuple(sorted(self._participants())),
            scored=scored,
            note=note,
        )


def _ms(value: Any) -> str:
    try:
        number = float(value)
    except (TypeError, ValueError):
        return "—"
    return f"{number:.1f}" if math.isfinite(number) else "—"


def _pct(values: pd.Series, q: float) -> float:
    values = pd.to_numeric(values, errors="coerce").dropna()
    return float(np.percentile(values, q)) if len(values) else math.nan


def timing_section(timing: pd.DataFrame) -> list[str]:
    """The report's section on the measured timing (markdown lines)."""
    lines = ["## Live session timing", ""]
    if timing.empty:
        return [*lines, "No measured trial finished.", ""]
    bound = float(timing["max_latency_ms"].iloc[0])
    steps = int(timing["steps"].sum())
    missed = int(timing["missed_deadlines"].sum())
    hz = float(timing["control_hz"].iloc[0])
    lines += [
        f"The control loop ran at {hz:g} Hz locked to wall-clock time. A step that starts more "
        "than one control period after its deadline has missed it; a trial is within the bound "
        f"when at most 1 % of its steps missed their deadline, no step stalled (> 100 ms), and "
        f"the 95th percentiles of the input sample's age and of the input-to-display latency "
        f"are at most {bound:g} ms. Latency runs from the input event to the animation frame "
        "that draws its effect, as the page measured it.",
        "",
        f"- missed deadlines: {missed} of {steps} steps ({100 * missed / max(steps, 1):.2f} %); "
        f"stalls: {int(timing['stalls'].sum())}",
        f"- input-to-display latency over trials: median of trial medians "
        f"{_ms(_pct(timing['latency_p50_ms'], 50))} ms, largest trial p95 "
        f"{_ms(pd.to_numeric(timing['latency_p95_ms'], errors='coerce').max())} ms, largest "
        f"{_ms(pd.to_numeric(timing['latency_max_ms'], errors='coerce').max())} ms",
        f"- input sample age: median of trial medians {_ms(_pct(timing['age_p50_ms'], 50))} ms, "
        f"largest trial p95 {_ms(pd.to_numeric(timing['age_p95_ms'], errors='coerce').max())} ms",
    ]
    marked = timing[~timing["timing_ok"].astype(bool)]
    if len(marked):
        lines.append(
            f"- **{len(marked)} of {len(timing)} trial(s) outside the bound** (scored as they "
            "are; `timing.csv` marks them with `timing_ok` false):"
        )
        for r in marked.itertuples():
            lines.append(f"  - trial {r.trial} (participant {r.participant}): {r.timing_problem}")
    else:
        lines.append(f"- every trial ({len(timing)}) within the bound")
    lines += [
        "",
        "| participant | trial | arbiter | ring | γ | steps | missed | late max [ms] | stalls "
        "| age p50 / p95 [ms] | latency p50 / p95 / max [ms] (n) | within bound |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in timing.itertuples():
        lines.append(
            f"| {r.participant} | {r.trial} | {r.arbiter} | {r.ring} | {float(r.gamma):g} | "
            f"{r.steps} | {r.missed_deadlines} | {_ms(r.late_max_ms)} | {r.stalls} | "
            f"{_ms(r.age_p50_ms)} / {_ms(r.age_p95_ms)} | {_ms(r.latency_p50_ms)} / "
            f"{_ms(r.latency_p95_ms)} / {_ms(r.latency_max_ms)} ({r.latency_n}) | "
            f"{'yes' if r.timing_ok else '**no**'} |"
        )
    return [*lines, ""]


def report_preamble(
    study: Study,
    trials: pd.DataFrame,
    timing: pd.DataFrame,
    people: pd.DataFrame,
    answers: pd.DataFrame,
    n_practice: int,
) -> str:
    """The live study's lines above the scoring in ``report.md``."""
    sc, manifest = study.scenario, study.manifest
    failed = int((trials["status"] != "ok").sum()) if len(trials) else 0
    lines = [
        f"- scenario sha256: `{manifest['scenario_sha256']}`",
        f"- live study: {len(people)} participant(s); trials: {len(trials)} measured "
        f"({failed} failed), {n_practice} practice (not scored)",
        f"- arbiters: {', '.join(a.display for a in sc.arbiters)}; operator: people "
        f"(`human_model` = {LIVE_HUMAN_LABEL})",
        f"- reach rule: {sc.task.reach_rule}; first movement: {sc.task.first_movement}",
        f"- fittsbench {manifest['versions']['fittsbench']}, mujoco "
        f"{manifest['versions']['mujoco']}; commit {manifest.get('git_commit') or 'unknown'}",
        "",
    ]
    if failed:
        lines += ["## Failed trials", ""]
        for r in trials[trials["status"] != "ok"].itertuples():
            lines.append(f"- trial {r.trial} (participant {r.participant}): {r.reason}")
        lines.append("")
    if len(people):
        lines += [
            "## Participants",
            "",
            "| participant | device | input | gain | pointer | status | started | finished |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in people.to_dict("records"):
            lines.append(
                f"| {r.get('participant')} | {r.get('device')} | {r.get('stick', '')} | "
                f"{r.get('gain_text', '')} | {r.get('pointer', '') or '—'} | {r.get('status')} | "
                f"{r.get('started', '')} | {r.get('finished', '') or '—'} |"
            )
        lines.append("")
    lines += timing_section(timing)
    if len(answers):
        lines += [
            "## Questionnaires",
            "",
            "Answered after each condition; the columns of `questionnaires.csv` are joined onto "
            "the reaches when the folder is scored (`fittsbench score DIR --measure tlx_ave`).",
            "",
            "| arbiter | ring | γ | n | " + " | ".join(SUMMARY_MEASURES) + " |",
            "|---|---|---|---|" + "---|" * len(SUMMARY_MEASURES),
        ]
        means = answers.groupby(["arbiter", "ring", "gamma"], sort=True)
        for (arbiter, ring, gamma), block in means:
            cells = " | ".join(
                _ms(pd.to_numeric(block[m], errors="coerce").mean()) for m in SUMMARY_MEASURES
            )
            lines.append(f"| {arbiter} | {ring} | {float(gamma):g} | {len(block)} | {cells} |")
        lines.append("")
    return "\n".join(lines)
