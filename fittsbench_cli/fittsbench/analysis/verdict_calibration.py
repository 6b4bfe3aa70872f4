"""Is the verdict calibrated? Null comparisons by simulation.

A pool of synthetic participants is run under the reference arbiter and under the same arbiter
on an independent noise stream (``noise_stream: 1``: the same participants, other motor noise),
so every true difference is zero. The pool is cut into disjoint groups of ``n`` participants;
each group is one null comparison. Over the comparisons:

* **coverage**: the share of 95 % intervals that hold the true difference, zero, for the mean
  MT and each of delta a, b1, b2, b3 (a calibrated model: about 95 %);
* **false positives**: the share of comparisons whose verdict calls the difference higher or
  lower: the label the verdict prints (Holm-adjusted over its family), the bar; beside it the
  share with an unadjusted p < .05, which for a calibrated test is 1 - coverage, 5 % on
  average (so it lies above 5 % about half the time).

The identical arbiter (bit-identical results, which the pipeline's common random numbers give;
``tests/analysis/test_compare_verdicts.py`` checks that) is the second null: its difference is exactly
zero, and it must be found equivalent within the margin (TOST).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from fittsbench.analysis.power import clopper_pearson
from fittsbench.analysis.verdicts import VerdictOptions, fit_verdict

VALUES = ("mean_mt", "a", "b1", "b2", "b3")

#: The bars: coverage within [COVERAGE_LOW, COVERAGE_HIGH], false positives at most FP_MAX.
COVERAGE_LOW, COVERAGE_HIGH, FP_MAX = 0.93, 0.97, 0.05


@dataclass
class CalibrationResult:
    """Per value: coverage and false-positive rate over the null comparisons."""

    table: pd.DataFrame  # value, comparisons, coverage (+ CI), false_positive, false_label
    identical_equivalent: float  # share of identical-arbiter comparisons found equivalent
    n: int
    random_effects: str

    @property
    def passed(self) -> bool:
        """Every value's coverage within the bars, the verdict's false positives (its label)
        at most 5 %, and the identical arbiter equivalent in every comparison."""
        t = self.table
        return bool(
            (t["coverage"].between(COVERAGE_LOW, COVERAGE_HIGH)).all()
            and (t["false_label"] <= FP_MAX).all()
            and self.identical_equivalent == 1.0
        )

    def to_text(self) -> str:
        lines = [
            f"Null comparisons of {self.n} participants (random effects '{self.random_effects}'),"
            f" {int(self.table['comparisons'].iloc[0])} disjoint groups",
            f"{'value':<8} {'coverage':>9} {'95 % CI':>15} {'p < .05':>8} {'verdict':>8}",
        ]
        for r in self.table.itertuples():
            lines.append(
                f"{r.value:<8} {r.coverage:>9.3f} [{r.coverage_low:.3f}, {r.coverage_high:.3f}] "
                f"{r.false_positive:>8.3f} {r.false_label:>8.3f}"
            )
        lines.append(
            f"identical arbiter found equivalent (TOST): {self.identical_equivalent:.3f} of the "
            "comparisons"
        )
        lines.append(
            f"bars: coverage {COVERAGE_LOW:.2f}-{COVERAGE_HIGH:.2f}, the verdict's false "
            f"positives (Holm label) <= {FP_MAX:.2f}, the identical arbiter equivalent: "
            f"{'PASS' if self.passed else 'MISSED'} (p < .05 unadjusted: 1 - coverage, for the "
            "record)"
        )
        return "\n".join(lines)


def null_comparisons(
    means: pd.DataFrame,
    reference: str,
    replicate: str,
    n: int,
    *,
    random_effects: str = "paired",
    margin_s: float = 0.02,
    progress: Callable[[int, int], None] | None = None,
) -> CalibrationResult:
    """Coverage and false positives of the verdict over disjoint groups of ``n`` participants.

    Args:
        means: Condition means (``run_means``) of the reference and its replicate.
        reference, replicate: Their labels.
        n: Participants per comparison.
        random_effects: The verdict's model.
        margin_s: The equivalence margin of the identical-arbiter check [s].
        progress: Called with (done, total) after each comparison.
    """
    data = means[means["arbiter"].isin([reference, replicate])].copy()
    data["participant"] = data["participant"].astype(str)
    ids = sorted(data["participant"].unique(), key=lambda p: (len(p), p))
    groups = [ids[i : i + n] for i in range(0, len(ids) - n + 1, n)]
    options = VerdictOptions(random_effects=random_effects, margin_s=margin_s, bootstrap=100)
    covered: dict[str, list[bool]] = {v: [] for v in VALUES}
    significant: dict[str, list[bool]] = {v: [] for v in VALUES}
    labelled: dict[str, list[bool]] = {v: [] for v in VALUES}
    equivalent: list[bool] = []
    for i, group in enumerate(groups):
        block = data[data["participant"].isin(group)]
        verdict = fit_verdict(block, [reference, replicate], options)
        labels = verdict.verdict_labels()[replicate]
        rows = _rows(verdict, replicate)
        for value, (low, high, p) in rows.items():
            covered[value].append(low <= 0.0 <= high)
            significant[value].append(p < 0.05)
            labelled[value].append(labels[value] != "n.s.")
        identical = block[block["arbiter"] == reference]
        twin = pd.concat([identical, identical.assign(arbiter="identical")], ignore_index=True)
        same = fit_verdict(twin, [reference, "identical"], options)
        equivalent.append(
            float(same.mean_mt.set_index("arbiter").loc["identical", "p_tost"]) < 0.05
        )
        if progress is not None:
            progress(i + 1, len(groups))
    rows_out = []
    for value in VALUES:
        hits, total = int(np.sum(covered[value])), len(covered[value])
        low, high = clopper_pearson(hits, total)
        rows_out.append(
            {
                "value": value,
                "comparisons": total,
                "coverage": hits / total,
                "coverage_low": low,
                "coverage_high": high,
                "false_positive": float(np.mean(significant[value])),
                "false_label": float(np.mean(labelled[value])),
            }
        )
    return CalibrationResult(
        table=pd.DataFrame(rows_out),
        identical_equivalent=float(np.mean(equivalent)),
        n=n,
        random_effects=random_effects,
    )


def _rows(verdict, arbiter: str) -> dict[str, tuple[float, float, float]]:
    """(CI low, CI high, p) of each value of one compared arbiter."""
    out = {}
    mean = verdict.mean_mt.set_index("arbiter").loc[arbiter]
    out["mean_mt"] = (float(mean["diff_ci_low"]), float(mean["diff_ci_high"]), float(mean["p"]))
    diffs = verdict.differences[verdict.differences["arbiter"] == arbiter].set_index("term")
    for term in ("a", "b1", "b2", "b3"):
        r = diffs.loc[term]
        out[term] = (float(r["ci_low"]), float(r["ci_high"]), float(r["p"]))
    return out


def calibration_scenario(
    base: dict, participants: int, seed: int, arbiter: str = "linear_blend"
) -> dict:
    """A scenario (as a mapping) running ``arbiter`` and its replicate on a fresh noise stream."""
    data = {k: v for k, v in base.items() if k != "arbiters"}
    data["name"] = f"{base.get('name', 'scenario')}-null"
    data["seed"] = seed
    data["arbiters"] = [
        {"name": arbiter},
        {"name": arbiter, "label": "replicate", "noise_stream": 1},
    ]
    data["human"] = {**base.get("human", {}), "participants": participants}
    return data


__all__: Sequence[str] = (
    "CalibrationResult",
    "calibration_scenario",
    "null_comparisons",
)
