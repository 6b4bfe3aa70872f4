"""Mutation check: hand-made bugs the test suite must catch, applied one at a time.

Each mutant is an exact text replacement in one source file (the old text must occur exactly
once, otherwise the mutant is reported "not applicable"). For each mutant the script applies it
to a temporary copy of the repository, runs the tests named for it there, and reports the mutant
**killed** (the tests fail) or **survived** (they pass). It exits 1 if any mutant survived,
errored or no longer applies, 2 when the check cannot start (the tests fail on the unmutated
copy, or the copy's package is not the one imported), 0 when every mutant is killed.

Usage::

    python bench/mutants.py                 # every mutant, against its focused tests (minutes)
    python bench/mutants.py --list          # the mutants and their tests
    python bench/mutants.py --only williams-cyclic --only drift-68-percent-interval
    python bench/mutants.py --suite         # the whole default suite per mutant (slow)
    python bench/mutants.py --ref HEAD      # mutate a commit instead of the working tree
    python bench/mutants.py --keep          # keep the temporary copy and print its path

Run it from the project's environment (``pip install -e '.[test]'`` or ``pip install
'.[test]'``); nothing is installed. The copy holds the working tree's files that git tracks or
would track (``git ls-files --cached --others --exclude-standard``), or the tree of ``--ref``.
It is importable without an install: each of pyproject's source roots
(``[tool.setuptools.packages.find]`` ``where``: ``fittsbench_cli``, ``arbiters``,
``human_models``) holds a package at the path of its import name, so the script runs ``python -m
pytest`` in the copy with ``PYTHONPATH`` set to the copy's source roots. ``PYTHONPATH`` comes
before site-packages and before the meta-path finder of an editable install, so the copy is
what the tests import (the script checks this before the first mutant).
``PYTHONDONTWRITEBYTECODE=1`` keeps a stale ``.pyc`` from hiding
a mutation of equal length.

``tests/project/test_mutation_script.py`` (in the default suite) checks that every mutant below still
applies exactly once to the current source and that its tests exist, so the list does not rot.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tarfile
import tempfile
import time
from dataclasses import dataclass
from io import BytesIO
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

#: The modules checked to come from the copy (and the shipped scenarios' folder with them).
PROBE_MODULES = (
    "fittsbench",
    "fittsbench_arbiters",
    "fittsbench_human_models",
    "fittsbench.analysis.compare",
)


@dataclass(frozen=True)
class Mutant:
    """One hand-made bug.

    Attributes:
        name: Short identifier (``--only NAME``).
        bug: What the mutation does, in words.
        path: Repository-relative file to mutate.
        old: Text that must occur exactly once in ``path``.
        new: Its replacement.
        tests: Pytest targets (files or node ids, repository-relative) that must fail.
    """

    name: str
    bug: str
    path: str
    old: str
    new: str
    tests: tuple[str, ...]

    def apply(self, text: str) -> str | None:
        """The mutated text, or ``None`` when ``old`` does not occur exactly once."""
        if text.count(self.old) != 1:
            return None
        return text.replace(self.old, self.new)


ANOVA = "fittsbench_cli/fittsbench/analysis/scoring/anova.py"
COMPARE = "fittsbench_cli/fittsbench/analysis/compare.py"
EXECUTOR = "fittsbench_cli/fittsbench/runner/executor.py"
SESSION = "fittsbench_cli/fittsbench/runner/session.py"
RESULTS = "fittsbench_cli/fittsbench/runner/results.py"
ADAPTED = "fittsbench_cli/fittsbench/analysis/scoring/adapted_fitts.py"
SCHEMA = "fittsbench_cli/fittsbench/core/schema.py"

MUTANTS: tuple[Mutant, ...] = (
    Mutant(
        "anova-gg-uncorrected-p",
        "GG-corrected ANOVA rows report the uncorrected p",
        ANOVA,
        'p = float(row["p_GG_corr"])',
        'p = float(row["p_unc"])',
        ("tests/scoring/test_anova_identities.py",),
    ),
    Mutant(
        "anova-gg-uncorrected-df",
        "GG-corrected ANOVA rows report the uncorrected degrees of freedom",
        ANOVA,
        "        df_num, df_den = max(df_num * eps, 1.0), max(df_den * eps, 1.0)\n",
        "",
        ("tests/scoring/test_anova_identities.py",),
    ),
    Mutant(
        "drift-rel-tol-ignored",
        "the drift rule ignores rel_tol",
        COMPARE,
        "beyond = abs(diff) > tol.abs_tol and abs(diff) > tol.rel_tol * abs(b_val)",
        "beyond = abs(diff) > tol.abs_tol",
        ("tests/analysis/test_drift_rule.py",),
    ),
    Mutant(
        "drift-abs-tol-ignored",
        "the drift rule ignores abs_tol",
        COMPARE,
        "beyond = abs(diff) > tol.abs_tol and abs(diff) > tol.rel_tol * abs(b_val)",
        "beyond = abs(diff) > tol.rel_tol * abs(b_val)",
        ("tests/analysis/test_drift_rule.py",),
    ),
    Mutant(
        "drift-68-percent-interval",
        "the drift rule uses a 68 % instead of a 95 % interval",
        COMPARE,
        "Z_95 = 1.959963984540054",
        "Z_95 = 0.994457883209753",
        ("tests/analysis/test_drift_rule.py",),
    ),
    Mutant(
        "drift-interval-ignored",
        "the drift rule ignores the combined interval",
        COMPARE,
        "beyond = beyond and abs(diff) > ci",
        "beyond = beyond",
        ("tests/analysis/test_drift_rule.py",),
    ),
    Mutant(
        "williams-cyclic",
        "a cyclic instead of a Williams Latin square",
        EXECUTOR,
        "rows = [[(c + r) % n for c in first] for r in range(n)]",
        "rows = [[(c + r) % n for c in range(n)] for r in range(n)]",
        ("tests/runner/test_counterbalance.py",),
    ),
    Mutant(
        "williams-odd-without-mirror",
        "odd n: the Williams square without its mirrored rows",
        EXECUTOR,
        "    if n % 2 == 1:\n        rows += [list(reversed(row)) for row in rows]",
        "    if False:\n        rows += [list(reversed(row)) for row in rows]",
        ("tests/runner/test_counterbalance.py",),
    ),
    Mutant(
        "resume-without-scenario-check",
        "resuming without the scenario-hash check",
        SESSION,
        'if manifest["scenario_sha256"] != scenario.sha256():',
        "if False:",
        ("tests/runner/test_resume.py",),
    ),
    Mutant(
        "resume-trusts-status-file",
        "resuming trusts a trial's status file without its part files",
        RESULTS,
        "        if (\n"
        '            stem.with_suffix(".reaches.parquet").is_file()\n'
        '            and stem.with_suffix(".traj.parquet").is_file()\n'
        "        ):\n",
        "        if True:\n",
        ("tests/runner/test_resume.py",),
    ),
    Mutant(
        "random-effects-labels-swapped",
        "random-effect covariance labels swapped (ID and gamma)",
        ADAPTED,
        '{"1": "intercept", "id_bits": "id", "gamma": "gamma"}[t]',
        '{"1": "intercept", "id_bits": "gamma", "gamma": "id"}[t]',
        ("tests/scoring/test_random_effects.py",),
    ),
    Mutant(
        "random-effects-components-swapped",
        "uncorrelated random-effect variance components in the wrong order",
        ADAPTED,
        "cov = np.diag([float(np.asarray(result.cov_re)[0, 0]), *vcomp])",
        "cov = np.diag([float(np.asarray(result.cov_re)[0, 0]), *vcomp[::-1]])",
        ("tests/scoring/test_random_effects.py",),
    ),
    Mutant(
        "reach-column-renamed",
        "a reach column renamed (scoring then sees an all-NaN radius_m)",
        SCHEMA,
        "    radius_m: float\n    width_m: float\n    amplitude_m: float\n",
        "    ring_radius_m: float\n    width_m: float\n    amplitude_m: float\n",
        ("tests/core/test_reach_schema.py",),
    ),
    Mutant(
        "reach-columns-reordered",
        "two reach fields in the wrong order (the trial fills them by position)",
        SCHEMA,
        "    radius_m: float\n    width_m: float\n    amplitude_m: float\n",
        "    width_m: float\n    radius_m: float\n    amplitude_m: float\n",
        ("tests/core/test_reach_schema.py",),
    ),
)


# --- the copy ------------------------------------------------------------------------------


def _git(*args: str, binary: bool = False) -> bytes | str:
    out = subprocess.run(["git", "-C", str(REPO), *args], capture_output=True, check=True)
    return out.stdout if binary else out.stdout.decode()


def copy_repository(dest: Path, ref: str | None) -> None:
    """The working tree's files git tracks or would track, or the tree of ``ref``, in ``dest``."""
    dest.mkdir(parents=True, exist_ok=True)
    if ref is not None:
        archive = _git("archive", "--format=tar", ref, binary=True)
        assert isinstance(archive, bytes)
        with tarfile.open(fileobj=BytesIO(archive)) as tar:
            try:
                tar.extractall(dest, filter="data")
            except TypeError:  # Python without extraction filters; git's own archive
                tar.extractall(dest)
        return
    listing = _git("ls-files", "-z", "--cached", "--others", "--exclude-standard")
    assert isinstance(listing, str)
    for rel in filter(None, listing.split("\0")):
        src = REPO / rel
        target = dest / rel
        if src.is_symlink():  # fittsbench/scenarios: a link to the top-level scenarios/
            target.parent.mkdir(parents=True, exist_ok=True)
            target.symlink_to(os.readlink(src))
            continue
        if not src.is_file():  # deleted in the working tree
            continue
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, target)


def source_roots(pyproject: Path) -> list[str]:
    """``[tool.setuptools.packages.find]`` ``where`` of ``pyproject.toml``: the folders that hold
    the packages."""
    text = pyproject.read_text(encoding="utf-8")
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10: read the one list by hand
        section = text.split("[tool.setuptools.packages.find]", 1)[1].split("\n[", 1)[0]
        where = re.search(r"^where\s*=\s*\[([^\]]*)\]", section, flags=re.M)
        return re.findall(r'"([^"]+)"', where.group(1)) if where else []
    return list(tomllib.loads(text)["tool"]["setuptools"]["packages"]["find"]["where"])


def _env(copy: Path) -> dict[str, str]:
    env = dict(os.environ)
    roots = [str(copy / root) for root in source_roots(copy / "pyproject.toml")]
    env["PYTHONPATH"] = os.pathsep.join([*roots, *filter(None, [env.get("PYTHONPATH")])])
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    return env


def check_imports(copy: Path) -> str:
    """``""`` when the copy's package is the one imported there; otherwise what was imported."""
    code = (
        "import importlib, sys\n"
        f"for name in {PROBE_MODULES!r}:\n"
        "    print(importlib.import_module(name).__file__)\n"
        "from fittsbench.config.scenario import SHIPPED_DIR\n"
        "print(SHIPPED_DIR.resolve())\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=copy, env=_env(copy), capture_output=True, text=True
    )
    if out.returncode != 0:
        return out.stderr.strip()
    files = out.stdout.split()
    foreign = [f for f in files if not Path(f).is_relative_to(copy)]
    return f"imported from outside the copy: {foreign}" if foreign else ""


def run_tests(
    copy: Path, targets: tuple[str, ...], timeout_s: float, *, first_failure: bool = False
) -> tuple[int, str]:
    """Run pytest in the copy; return its exit code and its output."""
    cmd = [sys.executable, "-m", "pytest", "-q", "-rf", "-p", "no:cacheprovider", *targets]
    if first_failure:
        cmd.insert(3, "-x")
    try:
        out = subprocess.run(
            cmd,
            cwd=copy,
            env=_env(copy),
            capture_output=True,
            text=True,
            timeout=timeout_s,
        )
    except subprocess.TimeoutExpired:
        return -1, f"timed out after {timeout_s:.0f} s"
    return out.returncode, (out.stdout + out.stderr).strip()


def _tail(output: str, n: int = 15) -> str:
    return "\n".join(output.splitlines()[-n:])


# --- the check -----------------------------------------------------------------------------


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--list", action="store_true", help="list the mutants and exit")
    parser.add_argument("--only", action="append", metavar="NAME", help="run only these mutants")
    parser.add_argument("--suite", action="store_true", help="run the whole default suite")
    parser.add_argument("--ref", help="mutate this commit instead of the working tree")
    parser.add_argument("--keep", action="store_true", help="keep the temporary copy")
    parser.add_argument("--timeout", type=float, default=1800.0, help="seconds per pytest run")
    args = parser.parse_args(argv)

    mutants = list(MUTANTS)
    if args.only:
        unknown = sorted(set(args.only) - {m.name for m in MUTANTS})
        if unknown:
            parser.error(f"unknown mutant(s) {unknown}; see --list")
        mutants = [m for m in MUTANTS if m.name in args.only]
    if args.list:
        for m in mutants:
            print(f"{m.name:<36} {m.path}\n{'':<36} {m.bug}; tests: {', '.join(m.tests)}")
        return 0

    tmp = Path(tempfile.mkdtemp(prefix="fittsbench-mutants-"))
    copy = tmp / "repo"
    try:
        copy_repository(copy, args.ref)
        problem = check_imports(copy)
        if problem:
            print(f"cannot start: the copy's package is not the one imported: {problem}")
            return 2
        suite_targets: tuple[str, ...] = ()
        baseline_targets = (
            suite_targets
            if args.suite
            else tuple(dict.fromkeys(t for m in mutants for t in m.tests))
        )
        t0 = time.perf_counter()
        rc, output = run_tests(copy, baseline_targets, args.timeout)
        if rc != 0:
            print(
                f"cannot start: the tests fail on the unmutated copy (pytest exit {rc}):\n"
                + _tail(output)
            )
            return 2
        print(f"unmutated copy: tests pass ({time.perf_counter() - t0:.0f} s)")

        outcomes: list[tuple[Mutant, str]] = []
        for m in mutants:
            path = copy / m.path
            original = path.read_text(encoding="utf-8")
            mutated = m.apply(original)
            if mutated is None:
                outcome, detail = "not applicable", f"{m.old!r} occurs {original.count(m.old)}x"
            else:
                path.write_text(mutated, encoding="utf-8")
                t0 = time.perf_counter()
                try:
                    rc, output = run_tests(
                        copy,
                        suite_targets if args.suite else m.tests,
                        args.timeout,
                        first_failure=args.suite,
                    )
                finally:
                    path.write_text(original, encoding="utf-8")
                took = f"{time.perf_counter() - t0:.0f} s"
                if rc == 1:
                    failed = re.findall(r"^FAILED (.+?)(?: - .*)?$", output, flags=re.M)
                    shown = ", ".join(f.split("::", 1)[-1] for f in failed[:3])
                    more = f" and {len(failed) - 3} more" if len(failed) > 3 else ""
                    outcome, detail = "killed", f"{took}; failed: {shown}{more}"
                elif rc == 0:
                    outcome, detail = "survived", took
                else:
                    outcome, detail = "error", f"pytest exit {rc}, {took}:\n{_tail(output)}"
            outcomes.append((m, outcome))
            print(f"{outcome:<15} {m.name:<36} {m.bug} ({detail})", flush=True)

        killed = sum(outcome == "killed" for _, outcome in outcomes)
        print(f"\n{killed} of {len(outcomes)} mutants killed")
        for m, outcome in outcomes:
            if outcome != "killed":
                print(f"  {outcome}: {m.name} ({m.path})")
        return 0 if killed == len(outcomes) else 1
    finally:
        if args.keep:
            print(f"copy kept in {copy}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
