"""Pipelines: the compositions that both compute and write (the top layer, beside the API).

- :func:`score_tables` / :func:`score_file`: a reaches table -> the statistics of
  :mod:`fittsbench.analysis.scoring` (condition means, adapted Fitts' law, Fitts lines,
  RM-ANOVA, post-hoc tests, ISO throughput, effort) -> ``coefficients.json``, the CSV tables
  and the report of :mod:`fittsbench.report.markdown`, each written atomically.
- :func:`score_run`: a run session's assembled tables (:mod:`fittsbench.runner.session`) scored
  before the folder is marked complete, and ``report.html`` (``fittsbench.scored_run`` runs
  the session with it).
- :func:`validate`: the validation of :mod:`fittsbench.analysis.validation` and its files.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor, Future
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from fittsbench.analysis.measures import (
    MEASURES,
    MOVEMENT_COLUMNS,
    ArbiterScores,
    movement_measures,
)
from fittsbench.analysis.measures.model_fit import participant_mean_se
from fittsbench.analysis.scoring.adapted_fitts import (
    NO_DF_PROBLEM,
    AdaptedFitts,
    fit_adapted_fitts,
    structures_for,
)
from fittsbench.analysis.scoring.anova import (
    ANOVA_COLUMNS,
    NORMALITY_COLUMNS,
    POSTHOC_COLUMNS,
    normality,
    posthoc_tests,
    rm_anova_ring_gamma,
)
from fittsbench.analysis.scoring.conditions import condition_rows
from fittsbench.analysis.scoring.effort import effort_from_trajectories, effort_summary
from fittsbench.analysis.scoring.fitts_line import effective_id, fitts_lines
from fittsbench.analysis.scoring.iso import iso_throughput
from fittsbench.analysis.scoring.learning import LEARNING_COLUMNS, learning_effects
from fittsbench.analysis.scoring.means import (
    MeansResult,
    condition_means,
    gamma_key,
    group_labels,
)
from fittsbench.analysis.scoring.study_data import FRAME_SOURCE, TableInfo, load_table
from fittsbench.analysis.scoring.units import describe_units
from fittsbench.core.errors import DataError
from fittsbench.core.io import write_csv_atomic, write_json_atomic, write_text_atomic
from fittsbench.core.schema import COEFFICIENTS_SCHEMA_VERSION
from fittsbench.report.apa import write_paper_tables
from fittsbench.report.figures import (
    check_error_bars,
    error_label,
    parse_figure_formats,
    render_figures,
    write_rendered,
)
from fittsbench.report.html_report import write_html_report
from fittsbench.report.markdown import (
    PLOTS_DIR,
    REPORT_NAME,
    append_section,
    build_report,
    plot_box,
    plot_mt_vs_id,
    slug,
)

if TYPE_CHECKING:  # the run and the validation are imported when called (they load MuJoCo)
    from fittsbench.analysis.validation import ValidationResult
    from fittsbench.runner.session import RunTables

__all__ = [
    "COEFFICIENTS_SCHEMA_VERSION",
    "ScoreOptions",
    "ScoreSummary",
    "append_section",
    "load_table",
    "score_file",
    "score_run",
    "score_tables",
    "validate",
]


#: Movement-time column the Fitts models are fitted to.
MT_COLUMN = "mt_s"


@dataclass(frozen=True)
class ScoreSummary:
    """What a scoring run computed and wrote.

    Attributes:
        out_dir: The result folder.
        files: Every file written (relative to ``out_dir``).
        coefficients: The content of ``coefficients.json``.
        anova: The ANOVA table (``anova.csv``).
        first_movement: The first-movement rule applied.
        warnings: Things the report flags (non-converged fits, dropped participants, ...).
    """

    out_dir: Path
    files: tuple[str, ...]
    coefficients: dict[str, Any]
    anova: pd.DataFrame
    first_movement: str
    warnings: tuple[str, ...] = field(default_factory=tuple)

    @property
    def arbiters(self) -> tuple[str, ...]:
        """Analysis groups scored."""
        return tuple(self.coefficients["arbiters"])

    @property
    def text(self) -> str:
        """A few lines for the console: coefficients per arbiter, then the warnings."""
        lines = [f"first movement: {self.first_movement}"]
        for group, entry in self.coefficients["arbiters"].items():
            terms = []
            for key in ("a", "b1", "b2", "b3"):
                coef = entry.get(key)
                terms.append(
                    f"{key}={coef['estimate']:.3f}±{coef['se']:.3f}" if coef else f"{key}=—"
                )
            lines.append(
                f"{group}: "
                + " ".join(terms)
                + f"  R²(marginal)={entry['r2_marginal']:.3f} random effects: "
                f"{entry['random_effects']}"
            )
        lines += [f"warning: {w}" for w in self.warnings]
        lines.append(f"report: {self.out_dir / REPORT_NAME}")
        return "\n".join(lines)


def _mean_mt_by_gamma(block: pd.DataFrame) -> dict[str, dict[str, Any]]:
    """The mean movement time at each gamma, and its standard error over participants' means
    at that gamma (``None`` below two participants): what the baseline gate checks per gamma."""
    by_gamma = block.groupby("gamma")
    means = {gamma_key(g): float(v) for g, v in by_gamma[MT_COLUMN].mean().items()}
    errors = {gamma_key(g): participant_mean_se(rows) for g, rows in by_gamma}
    return {"mean_mt_by_gamma_s": means, "mean_mt_by_gamma_se_s": errors}


def _coefficients_entry(
    fit: AdaptedFitts,
    lines: pd.DataFrame,
    block: pd.DataFrame,
    iso: Any,
    effort: dict[str, dict[str, float]],
    movements: pd.DataFrame,
) -> dict[str, Any]:
    entry: dict[str, Any] = {}
    for key, coef in fit.coefficients.items():
        entry[key] = None if coef is None else coef.as_dict()
    entry.update(
        {
            "model": fit.model,
            "model_note": fit.note,
            "random_effects": fit.random_effects,
            "random_effects_asked": fit.random_effects_asked,
            "converged": fit.converged,
            "random_effects_tried": [
                {"structure": a.structure, "problem": a.problem} for a in fit.attempts
            ],
            "random_effects_cov": fit.random_effects_cov,
            "random_effects_sd": fit.random_effects_sd,
            "random_effects_corr": fit.random_effects_corr,
            "residual_variance": fit.residual_variance,
            "df_method": fit.df_method,
            "loglik": fit.loglik,
            "aic": fit.aic,
            "bic": fit.bic,
            "loglik_ml": fit.loglik_ml,
            "aic_ml": fit.aic_ml,
            "bic_ml": fit.bic_ml,
            "n_participants": fit.n_participants,
            "n_observations": fit.n_observations,
            "fitts_by_gamma": {
                gamma_key(r.gamma): {"a": r.a, "b": r.b, "r2": r.r2} for r in lines.itertuples()
            },
            **_mean_mt_by_gamma(block),
            "effective_id_bits": {
                gamma_key(g): (float(v) if np.isfinite(v) else None)
                for g, v in block.groupby("gamma")["effective_id_bits"].mean().items()
            },
            "throughput_note": iso.reason,
            "iso_effective_id_bits": iso.effective_id_bits,
            "effective_width_m": iso.effective_width_m,
            "error_rate": iso.error_rate,
            "effort": effort,
        }
    )
    entry.update(_measure_values(ArbiterScores(fit, block, movements, iso), block))
    return entry


def _measure_values(scores: ArbiterScores, block: pd.DataFrame) -> dict[str, Any]:
    """Every measure of the table, one value for the arbiter: a coefficient measure (and its
    SE) as computed; a movement or trial measure as the mean of its condition means."""
    values: dict[str, Any] = {}
    for m in MEASURES:
        if m.level == "coefficient":
            assert m.compute is not None
            values[m.name] = m.compute(scores)
            if m.standard_error is not None and m.se_key:
                values[m.se_key] = m.standard_error(scores)
        elif m.name in block.columns and block[m.name].notna().any():
            values[m.name] = float(block[m.name].mean())
    return values


def fit_warnings(group: str, fit: AdaptedFitts, asked: str) -> list[str]:
    """The report's warnings on a group's mixed model: a fallback to OLS, a simpler structure
    than the study's (or than the one asked) and why, a reduced fixed-effects model."""
    out = []
    richest = "intercept+gamma+id" if asked == "auto" else asked
    rejected = "; ".join(f"{a.structure}: {a.problem}" for a in fit.attempts if a.problem)
    if not fit.converged:
        out.append(
            f"{group}: no mixed model converged; OLS coefficients reported "
            f"(random_effects = none; {rejected})"
        )
    elif fit.random_effects != richest:
        out.append(
            f"{group}: random effects simplified to '{fit.random_effects}' "
            f"({'chosen automatically: ' if asked == 'auto' else ''}the data do not support "
            f"more: {rejected})"
        )
    if fit.df_method.startswith("Satterthwaite (not formed"):
        out.append(f"{group}: no t test (df, p) for some terms: {NO_DF_PROBLEM}")
    if fit.note:
        out.append(f"{group}: {fit.note}")
    return out


def _scored_rows(
    reaches: pd.DataFrame, trials: pd.DataFrame | None, first_movement: str
) -> pd.DataFrame:
    """The movements that enter the means (for the ISO computation on raw end points)."""
    table = reaches
    if trials is not None and len(trials) and "trial" in reaches.columns:
        ok = set(trials.loc[trials["status"].astype(str) == "ok", "trial"])
        table = table[table["trial"].isin(ok)]
    if first_movement == "exclude" and "excluded" in table.columns:
        table = table[~table["excluded"].fillna(False).astype(bool)]
    return table.assign(group=group_labels(table), ring=table["ring"].astype(str))


@dataclass(frozen=True)
class ScoreOptions:
    """How :func:`score_tables` scores a table, and how its report describes the data.

    Attributes:
        first_movement: ``"exclude"`` drops rows flagged ``excluded``; ``"include"`` keeps all.
        measures: Columns that each get the RM-ANOVA, post-hoc tests and normality checks
            (movement time always among them, first).
        reach_rule: The scenario's reach rule; ``"command"`` has no end-point spread, so the
            ISO throughput is reported as unavailable.
        random_effects: The mixed model's structure: ``auto`` or one of
            :data:`~fittsbench.analysis.scoring.adapted_fitts.STRUCTURE_NAMES` (see
            :func:`~fittsbench.analysis.scoring.adapted_fitts.structures_for`).
        figure_formats: Formats of every plot besides PNG (``"pdf"``, ``"svg"``).
        error_bars: ``"se"`` (one SE over participants) or ``"ci95"`` (95 % t interval).
        title: Report title.
        preamble: Markdown inserted at the top of ``report.md`` (run summary, manifest ...).
        source_note: One line describing the data source for the report.
        first_movement_note: Extra explanation of the first-movement rule for the report.
        data_notes: Lines for the report's data section (file hash, how it was read, units);
            default: the units of a fittsbench table.
        data_info: What was read, for ``coefficients.json`` (``data``).
    """

    first_movement: str = "exclude"
    measures: Sequence[str] = (MT_COLUMN,)
    reach_rule: str = "command"
    random_effects: str = "auto"
    figure_formats: Sequence[str] = ("png",)
    error_bars: str = "se"
    title: str = ""
    preamble: str = ""
    source_note: str = ""
    first_movement_note: str = ""
    data_notes: Sequence[str] | None = None
    data_info: Mapping[str, Any] | None = None

    def checked(self) -> ScoreOptions:
        """These options with the figure formats parsed and movement time first among the
        measures; a bad figure format, error bar or random-effects choice raises
        :class:`DataError` (before anything is computed)."""
        figure_formats = parse_figure_formats(self.figure_formats)
        error_bars = check_error_bars(self.error_bars)
        structures_for(self.random_effects)
        measures = list(dict.fromkeys([MT_COLUMN, *self.measures]))  # added to MT, never instead
        return replace(
            self, figure_formats=figure_formats, error_bars=error_bars, measures=measures
        )


@dataclass(frozen=True)
class _GroupScores:
    """The statistics of every analysis group, in the groups' order.

    Attributes:
        arbiters: ``coefficients.json``'s entry of each group.
        warnings: What the report flags, in the order found.
        not_computed: The tests that could not be computed, and why.
        anova, posthoc, normality: The tests of every measure of every group.
        learning: The learning effects over blocks (empty without blocks).
    """

    arbiters: dict[str, Any]
    warnings: list[str]
    not_computed: list[str]
    anova: pd.DataFrame
    posthoc: pd.DataFrame
    normality: pd.DataFrame
    learning: pd.DataFrame


def score_tables(
    reaches: pd.DataFrame,
    out_dir: Path | str,
    options: ScoreOptions | None = None,
    *,
    trials: pd.DataFrame | None = None,
    trajectories: pd.DataFrame | None = None,
    conditions: pd.DataFrame | None = None,
    executor: Executor | None = None,
) -> ScoreSummary:
    """Score a reaches table and write the result files into ``out_dir``.

    Writes ``coefficients.json``, ``fitts.csv``, ``means.csv``, ``anova.csv``, ``posthoc.csv``,
    ``normality.csv``, the model tables, ``report.md`` and ``plots/*.png``, each atomically.

    Args:
        reaches: Reaches-schema table (one row per movement, or per condition for study data).
        out_dir: Result folder (created if needed).
        options: The scoring's rules and the report's texts (default: :class:`ScoreOptions`'s).
        trials: Optional trials table; only trials with status ``"ok"`` are scored.
        trajectories: Optional 40 Hz trajectories, used to fill missing effort columns.
        conditions: A per-condition table (a live study's questionnaires: one row per
            participant x condition): its measures' ANOVA, post-hoc tests and normality checks
            read it, so an answer counts whatever that condition's trials did.
        executor: Worker processes for the mixed models and the plots (pure functions of the
            condition means, collected in order: the same files as without); ``None``: here.

    Returns:
        A :class:`ScoreSummary`.

    Raises:
        DataError: The table lacks required columns, a measure is not numeric, or an option
            value is invalid.
    """
    options = (options or ScoreOptions()).checked()
    out_dir = Path(out_dir)
    if trajectories is not None and len(trajectories):
        reaches = effort_from_trajectories(reaches, trajectories)
    result = _scored_means(reaches, trials, options)
    movements = _scored_rows(reaches, trials, options.first_movement)
    lines = fitts_lines(result.means, MT_COLUMN)
    blocks = {group: result.means[result.means["group"] == group] for group in result.groups}
    per_condition = condition_rows(conditions, options.measures)
    plot_calls = _plot_calls(result, lines, out_dir / PLOTS_DIR, options)
    fits, rendered = _start_in_workers(executor, blocks, plot_calls, options.random_effects)
    scores = _score_groups(result, blocks, fits, lines, movements, per_condition, options)
    coefficients = _coefficients(result, scores, options)
    written = _write_tables(out_dir, coefficients, lines, result.means, scores)
    plots = _draw_plots(plot_calls, rendered)
    written += _plot_files(plots, options.figure_formats)
    write_text_atomic(out_dir / REPORT_NAME, _report(result, scores, lines, plots, options))
    written.append(REPORT_NAME)
    return ScoreSummary(
        out_dir=out_dir,
        files=tuple(written),
        coefficients=coefficients,
        anova=scores.anova,
        first_movement=result.first_movement,
        warnings=tuple(scores.warnings),
    )


def _scored_means(
    reaches: pd.DataFrame, trials: pd.DataFrame | None, options: ScoreOptions
) -> MeansResult:
    """The condition means of the measures and of the table's effort measures (its movement
    and trial measures), with each cell's effective ID."""
    effort_cols = [
        m.name
        for m in MEASURES.of_level("movement", "trial")
        if m.name in reaches.columns and m.name not in options.measures
    ]
    result = condition_means(
        reaches,
        [*options.measures, *effort_cols],
        first_movement=options.first_movement,
        trials=trials,
    )
    result.means["effective_id_bits"] = effective_id(result.means, MT_COLUMN)
    return result


def _start_in_workers(
    executor: Executor | None,
    blocks: Mapping[str, pd.DataFrame],
    plot_calls: Sequence[tuple[str, str, Callable[..., Any], tuple[Any, ...], dict[str, Any]]],
    random_effects: str,
) -> tuple[dict[str, Future[AdaptedFitts]], list[Future[Any]] | None]:
    """The mixed models (most of the scoring's time) and the plots depend on the means only:
    with an executor they start in its workers now and are collected in order later (none
    started without one: they are then computed in turn)."""
    if executor is None:
        return {}, None
    fits = {
        g: executor.submit(fit_adapted_fitts, blocks[g], MT_COLUMN, random_effects=random_effects)
        for g in blocks
    }
    rendered = [
        executor.submit(render_figures, plot, *args, **kwargs)
        for _, _, plot, args, kwargs in plot_calls
    ]
    return fits, rendered


def _score_groups(
    result: MeansResult,
    blocks: Mapping[str, pd.DataFrame],
    fits: Mapping[str, Future[AdaptedFitts]],
    lines: pd.DataFrame,
    movements: pd.DataFrame,
    per_condition: pd.DataFrame | None,
    options: ScoreOptions,
) -> _GroupScores:
    """Each group's mixed model (from ``fits`` when it was started in a worker), ISO
    throughput, effort and measures, the tests of each measure, then the learning effects."""
    arbiters: dict[str, Any] = {}
    warnings_list: list[str] = []
    not_computed: list[str] = []
    tests: list[tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]] = []
    for group in result.groups:
        block = blocks[group]
        fit = (
            fits[group].result()
            if fits
            else fit_adapted_fitts(block, MT_COLUMN, random_effects=options.random_effects)
        )
        warnings_list += fit_warnings(group, fit, options.random_effects)
        moved = movements[movements["group"] == group]
        iso = iso_throughput(moved, reach_rule=options.reach_rule)
        effort = effort_summary(result.means, group)
        group_lines = lines[lines["arbiter"] == group]
        arbiters[group] = _coefficients_entry(fit, group_lines, block, iso, effort, moved)
        for measure in options.measures:
            source = block
            if per_condition is not None and measure in per_condition.columns:
                source = per_condition[per_condition["group"] == group]
            found = _measure_tests(source, measure, group, warnings_list, not_computed)
            if found is not None:
                tests.append(found)
    return _GroupScores(
        arbiters=arbiters,
        warnings=warnings_list,
        not_computed=not_computed,
        anova=_concat([t[0] for t in tests], ANOVA_COLUMNS),
        posthoc=_concat([t[1] for t in tests], POSTHOC_COLUMNS),
        normality=_concat([t[2] for t in tests], NORMALITY_COLUMNS),
        learning=_learning_effects(movements, result.groups, arbiters),
    )


def _learning_effects(
    movements: pd.DataFrame, groups: Sequence[str], arbiters: dict[str, Any]
) -> pd.DataFrame:
    """Each group's learning effect over the blocks, added to its entry in ``arbiters``; the
    blocks' table of every group (empty where the movements have no blocks)."""
    parts = []
    if "block" in movements.columns and movements["block"].notna().any():
        for group in groups:
            learning = learning_effects(movements[movements["group"] == group], group)
            arbiters[group]["learning"] = learning.as_dict()
            parts.append(learning.blocks)
    return _concat(parts, LEARNING_COLUMNS)


def _coefficients(
    result: MeansResult, scores: _GroupScores, options: ScoreOptions
) -> dict[str, Any]:
    """The content of ``coefficients.json``."""
    return {
        "schema_version": COEFFICIENTS_SCHEMA_VERSION,
        "first_movement": result.first_movement,
        "first_movement_note": options.first_movement_note,
        "measure": MT_COLUMN,
        "reach_rule": options.reach_rule,
        "source": options.source_note,
        "measures": options.measures,
        "not_computed": scores.not_computed,
        "data": dict(options.data_info or {"units": describe_units({})}),
        "arbiters": scores.arbiters,
    }


def _write_tables(
    out_dir: Path,
    coefficients: dict[str, Any],
    lines: pd.DataFrame,
    means: pd.DataFrame,
    scores: _GroupScores,
) -> list[str]:
    """``coefficients.json`` and the CSV tables (the model's, the tests', the learning effects'
    where there are blocks), written into ``out_dir``; returns their names."""
    out_dir.mkdir(parents=True, exist_ok=True)
    write_json_atomic(out_dir / "coefficients.json", coefficients)
    write_csv_atomic(out_dir / "fitts.csv", lines)
    write_csv_atomic(out_dir / "means.csv", means.rename(columns={"group": "arbiter_group"}))
    write_csv_atomic(out_dir / "anova.csv", scores.anova)
    write_csv_atomic(out_dir / "posthoc.csv", scores.posthoc)
    write_csv_atomic(out_dir / "normality.csv", scores.normality)
    written = ["coefficients.json", "fitts.csv", "means.csv", "anova.csv", "posthoc.csv"]
    written += ["normality.csv"]
    written += _write_model_tables(out_dir, scores.arbiters, scores.anova)
    if not scores.learning.empty:
        write_csv_atomic(out_dir / "learning.csv", scores.learning)
        written.append("learning.csv")
    return written


def _draw_plots(
    plot_calls: Sequence[tuple[str, str, Callable[..., Any], tuple[Any, ...], dict[str, Any]]],
    rendered: Sequence[Future[Any]] | None,
) -> dict[str, str]:
    """Every plot drawn here, or written from what a worker rendered; the report's key ->
    link of each."""
    plots: dict[str, str] = {}
    for i, (key, link, plot, args, kwargs) in enumerate(plot_calls):
        if rendered is None:
            plot(*args, **kwargs)
        else:
            write_rendered(rendered[i].result()[1])
        plots[key] = link
    return plots


def _plot_files(plots: Mapping[str, str], figure_formats: Sequence[str]) -> list[str]:
    """The files of the plots: each PNG, then each one's other formats."""
    links = list(dict.fromkeys(plots.values()))
    return links + [
        str(Path(link).with_suffix(f".{fmt}"))
        for link in links
        for fmt in figure_formats
        if fmt != "png"
    ]


def _report(
    result: MeansResult,
    scores: _GroupScores,
    lines: pd.DataFrame,
    plots: Mapping[str, str],
    options: ScoreOptions,
) -> str:
    """The text of ``report.md``."""
    return build_report(
        title=options.title,
        preamble=options.preamble,
        source_note=options.source_note,
        first_movement=result.first_movement,
        first_movement_note=options.first_movement_note,
        data_notes=_report_data_notes(options.data_notes, result.means),
        coefficients=scores.arbiters,
        fitts=lines,
        anova=scores.anova,
        posthoc=scores.posthoc,
        normality=scores.normality,
        plots=plots,
        not_computed=scores.not_computed,
        learning=scores.learning,
        figure_note=_figure_note(options.error_bars, options.figure_formats),
        counts={
            "n_rows_in": result.n_rows_in,
            "n_rows_used": result.n_rows_used,
            "n_failed_trials": result.n_failed_trials,
        },
        warnings_list=scores.warnings,
    )


def _report_data_notes(data_notes: Sequence[str] | None, means: pd.DataFrame) -> list[str]:
    """The report's lines on the data (default: a fittsbench table's units), and the range of
    rows per cell where the cells are unbalanced."""
    notes = [f"Units: {describe_units({})}."] if data_notes is None else list(data_notes)
    n_rows = means["n_rows"]
    if n_rows.nunique() > 1:
        notes.append(
            f"Rows per participant x condition: {int(n_rows.min())} to {int(n_rows.max())} "
            "(unbalanced cells are averaged; the mixed model uses every cell, the ANOVA the "
            "participants with every cell)."
        )
    return notes


def _figure_note(error_bars: str, figure_formats: Sequence[str]) -> str:
    """The report's sentence on the plots: the error bars, the colours, the other formats."""
    others = ", ".join(f for f in figure_formats if f != "png").upper()
    also = f"; also as {others} beside each PNG" if len(figure_formats) > 1 else ""
    return f"Plots: {error_label(error_bars)}; one colour per γ in every plot{also}."


def _plot_calls(
    result: MeansResult, lines: pd.DataFrame, plot_dir: Path, options: ScoreOptions
) -> list[tuple[str, str, Callable[..., Any], tuple[Any, ...], dict[str, Any]]]:
    """The report's plots: ``(key, link, plot function, args, kwargs)`` each, in order."""
    means, formats = result.means, options.figure_formats
    calls: list[tuple[str, str, Callable[..., Any], tuple[Any, ...], dict[str, Any]]] = [
        (
            "mt_vs_id",
            f"{PLOTS_DIR}/mt_vs_id.png",
            plot_mt_vs_id,
            (means, lines, plot_dir / "mt_vs_id.png", MT_COLUMN),
            {"error_bars": options.error_bars, "formats": formats},
        )
    ]
    for group in result.groups:
        for measure in options.measures:
            if _empty_measure(means[means["group"] == group], measure):
                continue
            name = f"box_{slug(group)}_{slug(measure)}.png"
            calls.append(
                (
                    f"box:{measure} — {group}",
                    f"{PLOTS_DIR}/{name}",
                    plot_box,
                    (means, group, measure, plot_dir / name),
                    {"formats": formats},
                )
            )
    return calls


#: Columns of ``fixed_effects.csv`` and ``random_effects.csv``.
FIXED_EFFECTS_COLUMNS = [
    "arbiter",
    "term",
    "name",
    "estimate",
    "se",
    "t",
    "df",
    "p",
    "df_method",
    "wald_p",
    "wald_ci_low",
    "wald_ci_high",
]
RANDOM_EFFECTS_COLUMNS = ["arbiter", "structure", "term", "with", "covariance", "sd", "correlation"]
_TERM_NAMES = {"a": "Intercept", "b1": "id_bits", "b2": "gamma", "b3": "id_bits:gamma"}


def _write_model_tables(
    out_dir: Path, arbiters: Mapping[str, Any], anova: pd.DataFrame
) -> list[str]:
    """``fixed_effects.csv``, ``random_effects.csv``, and the tables and sentences for a paper
    (``tables.tex``, ``apa.txt``); returns their names."""
    write_csv_atomic(out_dir / "fixed_effects.csv", _fixed_effects_table(arbiters))
    write_csv_atomic(out_dir / "random_effects.csv", _random_effects_table(arbiters))
    return [
        "fixed_effects.csv",
        "random_effects.csv",
        *write_paper_tables(out_dir, arbiters, anova),
    ]


def _fixed_effects_table(arbiters: Mapping[str, Any]) -> pd.DataFrame:
    """One row per arbiter and term: estimate, SE, t with its df and p, and the Wald ones."""
    rows = []
    for group, entry in arbiters.items():
        for key, name in _TERM_NAMES.items():
            coef = entry.get(key)
            if coef is None:
                continue
            rows.append(
                {
                    "arbiter": group,
                    "term": key,
                    "name": name,
                    "estimate": coef["estimate"],
                    "se": coef["se"],
                    "t": coef["t"],
                    "df": coef["df"],
                    "p": coef["p_t"],
                    "df_method": entry["df_method"],
                    "wald_p": coef["p"],
                    "wald_ci_low": coef["ci_low"],
                    "wald_ci_high": coef["ci_high"],
                }
            )
    return pd.DataFrame(rows, columns=FIXED_EFFECTS_COLUMNS)


def _random_effects_table(arbiters: Mapping[str, Any]) -> pd.DataFrame:
    """Variances, SDs and correlations of the random effects, and the residual variance."""
    rows = []
    for group, entry in arbiters.items():
        cov = entry.get("random_effects_cov") or {}
        sd = entry.get("random_effects_sd") or {}
        corr = entry.get("random_effects_corr") or {}
        names = list(cov)
        for i, a in enumerate(names):
            for b in names[: i + 1]:
                rows.append(
                    {
                        "arbiter": group,
                        "structure": entry["random_effects"],
                        "term": a,
                        "with": b,
                        "covariance": cov[a][b],
                        "sd": sd[a] if a == b else np.nan,
                        "correlation": np.nan if a == b else corr[a][b],
                    }
                )
        residual = entry.get("residual_variance")
        rows.append(
            {
                "arbiter": group,
                "structure": entry["random_effects"],
                "term": "residual",
                "with": "residual",
                "covariance": residual,
                "sd": float(np.sqrt(residual))
                if residual is not None and residual >= 0
                else np.nan,
                "correlation": np.nan,
            }
        )
    return pd.DataFrame(rows, columns=RANDOM_EFFECTS_COLUMNS)


def _measure_tests(
    block: pd.DataFrame,
    measure: str,
    group: str,
    warnings_list: list[str],
    not_computed: list[str],
) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame] | None:
    """The RM-ANOVA, post-hoc tests and normality checks of one measure of one group (None,
    with a warning, when the measure is empty there)."""
    empty = _empty_measure(block, measure)
    if empty:
        warnings_list.append(
            f"{group}, {measure}: {empty}; no ANOVA, post-hoc tests or normality checks"
        )
        not_computed.append(f"{group}, {measure}: {empty}")
        return None
    anova = rm_anova_ring_gamma(block, measure, group, not_computed)
    n_complete = (
        block.dropna(subset=[measure])
        .groupby("participant")
        .size()
        .eq(block["ring"].nunique() * block["gamma"].nunique())
        .sum()
    )
    n_all = block["participant"].nunique()
    if n_complete < n_all:
        warnings_list.append(
            f"{group}, {measure}: {n_all - n_complete} participant(s) without every "
            "ring x gamma cell left out of the ANOVA (listwise deletion)"
        )
    return anova, posthoc_tests(block, measure, group), normality(block, measure, group)


def _empty_measure(block: pd.DataFrame, measure: str) -> str:
    """Why a measure cannot be analysed in a group ("" when it can): all missing, or constant."""
    values = pd.to_numeric(block[measure], errors="coerce").astype(float)
    values = values[np.isfinite(values)]
    if values.empty:
        return "every value is missing"
    if values.nunique() == 1:
        return f"the measure is constant (every value is {float(values.iloc[0]):g})"
    return ""


def _concat(parts: list[pd.DataFrame], columns: list[str]) -> pd.DataFrame:
    parts = [p for p in parts if not p.empty]
    return pd.concat(parts, ignore_index=True)[columns] if parts else pd.DataFrame(columns=columns)


def _find_key(payload: Any, key: str) -> Any:
    """First value of ``key`` anywhere in a nested dict/list (for manifest look-ups)."""
    if isinstance(payload, Mapping):
        if key in payload:
            return payload[key]
        for value in payload.values():
            found = _find_key(value, key)
            if found is not None:
                return found
    elif isinstance(payload, list):
        for value in payload:
            found = _find_key(value, key)
            if found is not None:
                return found
    return None


def _reach_rule_for(info: TableInfo) -> str:
    if info.kind in ("study_all_data", "study_all_times"):
        return "command"  # the study counted the commanded position entering the target
    folder = info.path if info.path.is_dir() else info.path.parent
    manifest = folder / "manifest.json"
    if manifest.is_file():
        try:
            rule = _find_key(json.loads(manifest.read_text(encoding="utf-8")), "reach_rule")
        except (OSError, ValueError):
            rule = None
        if isinstance(rule, str):
            return rule
    return "command"


def score_file(
    data_path: Path | str | pd.DataFrame,
    out_dir: Path | str,
    measures: Sequence[str] = ("mt_s",),
    first_movement: str = "exclude",
    column_map: Mapping[str, str] | Sequence[str] | None = None,
    *,
    units: Mapping[str, str] | Sequence[str] | str | None = None,
    figure_formats: Sequence[str] = ("png",),
    error_bars: str = "se",
    reach_rule: str | None = None,
    title: str = "",
    preamble: str = "",
    random_effects: str = "auto",
) -> ScoreSummary:
    """Score any table :func:`~fittsbench.analysis.scoring.study_data.load_table` recognises.

    Args:
        data_path: Reaches table or result folder, the study's ``all_data.csv`` or
            ``all_times/``, or any table with ``column_map``; or a DataFrame holding any of
            these tables (read, mapped, converted and checked as the file would be).
        out_dir: Result folder to write.
        measures: Columns to run the ANOVA on (e.g. ``average_mt``, ``tlx_ave``).
        first_movement: ``"exclude"`` or ``"include"``. For the study's files the rule is
            fixed by the data (``all_data.csv`` averages all 8 movements, ``all_times`` holds
            7); the rule actually applied is recorded and a different request is flagged.
        column_map: ``{our_column: their_column}`` or ``["ours=theirs", ...]``.
        units: The table's units, e.g. ``"mt=ms,radius=cm"`` (see
            :mod:`fittsbench.analysis.scoring.units`); default s, m, bits, gamma as a fraction.
        figure_formats: Formats of every plot besides PNG (``"pdf"``, ``"svg"``).
        error_bars: ``"se"`` or ``"ci95"``.
        reach_rule: Override the reach rule (default: ``"command"`` for the study's data, the
            manifest's ``reach_rule`` for a result folder, else ``"command"``).
        title: Report title (default: the file name).
        preamble: Markdown inserted at the top of the report.
        random_effects: The mixed model's random effects (see :class:`ScoreOptions`).

    Returns:
        A :class:`ScoreSummary`.

    Raises:
        DataError: Unreadable input, missing columns or invalid options.
    """
    table, info = load_table(data_path, column_map, units=units)
    is_frame = isinstance(data_path, pd.DataFrame)
    name = FRAME_SOURCE if is_frame else Path(data_path).name
    trials = None
    if info.trials_path is not None:
        try:
            trials = pd.read_parquet(info.trials_path)
        except (OSError, ValueError) as exc:
            raise DataError(f"{info.trials_path}: cannot read the trials table ({exc})") from exc
    rule, note = _first_movement_rule(first_movement, info)
    options = ScoreOptions(
        first_movement=rule,
        measures=tuple(measures),
        reach_rule=reach_rule or ("command" if is_frame else _reach_rule_for(info)),
        random_effects=random_effects,
        figure_formats=figure_formats,
        error_bars=error_bars,
        title=title or f"Scoring of {name}",
        preamble=preamble,
        source_note=f"`{name}` ({info.kind})",
        first_movement_note=note,
        data_notes=_data_notes(info),
        data_info=_data_info(info),
    )
    return score_tables(table, Path(out_dir), options, trials=trials, conditions=info.conditions)


def _first_movement_rule(asked: str, info: TableInfo) -> tuple[str, str]:
    """The first-movement rule that applies to the data (the one asked, unless the data fix
    it), and the report's note on how they were read (saying so when the asked rule could not
    be applied)."""
    if info.first_movement is None:
        return asked, info.note
    note = info.note
    if asked != info.first_movement:
        note += (
            f"; the requested first-movement rule '{asked}' cannot be applied to "
            f"these data, which fix it as '{info.first_movement}'"
        )
    return info.first_movement, note


def _data_notes(info: TableInfo) -> list[str]:
    """The report's lines on what was read and how."""
    lines = [f"File: `{info.path.name}`, sha256 `{info.sha256}`." if info.sha256 else ""]
    lines = [line for line in lines if line]
    if info.read_as:
        lines.append(f"Read as: {info.read_as}.")
    if info.column_map:
        mapped = ", ".join(f"{ours} = `{theirs}`" for ours, theirs in info.column_map.items())
        lines.append(f"Columns mapped: {mapped}.")
    lines.append(f"Units: {info.units_text}.")
    return lines


def _data_info(info: TableInfo) -> dict[str, Any]:
    """``coefficients.json``'s record of the data read."""
    return {
        "file": info.path.name,
        "kind": info.kind,
        "sha256": info.sha256,
        "read_as": info.read_as,
        "units": info.units_text,
        "units_declared": dict(info.units),
        "column_map": dict(info.column_map),
    }


def score_run(run: RunTables) -> None:
    """Write the scoring outputs and the reports (``report.md``, ``report.html``) of a
    finished run."""
    from fittsbench.runner import results

    out_dir, scenario, trials, manifest = run.out_dir, run.scenario, run.trials, run.manifest
    reaches, failures = run.reaches, run.failures
    # The movement measures of every movement, from the trials' trajectories, and the trial
    # measures (a trial's value on each of its movements).
    trajectories = results.read_trajectory_columns(out_dir, trials, ("trial", *MOVEMENT_COLUMNS))
    reaches = movement_measures(reaches, trajectories, trials)
    lines = [
        f"- scenario sha256: `{manifest['scenario_sha256']}`",
        f"- seed: {scenario.seed}",
        f"- trials: {len(trials)} ({int((trials['status'] != 'ok').sum())} failed)",
        f"- arbiters: {', '.join(a.display for a in scenario.arbiters)}; human model: {scenario.human.display} "
        f"x {scenario.human.participants} participants",
        f"- reach rule: {scenario.task.reach_rule}; first movement: {scenario.task.first_movement}",
        f"- fittsbench {manifest['versions']['fittsbench']}, mujoco {manifest['versions']['mujoco']}, "
        f"pin {manifest['versions']['pin']}; commit {manifest.get('git_commit') or 'unknown'}",
        "",
    ]
    if failures:
        lines += ["## Failed trials", ""] + [f"- {f}" for f in failures] + [""]
    verdict = None
    if len(scenario.arbiters) > 1 and run.executor is not None:
        # The verdict reads the assembled tables only: computed in a worker beside the scoring,
        # written after it (as without a worker).
        from fittsbench.report.comparison import compute_run_verdict

        verdict = run.executor.submit(compute_run_verdict, out_dir)
    try:
        options = ScoreOptions(
            first_movement=scenario.task.first_movement,
            reach_rule=scenario.task.reach_rule,
            title=scenario.name,
            preamble="\n".join(lines),
        )
        score_tables(reaches, out_dir, options, trials=trials, executor=run.executor)
        if len(scenario.arbiters) > 1:  # one model over the arbiters: the comparison section
            from fittsbench.report.comparison import write_run_verdict

            write_run_verdict(out_dir, computed=None if verdict is None else verdict.result())
    except DataError as err:
        # Nothing scoreable (e.g. every trial failed): the run's tables stay, the report says why.
        lines += ["## Scoring", "", f"Not scored: {err}", ""]
        results.write_text(out_dir / "report.md", f"# {scenario.name}\n\n" + "\n".join(lines))

    write_html_report(out_dir)  # report.html beside report.md, from the folder's files


def validate(
    data: Path | str,
    scenario_path: Path | str | None = None,
    *,
    out: Path | str | None = None,
    figure_formats: Sequence[str] = ("png",),
    error_bars: str = "se",
    **options: Any,
) -> ValidationResult:
    """Validate a population against real data and write its files into ``out``.

    Args:
        data: real movements (see :func:`fittsbench.analysis.validation.validate`).
        scenario_path: the scenario (default: the shipped study replica).
        out: folder for the plots, the markdown report, the CSV and the JSON summary (none
            written when ``None``).
        figure_formats: formats of every plot besides PNG (``"pdf"``, ``"svg"``).
        error_bars: ``"se"`` or ``"ci95"`` over participants.
        **options: ``params``, ``participants``, ``engine``, ``jobs``, ``progress`` of
            :func:`fittsbench.analysis.validation.validate`.
    """
    from fittsbench.analysis.validation import validate as compute
    from fittsbench.report.validation_report import write_outputs

    figure_formats = parse_figure_formats(figure_formats)  # bad options stop before the run
    error_bars = check_error_bars(error_bars)
    result = compute(data, scenario_path, **options)
    if out is not None:
        result.files = write_outputs(
            result, Path(out), figure_formats=figure_formats, error_bars=error_bars
        )
    return result
