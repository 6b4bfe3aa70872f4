"""Trial faults are recorded with their reason; interrupted runs resume to identical results;
corrupt result folders give one clear message."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import mujoco
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from fittsbench.cli import app
from fittsbench.config.scenario import parse_scenario
from fittsbench.core.errors import DataError, ResultsError
from fittsbench.pipelines import score_file
from fittsbench.runner.executor import ExecutorOptions
from fittsbench.runner.results import read_manifest
from fittsbench.scored_run import run_scenario

from ..conftest import REPO, small_scenario_dict, stiff_fr3_model

runner = CliRunner()


def _run_cli(path: Path, out: Path, *extra: str):
    return runner.invoke(app, ["run", str(path), "--out", str(out), "-j", "1", "-q", *extra])


@pytest.mark.parametrize(
    ("arbiter", "kind"),
    [
        ("tests.plugins.faulty:FarAway", "ik: IK error"),
        ("tests.plugins.faulty:NotANumber", "ik: IK diverged"),
    ],
)
def test_ik_faults_are_recorded_and_the_run_goes_on(
    write_scenario, tmp_path, arbiter, kind
) -> None:
    data = small_scenario_dict(
        arbiters=[{"name": arbiter, "label": "bad"}, {"name": "linear_blend"}]
    )
    out = tmp_path / "run"
    result = _run_cli(write_scenario(data), out, "--plugin-path", str(REPO))
    assert result.exit_code == 3, result.output  # some trials failed
    trials = pd.read_csv(out / "trials.csv")
    bad = trials[trials.arbiter == "bad"]
    good = trials[trials.arbiter == "linear_blend"]
    assert (bad.status == "failed").all() and bad.reason.str.startswith(kind).all(), (
        bad.reason.tolist()
    )
    assert (good.status == "ok").all()
    assert "failed" in result.output and (out / "report.md").is_file()
    assert "Failed trials" in (out / "report.md").read_text()


def test_timeouts_are_recorded(write_scenario, tmp_path) -> None:
    out = tmp_path / "run"
    result = _run_cli(write_scenario(small_scenario_dict(task={"trial_timeout_s": 0.4})), out)
    assert result.exit_code == 3
    trials = pd.read_csv(out / "trials.csv")
    assert trials.reason.str.startswith("timeout").all()


def test_simulation_instability_is_recorded(write_scenario, tmp_path) -> None:
    """A real MuJoCo blow-up: servos a million times too stiff for the 2 ms step."""
    mjcf = stiff_fr3_model(tmp_path)
    data = small_scenario_dict(robot={"model": str(mjcf)})
    out = tmp_path / "run"
    result = _run_cli(write_scenario(data), out)
    assert result.exit_code == 3, result.output
    trials = pd.read_csv(out / "trials.csv")
    assert trials.reason.str.startswith("unstable").all(), trials.reason.tolist()


def _subprocess_run(scenario: Path, out: Path, *extra: str, jobs: int = 1) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "fittsbench.cli",
            "run",
            str(scenario),
            "--out",
            str(out),
            "-j",
            str(jobs),
            "-q",
            *extra,
        ],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _wait_for_parts(out: Path, n: int, proc: subprocess.Popen, timeout_s: float = 60) -> None:
    t0 = time.time()
    while len(list((out / "parts").glob("trial-*.json"))) < n if (out / "parts").is_dir() else True:
        assert proc.poll() is None, proc.communicate()
        assert time.time() - t0 < timeout_s
        time.sleep(0.05)


def _children(pid: int) -> list[int]:
    out = subprocess.run(
        ["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True, text=True, check=False
    )
    return [int(p) for p in out.stdout.split()]


@pytest.mark.parametrize(
    ("sig", "jobs"),
    [(signal.SIGKILL, 1), (signal.SIGINT, 1), (signal.SIGINT, 2), ("worker", 2)],
    ids=["kill-9", "ctrl-c", "ctrl-c-2-workers", "kill-9-a-worker"],
)
@pytest.mark.slow  # long end-to-end: `.ci/run` runs it (`-m slow`)
def test_interrupted_run_resumes_to_identical_tables(write_scenario, tmp_path, sig, jobs) -> None:
    scenario = write_scenario(small_scenario_dict(human={"participants": 3}))
    ref = tmp_path / "ref"
    proc = _subprocess_run(scenario, ref)
    assert proc.wait(timeout=120) == 0, proc.communicate()
    out = tmp_path / "cut"
    # Small batches: in one batch of all six short trials they would end within a fraction of
    # a second of each other, and no interrupt could land between them. In this process (jobs
    # 1) batches of 2 (the interrupt stops them at the next lock step); in the workers one
    # trial after another (the main process stops its workers within a poll of 0.2 s).
    extra = ("--batch-size", "1" if jobs > 1 else "2")
    proc = _subprocess_run(scenario, out, *extra, jobs=jobs)
    _wait_for_parts(out, 2, proc)
    if sig == "worker":
        workers = [p for p in _children(proc.pid) if _children(p) == []]
        assert workers, "no worker process found"
        os.kill(workers[0], signal.SIGKILL)
    elif sig == signal.SIGINT and jobs > 1:
        # Ctrl-C in a terminal reaches the whole foreground group: the main process and its
        # workers (the test's own group holds pytest, so signal them one by one).
        for pid in [proc.pid, *_children(proc.pid)]:
            os.kill(pid, signal.SIGINT)
    else:
        proc.send_signal(sig)
    proc.wait(timeout=60)
    stderr = proc.stderr.read() if proc.stderr else ""
    if sig == signal.SIGINT:
        assert proc.returncode == 130, stderr
        assert "--resume" in stderr and "Traceback" not in stderr
        assert read_manifest(out)["status"] == "interrupted"
    if sig == "worker":
        # A worker that dies takes nothing with it: the trials it held run again, each in a
        # process of its own, and the run ends complete with the reference's tables.
        assert proc.returncode == 0, stderr
        assert "Traceback" not in stderr
        assert (out / "reaches.csv").read_bytes() == (ref / "reaches.csv").read_bytes()
        assert read_manifest(out)["status"] == "complete"
        assert not list(out.rglob("*.tmp"))
        return
    done_before = len(list((out / "parts").glob("trial-*.json")))
    assert 2 <= done_before < 6
    result = runner.invoke(app, ["run", "--resume", str(out), "-j", "2", "-q"])
    assert result.exit_code == 0, result.output
    assert f"{6 - done_before} run now" in result.output
    assert (out / "reaches.csv").read_bytes() == (ref / "reaches.csv").read_bytes()
    pd.testing.assert_frame_equal(
        pd.read_parquet(out / "reaches.parquet"), pd.read_parquet(ref / "reaches.parquet")
    )
    assert read_manifest(out)["status"] == "complete"
    leftovers = [p for p in out.rglob("*.tmp")]
    assert not leftovers


def test_resume_of_a_foreign_folder_is_refused(tmp_path) -> None:
    result = runner.invoke(app, ["run", "--resume", str(tmp_path)])
    assert result.exit_code == 2
    assert "manifest.json is missing" in result.output


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("done") / "run"
    run_scenario(
        parse_scenario(small_scenario_dict()), out, ExecutorOptions(jobs=1), progress=False
    )
    return out


def _copy(src: Path, dst: Path) -> Path:
    import shutil

    shutil.copytree(src, dst)
    return dst


@pytest.mark.parametrize(
    ("damage", "expected"),
    [
        (lambda d: (d / "manifest.json").unlink(), ["manifest.json", "missing"]),
        (lambda d: (d / "manifest.json").write_text("{not json"), ["manifest.json", "JSON"]),
        (
            lambda d: (d / "manifest.json").write_text(
                json.dumps({**json.loads((d / "manifest.json").read_text()), "schema_version": 99})
            ),
            ["schema_version", "99"],
        ),
        (lambda d: (d / "coefficients.json").unlink(), ["coefficients.json", "missing"]),
    ],
    ids=["no-manifest", "edited-manifest", "other-schema", "no-coefficients"],
)
def test_corrupt_folders_are_named_precisely_by_compare(
    finished_run, tmp_path, damage, expected
) -> None:
    bad = _copy(finished_run, tmp_path / "bad")
    damage(bad)
    result = runner.invoke(app, ["compare", str(finished_run), str(bad)])
    assert result.exit_code == 2, result.output
    assert all(part in result.output for part in expected), result.output
    assert "Traceback" not in result.output


def test_truncated_parquet_is_named_by_score(finished_run, tmp_path) -> None:
    bad = _copy(finished_run, tmp_path / "bad")
    blob = (bad / "reaches.parquet").read_bytes()
    (bad / "reaches.parquet").write_bytes(blob[: len(blob) // 2])
    result = runner.invoke(
        app, ["score", str(bad / "reaches.parquet"), "--out", str(tmp_path / "s")]
    )
    assert result.exit_code == 2, result.output
    assert "reaches.parquet" in result.output and "Traceback" not in result.output


def test_read_manifest_rejects_missing_keys(finished_run, tmp_path) -> None:
    bad = _copy(finished_run, tmp_path / "bad")
    m = json.loads((bad / "manifest.json").read_text())
    del m["scenario_sha256"]
    (bad / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(ResultsError, match="lacks 'scenario_sha256'"):
        read_manifest(bad)


def test_mujoco_is_real() -> None:
    assert mujoco.mj_versionString()


_COLUMNS = [
    "participant",
    "gamma",
    "id_bits",
    "mt_s",
    "ring",
    "radius_m",
    "width_m",
    "arbiter",
    "movement",
    "excluded",
    "trial",
    "part_id",
    "auto_num",
    "ring_id",
    "fitts_id_num",
    "average_mt",
    "pid",
    "move_time",
    "other",
]
_cells = st.one_of(
    st.integers(-3, 30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=4),
    st.booleans(),
    st.none(),
)


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    columns=st.lists(st.sampled_from(_COLUMNS), min_size=1, max_size=8, unique=True),
    rows=st.integers(0, 12),
    data=st.data(),
)
def test_fuzzed_tables_either_score_or_raise_a_data_error(
    tmp_path_factory, columns, rows, data
) -> None:
    """`fittsbench score` on random tables: scored, or one DataError/ResultsError, never another
    exception."""
    table = pd.DataFrame({c: [data.draw(_cells) for _ in range(rows)] for c in columns})
    folder = tmp_path_factory.mktemp("fuzz")
    path = folder / "table.csv"
    table.to_csv(path, index=False)
    try:
        score_file(path, folder / "out")
    except (DataError, ResultsError) as err:
        assert str(err).strip()


@settings(max_examples=40, deadline=None)
@given(blob=st.binary(max_size=200))
def test_fuzzed_bytes_either_score_or_raise_a_data_error(tmp_path_factory, blob) -> None:
    folder = tmp_path_factory.mktemp("bytes")
    for name in ("t.csv", "t.parquet"):
        (folder / name).write_bytes(blob)
        try:
            score_file(folder / name, folder / "out")
        except (DataError, ResultsError) as err:
            assert str(err).strip()


@pytest.mark.slow  # long end-to-end: `.ci/run` runs it (`-m slow`)
@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(data=st.data())
def test_fuzzed_damage_to_a_real_reaches_table(finished_run, tmp_path_factory, data) -> None:
    """A real reaches table with random damage (rows dropped, cells replaced by NaN, negative
    numbers or text, columns deleted): scored, or one clear error."""
    table = pd.read_csv(finished_run / "reaches.csv")
    keep = data.draw(st.lists(st.booleans(), min_size=len(table), max_size=len(table)))
    table = table[keep].copy()
    for _ in range(data.draw(st.integers(0, 6))):
        if table.empty:
            break
        col = data.draw(st.sampled_from(list(table.columns)))
        row = data.draw(st.integers(0, len(table) - 1))
        table[col] = table[col].astype(object)
        table.iloc[row, table.columns.get_loc(col)] = data.draw(
            st.sampled_from([float("nan"), -1.0, 0.0, "x", None, 1e300])
        )
    for col in data.draw(st.lists(st.sampled_from(list(table.columns)), max_size=2, unique=True)):
        table = table.drop(columns=col)
    folder = tmp_path_factory.mktemp("damaged")
    table.to_csv(folder / "reaches.csv", index=False)
    try:
        score_file(folder / "reaches.csv", folder / "out")
    except (DataError, ResultsError) as err:
        assert str(err).strip()


@pytest.mark.parametrize("column", ["ring_id", "pid", "auto_num", "fitts_id_num", "move_time"])
def test_a_word_in_a_study_files_number_column_is_named(tmp_path: Path, column: str) -> None:
    """The study's all_times layout with a word where a number belongs: a DataError naming the
    column and the cell (it was a ValueError from the conversion; the fuzzed tables found it)."""
    table = pd.DataFrame(
        {"pid": [1, 2], "auto_num": [0.0, 0.4], "ring_id": [1, 2], "fitts_id_num": [2.0, 3.0],
         "move_time": [1.0, 1.1]}
    )  # fmt: skip
    table[column] = table[column].astype(object)
    table.loc[0, column] = "g"
    table.to_csv(tmp_path / "all_times.csv", index=False)
    with pytest.raises(DataError, match=f"column '{column}' must hold finite numbers, got 'g'"):
        score_file(tmp_path / "all_times.csv", tmp_path / "out")


@pytest.mark.parametrize(
    ("column", "value", "expected"),
    [
        ("mt_s", "x", "column 'mt_s' must hold finite numbers, got 'x' (row 3)"),
        ("gamma", 1.5, "column 'gamma' must lie in [0, 1], got 1.5 (row 3)"),
        ("mt_s", -0.2, "'mt_s' and 'id_bits' must be positive"),
        ("excluded", "maybe", "column 'excluded' must hold true/false, got 'maybe' (row 3)"),
    ],
)
def test_bad_cells_of_a_reaches_table_are_named(
    finished_run, tmp_path, column, value, expected
) -> None:
    table = pd.read_csv(finished_run / "reaches.csv")
    table[column] = table[column].astype(object)
    table.loc[2, column] = value
    table.to_csv(tmp_path / "reaches.csv", index=False)
    result = runner.invoke(
        app, ["score", str(tmp_path / "reaches.csv"), "--out", str(tmp_path / "s")]
    )
    assert result.exit_code == 2, result.output
    assert expected in result.output and "Traceback" not in result.output
