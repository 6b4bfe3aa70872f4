"""Is the arbiter verdict calibrated? Coverage and false positives over null comparisons.

Usage::

    python bench/verdict_calibration.py [--scenario scenarios/quick.yaml] [--participants 8] \\
        [--comparisons 200] [--seed 0] [--random-effects paired,intercept,intercept+cell] \\
        [--root runs/verdict-calibration] [--jobs 2] [--json out.json]

Runs the scenario's task and operator with the linear blend and its replicate on an
independent noise stream (the same participants, other noise: every true difference is zero),
``participants x comparisons`` synthetic participants in all, into ``ROOT/seed-S`` (a finished
run is reused). The pool is cut into disjoint groups, one null comparison each
(:mod:`fittsbench.analysis.verdict_calibration`), and for each model the script prints the
coverage of the 95 % intervals (mean MT, delta a, b1, b2, b3) with its Clopper-Pearson
interval, the false-positive rates (p < .05, and the Holm-adjusted label) and the share of
identical-arbiter comparisons found equivalent within 0.02 s. Exits 0 when the first model
meets the bars (coverage 93-97 %, the verdict's false positives at most 5 %, the identical
arbiter equivalent), 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import yaml

from fittsbench.analysis.verdict_calibration import calibration_scenario, null_comparisons
from fittsbench.analysis.verdicts import run_means
from fittsbench.config.scenario import parse_scenario
from fittsbench.runner.executor import ExecutorOptions, default_jobs
from fittsbench.runner.manifest import read_manifest
from fittsbench.runner.session import run_scenario

REPO = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", type=Path, default=REPO / "scenarios" / "quick.yaml")
    parser.add_argument("--participants", type=int, default=8, help="per comparison")
    parser.add_argument("--comparisons", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--random-effects", default="paired")
    parser.add_argument("--root", type=Path, default=Path("runs/verdict-calibration"))
    parser.add_argument("--jobs", type=int, default=None)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)
    base = yaml.safe_load(args.scenario.read_text(encoding="utf-8"))
    pool = args.participants * args.comparisons
    data = calibration_scenario(base, pool, args.seed)
    data["base_dir"] = str(args.scenario.resolve().parent)
    scenario = parse_scenario(data)
    out = args.root / f"{scenario.name}-n{pool}-seed-{args.seed}"
    started = time.perf_counter()
    started_before = (out / "manifest.json").is_file()
    done = started_before and (
        read_manifest(out).get("status") == "complete" or _tables_whole(out, scenario)
    )
    if not done:  # the trials and their tables only: the comparisons need no report
        run_scenario(
            scenario,
            out,
            ExecutorOptions(jobs=args.jobs or default_jobs()),
            resume=started_before,
            progress=True,
        )
    run_s = time.perf_counter() - started
    means = run_means(out)[0]
    results = []
    for structure in [s.strip() for s in args.random_effects.split(",") if s.strip()]:
        t0 = time.perf_counter()
        result = null_comparisons(
            means, "linear_blend", "replicate", args.participants, random_effects=structure
        )
        print(result.to_text())
        print(f"({time.perf_counter() - t0:.1f} s)\n")
        results.append(result)
    print(f"pool: {pool} participants, run {out} ({run_s:.0f} s)")
    if args.json:
        args.json.write_text(
            json.dumps(
                {
                    "scenario": str(args.scenario),
                    "pool": pool,
                    "participants": args.participants,
                    "seed": args.seed,
                    "models": {
                        r.random_effects: {
                            "passed": r.passed,
                            "identical_equivalent": r.identical_equivalent,
                            "table": r.table.to_dict(orient="records"),
                        }
                        for r in results
                    },
                },
                indent=2,
            )
            + "\n",
            encoding="utf-8",
        )
    return 0 if results and results[0].passed else 1


def _tables_whole(out: Path, scenario) -> bool:
    """Every trial's row is in the assembled tables (a run stopped after them is reusable)."""
    import pyarrow.parquet as pq

    from fittsbench.runner.executor import expand_trials

    path = out / "trials.parquet"
    if not (path.is_file() and (out / "reaches.parquet").is_file()):
        return False
    return pq.ParquetFile(path).metadata.num_rows == len(expand_trials(scenario))


if __name__ == "__main__":
    sys.exit(main())
