"""Hostile-input suite: generated careless or malicious commands, each judged on what a lab
leaving fittsbench running overnight, or a CI job gating on it, needs.

Usage::

    python bench/hostile.py                     # the full suite (300 cases, about 20 minutes)
    python bench/hostile.py --cases 600 --seed 3
    python bench/hostile.py --sample            # a few dozen fast cases (the default tests run it)
    python bench/hostile.py --json out.json     # also write every case and the counts
    python bench/hostile.py --exec              # a fresh interpreter per case (slower)

Categories: fuzzed scenario YAML (hostile values, deleted and unknown keys, alias bombs, deep
nesting, tags, bytes), fuzzed tables for ``score``, fuzzed result folders (deleted, truncated,
garbled files) under every command that reads them, bad options and paths, commands that would
overwrite another output (with and without ``--force``), signals at random points of a run
(SIGINT, SIGTERM, two SIGINTs, SIGKILL) followed by a resume, and full disks through a small
``RLIMIT_FSIZE`` followed by a resume; writes where a command does not own (``compare --out``
into a run or a user's folder, ``render`` / ``plot-trial`` over a user's image, two writers of
one folder at once, ``--resume`` of a baseline, a finished run, a scoring, or with another
``--out``), tampered parts then ``--resume`` (swapped or emptied tables and status files, stray
and temporary files, a part of another run, a manifest whose seed and hashes were edited
together), plug-ins that call ``os._exit`` or ``sys.exit``, kill their worker or leave a
non-daemon thread, Dask schedulers that never answer or have no worker (with Ctrl-C while
waiting); the CI gate (``compare --baseline`` against NaN, infinite or missing candidate values:
exit 1), validated inputs (values that would run but be silently wrong, unbounded counts, FIFOs
and devices, bytes that are not UTF-8, garbage scheduler addresses: exit 2, nothing written) and
the Python API (bad arguments: the project's own exception).

Each case is one ``fittsbench`` command in its own session (process group), with a time limit.
Outcomes, counted per category:

- ``ok``: exit 0, and the result is right where it can be checked (a resume reproduces the
  uninterrupted run byte for byte);
- ``clear_error``: exit 2, 3, 4, 130 or 143 (1 only for ``compare --baseline``) with a message
  and no traceback;
- ``traceback``: a Python traceback, exit 70 (an internal error) or any other exit code;
- ``hang``: the time limit passed;
- ``data_loss``: a folder the command must not touch changed, a moved-aside folder differs from
  the original, or a resumed run differs from the uninterrupted one;
- ``orphan``: a process of the case's session still alive after it ended;
- ``silently_wrong``: a case that must be refused ended with exit 0 (or another code), a
  tampered part resumed without a note or to another result, a plug-in that exits ending the
  run with success or its trials failed without a plug-in error.

By default every case is a ``fork`` of this process, which has imported fittsbench once (a real
process with its own exit code, signals, workers and session, started in milliseconds);
``--exec`` starts the installed ``fittsbench`` console script afresh per case. Signals "from the
start" come at least 0.1 s after the process starts: the interpreter's own start-up, before any
fittsbench code runs, is Python's.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import random
import resource
import shutil
import signal
import string
import subprocess
import sys
import tempfile
import time
from collections import Counter, defaultdict
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import yaml

REPO = Path(__file__).resolve().parents[1]
OUTCOMES = ("ok", "clear_error", "traceback", "hang", "data_loss", "orphan", "silently_wrong")
CLEAR_CODES = {2, 3, 4, 130, 143}


def small_scenario(**overrides: Any) -> dict[str, Any]:
    """One participant, one ring, two autonomy levels: two trials of a few seconds."""
    data: dict[str, Any] = {
        "name": "hostile",
        "seed": 5,
        "task": {
            "rings": [{"radius_m": 0.06, "width_m": 0.02, "reference_duration_s": 0.8}],
            "trial_timeout_s": 15,
        },
        "autonomy": {"levels": [0.0, 0.8]},
        "human": {"participants": 1},
    }
    for key, value in overrides.items():
        if isinstance(value, dict) and isinstance(data.get(key), dict):
            data[key] = {**data[key], **value}
        else:
            data[key] = value
    return data


# --- running one command ---------------------------------------------------------------------


@dataclass
class Case:
    """One hostile command and how it went."""

    category: str
    name: str
    argv: list[str]
    timeout_s: float = 120.0
    allow_drift: bool = False
    allow_kill: bool = False
    outcome: str = ""
    code: int | None = None
    wall_s: float = 0.0
    detail: str = ""
    stderr_tail: str = ""
    checks: list[str] = field(default_factory=list)


@dataclass
class Ran:
    code: int | None  # None: timed out
    stdout: str
    stderr: str
    wall_s: float
    orphans: int


def _session_members(sid: int) -> list[int]:
    out = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat", encoding="utf-8", errors="replace") as fh:
                fields = fh.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if fields[0] != "Z" and int(fields[3]) == sid:  # state, ppid, pgrp, session
            out.append(int(entry))
    return out


def _orphans(sid: int, grace_s: float = 8.0) -> int:
    """Processes of the case's session still alive ``grace_s`` after it ended (then killed)."""
    t0 = time.time()
    members = _session_members(sid)
    while members and time.time() - t0 < grace_s:
        time.sleep(0.1)
        members = _session_members(sid)
    for pid in members:
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass
    return len(members)


class Runner:
    """Runs commands as forks of this process (default) or as fresh interpreters."""

    def __init__(self, work: Path, exec_mode: bool) -> None:
        self.work = work
        self.exec_mode = exec_mode
        if not exec_mode:
            import fittsbench.cli  # noqa: F401 - imported once, before the forks
            import fittsbench.pipelines  # noqa: F401
            import fittsbench.runner.session  # noqa: F401

    def run(
        self,
        argv: list[str],
        timeout_s: float,
        *,
        fsize: int | None = None,
        signals: tuple[tuple[float, int], ...] = (),
        signal_when: Path | None = None,
    ) -> Ran:
        """Run ``fittsbench ARGV`` in a new session; send ``signals`` (delay, signal) after
        ``signal_when`` exists (or after start)."""
        out_r, out_w = os.pipe()
        err_r, err_w = os.pipe()
        t0 = time.time()
        pid = self._start(argv, out_w, err_w, fsize)
        os.close(out_w)
        os.close(err_w)
        chunks: dict[int, list[bytes]] = {out_r: [], err_r: []}
        for fd in chunks:
            os.set_blocking(fd, False)

        def drain() -> None:
            for fd, parts in chunks.items():
                while True:
                    try:
                        block = os.read(fd, 1 << 16)
                    except BlockingIOError:
                        break
                    if not block:
                        break
                    if sum(map(len, parts)) < 1_000_000:
                        parts.append(block)

        code: int | None = None
        deadline = t0 + timeout_s
        pending = list(signals)
        armed_at = None if signal_when is not None else t0
        while True:
            drain()
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                code = os.waitstatus_to_exitcode(status)
                break
            now = time.time()
            if armed_at is None and signal_when is not None and signal_when.exists():
                armed_at = now
            while pending and armed_at is not None and now - armed_at >= pending[0][0]:
                _, sig = pending.pop(0)
                try:
                    os.kill(pid, sig)
                except OSError:
                    pass
            if now > deadline:
                try:
                    os.killpg(pid, signal.SIGKILL)
                except OSError:
                    pass
                os.waitpid(pid, 0)
                break
            time.sleep(0.02)
        wall = time.time() - t0
        orphans = _orphans(pid)
        drain()
        for fd in chunks:
            os.close(fd)
        stdout = b"".join(chunks[out_r]).decode("utf-8", "replace")
        stderr = b"".join(chunks[err_r]).decode("utf-8", "replace")
        return Ran(code, stdout, stderr, wall, orphans)

    def _start(self, argv: list[str], out_fd: int, err_fd: int, fsize: int | None) -> int:
        if self.exec_mode:

            def setup() -> None:
                if fsize is not None:
                    resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))

            env = {**os.environ, "PYTHONPATH": os.environ.get("PYTHONPATH", "")}
            script = Path(sys.executable).parent / "fittsbench"  # the installed console script
            command = (
                [str(script)]
                if script.is_file()
                else [sys.executable, "-c", "from fittsbench.cli import main; main()"]
            )
            proc = subprocess.Popen(
                [*command, *argv],
                stdout=out_fd,
                stderr=err_fd,
                stdin=subprocess.DEVNULL,
                start_new_session=True,
                preexec_fn=setup,
                cwd=self.work,
                env=env,
            )
            return proc.pid
        pid = os.fork()
        if pid:
            return pid
        code = 70
        try:  # the child: a new session, its own stdio, the command line's main()
            os.setsid()
            os.dup2(out_fd, 1)
            os.dup2(err_fd, 2)
            os.close(out_fd)
            os.close(err_fd)
            devnull = os.open(os.devnull, os.O_RDONLY)
            os.dup2(devnull, 0)
            os.chdir(self.work)
            sys.stdout = open(1, "w", closefd=False)  # noqa: SIM115
            sys.stderr = open(2, "w", closefd=False)  # noqa: SIM115
            if fsize is not None:
                resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))
            sys.argv = ["fittsbench", *argv]
            from fittsbench.cli import main

            try:
                main()
                code = 0
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        except BaseException:  # noqa: BLE001 - report as a crash, like Python would
            import traceback

            traceback.print_exc()
            code = 1
        finally:
            try:
                sys.stdout.flush()
                sys.stderr.flush()
            finally:
                os._exit(code)


def judge(case: Case, ran: Ran) -> str:
    """The outcome of a command, before any result check."""
    case.code, case.wall_s = ran.code, round(ran.wall_s, 2)
    text = ran.stdout + ran.stderr
    case.stderr_tail = ran.stderr[-400:]
    if ran.code is None:
        return "hang"
    if "Traceback (most recent call last)" in text or ran.code == 70:
        return "traceback"
    if ran.orphans:
        case.detail = f"{ran.orphans} process(es) outlived the command"
        return "orphan"
    if ran.code == 0:
        return "ok"
    if ran.code == -signal.SIGKILL and case.allow_kill:
        return "clear_error"  # kill -9 cannot be handled: judged on its workers and resume
    if ran.code in CLEAR_CODES or (ran.code == 1 and case.allow_drift):
        if not ran.stderr.strip() and ran.code != 1:
            case.detail = "no message"
            return "traceback"
        if len(text) > 50_000:
            case.detail = f"{len(text)} characters of output"
            return "traceback"
        return "clear_error"
    case.detail = f"exit code {ran.code}"
    return "traceback"


def digest(folder: Path) -> str:
    """sha256 over every file's path and bytes (a folder's identity for data-loss checks)."""
    h = hashlib.sha256()
    if not folder.exists():
        return "absent"
    for p in sorted(folder.rglob("*")):
        if p.is_file() and not p.is_symlink():
            h.update(str(p.relative_to(folder)).encode() + b"\0")
            h.update(hashlib.sha256(p.read_bytes()).digest())
    return h.hexdigest()


def _file_hashes(folder: Path) -> dict[str, str]:
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in folder.rglob("*")
        if p.is_file()
    }


def _lost_files(originals: dict[str, str], victim: Path) -> list[str]:
    """Files of ``originals`` found nowhere with their bytes: not in place, not in a folder
    moved aside (``NAME.replaced-*``), not as a file moved aside beside it."""
    places = [victim, *sorted(victim.parent.glob(victim.name + ".replaced-*"))]
    lost = []
    for rel, sha in originals.items():
        found = False
        for root in places:
            p = root / rel
            candidates = (
                [p, *p.parent.glob(f"{p.stem}.replaced-*{p.suffix}")] if p.parent.is_dir() else []
            )
            if any(
                c.is_file() and hashlib.sha256(c.read_bytes()).hexdigest() == sha
                for c in candidates
            ):
                found = True
                break
        if not found:
            lost.append(rel)
    return lost


# --- generators ------------------------------------------------------------------------------

HOSTILE_VALUES: list[Any] = [
    None,
    True,
    "x",
    "",
    -1,
    0,
    1e-300,
    1e300,
    float("inf"),
    float("-inf"),
    float("nan"),
    2**70,
    [],
    {},
    [1, 2, 3],
    "∞",
    "\x00\x01",
    "a" * 5000,
    {"nested": {"deeper": [None, {"x": 1}]}},
]
HOSTILE_NAMES = [
    "os:system",
    "venv.__main__:EnvBuilder",
    "subprocess:Popen",
    "tests.plugins.faulty:FarAway",
    "no_such_module:Thing",
    "x" * 3000 + ":Y",
    "fittsbench_arbiters.linear_blend:Nope",
    "numpy:ndarray",
    "../../etc/passwd:X",
    "linear_blnd",
]

ALIAS_BOMB = (
    'a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n'
    + "".join(
        f"{b}: &{b} [" + ",".join([f"*{a}"] * 9) + "]\n"
        for a, b in zip("abcdefgh", "bcdefghi", strict=True)
    )
    + "name: *i\n"
)
RAW_DOCUMENTS = [
    ALIAS_BOMB,
    "name: " + "[" * 5000 + "]" * 5000 + "\n",
    "name: &x [1, *x]\n",
    "!!python/object/apply:os.system ['echo pwned']\n",
    "name: !!binary aGVsbG8=\ntask: {rings: [{radius_m: 0.06, width_m: 0.02}]}\n",
    "",
    "- just\n- a list\n",
    "42\n",
    "name: a\nname: b\ntask: {rings: [{radius_m: 0.06, width_m: 0.02}]}\n",
    "\ttabs: are\n\tnot: yaml\n",
    "name: x\ntask: {rings: [" + ", ".join(["{radius_m: 0.06, width_m: 0.02}"] * 3000) + "]}\n",
    "name: " + "y" * 2_000_000 + "\n",
    "\ufeffname: bom\ntask: {rings: [{radius_m: 0.06, width_m: 0.02}]}\n",
    "task:\n  rings:\n    - radius_m: 0.06\n      width_m: 0.02\n  order: [0, -1, 2, 3]\nname: neg\n",
]


def _leaf_paths(data: Any, prefix: tuple = ()) -> list[tuple]:
    out = []
    if isinstance(data, dict):
        for k, v in data.items():
            out += _leaf_paths(v, (*prefix, k)) or [(*prefix, k)]
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out += _leaf_paths(v, (*prefix, i)) or [(*prefix, i)]
    return out if out or not prefix else [prefix]


def _set(data: Any, path: tuple, value: Any) -> None:
    for key in path[:-1]:
        data = data[key]
    data[path[-1]] = value


def _delete(data: Any, path: tuple) -> None:
    for key in path[:-1]:
        data = data[key]
    if isinstance(data, dict):
        data.pop(path[-1], None)
    elif isinstance(data, list) and len(data) > 1:
        data.pop(path[-1])


def _mutate(rng: random.Random, data: dict[str, Any]) -> None:
    kind = rng.random()
    paths = _leaf_paths(data)
    if kind < 0.55:
        _set(data, rng.choice(paths), rng.choice(HOSTILE_VALUES))
    elif kind < 0.65:
        _delete(data, rng.choice(paths))
    elif kind < 0.72:
        data[rng.choice(["colour", "task", "autonomy"])] = rng.choice(HOSTILE_VALUES)
    elif kind < 0.85:
        data["arbiters"] = [{"name": rng.choice(HOSTILE_NAMES)}]
    elif kind < 0.92:
        ring = {"radius_m": 0.06, "width_m": 0.02}
        data["task"]["rings"] = rng.choice(
            [
                [ring, {**ring, "reference_duration_s": 1.3}],
                [ring, {**ring, "radius_m": 0.060004}],
                [{"radius_m": 0.005, "width_m": 0.02}],
                [{"width_m": 0.01, "id_bits": 2000}],
                [{"radius_m": 0.03 + 0.0001 * k, "width_m": 0.01} for k in range(150)],
            ]
        )
        if len(data["task"]["rings"]) > 100:
            data["autonomy"]["levels"] = [k / 99 for k in range(100)]
    else:
        data["task"]["order"] = rng.choice(
            [[0, -1, 2], [0, 99], [0] * 9, list(range(9))[::-1], [0, 1.5]]
        )


def fuzzed_scenario(rng: random.Random) -> str:
    """A YAML text: a raw hostile document, or the small scenario with 1-3 mutations."""
    if rng.random() < 0.2:
        if rng.random() < 0.3:
            return "".join(
                rng.choice(string.printable + "äö∞\x00") for _ in range(rng.randint(1, 400))
            )
        return rng.choice(RAW_DOCUMENTS)
    data = small_scenario()
    extra = {
        "robot": {"timestep_s": 0.002},
        "rates": {"control_hz": 500, "log_hz": 40},
        "ik": {"damping": 0.001},
    }
    for key, value in extra.items():
        if rng.random() < 0.3:
            data[key] = value
    for _ in range(rng.randint(1, 3)):
        try:
            _mutate(rng, data)
        except (TypeError, KeyError, IndexError, AttributeError):
            pass  # an earlier mutation removed what this one edits
    try:
        return yaml.safe_dump(data, allow_unicode=True)
    except yaml.YAMLError:
        return json.dumps(data, default=str)


def fuzzed_table(rng: random.Random, base: Path, dest: Path) -> Path:
    """A reaches table damaged at random (or bytes that are no table at all)."""
    import pandas as pd

    if rng.random() < 0.15:
        dest = dest.with_suffix(rng.choice([".csv", ".parquet"]))
        blob = (
            base.read_bytes()
            if rng.random() < 0.5
            else bytes(rng.getrandbits(8) for _ in range(300))
        )
        dest.write_bytes(blob[: rng.randint(0, len(blob))])
        return dest
    table = pd.read_csv(base)
    for _ in range(rng.randint(1, 5)):
        kind = rng.random()
        if kind < 0.4 and len(table):
            col = rng.choice(list(table.columns))
            row = rng.randrange(len(table))
            table[col] = table[col].astype(object)
            table.iloc[row, table.columns.get_loc(col)] = rng.choice(
                [float("nan"), float("inf"), -1.0, 0.0, "x", None, 1e300, "1,5", True, "∞"]
            )
        elif kind < 0.55:
            table = table.drop(columns=rng.choice(list(table.columns)))
        elif kind < 0.7:
            table = table.sample(frac=rng.random(), random_state=rng.randrange(1000))
        elif kind < 0.8 and len(table.columns) > 1:
            cols = list(table.columns)
            a, b = rng.sample(range(len(cols)), 2)
            cols[a], cols[b] = cols[b], cols[a]
            table.columns = cols
        elif kind < 0.9:
            table = table.iloc[:0]
        else:
            table = pd.concat([table] * rng.randint(2, 20), ignore_index=True)
    if rng.random() < 0.3:
        dest = dest.with_suffix(".parquet")
        try:
            table.astype(str).to_parquet(dest)
        except Exception:  # noqa: BLE001 - then a CSV
            dest = dest.with_suffix(".csv")
            table.to_csv(dest, index=False)
    else:
        dest = dest.with_suffix(".csv")
        table.to_csv(dest, index=False)
    return dest


def damage_folder(rng: random.Random, folder: Path) -> str:
    """Damage a copied result folder at random; return what was done."""
    files = sorted(p for p in folder.rglob("*") if p.is_file())
    kind = rng.random()
    target = rng.choice(files)
    rel = target.relative_to(folder)
    if kind < 0.2:
        target.unlink()
        return f"deleted {rel}"
    if kind < 0.4:
        blob = target.read_bytes()
        target.write_bytes(blob[: rng.randint(0, max(0, len(blob) - 1))])
        return f"truncated {rel}"
    if kind < 0.5:
        target.write_bytes(bytes(rng.getrandbits(8) for _ in range(rng.randint(0, 200))))
        return f"garbled {rel}"
    manifest = folder / "manifest.json"
    data = json.loads(manifest.read_text())
    if kind < 0.6:
        data[rng.choice(list(data))] = rng.choice(HOSTILE_VALUES)
        manifest.write_text(json.dumps(data, default=str))
        return "a manifest value replaced"
    if kind < 0.7:
        data["schema_version"] = rng.choice([0, 99, "1", None])
        manifest.write_text(json.dumps(data))
        return "another schema version"
    if kind < 0.8:
        paths = _leaf_paths(data["scenario"])
        _set(data["scenario"], rng.choice(paths), rng.choice(HOSTILE_VALUES))
        manifest.write_text(json.dumps(data, default=str))
        return "the manifest's scenario edited"
    if kind < 0.9:
        shutil.rmtree(folder / "parts", ignore_errors=True)
        return "parts deleted"
    manifest.write_text(rng.choice(["[]", "null", "{", '"x"', json.dumps({"schema_version": 1})]))
    return "manifest replaced"


# --- the suite -------------------------------------------------------------------------------


class Suite:
    def __init__(
        self, work: Path, seed: int, exec_mode: bool, verbose: bool, participants: int = 4
    ) -> None:
        self.participants = participants
        self.work = work
        self.rng = random.Random(seed)
        self.runner = Runner(work, exec_mode)
        self.verbose = verbose
        self.cases: list[Case] = []
        self.counter = 0

    def _path(self, stem: str) -> Path:
        self.counter += 1
        return self.work / f"{stem}-{self.counter:04d}"

    def _record(self, case: Case, ran: Ran, outcome: str | None = None) -> Case:
        judged = judge(case, ran)
        case.outcome = outcome if (outcome and judged in ("ok", "clear_error")) else judged
        self.cases.append(case)
        if self.verbose:
            print(
                f"{len(self.cases):4d} {case.category:<10} {case.outcome:<12} exit {case.code} "
                f"{case.wall_s:6.1f} s  {case.name[:70]} {case.detail[:80]}",
                flush=True,
            )
        return case

    # fixtures ----------------------------------------------------------------------------

    def prepare(self) -> None:
        """A finished small run (RUN_A) and the signal scenario's uninterrupted reference."""
        self.scenario = self.work / "small.yaml"
        self.scenario.write_text(yaml.safe_dump(small_scenario()))
        self.run_a = self.work / "RUN_A"
        ran = self.runner.run(
            ["run", str(self.scenario), "--out", str(self.run_a), "-q", "-j", "1"], 600
        )
        if ran.code != 0:
            raise SystemExit(f"the reference run failed ({ran.code}): {ran.stderr[-2000:]}")
        self.long_scenario = self.work / "long.yaml"
        self.long_scenario.write_text(
            yaml.safe_dump(small_scenario(human={"participants": self.participants}))
        )
        self.reference = self.work / "REFERENCE"
        ran = self.runner.run(
            ["run", str(self.long_scenario), "--out", str(self.reference), "-q", "-j", "1"], 900
        )
        if ran.code != 0:
            raise SystemExit(f"the reference run failed ({ran.code}): {ran.stderr[-2000:]}")
        self.reference_reaches = (self.reference / "reaches.csv").read_bytes()
        self.table = self.run_a / "reaches.csv"

    # categories --------------------------------------------------------------------------

    def yaml_case(self) -> None:
        path = self._path("scenario").with_suffix(".yaml")
        path.write_text(fuzzed_scenario(self.rng), encoding="utf-8", errors="surrogateescape")
        out = self._path("out")
        case = Case("yaml", path.name, ["run", str(path), "--out", str(out), "-q", "-j", "1"], 240)
        self._record(case, self.runner.run(case.argv, case.timeout_s))

    def table_case(self) -> None:
        table = fuzzed_table(self.rng, self.table, self._path("table"))
        out = self._path("scored")
        case = Case("table", table.name, ["score", str(table), "--out", str(out)], 180)
        self._record(case, self.runner.run(case.argv, case.timeout_s))

    def folder_case(self) -> None:
        folder = self._path("damaged")
        shutil.copytree(self.run_a, folder)
        what = damage_folder(self.rng, folder)
        before_a = digest(self.run_a)
        new = self._path("new")
        command = self.rng.choice(
            [
                ["compare", str(self.run_a), str(folder)],
                ["compare", "--baseline", str(self.run_a), str(folder)],
                ["score", str(folder), "--out", str(new)],
                ["baseline", str(folder), "--out", str(new)],
                ["run", "--resume", str(folder), "-q", "-j", "1"],
                ["plot-trial", str(folder), "--trial", "0", "--out", str(new) + ".png"],
                ["score", str(folder / "reaches.csv"), "--out", str(new)],
            ]
        )
        case = Case(
            "folder", f"{what}; {command[0]}", command, 240, allow_drift="--baseline" in command
        )
        ran = self.runner.run(command, case.timeout_s)
        outcome = None
        if digest(self.run_a) != before_a:
            outcome = "data_loss"
            case.detail = "the untouched run changed"
        self._record(case, ran, outcome)

    def option_case(self) -> None:
        a, s = str(self.run_a), str(self.scenario)
        blocker = self.work / "a_file"
        blocker.write_text("mine")
        long = str(self.work / ("n" * 300))
        options = [
            ["run", s, "--out", "/dev/null", "-q"],
            ["run", s, "--out", str(blocker), "-q"],
            ["run", s, "--out", long, "-q"],
            ["run", s, "--out", str(blocker / "sub"), "-q"],
            ["run", s, "--jobs", "0"],
            ["run", s, "--jobs", "-3"],
            ["run", s, "--seed", "-1"],
            ["run", s, "--executor", "bogus"],
            [
                "run",
                s,
                "--out",
                str(self._path("dask")),
                "-q",
                "--executor",
                "dask",
                "--scheduler",
                "tcp://127.0.0.1:9",
            ],
            ["run", s, "--resume", a],
            ["run", "--resume", str(self.work)],
            ["run", str(self.work / "missing.yaml")],
            ["run", str(self.work)],
            ["run", "/dev/zero", "-q"],
            ["compare", a, "--format", "bogus"],
            ["compare", a, "--baseline", a, a],
            ["compare", a, "--abs-tol", "nan", "--baseline", a],
            ["score", "/dev/null", "--out", str(self._path("s"))],
            ["score", a, "--out", str(self._path("s")), "--first-movement", "sometimes"],
            ["score", a, "--out", str(self._path("s")), "--column", "broken"],
            ["score", a, "--out", str(self._path("s")), "--measure", "no_such_column"],
            ["calibrate", a, "--model", "bogus", "--out", str(self._path("p")) + ".yaml"],
            ["calibrate", a, "--model", "min_jerk", "--out", str(self._path("p")) + ".txt"],
            ["validate", "--data", str(self.work / "none"), "--out", str(self._path("v"))],
            ["plot-trial", a, "--trial", "99999", "--out", str(self._path("t")) + ".png"],
            ["plot-trial", a, "--trial", "0", "--out", str(self._path("t")) + ".jpg"],
            ["render", a, "--trial", "-1", "--out", str(self._path("r")) + ".gif"],
            ["render", a, "--trial", "0", "--out", str(self._path("r")) + ".png", "--width", "0"],
            ["--plugin-path", str(blocker), "run", s],
            ["no-such-command"],
            ["run", s, "--out", str(self._path("x")), "--unknown-option"],
        ]
        argv = options[len([c for c in self.cases if c.category == "option"]) % len(options)]
        case = Case("option", " ".join(argv)[:120], argv, 180)
        self._record(case, self.runner.run(argv, case.timeout_s))

    def overwrite_case(self) -> None:
        victim = self._path("victim")
        shutil.copytree(self.run_a, victim)
        before = digest(victim)
        originals = _file_hashes(victim)
        force = self.rng.random() < 0.4
        plots = victim / "plots"
        existing_png = next(iter(sorted(plots.glob("*.png"))), plots / "x.png")
        commands = [
            ["score", str(self.run_a), "--out", str(victim)],
            ["baseline", str(self.run_a), "--out", str(victim)],
            ["run", str(self.scenario), "--out", str(victim), "-q", "-j", "1"],
            ["validate", "--data", str(self.run_a), "--out", str(victim)],
            [
                "calibrate",
                str(self.run_a),
                "--model",
                "min_jerk",
                "--out",
                str(victim / "manifest.json"),
            ],
            ["plot-trial", str(self.run_a), "--trial", "0", "--out", str(existing_png)],
            ["score", str(victim), "--out", str(victim)],
            ["score", str(victim / "reaches.csv"), "--out", str(victim)],
        ]
        argv = self.rng.choice(commands) + (["--force"] if force else [])
        case = Case(
            "overwrite",
            " ".join(a.replace(str(self.work) + "/", "") for a in argv)[:120],
            argv,
            300,
        )
        ran = self.runner.run(argv, case.timeout_s)
        outcome = None
        if digest(victim) != before:
            if not force:
                outcome, case.detail = "data_loss", "overwritten without --force"
            else:
                lost = _lost_files(originals, victim)
                if lost:
                    outcome = "data_loss"
                    case.detail = f"--force lost {len(lost)} file(s), e.g. {lost[0]}"
        self._record(case, ran, outcome)

    def _resume_check(self, case: Case, out: Path) -> str | None:
        """After an interruption: a folder with a manifest must resume to the reference."""
        if not (out / "manifest.json").is_file():
            return None  # nothing was written (or only a folder)
        ran = self.runner.run(["run", "--resume", str(out), "-q", "-j", "1"], 600)
        case.checks.append(f"resume exit {ran.code}")
        if ran.code != 0 or "Traceback" in ran.stderr:
            case.detail = f"resume failed ({ran.code}): {ran.stderr[-300:]}"
            return "data_loss"
        if (out / "reaches.csv").read_bytes() != self.reference_reaches:
            case.detail = "the resumed run differs from the uninterrupted one"
            return "data_loss"
        if [p for p in out.rglob("*") if ".fbtmp" in p.name]:
            case.detail = "temporary files left after the resume"
            return "data_loss"
        return None

    def signal_case(self) -> None:
        out = self._path("sig")
        jobs = self.rng.choice(["1", "2"])
        sig = self.rng.choice(
            [
                (signal.SIGINT,),
                (signal.SIGTERM,),
                (signal.SIGINT, signal.SIGINT),
                (signal.SIGKILL,),
                (signal.SIGTERM, signal.SIGINT),
            ]
        )
        when = self.rng.choice([None, out / "manifest.json", out / "parts", out / "parts"])
        # From the start: after the interpreter's own first 0.1 s (Python's start-up, before
        # any fittsbench code runs, is not fittsbench's to handle).
        delay = self.rng.uniform(0.0, 1.0) if when is not None else self.rng.uniform(0.1, 4.0)
        argv = ["run", str(self.long_scenario), "--out", str(out), "-q", "-j", jobs]
        names = "+".join(signal.Signals(s).name for s in sig)
        case = Case(
            "signal",
            f"{names} after {delay:.1f} s ({when.name if when else 'start'}), -j {jobs}",
            argv,
            600,
        )
        signals = tuple((delay + 0.05 * k, s) for k, s in enumerate(sig))
        ran = self.runner.run(argv, case.timeout_s, signals=signals, signal_when=when)
        expected = {0, 130, 143, -signal.SIGKILL}
        outcome = None
        if ran.code is not None and ran.code not in expected and ran.code not in CLEAR_CODES:
            outcome = "traceback"
            case.detail = f"exit {ran.code}"
        elif ran.code == 0:
            if (out / "reaches.csv").read_bytes() != self.reference_reaches:
                outcome, case.detail = "data_loss", "finished run differs from the reference"
        elif ran.code is not None:
            outcome = self._resume_check(case, out)
        case.allow_kill = signal.SIGKILL in sig
        self._record(case, ran, outcome)

    def disk_case(self) -> None:
        limit = int(10 ** self.rng.uniform(2.5, 6.5))
        if self.rng.random() < 0.6:
            out = self._path("disk")
            argv = [
                "run",
                str(self.long_scenario),
                "--out",
                str(out),
                "-q",
                "-j",
                self.rng.choice(["1", "2"]),
            ]
        else:
            out = self._path("diskscore")
            argv = ["score", str(self.run_a), "--out", str(out)]
        case = Case("disk", f"{argv[0]} with a {limit:,}-byte file-size limit", argv, 600)
        ran = self.runner.run(argv, case.timeout_s, fsize=limit)
        outcome = None
        if argv[0] == "run" and ran.code in (0, 4):
            if ran.code == 4 or not (out / "reaches.csv").is_file():
                outcome = self._resume_check(case, out)
            elif (out / "reaches.csv").read_bytes() != self.reference_reaches:
                outcome, case.detail = "data_loss", "the run differs from the reference"
        if ran.code not in (None, 0, 4) and outcome is None:
            outcome, case.detail = "traceback", f"exit {ran.code}; a full disk is exit 4"
        self._record(case, ran, outcome)

    # writes where the command does not own, and --resume of what is not an unfinished run --

    def _owned_fixtures(self) -> None:
        if getattr(self, "_owned_ready", False):
            return
        self.baseline_dir = self.work / "BASELINE"
        self.runner.run(["baseline", str(self.run_a), "--out", str(self.baseline_dir)], 120)
        self.scored_dir = self.work / "SCORED"
        self.runner.run(["score", str(self.run_a), "--out", str(self.scored_dir)], 180)
        self._owned_ready = True

    def _run_pair(self, argv: list[str], timeout_s: float) -> list[int | None]:
        """The same command twice at the same moment (two writers of one folder)."""
        pids = []
        for _ in range(2):
            fd = os.open(os.devnull, os.O_WRONLY)
            pids.append(self.runner._start(argv, fd, os.dup(fd), None))
            os.close(fd)
        codes: list[int | None] = [None, None]
        deadline = time.time() + timeout_s
        while time.time() < deadline and None in codes:
            for k, pid in enumerate(pids):
                if codes[k] is None:
                    done, status = os.waitpid(pid, os.WNOHANG)
                    if done:
                        codes[k] = os.waitstatus_to_exitcode(status)
            time.sleep(0.05)
        for k, pid in enumerate(pids):
            if codes[k] is None:
                os.killpg(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
        return codes

    def owned_case(self) -> None:
        self._owned_fixtures()
        n = len([c for c in self.cases if c.category == "owned"])
        force = n % 4 == 3
        victim = self._path("mine")
        kind = n % 9
        if kind in (0, 5, 6):
            shutil.copytree(self.run_a, victim)
        else:
            victim.mkdir()
            (victim / "thesis.tex").write_text("years of work")
        image = self._path("photo").with_suffix(".png")
        image.write_bytes(b"\x89PNG my own picture")
        cut = self._path("cut")
        shutil.copytree(self.run_a, cut)
        manifest = json.loads((cut / "manifest.json").read_text())
        manifest["status"] = "interrupted"
        (cut / "manifest.json").write_text(json.dumps(manifest))
        a = str(self.run_a)
        commands = [
            ["compare", a, a, "--out", str(victim)],
            ["compare", a, a, "--out", str(victim)],
            ["plot-trial", a, "--trial", "0", "--out", str(image)],
            ["render", a, "--trial", "0", "--out", str(image)],
            ["run", "--resume", str(self.baseline_dir), "-q", "-j", "1"],
            ["run", "--resume", str(victim), "-q", "-j", "1"],
            ["score", a, "--out", str(victim)],
            ["run", "--resume", str(self.scored_dir), "-q", "-j", "1"],
            ["run", "--resume", str(cut), "--out", str(self._path("other")), "-q", "-j", "1"],
        ]
        argv = commands[kind] + (["--force"] if force and kind in (0, 1, 2, 3, 6) else [])
        watched = {
            "victim": victim,
            "image": image,
            "baseline": self.baseline_dir,
            "scored": self.scored_dir,
            "cut": cut,
        }
        originals = {k: _file_hashes(v) if v.is_dir() else {} for k, v in watched.items()}
        before = {k: digest(v) if v.is_dir() else v.read_bytes() for k, v in watched.items()}
        case = Case("owned", " ".join(x.replace(str(self.work) + "/", "") for x in argv), argv, 120)
        if kind == 6:  # two writers of one folder at the same moment
            codes = self._run_pair(argv, case.timeout_s)
            both_clear = all(c in (0, 2) for c in codes)
            code = None if None in codes else (0 if both_clear and 0 in codes else max(codes))
            ran = Ran(code, "", f"two writers: exit codes {codes}", 0.0, 0)
        else:
            ran = self.runner.run(argv, case.timeout_s)
        outcome = None
        for key, path in watched.items():
            now = digest(path) if path.is_dir() else (path.read_bytes() if path.exists() else b"")
            if now == before[key]:
                continue
            if not force:
                outcome, case.detail = "data_loss", f"{key} changed without --force"
            elif path.is_dir() or key == "victim":
                lost = _lost_files(originals[key], path)
                if lost:
                    outcome, case.detail = "data_loss", f"--force lost {lost[0]}"
            elif not list(path.parent.glob(f"{path.stem}.replaced-*{path.suffix}")):
                outcome, case.detail = "data_loss", f"--force replaced {key}, not moved aside"
        if kind == 6 and force and outcome is None and not (victim / "coefficients.json").is_file():
            outcome, case.detail = "data_loss", "two writers with --force: no scoring left"
        self._record(case, ran, outcome)

    # resume of parts that were tampered with ---------------------------------------------

    def part_case(self) -> None:
        cut = self._path("parts")
        shutil.copytree(self.reference, cut)
        parts = cut / "parts"
        names = sorted(parts.glob("trial-*.json"))
        drop = self.rng.choice(names)
        for f in parts.glob(drop.name.replace(".json", ".*")):
            f.unlink()
        for name in ("reaches.csv", "reaches.parquet", "trials.csv", "trials.parquet"):
            (cut / name).unlink(missing_ok=True)
        manifest = json.loads((cut / "manifest.json").read_text())
        manifest["status"] = "interrupted"
        kept = sorted(parts.glob("trial-*.json"))
        x, y = self.rng.sample(kept, 2)
        damage = self.rng.choice(
            [
                "swap-tables",
                "swap-status",
                "empty-status",
                "empty-table",
                "stray",
                "temp",
                "foreign",
                "manifest-seed",
            ]
        )
        if damage == "swap-tables":
            tx, ty = (p.with_name(p.name.replace(".json", ".traj.parquet")) for p in (x, y))
            bx = tx.read_bytes()
            tx.write_bytes(ty.read_bytes())
            ty.write_bytes(bx)
        elif damage == "swap-status":
            bx = x.read_bytes()
            x.write_bytes(y.read_bytes())
            y.write_bytes(bx)
        elif damage == "empty-status":
            x.write_bytes(b"")
        elif damage == "empty-table":
            x.with_name(x.name.replace(".json", ".reaches.parquet")).write_bytes(b"")
        elif damage == "stray":
            (parts / (x.name + ".tmp")).write_text("{}")
        elif damage == "temp":
            (parts / f".{x.name}.q8z1.fbtmp.tmp").write_text("{")
        elif damage == "foreign":
            for f in (self.run_a / "parts").glob("trial-000000.*"):
                shutil.copy(f, parts / f.name)
        else:
            manifest["scenario"]["seed"] = manifest["seed"] = 1000 + self.rng.randrange(1000)
            from fittsbench.config.scenario import parse_scenario

            sha = parse_scenario(
                manifest["scenario"], base_dir=manifest.get("base_dir", ".")
            ).sha256()
            manifest["scenario_sha256"] = manifest["inputs"]["scenario"] = sha
        (cut / "manifest.json").write_text(json.dumps(manifest))
        before = digest(cut)
        argv = ["run", "--resume", str(cut), "-q", "-j", self.rng.choice(["1", "2"])]
        case = Case("part", f"{damage}, then --resume", argv, 300)
        ran = self.runner.run(argv, case.timeout_s)
        outcome = None
        if ran.code == 0:
            if (cut / "reaches.csv").read_bytes() != self.reference_reaches:
                outcome, case.detail = "silently_wrong", f"{damage} resumed to another result"
            elif (
                damage not in ("foreign", "manifest-seed")
                and "note:" not in ran.stdout + ran.stderr
            ):
                outcome, case.detail = "silently_wrong", f"{damage} passed without a note"
            elif damage in ("foreign", "manifest-seed"):
                outcome, case.detail = "silently_wrong", f"{damage} was accepted"
        elif ran.code == 2 and digest(cut) != before:
            outcome, case.detail = "data_loss", "a refused resume changed the folder"
        self._record(case, ran, outcome)

    # plug-ins that exit, kill their worker or leave a thread behind ----------------------

    PLUGIN_SOURCE = """
import os, signal, sys, threading, time
import numpy as np
from fittsbench.plugin import Arbiter, StepState


class _Late(Arbiter):
    def reset(self, ctx):
        super().reset(ctx)
        self._gamma = ctx.gamma

    def command(self, state: StepState) -> np.ndarray:
        if state.t_s > 0.2 and self._gamma > 0.5:
            self.act()
        return state.u_h


class OsExit(_Late):
    def act(self):
        os._exit(0)


class SysExit(_Late):
    def act(self):
        sys.exit(5)


class Kills(_Late):
    def act(self):
        os.kill(os.getpid(), signal.SIGKILL)


class Threaded(Arbiter):
    def reset(self, ctx):
        super().reset(ctx)
        threading.Thread(target=time.sleep, args=(3600,), daemon=False).start()

    def command(self, state: StepState) -> np.ndarray:
        return state.u_h
"""

    def plugin_case(self) -> None:
        lab = self.work / "hostile_lab"
        if not lab.is_dir():
            lab.mkdir()
            (lab / "hostile_exits.py").write_text(self.PLUGIN_SOURCE)
        name, jobs = self.rng.choice(
            [
                ("OsExit", "1"),
                ("OsExit", "2"),
                ("SysExit", "1"),
                ("SysExit", "2"),
                ("Kills", "2"),
                ("Threaded", "1"),
                ("Threaded", "2"),
            ]
        )
        scenario = self._path("plugin").with_suffix(".yaml")
        scenario.write_text(
            yaml.safe_dump(
                small_scenario(
                    arbiters=[{"name": f"hostile_exits:{name}"}], human={"participants": 2}
                )
            )
        )
        out = self._path("prun")
        argv = [
            "--plugin-path",
            str(lab),
            "run",
            str(scenario),
            "--out",
            str(out),
            "-q",
            "-j",
            jobs,
        ]
        argv += ["--batch-size", self.rng.choice(["1", "32"])]
        case = Case("plugin", f"{name} -j {jobs}", argv, 120)
        ran = self.runner.run(argv, case.timeout_s)
        outcome = None
        trials = out / "trials.csv"
        if name == "Threaded":
            if ran.code not in (0, None):
                outcome, case.detail = "traceback", f"exit {ran.code}"
        elif ran.code == 0:
            outcome, case.detail = "silently_wrong", f"{name} ended the run with success"
        elif ran.code == 3 and trials.is_file():
            import csv

            rows = list(csv.DictReader(trials.open(encoding="utf-8")))
            bad = [r for r in rows if (r["status"] == "failed") != (float(r["gamma"]) > 0.5)]
            reasons = [r["reason"] for r in rows if r["status"] == "failed"]
            if bad or not all(r.startswith("plug-in error") for r in reasons):
                outcome, case.detail = "silently_wrong", f"trials {bad[:1]} reasons {reasons[:1]}"
        elif ran.code is not None:
            outcome, case.detail = "traceback", f"exit {ran.code}, not 3 with plug-in errors"
        self._record(case, ran, outcome)

    # external services that never answer -------------------------------------------------

    def _services(self) -> dict[str, str]:
        if hasattr(self, "_service_addresses"):
            return self._service_addresses
        import socket
        import threading

        addresses: dict[str, str] = {}
        server = socket.socket()
        server.bind(("127.0.0.1", 0))
        server.listen(64)
        held: list[Any] = []

        def serve() -> None:
            while True:
                try:
                    held.append(server.accept()[0])
                except OSError:
                    return

        threading.Thread(target=serve, daemon=True).start()
        addresses["silent"] = f"tcp://127.0.0.1:{server.getsockname()[1]}"
        code = (
            "from distributed import LocalCluster\n"
            "c = LocalCluster(n_workers=0, processes=False, protocol='tcp', dashboard_address=None)\n"
            "print(c.scheduler_address, flush=True)\n"
            "import time\n"
            "time.sleep(86400)\n"
        )
        try:
            proc = subprocess.Popen(
                [sys.executable, "-c", code],
                stdout=subprocess.PIPE,
                text=True,
                stderr=subprocess.DEVNULL,
            )
            line = proc.stdout.readline().strip() if proc.stdout else ""
            if line.startswith("tcp://"):
                import atexit

                addresses["empty"] = line
                atexit.register(proc.kill)
            else:
                proc.kill()
        except OSError:
            pass
        self._service_addresses = addresses
        return addresses

    def service_case(self) -> None:
        addresses = self._services()
        which = self.rng.choice(sorted(addresses))
        out = self._path("svc")
        argv = [
            "run",
            str(self.scenario),
            "--out",
            str(out),
            "-q",
            "--executor",
            "dask",
            "--scheduler",
            addresses[which],
        ]
        interrupt_it = self.rng.random() < 0.3
        case = Case("service", f"dask {which}{' + SIGINT' if interrupt_it else ''}", argv, 120)
        signals = ((3.0, signal.SIGINT),) if interrupt_it else ()
        when = out / "manifest.json" if interrupt_it else None
        ran = self.runner.run(argv, case.timeout_s, signals=signals, signal_when=when)
        outcome = None
        expected = 130 if interrupt_it else 4
        if ran.code is not None and ran.code != expected:
            outcome, case.detail = "traceback", f"exit {ran.code}, expected {expected}"
        self._record(case, ran, outcome)

    # CI gate, validated inputs, the API's guarantees ---------------------------------------

    def _expect_refusal(self, case: Case, ran: Ran, code: int, created: list[Path]) -> None:
        """Record a case that must be refused with ``code``: exit 0 is silently wrong, a
        path in ``created`` that exists afterwards is data written where nothing may be."""
        before_a = self._digest_a
        outcome = None
        made = [p for p in created if os.path.lexists(p)]
        if ran.code == 0:
            outcome, case.detail = "silently_wrong", f"exit 0; exit {code} expected"
        elif ran.code not in (None, code) and ran.code in CLEAR_CODES | {1}:
            outcome, case.detail = "silently_wrong", f"exit {ran.code}; exit {code} expected"
        elif made:
            outcome, case.detail = "data_loss", f"wrote {made[0].name} although refused"
        if digest(self.run_a) != before_a:
            outcome, case.detail = "data_loss", "the untouched run changed"
        case.checks += [f"exit {code}", "nothing written", "RUN_A unchanged"]
        self._record(case, ran, outcome)

    @property
    def _digest_a(self) -> str:
        if not hasattr(self, "_run_a_digest"):
            self._run_a_digest = digest(self.run_a)
        return self._run_a_digest

    def gate_case(self) -> None:
        """compare --baseline RUN_A against a candidate whose values are NaN, infinite,
        missing or absent: exit 1 with a message, never "ok"."""
        cand = self._path("gate")
        shutil.copytree(self.run_a, cand)
        path = cand / "coefficients.json"
        data = json.loads(path.read_text())
        arbiter = next(iter(data["arbiters"]))
        entry = data["arbiters"][arbiter]
        kind = self.rng.choice(["nan", "inf", "-inf", "null", "string", "drop", "empty", "all"])
        names = [k for k, v in entry.items() if isinstance(v, dict) and "estimate" in v]
        values = {"nan": float("nan"), "inf": float("inf"), "-inf": float("-inf"), "null": None}
        if kind in values:
            entry[self.rng.choice(names)]["estimate"] = values[kind]
        elif kind == "string":
            entry[self.rng.choice(names)]["estimate"] = "NaN"
        elif kind == "drop":
            del entry[self.rng.choice(names)]
        elif kind == "empty":
            data["arbiters"] = {}
        else:
            for name in names:
                entry[name] = {"estimate": float("nan"), "se": float("nan")}
        path.write_text(json.dumps(data))
        argv = ["compare", "--baseline", str(self.run_a), str(cand)]
        case = Case("gate", f"candidate with {kind} values", argv, 120, allow_drift=True)
        self._expect_refusal(case, self.runner.run(argv, case.timeout_s), 1, [])

    def _input_argvs(self) -> list[tuple[str, list[str], list[Path]]]:
        """(name, argv, paths that must not exist afterwards) of every validated input."""
        out = self._path("in-out")
        s = str(self.scenario)

        def scenario(stem: str, **change: Any) -> str:
            path = self._path(stem).with_suffix(".yaml")
            path.write_text(yaml.safe_dump(small_scenario(**change)))
            return str(path)

        population = self._path("pop").with_suffix(".yaml")
        bad_pop = self.rng.choice(
            [
                {"parameters": {"fitts_b_s": {"lower": 0.7, "upper": 0.05}}},
                {"correlations": {"fitts_a_s,fitts_b_s": 5}},
                {"parameters": {"fitts_b_s": {"sd": -1}}},
            ]
        )
        population.write_text(yaml.safe_dump(bad_pop))
        fifo = self._path("fifo")
        os.mkfifo(fifo)
        label = self.rng.choice(["NA", "None", "null", "nan", "", "N/A", " x"])
        name = self.rng.choice(["../../escape", "/abs-escape", "a/b", ".."])
        count = self.rng.choice(
            [
                ["run", s, "-o", str(out), "-j", "100000000000"],
                ["run", s, "-o", str(out), "--batch-size", "100000000000"],
                ["validate", s, "--seeds", "1000000000", "-o", str(out)],
                ["power", s, "--arbiters", "linear_blend,linear_blend", "--participants", "0"],
                ["power", s, "--arbiters", "linear_blend,linear_blend", "--participants", ","],
                [
                    "calibrate",
                    str(self.table),
                    "-m",
                    "min_jerk",
                    "-o",
                    str(out) + ".yaml",
                    "--design",
                    "999999999",
                ],
                [
                    "calibrate",
                    str(self.table),
                    "-m",
                    "min_jerk",
                    "-o",
                    str(out) + ".yaml",
                    "--trials",
                    "999999999",
                ],
            ]
        )
        scheduler = self.rng.choice(
            ["http://localhost:8786", "garbage address", "localhost:99999", "tcp://h:1/x"]
        )
        return [
            (
                "gamma levels one cell apart",
                [
                    "run",
                    scenario("gamma", autonomy={"levels": [0, 0.4, 0.40000000001]}),
                    "-o",
                    str(out),
                ],
                [out],
            ),
            (
                "control_hz 1000 on a 2 ms step",
                ["run", scenario("rate", rates={"control_hz": 1000}), "-o", str(out)],
                [out],
            ),
            (
                f"scenario name {name!r}",
                ["run", scenario("name", name=name), "-q"],
                [self.work.parent / "escape", Path("/abs-escape"), self.work / "a"],
            ),
            (
                f"arbiter label {label!r}",
                [
                    "run",
                    scenario("label", arbiters=[{"name": "linear_blend", "label": label}]),
                    "-o",
                    str(out),
                ],
                [out],
            ),
            (
                f"population {bad_pop}",
                [
                    "run",
                    scenario("pop", human={"participants": 1, "population": str(population)}),
                    "-o",
                    str(out),
                ],
                [out],
            ),
            (f"count {' '.join(count[-2:])}", count, [out, Path(str(out) + ".yaml")]),
            ("a FIFO as DATA", ["score", str(fifo), "-o", str(out)], [out]),
            (
                "a FIFO as --mapping",
                ["score", str(self.table), "-o", str(out), "--mapping", str(fifo)],
                [out],
            ),
            ("a FIFO as the scenario", ["run", str(fifo), "-o", str(out)], [out]),
            ("/dev/zero as DATA", ["score", "/dev/zero", "-o", str(out)], [out]),
            (
                "a non-UTF-8 byte in --out",
                ["run", s, "-o", str(self.work) + "/bad\udcffname", "-q"],
                [Path(str(self.work) + "/bad\udcffname")],
            ),
            (
                f"--scheduler {scheduler!r}",
                ["run", s, "-o", str(out), "-q", "--executor", "dask", "--scheduler", scheduler],
                [out],
            ),
        ]

    def inputs_case(self) -> None:
        """One input that must be validated: refused with exit 2, nothing written."""
        name, argv, created = self.rng.choice(self._input_argvs())
        case = Case("inputs", name, argv, 120)
        self._expect_refusal(case, self.runner.run(argv, case.timeout_s), 2, created)

    def api_case(self) -> None:
        """One call of the Python API with a bad argument: the project's own exception (exit
        2 here), never a raw one (a traceback) or a return (silently wrong)."""
        out = self._path("api-out")
        run_a = str(self.run_a)
        reaches = f"fittsbench.load({run_a!r}).reaches"
        calls = [
            ("load of a missing folder", f"fittsbench.load({str(out)!r})"),
            ("load of None", "fittsbench.load(None)"),
            ("load_scenario of 5", "fittsbench.load_scenario(5)"),
            (
                "load_scenario of a bad mapping",
                "fittsbench.load_scenario({'name': 'x', 'task': 5})",
            ),
            (
                "run with seed -1",
                f"fittsbench.run({str(self.scenario)!r}, out={str(out)!r}, seed=-1)",
            ),
            (
                "run with jobs 1.5",
                f"fittsbench.run({str(self.scenario)!r}, out={str(out)!r}, jobs=1.5)",
            ),
            ("score of an empty DataFrame", f"fittsbench.score(pd.DataFrame(), out={str(out)!r})"),
            (
                "score of an all-NaN table",
                f"fittsbench.score({reaches}.assign(mt_s=np.nan), out={str(out)!r})",
            ),
            (
                "score of negative times",
                f"fittsbench.score({reaches}.assign(mt_s=-1.0), out={str(out)!r})",
            ),
            ("score with out=None", f"fittsbench.score({reaches}, out=None)"),
            ("score of 5", f"fittsbench.score(5, out={str(out)!r})"),
            ("compare of a missing folder", f"fittsbench.compare([{str(out)!r}])"),
            ("trajectories of trial 'a'", f"fittsbench.load({run_a!r}).trajectories(trials=['a'])"),
        ]
        name, code = self.rng.choice(calls)
        script = (
            "import sys, fittsbench, numpy as np, pandas as pd\n"
            f"try:\n    {code}\nexcept fittsbench.FittsbenchError as e:\n"
            "    print(type(e).__name__, e, file=sys.stderr); sys.exit(2)\n"
        )
        case = Case("api", name, ["python", "-c", code], 120)
        self._expect_refusal(case, self._python(script, case.timeout_s), 2, [out])

    def _python(self, script: str, timeout_s: float) -> Ran:
        t0 = time.time()
        proc = subprocess.Popen(
            [sys.executable, "-c", script],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            stdin=subprocess.DEVNULL,
            start_new_session=True,
            cwd=self.work,
            text=True,
        )
        try:
            stdout, stderr = proc.communicate(timeout=timeout_s)
            code: int | None = proc.returncode
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            stdout, stderr = proc.communicate()
            code = None
        return Ran(code, stdout, stderr, time.time() - t0, _orphans(proc.pid))


PLAN_FULL = {
    "yaml": 90,
    "table": 50,
    "folder": 60,
    "option": 31,
    "overwrite": 25,
    "signal": 28,
    "disk": 16,
    "owned": 27,
    "part": 16,
    "plugin": 14,
    "service": 8,
    "gate": 40,
    "inputs": 120,
    "api": 60,
}
PLAN_SAMPLE = {
    "yaml": 12,
    "table": 6,
    "folder": 6,
    "option": 8,
    "overwrite": 4,
    "signal": 2,
    "disk": 2,
    "owned": 6,
    "part": 2,
    "plugin": 2,
    "service": 1,
    "gate": 3,
    "inputs": 6,
    "api": 3,
}


def run_suite(
    plan: dict[str, int],
    seed: int = 0,
    exec_mode: bool = False,
    verbose: bool = True,
    work: Path | None = None,
) -> dict[str, Any]:
    """Run the cases of ``plan`` (category -> count) and return the counts and the cases."""
    own = work is None
    work = Path(tempfile.mkdtemp(prefix="fittsbench-hostile-")) if work is None else work
    t0 = time.time()
    try:
        suite = Suite(work, seed, exec_mode, verbose, participants=2 if plan is PLAN_SAMPLE else 4)
        suite.prepare()
        order = [cat for cat, n in plan.items() for _ in range(n)]
        random.Random(seed + 1).shuffle(order)
        harness_errors = 0
        for cat in order:
            try:
                getattr(suite, f"{cat}_case")()
            except Exception as exc:  # noqa: BLE001 - a bug of this script, not of fittsbench
                harness_errors += 1
                print(f"harness error in a {cat} case: {type(exc).__name__}: {exc}", flush=True)
    finally:
        if own:
            shutil.rmtree(work, ignore_errors=True)
    counts: dict[str, Counter] = defaultdict(Counter)
    for case in suite.cases:
        counts[case.category][case.outcome] += 1
    total = Counter(case.outcome for case in suite.cases)
    return {
        "cases": len(suite.cases),
        "harness_errors": harness_errors,
        "seed": seed,
        "mode": "exec" if exec_mode else "fork",
        "wall_s": round(time.time() - t0, 1),
        "totals": {o: total.get(o, 0) for o in OUTCOMES},
        "by_category": {c: {o: n.get(o, 0) for o in OUTCOMES} for c, n in counts.items()},
        "details": [asdict(c) for c in suite.cases],
    }


def table(summary: dict[str, Any]) -> str:
    head = f"{'category':<10}" + "".join(f"{o:>15}" for o in OUTCOMES)
    lines = [head]
    for cat, counts in summary["by_category"].items():
        lines.append(f"{cat:<10}" + "".join(f"{counts[o]:>15}" for o in OUTCOMES))
    lines.append(f"{'total':<10}" + "".join(f"{summary['totals'][o]:>15}" for o in OUTCOMES))
    lines.append(f"{summary['cases']} cases in {summary['wall_s']} s ({summary['mode']} mode)")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--cases", type=int, default=None, help="Scale the full plan to about N cases."
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--sample", action="store_true", help="A few dozen fast cases.")
    parser.add_argument("--exec", action="store_true", help="A fresh interpreter per case.")
    parser.add_argument("--json", type=Path, help="Write the counts and every case here.")
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args(argv)
    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
    plan = PLAN_SAMPLE if args.sample else dict(PLAN_FULL)
    if args.cases:
        scale = args.cases / sum(plan.values())
        plan = {k: max(1, round(v * scale)) for k, v in plan.items()}
    summary = run_suite(plan, seed=args.seed, exec_mode=args.exec, verbose=not args.quiet)
    print(table(summary))
    bad = [c for c in summary["details"] if c["outcome"] not in ("ok", "clear_error")]
    for c in bad[:40]:
        print(
            f"  {c['outcome']}: [{c['category']}] {c['name'][:100]} (exit {c['code']}) {c['detail'][:200]}"
        )
        if c["stderr_tail"]:
            print("    " + c["stderr_tail"].strip().replace("\n", "\n    ")[-600:])
    if args.json:
        args.json.write_text(json.dumps(summary, indent=2, default=str) + "\n", encoding="utf-8")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
