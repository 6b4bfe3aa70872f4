"""Live sessions in a real browser: headless Chromium opens the page the server prints, a
scripted participant drives the pointer (or a scripted gamepad) to each active target, answers
the questionnaires, and the study folder that results scores and compares like a simulated run.

The page keeps its Content-Security-Policy here (no script evaluated from strings), so the
tests check that it works under it. Set ``FITTSBENCH_DOC_IMAGES=1`` to refresh the screenshot
in ``docs/images/``.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from fittsbench.cli import app
from fittsbench.config.scenario import load_scenario
from fittsbench.runner.executor import ExecutorOptions
from fittsbench.scored_run import run_scenario

from ..conftest import REPO
from .helpers import (
    GAMEPAD_INIT,
    Gamepad,
    LiveServer,
    Pointer,
    browser,
    run_protocol,
    tiny_scenario,
    view,
    wait_screen,
    write_yaml,
)

runner = CliRunner()
PAD_OPTIONS = "--port 0 --practice 0 --device gamepad --stick position".split()
DOC_IMAGE = REPO / "docs" / "images" / "live-page.png"


def _page(b, url: str, init: str | None = None):
    page = b.new_page(viewport={"width": 1280, "height": 800})
    requests: list[str] = []
    page.on("request", lambda r: requests.append(r.url))
    if init:
        page.add_init_script(init)
    page.goto(url)
    return page, requests


def _only_own(requests: list[str], url: str) -> None:
    origin = url.split("/?")[0]
    foreign = [r for r in requests if not (r.startswith(origin) or r.startswith("data:"))]
    assert not foreign, foreign


@pytest.mark.slow  # long end-to-end: `.ci/run` runs it (`-m slow`)
@pytest.mark.realtime
def test_a_pointer_participant_completes_a_study(tmp_path: Path) -> None:
    scenario = write_yaml(tmp_path / "tiny.yaml", tiny_scenario())
    out = tmp_path / "study"
    server = LiveServer(
        [str(scenario), "-p", "1", "--out", str(out), "--port", "0", "--practice", "1"], tmp_path
    )
    try:
        url = server.wait_url()
        with browser() as b:
            page, requests = _page(b, url)
            assert wait_screen(page, ("pause",)) == "pause"
            assert "Press" in page.inner_text("#panel")
            shots = {s: tmp_path / f"live-{s}.png" for s in ("pause", "questionnaire")}
            trials = run_protocol(page, Pointer(page), screens=shots)
            assert view(page)["screen"] == "done"
            # the tables and the report are there when the page says thank you
            written = {n: (out / n).is_file() for n in ("trials.csv", "reaches.csv", "report.md")}
            _only_own(requests, url)
        rc = server.wait()
    finally:
        server.kill()
    assert rc == 0, server.output
    assert all(written.values()), written
    assert trials == 4  # 2 conditions x (1 practice + 1 measured)
    if os.environ.get("FITTSBENCH_DOC_IMAGES"):
        for path in shots.values():
            shutil.copyfile(path, DOC_IMAGE.parent / path.name)
    trials_csv = pd.read_csv(out / "trials.csv")
    assert trials_csv["status"].tolist() == ["ok", "ok"]
    reaches = pd.read_csv(out / "reaches.csv")
    assert len(reaches) == 8 and set(reaches["participant"]) == {1}
    assert sorted(reaches["gamma"].unique()) == [0.0, 0.8]
    practice = pd.read_csv(out / "practice" / "trials.csv")
    assert practice["trial"].tolist() == [1, 101] and (practice["status"] == "ok").all()
    timing = pd.read_csv(out / "timing.csv")
    assert (timing["latency_n"] > 10).all() and (timing["latency_p50_ms"] > 0).all()
    assert (timing["latency_p95_ms"] < 1000).all() and (timing["steps"] > 100).all()
    people = pd.read_csv(out / "participants.csv")
    assert people["status"].tolist() == ["complete"]
    assert people["pointer"].iloc[0] in ("raw", "os")  # pointer lock engaged
    assert timing["pointer"].isin(["raw", "os"]).all()
    answers = pd.read_csv(out / "questionnaires.csv")
    assert len(answers) == 2 and answers["tlx_ave"].nunique() == 2
    report = (out / "report.md").read_text(encoding="utf-8")
    for words in ("## Live session timing", "input-to-display latency", "missed deadlines"):
        assert words in report
    # --resume of a finished participant rebuilds the tables and the report
    for name in ("trials.csv", "reaches.csv", "report.md", "timing.csv"):
        (out / name).unlink()
    rebuilt = runner.invoke(app, ["live", "--resume", "-p", "1", "--out", str(out)])
    assert rebuilt.exit_code == 0, rebuilt.output
    assert "finished every step already" in rebuilt.output
    assert pd.read_csv(out / "reaches.csv").equals(reaches)
    assert "## Live session timing" in (out / "report.md").read_text(encoding="utf-8")

    scored = runner.invoke(
        app,
        ["score", str(out), "--out", str(tmp_path / "scored"), "-m", "tlx_ave", "-m", "per_auto"],
    )
    assert scored.exit_code == 0, scored.output
    means = pd.read_csv(tmp_path / "scored" / "means.csv")
    assert {"tlx_ave", "per_auto"} <= set(means.columns) and means["tlx_ave"].notna().all()

    sim = tmp_path / "simulated"
    run_scenario(load_scenario(scenario), sim, ExecutorOptions(jobs=1), progress=False)
    compared = runner.invoke(app, ["compare", str(out), str(sim), "--format", "csv"])
    assert compared.exit_code == 0, compared.output
    assert "study" in compared.output and "simulated" in compared.output


@pytest.mark.slow  # long end-to-end: `.ci/run` runs it (`-m slow`)
@pytest.mark.realtime
def test_a_scripted_gamepad_does_a_trial(tmp_path: Path) -> None:
    data = tiny_scenario(n_targets=9, step=5)
    data["autonomy"]["levels"] = [0.4]
    data["task"]["rings"] = [{"radius_m": 0.12, "width_m": 0.02, "reference_duration_s": 1.3}]
    scenario = write_yaml(tmp_path / "pad.yaml", data)
    out = tmp_path / "study"
    shot = tmp_path / "live-page.png"
    server = LiveServer(
        [str(scenario), "-p", "2", "--out", str(out), *PAD_OPTIONS],
        tmp_path,
    )
    try:
        url = server.wait_url()
        with browser() as b:
            page, requests = _page(b, url, GAMEPAD_INIT)
            wait_screen(page, ("pause",))
            page.wait_for_function("() => document.body.innerText.includes('Scripted gamepad')")
            trials = run_protocol(page, Gamepad(page), shot=shot)
            _only_own(requests, url)
            # the 3-D mouse's HID reports: translation (report 1), buttons (report 3)
            parsed = page.evaluate(
                """() => {
                  const t = new DataView(new Int16Array([175, -350, 35]).buffer);
                  const b = new DataView(new Uint8Array([1]).buffer);
                  return [fittsLive.parseSpaceMouse(1, t), fittsLive.parseSpaceMouse(3, b),
                          fittsLive.parseSpaceMouse(2, t)];
                }"""
            )
        rc = server.wait()
    finally:
        server.kill()
    assert rc == 0, server.output
    assert trials == 1 and shot.is_file()
    assert parsed == [{"x": 0.5, "y": 1.0, "z": 0.1}, {"buttons": 1}, None]  # away = up
    reaches = pd.read_csv(out / "reaches.csv")
    assert len(reaches) == 8 and reaches["gamma"].eq(0.4).all()
    people = pd.read_csv(out / "participants.csv")
    assert people["device"].iloc[0] == "gamepad" and "Scripted gamepad" in people["gamepad"].iloc[0]
    assert "full deflection" in people["gain_text"].iloc[0]
    if os.environ.get("FITTSBENCH_DOC_IMAGES"):
        shutil.copyfile(shot, DOC_IMAGE)


@pytest.mark.slow  # long end-to-end: `.ci/run` runs it (`-m slow`)
@pytest.mark.realtime
def test_a_killed_server_resumes_the_participant(tmp_path: Path) -> None:
    scenario = write_yaml(tmp_path / "tiny.yaml", tiny_scenario())
    out = tmp_path / "study"
    args = [str(scenario), "-p", "2", "--out", str(out), "--port", "0", "--practice", "1"]
    server = LiveServer(args, tmp_path)
    try:
        url = server.wait_url()
        with browser() as b:
            page, _ = _page(b, url)
            pointer = Pointer(page)
            # condition 1 (practice, measured, questions) and condition 2's practice, then the
            # server dies in the middle of condition 2's measured trial
            run_protocol(page, pointer, stop_after=4)
            assert view(page)["screen"] == "trial"
            server.kill()
            wait_screen(page, ("lost",))
            manifest = json.loads((out / "manifest.json").read_text())
            assert manifest["status"] == "running"
            server = LiveServer([*args, "--resume"], tmp_path)
            url = server.wait_url()
            page.goto(url)
            assert wait_screen(page, ("pause",)) == "pause"
            assert "measured trial" in page.inner_text("#panel")  # its practice is not repeated
            trials = run_protocol(page, pointer)
        rc = server.wait()
    finally:
        server.kill()
    assert rc == 0, server.output
    assert "4 of 6 steps already done" in server.output
    assert trials == 1
    t = pd.read_csv(out / "trials.csv")
    assert t["trial"].tolist() == [2, 3] and (t["status"] == "ok").all()
    assert len(pd.read_csv(out / "questionnaires.csv")) == 2
    assert pd.read_csv(out / "practice" / "trials.csv")["trial"].tolist() == [201, 301]
    record = json.loads((out / "participants" / "participant-0002.json").read_text())
    assert record["status"] == "complete"
    assert json.loads((out / "manifest.json").read_text())["status"] == "complete"


@pytest.mark.slow
@pytest.mark.realtime
def test_a_participant_completes_a_small_quick_study(tmp_path: Path) -> None:
    """The shipped quick scenario (two rings, three autonomy levels), five targets a ring."""
    import yaml

    data = yaml.safe_load((REPO / "scenarios" / "quick.yaml").read_text(encoding="utf-8"))
    data["task"].update({"n_targets": 5, "step": 2})
    scenario = write_yaml(tmp_path / "quick-small.yaml", data)
    out = tmp_path / "live-quick"
    server = LiveServer(
        [str(scenario), "-p", "1", "--out", str(out), "--port", "0", "--practice", "0"], tmp_path
    )
    try:
        url = server.wait_url()
        with browser() as b:
            page, requests = _page(b, url)
            trials = run_protocol(page, Pointer(page))
            _only_own(requests, url)
        rc = server.wait(300)
    finally:
        server.kill()
    assert rc == 0, server.output
    assert trials == 6
    assert len(pd.read_csv(out / "trials.csv")) == 6
    scored = runner.invoke(
        app, ["score", str(out), "--out", str(tmp_path / "scored"), "-m", "tlx_ave"]
    )
    assert scored.exit_code == 0, scored.output
    sim = tmp_path / "simulated"
    run_scenario(load_scenario(scenario), sim, ExecutorOptions(jobs=1), progress=False)
    compared = runner.invoke(app, ["compare", str(out), str(sim)])
    assert compared.exit_code == 0, compared.output
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "## Live session timing" in report
