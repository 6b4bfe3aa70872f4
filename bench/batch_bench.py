"""Cost per trial-step of lock-step batches (fittsbench.sim.batch) against bare MuJoCo.

For each arbiter, one small scenario (the study's ring, 2 gammas, ``participants`` synthetic
participants: 2 x participants trials) runs one trial after another (``serial``:
sim.trial.run_trial, the trial loop with one slot, set up afresh per trial) and in lock-step
batches of each size; the cost per trial-step is the wall time over the control steps
simulated. The reference is bare ``mujoco.mj_step`` on the same model, the same substeps a
control step takes. Every batched result is compared with the one-by-one one (``identical``:
reaches, trajectories, statuses bit for bit). On a shared machine the figures
move by several microseconds from run to run; ``--repeat N`` runs each configuration N times
and keeps the fastest (every run is compared with the serial one).

    python bench/batch_bench.py                        # the table
    python bench/batch_bench.py --repeat 3             # the fastest of 3 runs of each
    python bench/batch_bench.py --sizes 1,8,32 --participants 16 --json out.json

``batch_bench()`` returns the figures as a dict, for bench/run.py or a notebook.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from fittsbench.config.scenario import parse_scenario
from fittsbench.core.schema import TrialResult
from fittsbench.runner.executor import _error_result, expand_trials, preflight, trial_rng
from fittsbench.sim.batch import BatchRunner
from fittsbench.sim.trial import run_trial

ARBITERS: dict[str, dict[str, Any]] = {
    "linear_blend": {"name": "linear_blend"},
    "policy_blend": {"name": "policy_blend"},
    "qp_arbitration": {"name": "qp_arbitration", "params": {"shortcut": True}},
}


def scenario_dict(arbiter: dict[str, Any], participants: int, timeout_s: float) -> dict:
    """The study's middle ring, gamma 0 and 0.8, ``participants`` participants."""
    return {
        "name": "batch-bench",
        "seed": 3,
        "task": {
            "rings": [{"radius_m": 0.06, "width_m": 0.02, "reference_duration_s": 0.8}],
            "trial_timeout_s": timeout_s,
        },
        "autonomy": {"levels": [0.0, 0.8]},
        "human": {"participants": participants},
        "arbiters": [arbiter],
    }


def mj_step_us(env: Any, n: int = 20000) -> float:
    """Bare ``mj_step`` per control step [us] on the scenario's model (its substeps)."""
    model = env.robot.model
    sc = env.scenario
    substeps = max(1, int(round(1.0 / sc.rates.control_hz / sc.robot.timestep_s)))
    data = mujoco.MjData(model)
    q0 = env.start_posture(0)
    data.qpos[:] = q0
    data.ctrl[:] = q0
    mujoco.mj_forward(model, data)
    t0 = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(model, data, substeps)
    return (time.perf_counter() - t0) / n * 1e6


def _same(a: TrialResult, b: TrialResult) -> bool:
    return (
        (a.status, a.reason, a.steps, a.max_ik_error_m, a.reaches)
        == (b.status, b.reason, b.steps, b.max_ik_error_m, b.reaches)
        and list(a.trajectory) == list(b.trajectory)
        and all(a.trajectory[c].tobytes() == b.trajectory[c].tobytes() for c in a.trajectory)
    )


def batch_bench(
    sizes: tuple[int, ...] = (1, 8, 32),
    arbiters: tuple[str, ...] = tuple(ARBITERS),
    participants: int = 16,
    timeout_s: float = 8.0,
    repeat: int = 1,
) -> dict[str, Any]:
    """The figures: per arbiter, one trial after another's and each batch size's cost per trial-step
    [us] (the fastest of ``repeat`` runs), their ratio to bare ``mj_step``, and whether every
    batched trial equals its serial run."""
    rows: list[dict[str, Any]] = []
    mj_us: list[float] = []
    for name in arbiters:
        sc = parse_scenario(scenario_dict(ARBITERS[name], participants, timeout_s))
        env = preflight(sc)
        specs = expand_trials(sc)
        # Warm-up: compiled kernels loaded, the first trial's caches filled.
        list(BatchRunner(env, 2).run([(s, trial_rng(sc, s)) for s in specs[:2]], _error_result))
        run_trial(env, specs[0], trial_rng(sc, specs[0]))
        bare = mj_step_us(env)
        mj_us.append(bare)
        wall = np.inf
        for _ in range(repeat):
            t0 = time.perf_counter()
            serial = [run_trial(env, s, trial_rng(sc, s)) for s in specs]
            wall = min(wall, time.perf_counter() - t0)
        steps = sum(r.steps for r in serial)
        us = wall / steps * 1e6
        rows.append(
            {
                "arbiter": name,
                "mode": "serial",
                "batch_size": None,
                "trials": len(specs),
                "steps": steps,
                "us_per_trial_step": round(us, 2),
                "x_mj_step": round(us / bare, 2),
                "identical": True,
            }
        )
        for size in sizes:
            wall, identical = np.inf, True
            for _ in range(repeat):
                runner = BatchRunner(env, size)
                t0 = time.perf_counter()
                results = list(runner.run([(s, trial_rng(sc, s)) for s in specs], _error_result))
                wall = min(wall, time.perf_counter() - t0)
                by_trial = {r.spec.trial: r for r in results}
                identical = identical and all(_same(r, by_trial[r.spec.trial]) for r in serial)
            us = wall / steps * 1e6
            rows.append(
                {
                    "arbiter": name,
                    "mode": "batch",
                    "batch_size": size,
                    "trials": len(specs),
                    "steps": steps,
                    "us_per_trial_step": round(us, 2),
                    "x_mj_step": round(us / bare, 2),
                    "identical": identical,
                }
            )
    return {"mj_step_us": round(float(np.median(mj_us)), 2), "rows": rows}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="1,8,32", help="batch sizes, comma-separated")
    ap.add_argument("--arbiters", default=",".join(ARBITERS), help="arbiters, comma-separated")
    ap.add_argument("--participants", type=int, default=16)
    ap.add_argument("--timeout", type=float, default=8.0, help="trial time-out [s]")
    ap.add_argument("--repeat", type=int, default=1, help="runs of each, the fastest kept")
    ap.add_argument("--json", type=Path, default=None, help="also write the figures here")
    args = ap.parse_args(argv)
    figures = batch_bench(
        tuple(int(x) for x in args.sizes.split(",")),
        tuple(args.arbiters.split(",")),
        args.participants,
        args.timeout,
        max(1, args.repeat),
    )
    print(f"bare mj_step: {figures['mj_step_us']:.2f} us per control step")
    print(f"{'arbiter':<16} {'mode':<10} {'us/trial-step':>14} {'x mj_step':>10} identical")
    for r in figures["rows"]:
        mode = "serial" if r["mode"] == "serial" else f"batch {r['batch_size']}"
        print(
            f"{r['arbiter']:<16} {mode:<10} {r['us_per_trial_step']:>14.2f} "
            f"{r['x_mj_step']:>10.2f} {r['identical']}"
        )
    if args.json is not None:
        args.json.write_text(json.dumps(figures, indent=2) + "\n", encoding="utf-8")
    return 0 if all(r["identical"] for r in figures["rows"]) else 1


if __name__ == "__main__":
    sys.exit(main())
