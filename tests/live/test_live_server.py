"""The live server without a browser: its token and assets, and a scripted participant speaking
the page's protocol over the WebSocket (a dropped connection, a bad questionnaire, a timing
bound no trial meets, a second participant appending to the study)."""

from __future__ import annotations

import json
import urllib.error
import urllib.request
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from fittsbench.cli import app

from .helpers import LiveServer, socket_participant, tiny_scenario, write_yaml


def _get(url: str) -> tuple[int, dict[str, str], bytes]:
    try:
        with urllib.request.urlopen(url, timeout=10) as r:
            return r.status, dict(r.headers), r.read()
    except urllib.error.HTTPError as err:
        return err.code, dict(err.headers), err.read()


OPTIONS = ["--port", "0", "--practice", "0"]


@pytest.fixture
def one_condition(tmp_path: Path) -> Path:
    data = tiny_scenario()
    data["autonomy"]["levels"] = [0.8]
    return write_yaml(tmp_path / "one.yaml", data)


@pytest.mark.slow  # long end-to-end: `.ci/run` runs it (`-m slow`)
@pytest.mark.realtime
def test_token_assets_and_a_scripted_participant(one_condition: Path, tmp_path: Path) -> None:
    out = tmp_path / "study"
    server = LiveServer(
        [str(one_condition), "-p", "4", "--out", str(out), *OPTIONS, "--max-latency-ms", "1"],
        tmp_path,
    )
    try:
        url = server.wait_url()
        base, token = url.split("/?token=")
        assert base.startswith("http://127.0.0.1:")
        status, headers, body = _get(url)
        assert status == 200 and b"/assets/live.js?token=" in body
        assert "default-src 'none'" in headers["content-security-policy"]
        assert _get(base + "/")[0] == 403
        assert _get(base + "/?token=wrong")[0] == 403
        assert _get(f"{base}/assets/live.js?token={token}")[0] == 200
        assert _get(f"{base}/assets/live.js")[0] == 403
        for name in ("index.html", "..%2f__init__.py", "server.py"):
            assert _get(f"{base}/assets/{name}?token={token}")[0] == 404
        log = socket_participant(url, drop_mid_trial=True, bad_answers_first=True, latency_ms=5.0)
        rc = server.wait()
    finally:
        server.kill()
    assert rc == 0, server.output
    # the dropped connection abandoned the trial, which ran again
    assert len(log["trials"]) == 2 and len(log["ends"]) == 1, log
    assert "abandoned" in server.output
    assert log["errors"] and "unanswered item(s) ['tlx_mental']" in log["errors"][0]
    trials = pd.read_csv(out / "trials.csv")
    assert trials["participant"].tolist() == [4] and trials["status"].tolist() == ["ok"]
    assert trials["trial"].tolist() == [3]  # (participant - 1) x 1 condition
    reaches = pd.read_csv(out / "reaches.csv")
    assert set(reaches["human_model"]) == {"person"} and len(reaches) == 4
    answers = pd.read_csv(out / "questionnaires.csv")
    assert len(answers) == 1 and answers["tlx_ave"].iloc[0] == 1.0
    # a bound of 1 ms no real latency meets (the script reports 5 ms): the trial is marked
    timing = pd.read_csv(out / "timing.csv")
    assert not timing["timing_ok"].iloc[0]
    assert "latency p95 5.0 ms > 1 ms" in timing["timing_problem"].iloc[0]
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "## Live session timing" in report and "outside the bound" in report
    assert "missed deadlines:" in report
    steps = pd.read_parquet(out / "timing" / "trial-000003.steps.parquet")
    assert len(steps) == timing["steps"].iloc[0] and steps["age_ms"].notna().mean() > 0.9
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["kind"] == "live" and manifest["status"] == "complete"
    assert manifest["live"]["participants"] == [4]

    # starting participant 4 again is refused; resuming a finished one does nothing
    runner = CliRunner()
    again = runner.invoke(app, ["live", "-p", "4", "--out", str(out), "--port", "0"])
    assert again.exit_code == 2 and "has already started" in again.output
    done = runner.invoke(app, ["live", "-p", "4", "--out", str(out), "--port", "0", "--resume"])
    assert done.exit_code == 0 and "finished every step already" in done.output
    other = runner.invoke(app, ["live", "-p", "9", "--out", str(out), "--port", "0", "--resume"])
    assert other.exit_code == 2 and "nothing to resume" in other.output

    # killed before the questions were answered: resuming starts at the questions
    (out / "questionnaires" / "trial-000003.json").unlink()
    server = LiveServer(["-p", "4", "--out", str(out), "--resume", *OPTIONS], tmp_path)
    try:
        log = socket_participant(server.wait_url())
        assert server.wait() == 0, server.output
    finally:
        server.kill()
    assert log["screens"] == ["questionnaire", "saving", "done"] and not log["trials"]
    assert len(pd.read_csv(out / "questionnaires.csv")) == 1

    # a second participant appends to the folder (its scenario from the folder)
    server = LiveServer(["-p", "5", "--out", str(out), "--port", "0", "--practice", "0"], tmp_path)
    try:
        socket_participant(server.wait_url())
        assert server.wait() == 0, server.output
    finally:
        server.kill()
    trials = pd.read_csv(out / "trials.csv")
    assert trials["participant"].tolist() == [4, 5] and trials["trial"].tolist() == [3, 4]
    assert set(pd.read_csv(out / "questionnaires.csv")["participant"]) == {4, 5}
    scored = runner.invoke(
        app, ["score", str(out), "--out", str(tmp_path / "scored"), "--measure", "tlx_ave"]
    )
    assert scored.exit_code == 0, scored.output
    means = pd.read_csv(tmp_path / "scored" / "means.csv")
    assert sorted(means["participant"]) == [4, 5] and "tlx_ave" in means.columns


def test_another_scenario_is_refused(one_condition: Path, tmp_path: Path) -> None:
    out = tmp_path / "study"
    out.mkdir()
    (out / "something.txt").write_text("not a study")
    result = CliRunner().invoke(app, ["live", str(one_condition), "-p", "1", "--out", str(out)])
    assert result.exit_code == 2 and "holds no live study" in result.output


@pytest.mark.slow
@pytest.mark.realtime
def test_consent_then_a_failed_trial_runs_again_once(tmp_path: Path) -> None:
    data = tiny_scenario(trial_timeout_s=2)
    data["autonomy"]["levels"] = [0.0]
    data["live"] = {
        "repeat_failed": 1,
        "consent": "I agree to take part.\n\nI may stop at any time.",
        "instructions": "Chase the green target.",
    }
    scenario = write_yaml(tmp_path / "one.yaml", data)
    out = tmp_path / "study"
    server = LiveServer([str(scenario), "-p", "1", "--out", str(out), *OPTIONS], tmp_path)
    try:
        log = socket_participant(server.wait_url(), still=True)
        rc = server.wait()
    finally:
        server.kill()
    assert log["consent"] == [data["live"]["consent"]] and log["screens"][0] == "consent"
    # the measured trial timed out, ran once more, timed out again: recorded as failed
    assert [e["status"] for e in log["ends"]] == ["failed", "failed"], log["ends"]
    assert rc == 3, server.output  # a failed trial
    assert "runs again (attempt 2" in server.output and "recorded as failed" in server.output
    kept = sorted(p.name for p in (out / "attempts").iterdir())
    assert "trial-000000.attempt-1.json" in kept and "trial-000000.attempt-1.timing.json" in kept
    assert "trial-000000.attempt-1.reaches.parquet" in kept
    trials = pd.read_csv(out / "trials.csv")
    assert trials["status"].tolist() == ["failed"] and "timeout" in trials["reason"].iloc[0]
    assert len(pd.read_csv(out / "questionnaires.csv")) == 1  # asked all the same
    people = pd.read_csv(out / "participants.csv")
    assert isinstance(people["consented"].iloc[0], str) and people["consented"].iloc[0]
