"""Verdict stability across seeds: the same scenario at several seeds, one verdict each.

Usage::

    python bench/verdict_seeds.py scenarios/benchmark.yaml --seeds 2026,2027,2028,2029,2030 \\
        --root runs/verdict-seeds --random-effects paired [--jobs 2] [--json out.json]

Runs every seed into ``ROOT/seed-S`` (a finished folder is reused), fits the verdict of each
(:mod:`fittsbench.analysis.verdicts`) and prints, per compared arbiter and value (delta a, b1,
b2, b3 and the difference in mean MT), the estimate and its label at every seed: ``higher`` /
``lower`` (Holm p < .05, by sign) or ``n.s.``. Exits 0 when every label agrees across the seeds,
1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from fittsbench.analysis.verdicts import VerdictOptions, summary_rows, verdict_from_folders
from fittsbench.config.scenario import load_scenario
from fittsbench.runner.executor import ExecutorOptions, default_jobs
from fittsbench.runner.manifest import read_manifest
from fittsbench.scored_run import run_scenario


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", type=Path)
    parser.add_argument("--seeds", default="2026,2027,2028,2029,2030")
    parser.add_argument("--root", type=Path, default=Path("runs/verdict-seeds"))
    parser.add_argument("--random-effects", default="paired")
    parser.add_argument("--participants", type=int, default=None, help="override the scenario's")
    parser.add_argument("--jobs", type=int, default=None)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)
    seeds = [int(s) for s in args.seeds.split(",") if s.strip()]
    base = load_scenario(args.scenario)
    if args.participants:
        base = base.model_copy(
            update={"human": base.human.model_copy(update={"participants": args.participants})}
        )
    folders = []
    for seed in seeds:
        out = args.root / f"seed-{seed}"
        done = (out / "manifest.json").is_file() and read_manifest(out).get("status") == "complete"
        if not done:
            sc = base.model_copy(update={"seed": seed})
            run_scenario(sc, out, ExecutorOptions(jobs=args.jobs or default_jobs()), progress=False)
        folders.append(out)
    table: dict[tuple[str, str], dict[int, dict]] = {}
    failures: dict[int, str] = {}
    rankings: dict[int, str] = {}
    tost: dict[tuple[str, int], float] = {}
    for seed, folder in zip(seeds, folders, strict=True):
        verdict, _ = verdict_from_folders(
            [folder], VerdictOptions(random_effects=args.random_effects, margin_s=0.02)
        )
        for row in summary_rows(verdict):
            table.setdefault((row["arbiter"], row["value"]), {})[seed] = row
        totals = verdict.outcome_totals()
        failures[seed] = ", ".join(
            f"{r.arbiter} {r.failed}" + (f" ({r.kinds})" if r.kinds else "")
            for r in totals.itertuples()
        )
        rankings[seed] = " < ".join(
            f"{r.arbiter}" + (f" [{r.failed_cells} failed]" if r.failed_cells else "")
            for r in verdict.ranking.itertuples()
        )
        for r in verdict.mean_mt.itertuples():
            if r.arbiter != verdict.reference:
                tost[(r.arbiter, seed)] = float(r.p_tost)
    header = ["arbiter", "value", *[f"seed {s}" for s in seeds], "stable"]
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    stable_all = True
    for (arbiter, value), per_seed in table.items():
        labels = {per_seed[s]["verdict"] for s in seeds}
        stable = len(labels) == 1
        stable_all &= stable
        cells = [
            f"{per_seed[s]['estimate']:+.3f} [{per_seed[s]['ci_low']:+.3f}, {per_seed[s]['ci_high']:+.3f}] "
            f"{per_seed[s]['verdict']}"
            for s in seeds
        ]
        lines.append("| " + " | ".join([arbiter, value, *cells, "yes" if stable else "NO"]) + " |")
    print(
        f"{base.name}: {base.human.participants} participants, random effects "
        f"{args.random_effects}, seeds {', '.join(map(str, seeds))}"
    )
    print("\n".join(lines))
    print("every verdict the same at every seed" if stable_all else "some verdicts differ")
    print("\nmean MT within +- 0.02 s of the reference (TOST p):")
    for arbiter in dict.fromkeys(a for a, _ in tost):
        print(f"- {arbiter}: " + ", ".join(f"seed {s} {tost[(arbiter, s)]:.3f}" for s in seeds))
    print("\nfailed trials per arbiter:")
    for seed in seeds:
        print(f"- seed {seed}: {failures[seed]}")
    print("\nranking (failed cells first, then mean MT):")
    for seed in seeds:
        print(f"- seed {seed}: {rankings[seed]}")
    if args.json:
        args.json.write_text(
            json.dumps(
                {f"{a} {v}": per for (a, v), per in table.items()}, indent=2, sort_keys=True
            ),
            encoding="utf-8",
        )
    return 0 if stable_all else 1


if __name__ == "__main__":
    sys.exit(main())
