"""The API has the command line's guarantees: every public function raises the project's own
exceptions, each naming the argument or field, the value and what is valid; no raw
``pydantic.ValidationError``, ``KeyError``, ``TypeError`` or ``FileNotFoundError`` escapes."""

from __future__ import annotations

import inspect
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import fittsbench
from fittsbench.core.guard import project_errors
from tests.conftest import small_scenario_dict
from tests.result_folder import make_result_folder

PUBLIC = ["run", "load", "score", "compare", "load_scenario"]


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    return make_result_folder(tmp_path_factory.mktemp("api"))


def _raises(kind: type[Exception], call, *words: str) -> str:
    with pytest.raises(fittsbench.FittsbenchError) as info:
        call()
    assert isinstance(info.value, kind), repr(info.value)
    message = str(info.value)
    for word in words:
        assert word in message, message
    return message


def test_every_public_function_is_guarded() -> None:
    for name in PUBLIC:
        function = getattr(fittsbench, name)
        assert inspect.isfunction(function) and hasattr(function, "__wrapped__"), name
    assert hasattr(fittsbench.Result.trajectories, "__wrapped__")


def test_bad_arguments_of_run_and_load_scenario(tmp_path) -> None:
    sc = small_scenario_dict()
    _raises(
        fittsbench.ScenarioError,
        lambda: fittsbench.run(sc, out=tmp_path / "a", seed=-1),
        "seed",
        "-1",
        "valid: an integer from 0",
    )
    _raises(
        fittsbench.ScenarioError,
        lambda: fittsbench.run(sc, out=tmp_path / "a", seed="7"),
        "seed",
        "'7'",
        "not an integer",
    )
    _raises(
        fittsbench.ScenarioError,
        lambda: fittsbench.run(sc, out=tmp_path / "a", jobs=0),
        "jobs",
        "0",
        "1 to 1,024",
    )
    _raises(
        fittsbench.ScenarioError,
        lambda: fittsbench.run(sc, out=tmp_path / "a", jobs=1.5),
        "jobs",
        "1.5",
    )
    _raises(fittsbench.ResultsError, lambda: fittsbench.run(sc, out=5), "out", "5", "valid:")
    _raises(
        fittsbench.ScenarioError,
        lambda: fittsbench.run({**sc, "task": 5}, out=tmp_path / "b"),
        "task",
        "got 5",
    )
    _raises(fittsbench.ScenarioError, lambda: fittsbench.load_scenario(5), "scenario", "valid:")
    _raises(
        fittsbench.ScenarioError,
        lambda: fittsbench.load_scenario(tmp_path / "no.yaml"),
        "no.yaml",
        "shipped scenarios",
    )
    _raises(fittsbench.ScenarioError, lambda: fittsbench.load_scenario("a\x00b"), "null byte")
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_bad_folders_for_load_compare_and_trajectories(tmp_path, folder) -> None:
    _raises(fittsbench.ResultsError, lambda: fittsbench.load(tmp_path / "none"), "none")
    _raises(fittsbench.ResultsError, lambda: fittsbench.load(None), "result_dir", "None")
    _raises(fittsbench.ResultsError, lambda: fittsbench.compare([tmp_path / "none"]), "none")
    _raises(fittsbench.ResultsError, lambda: fittsbench.compare(7), "dirs", "valid:")
    # one path is one folder, not the characters of its name
    assert set(fittsbench.compare(str(folder))["arbiter"]) == {"linear_blend"}
    result = fittsbench.load(folder)
    _raises(fittsbench.ResultsError, lambda: result.trajectories(trials=["a"]), "trials", "'a'")
    _raises(fittsbench.ResultsError, lambda: result.trajectories(trials=5), "trials", "valid:")
    bare = fittsbench.Result(tmp_path, result.manifest, result.reaches, result.trials, {})
    _raises(fittsbench.ResultsError, bare.trajectories, "trajectories.parquet", "missing")


def test_empty_nan_and_impossible_tables_for_score(tmp_path, folder) -> None:
    reaches = fittsbench.load(folder).reaches
    out = tmp_path / "s"
    _raises(
        fittsbench.DataError,
        lambda: fittsbench.score(pd.DataFrame(), out=out),
        "empty DataFrame",
        "valid:",
    )
    _raises(
        fittsbench.DataError, lambda: fittsbench.score(reaches.iloc[:0], out=out), "empty DataFrame"
    )
    for bad, words in (
        # the API reads a DataFrame as a file is read: its check of the column names the cell
        (np.nan, "finite"),
        (np.inf, "finite"),
        (-1.0, "positive"),
    ):
        _raises(
            fittsbench.DataError,
            lambda b=bad: fittsbench.score(reaches.assign(mt_s=b), out=out),
            "mt_s",
            *words.split("|"),
        )
    one_inf = reaches.copy()
    one_inf.loc[one_inf.index[-1], "mt_s"] = np.inf
    _raises(fittsbench.DataError, lambda: fittsbench.score(one_inf, out=out), "mt_s", "inf")
    _raises(fittsbench.DataError, lambda: fittsbench.score(reaches, out=None), "out", "None")
    _raises(fittsbench.DataError, lambda: fittsbench.score(5, out=out), "data", "5")
    _raises(
        fittsbench.DataError,
        lambda: fittsbench.score(reaches, out=out, measures=5),
        "measures",
        "valid:",
    )
    _raises(
        fittsbench.DataError, lambda: fittsbench.score(tmp_path / "none.csv", out=out), "none.csv"
    )
    _raises(
        fittsbench.DataError,
        lambda: fittsbench.score(tmp_path / "x.csv", out=out, column_map={"mt_s": 3}),
        "column_map",
    )
    assert not out.exists()
    # one measure given as a str is that measure, not its letters
    summary = fittsbench.score(reaches, out=tmp_path / "ok", measures="robot_lead_m")
    assert (summary.out_dir / "coefficients.json").is_file()


def test_the_guard_translates_raw_errors_and_keeps_the_cause() -> None:
    from fittsbench.config.scenario import RatesSpec

    @project_errors(fittsbench.DataError)
    def raw(kind: str):
        if kind == "key":
            return {}["mt_s"]
        if kind == "file":
            return Path("/nonexistent-folder/x.csv").read_text()
        if kind == "pydantic":
            return RatesSpec.model_validate({"control_hz": "fast"})
        if kind == "memory":
            raise MemoryError
        raise KeyboardInterrupt

    msg = _raises(fittsbench.DataError, lambda: raw("key"), "fittsbench.", "KeyError", "mt_s")
    assert "raw" in msg
    _raises(fittsbench.ResultsError, lambda: raw("file"), "x.csv", "no such file")
    _raises(fittsbench.DataError, lambda: raw("pydantic"), "control_hz", "'fast'")
    _raises(fittsbench.EnvironmentProblem, lambda: raw("memory"), "out of memory")
    with pytest.raises(KeyboardInterrupt):
        raw("interrupt")
    with pytest.raises(fittsbench.DataError) as info:
        raw("key")
    assert isinstance(info.value.__cause__, KeyError)


def test_a_table_with_more_participants_than_scoring_can_fit_is_refused(tmp_path, folder) -> None:
    """1,001 participants (the limit is 1,000 per arbiter): refused at once, not hours of
    mixed-model fitting; the real 1,000-row ceiling is time, not rows."""
    import time

    from fittsbench.core.counts import MAX_SCORED_PARTICIPANTS
    from fittsbench.runner.limits import check_costs

    reaches = fittsbench.load(folder).reaches
    n = MAX_SCORED_PARTICIPANTS + 1
    big = pd.concat([reaches.assign(participant=p) for p in range(1, n + 1)], ignore_index=True)
    t0 = time.perf_counter()
    _raises(
        fittsbench.DataError,
        lambda: fittsbench.score(big, out=tmp_path / "o"),
        "linear_blend",
        "1,001 participants",
        "limit is 1,000",
    )
    assert time.perf_counter() - t0 < 60 and not (tmp_path / "o").exists()
    sc = fittsbench.load_scenario(small_scenario_dict(human={"participants": n}))
    _raises(fittsbench.ScenarioError, lambda: check_costs(sc), "human.participants", "1,001")
