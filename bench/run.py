"""Speed benchmark: closed-loop step cost against bare ``mujoco.mj_step``, run wall times, memory.

Usage::

    python bench/run.py                  # step rates per arbiter (about a minute)
    python bench/run.py --wall           # plus `fittsbench run scenarios/arbiters.yaml --jobs 2`
    python bench/run.py --full           # the same at --jobs 1 and 2
    python bench/run.py --memory         # plus the sweep's peak memory at two sizes
    python bench/run.py --sweep 56       # plus scenarios/sweep.yaml cut to 56 participants
                                         # (10,080 trials) on a local Dask cluster
    python bench/run.py --json out.json  # also write the figures as JSON
    python bench/run.py --human intermittent  # another shipped operator
    python bench/run.py --batch-sizes 8,32,64  # the lock-step loop at these batch sizes
    python bench/run.py --scenario benchmark --wall --repeat 3
                                         # the standard comparison's conditions and operator
                                         # (scenarios/benchmark.yaml), beside the replica's;
                                         # its whole run timed with --jobs 2; medians of 3
    python bench/run.py --scenario benchmark --wall --arbiters linear_blend,policy_blend,qp_arbitration
                                         # the same with only these arbiters (the timed run
                                         # on a copy of the scenario holding only them)

``--scenario`` takes ``replica`` (the default: ``scenarios/pan2025.yaml``'s task and operator
with ``scenarios/arbiters.yaml``'s arbiters, and ``--wall`` times ``arbiters.yaml``),
``benchmark`` (``scenarios/benchmark.yaml``'s task, conditions, operator and arbiters; ``--wall``
times the whole of it), or both, comma-separated.

Every figure is measured in this run, on this machine, trial by trial and back to back, on the
same model with the same options (contacts as the trial runs them): the closed loop, then bare
``mj_step`` two ways for as many steps,

* *at rest*: the servos holding the trial's start posture;
* *in motion*: the trial's own servo commands (``ctrl``, recorded step by step from a second,
  untimed run of the same trial) replayed through bare ``mj_step`` from the same start, so the
  physics sees the arm move as it did in the trial (the replay sets ``ctrl`` each step);

and each arbiter's cost ratio is the median over trials of closed loop / bare, against both.

Then the lock-step loop (``fittsbench run --batch-size B``) per arbiter and batch size: its cost
per trial-step over ``--batch-trials`` trials, against bare ``mj_step`` in motion measured right
before and right after each batch run, the faster of the two (``batched`` in the JSON).
"""

from __future__ import annotations

import argparse
import json
import platform
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

from fittsbench.config.scenario import parse_scenario
from fittsbench.runner.executor import _error_result, expand_trials, preflight, trial_rng
from fittsbench.sim.batch import BatchRunner
from fittsbench.sim.trial import run_trial

REPO = Path(__file__).resolve().parents[1]
ARBITERS_SCENARIO = REPO / "scenarios" / "arbiters.yaml"
BENCHMARK_SCENARIO = REPO / "scenarios" / "benchmark.yaml"


def bare_step_rate(model: mujoco.MjModel, q0: np.ndarray, steps: int) -> float:
    """Bare ``mj_step`` calls per second from the trial's start posture (servos holding q0)."""
    data = mujoco.MjData(model)
    data.qpos[:] = q0
    data.ctrl[:] = q0
    mujoco.mj_forward(model, data)
    t = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)
    return steps / (time.perf_counter() - t)


def recorded_ctrl(env, spec, sc) -> np.ndarray:  # type: ignore[no-untyped-def]
    """The servo command of every physics step of a trial (an untimed run of it, the one-slot
    trial loop's command row copied after each control step, once per physics substep)."""
    rows: list[np.ndarray] = []
    times: list[float] = []
    substeps = max(1, int(round(1.0 / sc.rates.control_hz / sc.robot.timestep_s)))

    def record(t_s: float, _qpos: np.ndarray) -> None:
        if not times or t_s <= times[-1]:  # the start posture (again, for a trial simulated
            rows.clear()  # again with contacts on): no step yet
            times[:] = [t_s]
            return
        times.append(t_s)
        rows.extend([env.one_slot.ctrl[0].copy()] * substeps)

    run_trial(env, spec, trial_rng(sc, spec), on_step=record)
    return np.array(rows)


def bare_motion_rate(model: mujoco.MjModel, q0: np.ndarray, ctrl: np.ndarray) -> float:
    """Bare ``mj_step`` calls per second replaying a trial's servo commands from its start."""
    data = mujoco.MjData(model)
    data.qpos[:] = q0
    data.ctrl[:] = q0
    mujoco.mj_forward(model, data)
    c = data.ctrl
    step = mujoco.mj_step
    t = time.perf_counter()
    for row in ctrl:
        c[:] = row
        step(model, data)
    return len(ctrl) / (time.perf_counter() - t)


def closed_loop_rate(scenario_data: dict, arbiter: dict, n_trials: int) -> dict:
    """Closed-loop control steps per second for one arbiter, bare ``mj_step``'s rate on the same
    model at rest and in motion, and the median over trials of the ratios: each trial is timed,
    then as many bare steps right after it, so all see the same machine load."""
    sc = parse_scenario({**scenario_data, "arbiters": [arbiter]}, base_dir=REPO / "scenarios")
    env = preflight(sc)
    specs = expand_trials(sc)[: n_trials + 1]
    # Warm-up (untimed): compiled kernels load or compile on their first call in a process.
    run_trial(env, specs[0], trial_rng(sc, specs[0]))
    model = env.robot.model
    loop_s = rest_s = motion_s = 0.0
    steps = 0
    vs_rest, vs_motion = [], []
    for spec in specs[1:]:
        q0 = env.start_posture(spec.ring_index)
        t = time.perf_counter()
        res = run_trial(env, spec, trial_rng(sc, spec))
        dt_loop = time.perf_counter() - t
        substeps = max(1, int(round(1.0 / sc.rates.control_hz / sc.robot.timestep_s)))
        physics_steps = res.steps * substeps
        dt_rest = physics_steps / bare_step_rate(model, q0, physics_steps)
        ctrl = recorded_ctrl(env, spec, sc)
        dt_motion = len(ctrl) / bare_motion_rate(model, q0, ctrl)
        loop_s += dt_loop
        rest_s += dt_rest
        motion_s += dt_motion
        steps += res.steps
        vs_rest.append(dt_loop / dt_rest)
        vs_motion.append(dt_loop / dt_motion)
    return {
        "loop_steps_per_s": steps / loop_s,
        "us_per_step": 1e6 * loop_s / steps,
        "bare_mj_step_per_s": steps / rest_s,  # at rest (the figure of earlier versions)
        "bare_mj_step_in_motion_per_s": steps / motion_s,
        "ratio": float(np.median(vs_rest)),
        "ratio_in_motion": float(np.median(vs_motion)),
        "steps": steps,
        "contacts": env.robot.contacts,
    }


def batched_loop_rates(
    scenario_data: dict, arbiter: dict, n_trials: int, sizes: tuple[int, ...]
) -> list[dict]:
    """The lock-step loop (``fittsbench run --batch-size B``) per batch size: its cost per
    trial-step over ``n_trials`` trials against bare ``mj_step`` in motion, two ways.

    * ``ratio_in_motion``: bare ``mj_step`` measured right before and right after the batch
      run (the servo commands of the first three trials replayed, the fastest of five replays
      each time; the fastest bare step makes the ratio the least flattering);
    * ``ratio_paired``: bare ``mj_step`` measured beside every stretch of the loop, so that
      both see the same machine: each time a trial ends, the loop's time since the last one
      and a short bare replay (``PAIRED_STEPS`` steps of the same recorded commands) are timed,
      and the ratio is the loop's total time over the bare cost of as many steps, each stretch
      priced at the bare rate measured beside it. On a machine whose speed moves by a factor of
      two within seconds (this one, on some days) the first figure moves with it; the second
      much less. Both are reported."""
    sc = parse_scenario({**scenario_data, "arbiters": [arbiter]}, base_dir=REPO / "scenarios")
    env = preflight(sc)
    specs = expand_trials(sc)[:n_trials]
    model = env.robot.model
    substeps = max(1, int(round(1.0 / sc.rates.control_hz / sc.robot.timestep_s)))
    # Warm-up (untimed): the compiled kernels of the batch and of the arbiter's batched form.
    list(BatchRunner(env, 2).run([(s, trial_rng(sc, s)) for s in specs[:2]], _error_result))
    replays = [(env.start_posture(s.ring_index), recorded_ctrl(env, s, sc)) for s in specs[:3]]
    rows = []

    def bare_replays() -> float:
        return min(
            sum(len(c) / bare_motion_rate(model, q0, c) for q0, c in replays) for _ in range(5)
        )

    q_short, c_short = replays[0][0], replays[0][1][:PAIRED_STEPS]

    def bare_short_us() -> float:
        return 1e6 * substeps / bare_motion_rate(model, q_short, c_short)

    for size in sizes:
        runner = BatchRunner(env, size)
        before = bare_replays()
        loop_s = 0.0
        paired_bare_s = 0.0
        done_steps = 0  # trial-steps of the trials already ended
        counted = 0  # trial-steps priced so far
        results = []
        queue = runner.run([(s, trial_rng(sc, s)) for s in specs], _error_result)
        while True:
            t = time.perf_counter()
            r = next(queue, None)
            dt = time.perf_counter() - t
            loop_s += dt
            if r is not None:
                results.append(r)
                done_steps += r.steps
            running = sum(
                int(runner.steps[k]) for k, sl in enumerate(runner.slots) if sl is not None
            )
            advanced = done_steps + (running if r is not None else 0) - counted
            counted += advanced
            paired_bare_s += 1e-6 * bare_short_us() * advanced
            if r is None:
                break
        steps = sum(r.steps for r in results)
        bare_s = min(before, bare_replays())
        bare_us = 1e6 * substeps * bare_s / sum(len(c) for _, c in replays)
        us = 1e6 * loop_s / steps
        rows.append(
            {
                "batch_size": size,
                "trials": len(specs),
                "steps": steps,
                "us_per_trial_step": us,
                "bare_mj_step_in_motion_us": bare_us,
                "ratio_in_motion": us / bare_us,
                "ratio_paired": loop_s / paired_bare_s,
                "failed": sum(r.status != "ok" for r in results),
            }
        )
    return rows


#: Bare steps timed beside each stretch of the lock-step loop (``ratio_paired``).
PAIRED_STEPS = 500


_MEASURE = (
    "import resource, subprocess, sys, time\n"
    "t = time.perf_counter(); rc = subprocess.run(sys.argv[1:]).returncode\n"
    "print(rc, time.perf_counter() - t, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)\n"
)


def run_wall(scenario: Path, jobs: int, extra: tuple[str, ...] = ()) -> dict:
    """Wall time and peak memory (the largest process of the run) of a whole `fittsbench run`,
    measured in a fresh wrapper process so earlier runs do not count."""
    out = Path(tempfile.mkdtemp(prefix="fittsbench-bench-")) / "run"
    cmd = [
        sys.executable,
        "-c",
        _MEASURE,
        sys.executable,
        "-m",
        "fittsbench.cli",
        "run",
        str(scenario),
        "--out",
        str(out),
        "--jobs",
        str(jobs),
        "--quiet",
        *extra,
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    shutil.rmtree(out.parent, ignore_errors=True)
    rc, wall, rss_kib = proc.stdout.strip().splitlines()[-1].split()
    return {
        "scenario": scenario.name,
        "jobs": jobs,
        "wall_s": float(wall),
        "exit_code": int(rc),
        "peak_rss_mib": int(rss_kib) / 1024,
    }


def _sweep_cut(participants: int, arbiters: list[dict] | None = None) -> tuple[Path, int]:
    """``scenarios/sweep.yaml`` cut to ``participants`` (and ``arbiters``): its path in a
    temporary folder and its number of trials."""
    import yaml

    data = yaml.safe_load((REPO / "scenarios" / "sweep.yaml").read_text())
    cut = {**data, "human": {**data["human"], "participants": participants}}
    if arbiters is not None:
        cut["arbiters"] = arbiters
    path = Path(tempfile.mkdtemp(prefix="fittsbench-sweep-")) / "sweep.yaml"
    path.write_text(yaml.safe_dump(cut))
    n = participants * len(cut["arbiters"]) * len(data["task"]["rings"])
    return path, n * len(data["autonomy"]["levels"])


def dask_sweep(participants: int) -> dict:
    """Wall time of the sweep cut to ``participants`` through ``--executor dask`` (a local
    cluster of one worker process per core, started by the run)."""
    path, trials = _sweep_cut(participants)
    r = run_wall(path, 1, ("--executor", "dask"))
    shutil.rmtree(path.parent, ignore_errors=True)
    r["trials"] = trials
    r["trials_per_s"] = trials / r["wall_s"]
    return r


def sweep_memory(participants: list[int]) -> list[dict]:
    """Peak memory of the sweep scenario cut to ``participants`` (linear blend only): flat
    memory means the peak does not grow with the number of trials."""

    rows = []
    for n in participants:
        path, trials = _sweep_cut(n, [{"name": "linear_blend"}])
        r = run_wall(path, 2)
        r["trials"] = trials
        rows.append(r)
        shutil.rmtree(path.parent, ignore_errors=True)
    return rows


def _scenario_base(
    name: str, human: str | None, only: tuple[str, ...] = ()
) -> tuple[dict, list[dict], Path]:
    """The scenario data the step rates run on, its arbiters and the scenario ``--wall`` times;
    with ``only``, just those arbiters (the timed scenario a copy holding only them)."""
    import yaml

    if name == "benchmark":
        base = yaml.safe_load(BENCHMARK_SCENARIO.read_text())
        arbiters = list(base["arbiters"])
        wall = BENCHMARK_SCENARIO
    else:
        base = yaml.safe_load((REPO / "scenarios" / "pan2025.yaml").read_text())
        arbiters = [{"name": "linear_blend"}]
        wall = REPO / "scenarios" / "pan2025.yaml"
        if ARBITERS_SCENARIO.exists():
            arbiters = yaml.safe_load(ARBITERS_SCENARIO.read_text())["arbiters"]
            wall = ARBITERS_SCENARIO
    if human:
        base["human"] = {**base["human"], "name": human, "population": human}
    if only:
        unknown = sorted(set(only) - {a["name"] for a in arbiters})
        if unknown:
            raise SystemExit(
                f"--arbiters: {', '.join(unknown)} not in the {name} scenario; it has "
                f"{', '.join(a['name'] for a in arbiters)}"
            )
        arbiters = [a for a in arbiters if a["name"] in only]
        cut = yaml.safe_load(wall.read_text())
        cut["arbiters"] = [a for a in cut["arbiters"] if a["name"] in only]
        wall = Path(tempfile.mkdtemp(prefix="fittsbench-bench-")) / wall.name
        wall.write_text(yaml.safe_dump(cut, sort_keys=False))
    return base, arbiters, wall


def _median_rows(runs: list[list[dict]]) -> list[dict]:
    """Per batch size, the run with the median ratio (its figures kept together), and the
    ratios of every run."""
    rows = []
    for per_size in zip(*runs, strict=True):
        ordered = sorted(per_size, key=lambda r: r["ratio_in_motion"])
        row = dict(ordered[(len(ordered) - 1) // 2])
        row["ratio_runs"] = [r["ratio_in_motion"] for r in per_size]
        row["ratio_paired_runs"] = [r["ratio_paired"] for r in per_size]
        row["ratio_paired_median"] = float(np.median(row["ratio_paired_runs"]))
        rows.append(row)
    return rows


def measure_scenario(name: str, args: argparse.Namespace, sizes: tuple[int, ...]) -> dict:
    """Every figure of one scenario (``replica`` or ``benchmark``), printed as it comes."""
    base, arbiters, wall_scenario = _scenario_base(name, args.human, args.arbiters)
    if name == "replica":
        for arb in list(arbiters):  # the QP arbiter's other paths, measured beside it
            if arb["name"] == "qp_arbitration":
                for label, extra in (
                    (
                        "qp_arbitration+shortcut",
                        {"shortcut": True},
                    ),  # closed form where no bound binds
                    ("qp_arbitration+qpsolvers", {"via_qpsolvers": True}),  # DAQP through qpsolvers
                ):
                    params = {**arb.get("params", {}), **extra}
                    arbiters.append({**arb, "label": label, "params": params})
    out: dict = {
        "human": base["human"]["name"],
        "arbiters": {},
        "arbiters_run": [a.get("label") or a["name"] for a in arbiters],
    }
    print(f"\n== {name} ({base['human']['name']} operator)")
    if args.trials > 0:
        print(
            f"{'arbiter':<24} {'loop steps/s':>13} {'at rest/s':>10} {'moving/s':>10} "
            f"{'ratio':>6} {'moving':>6}  (steps; ratios: median over trials)"
        )
        for arb in arbiters:
            label = arb.get("label") or arb["name"]
            f = closed_loop_rate(base, arb, args.trials)
            out["arbiters"][label] = f
            print(
                f"{label:<24} {f['loop_steps_per_s']:>13.0f} {f['bare_mj_step_per_s']:>10.0f} "
                f"{f['bare_mj_step_in_motion_per_s']:>10.0f} {f['ratio']:>6.2f} "
                f"{f['ratio_in_motion']:>6.2f}  ({f['steps']}, contacts {f['contacts']})",
                flush=True,
            )
    if sizes:
        out["batched"] = {}
        print(
            f"lock-step batches ({args.batch_trials} trials each, median of {args.repeat}): "
            f"{'arbiter':<16} {'B':>4} {'us/trial-step':>14} {'bare moving':>12} {'ratio':>6}"
        )
        batched = [arb for arb in arbiters if not arb.get("label")]  # the QP's other paths:
        # serial only. The repeats take the arbiters in turn, so that a slow spell of a shared
        # machine falls on all of them rather than on one arbiter's runs.
        runs: dict[str, list[list[dict]]] = {arb["name"]: [] for arb in batched}
        for _ in range(args.repeat):
            for arb in batched:
                runs[arb["name"]].append(batched_loop_rates(base, arb, args.batch_trials, sizes))
        for arb in batched:
            rows = _median_rows(runs[arb["name"]])
            out["batched"][arb.get("label") or arb["name"]] = rows
            for r in rows:
                spread = "/".join(f"{x:.2f}" for x in r["ratio_runs"])
                paired = "/".join(f"{x:.2f}" for x in r["ratio_paired_runs"])
                print(
                    f"{'':<38}{arb['name']:<16} {r['batch_size']:>4} "
                    f"{r['us_per_trial_step']:>14.2f} {r['bare_mj_step_in_motion_us']:>12.2f} "
                    f"{r['ratio_in_motion']:>6.2f}  ({spread}); paired "
                    f"{r['ratio_paired_median']:.2f} ({paired})",
                    flush=True,
                )
    if args.full or args.wall:
        out["wall"] = {"scenario": wall_scenario.name, "runs": []}
        for jobs in (1, 2) if args.full else (2,):
            for _ in range(args.repeat):
                r = run_wall(wall_scenario, jobs)
                out["wall"]["runs"].append(r)
                print(
                    f"{wall_scenario.name} --jobs {jobs}: {r['wall_s']:.1f} s wall, exit "
                    f"{r['exit_code']}, peak RSS {r['peak_rss_mib']:.0f} MiB",
                    flush=True,
                )
            walls = [r["wall_s"] for r in out["wall"]["runs"] if r["jobs"] == jobs]
            out["wall"][f"median_s_jobs{jobs}"] = float(np.median(walls))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--trials", type=int, default=8, help="trials per arbiter for the step rate"
    )
    parser.add_argument(
        "--wall",
        action="store_true",
        help="also time `fittsbench run scenarios/arbiters.yaml --jobs 2`",
    )
    parser.add_argument("--full", action="store_true", help="the same at --jobs 1 and --jobs 2")
    parser.add_argument(
        "--memory",
        action="store_true",
        help="also measure the sweep's peak memory at 1 and 3 participants",
    )
    parser.add_argument(
        "--sweep",
        type=int,
        metavar="PARTICIPANTS",
        help="also time scenarios/sweep.yaml cut to this many participants (180 trials each) "
        "on a local Dask cluster; 56 gives 10,080 trials",
    )
    parser.add_argument(
        "--batch-sizes",
        default="8,32",
        help="batch sizes of the lock-step loop measured per arbiter (comma-separated; "
        "'' skips it)",
    )
    parser.add_argument(
        "--batch-trials", type=int, default=64, help="trials per arbiter for the lock-step loop"
    )
    parser.add_argument("--json", type=Path, help="write the figures to this JSON file")
    parser.add_argument(
        "--human",
        help="the operator (a shipped model with its shipped population; default: the scenario's)",
    )
    parser.add_argument(
        "--scenario",
        default="replica",
        help="replica, benchmark, or both comma-separated (see above; default: replica)",
    )
    parser.add_argument(
        "--repeat",
        type=int,
        default=1,
        help="runs of each lock-step and wall measurement; the medians are reported",
    )
    parser.add_argument(
        "--arbiters",
        type=lambda text: tuple(x.strip() for x in text.split(",") if x.strip()),
        default=(),
        help="only these of the scenario's arbiters (comma-separated), in the step rates and "
        "in the timed run (a copy of the scenario holding only them); e.g. the benchmark's "
        "three original arbiters: linear_blend,policy_blend,qp_arbitration",
    )
    args = parser.parse_args()
    figures: dict = {
        "machine": platform.platform(),
        "python": platform.python_version(),
        "mujoco": mujoco.__version__,
        "repeat": args.repeat,
        "scenarios": {},
    }
    sizes = tuple(int(x) for x in args.batch_sizes.split(",") if x.strip())
    for name in (x.strip() for x in args.scenario.split(",") if x.strip()):
        if name not in ("replica", "benchmark"):
            parser.error(f"--scenario: {name!r} is not one of replica, benchmark")
        figures["scenarios"][name] = measure_scenario(name, args, sizes)
    if args.memory:
        figures["sweep_memory"] = sweep_memory([1, 3])
        for r in figures["sweep_memory"]:
            print(
                f"sweep cut to {r['trials']} trials: {r['wall_s']:.1f} s wall, exit {r['exit_code']}, "
                f"peak RSS {r['peak_rss_mib']:.0f} MiB",
                flush=True,
            )
    if args.sweep:
        r = dask_sweep(args.sweep)
        figures["dask_sweep"] = r
        print(
            f"sweep, {r['trials']} trials on a local Dask cluster: {r['wall_s']:.1f} s wall "
            f"({r['trials_per_s']:.1f} trials/s), exit {r['exit_code']}",
            flush=True,
        )
    figures["peak_rss_self_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak RSS of this process: {figures['peak_rss_self_mib']:.0f} MiB")
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2) + "\n")


if __name__ == "__main__":
    main()
