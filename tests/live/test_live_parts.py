"""The live session's parts without a browser: questionnaires, the protocol, timing, the live
operator in the trial loop, per-condition measures, the device options and the port check."""

from __future__ import annotations

import math
import re
import socket
import threading
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from fittsbench.analysis.scoring.conditions import merge_condition_columns
from fittsbench.cli import app
from fittsbench.config.scenario import parse_scenario
from fittsbench.core.errors import DataError
from fittsbench.core.schema import TrialStatus
from fittsbench.live.arm_view import ArmView
from fittsbench.live.operator import InputChannel, LiveOperator, TrialAborted
from fittsbench.live.protocol import PRACTICE_SLOTS, conditions, remaining, steps
from fittsbench.live.questionnaires import (
    DERIVED,
    ITEM_COLUMNS,
    AnswerError,
    check_answers,
    definition,
)
from fittsbench.live.samples import MARGIN_S, MAX_DELAY_S, SampleTrack
from fittsbench.live.server import DeviceSetup, LiveError, bind_socket
from fittsbench.live.timing import Bound, StepLog, summarize
from fittsbench.plugin import HumanModel, Observation
from fittsbench.runner.executor import expand_trials, preflight, trial_rng, williams_square
from fittsbench.sim.trial import run_trial

from .helpers import MachineProbe, tiny_scenario, write_yaml

# --- questionnaires ----------------------------------------------------------------------------


def test_questionnaire_columns_are_the_studys() -> None:
    assert ITEM_COLUMNS[:6] == (
        "tlx_mental",
        "tlx_physical",
        "tlx_hurried",
        "tlx_successful",
        "tlx_hard",
        "tlx_insecure",
    )
    assert {c for c in ITEM_COLUMNS if c.startswith("mdmt_")} == {
        f"mdmt_{k}"
        for k in (
            "reliable",
            "capable",
            "predictable",
            "skilled",
            "counton",
            "competent",
            "consistent",
            "meticulous",
        )
    }
    assert {"per_auto", "single_trust"} <= set(ITEM_COLUMNS)
    shown = [i["column"] for s in definition() for i in s["items"]]
    assert tuple(shown) == ITEM_COLUMNS


def test_answers_give_the_studys_means() -> None:
    raw = {c: 1 + i % 7 for i, c in enumerate(ITEM_COLUMNS)}
    out = check_answers(raw)
    tlx = [raw[c] for c in ITEM_COLUMNS if c.startswith("tlx_")]
    assert out["tlx_ave"] == pytest.approx(sum(tlx) / 6)
    reliable = ("mdmt_reliable", "mdmt_predictable", "mdmt_counton", "mdmt_consistent")
    assert out["mdmt_reliable_ave"] == pytest.approx(sum(raw[c] for c in reliable) / 4)
    assert set(out) == {*ITEM_COLUMNS, *DERIVED}


@pytest.mark.parametrize(
    ("change", "says"),
    [
        ({"tlx_mental": None}, "unanswered item(s) ['tlx_mental']"),
        ({"tlx_mental": 22}, "tlx_mental: 22 is not a whole number in 1..21"),
        ({"per_auto": 2.5}, "per_auto: 2.5"),
        ({"per_auto": True}, "per_auto: True"),
        ({"bogus": 3}, "unknown item(s) ['bogus']"),
    ],
)
def test_bad_answers_are_named(change: dict, says: str) -> None:
    raw: dict = {c: 2 for c in ITEM_COLUMNS}
    for k, v in change.items():
        if v is None:
            raw.pop(k)
        else:
            raw[k] = v
    with pytest.raises(AnswerError, match=re.escape(says)):
        check_answers(raw)


# --- protocol ----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def tiny():
    return parse_scenario(tiny_scenario(), base_dir=".")


def test_conditions_follow_the_simulated_runs_latin_square(tiny) -> None:
    labels = ["R0.06-W0.02"]
    square = williams_square(2)
    for p in (1, 2, 3, 7):  # beyond the scenario's two synthetic participants too
        conds = conditions(tiny, p, labels)
        assert [c.spec.gamma_index for c in conds] == square[(p - 1) % len(square)]
        assert [c.spec.trial for c in conds] == [(p - 1) * 2, (p - 1) * 2 + 1]
        assert all(c.spec.params == () and c.spec.participant == p for c in conds)
    simulated = [s for s in expand_trials(tiny) if s.participant == 2]
    live = conditions(tiny, 2, labels)
    assert [(s.ring_index, s.gamma_index, s.order) for s in simulated] == [
        (c.spec.ring_index, c.spec.gamma_index, c.spec.order) for c in live
    ]


def test_resume_skips_what_is_done(tiny) -> None:
    conds = conditions(tiny, 1, ["R"])
    plan = steps(conds, practice=2)
    assert [s.kind for s in plan] == ["practice", "practice", "trial", "questionnaire"] * 2
    first, second = conds[0].spec.trial, conds[1].spec.trial
    assert plan[1].spec.trial == PRACTICE_SLOTS * first + 2
    # condition 1 measured but not answered; one practice of condition 2 done
    left = remaining(
        plan, {first}, {PRACTICE_SLOTS * first + 1, PRACTICE_SLOTS * second + 1}, set()
    )
    assert [(s.kind, s.condition.position, s.practice) for s in left] == [
        ("questionnaire", 0, 0),
        ("practice", 1, 2),
        ("trial", 1, 0),
        ("questionnaire", 1, 0),
    ]
    assert remaining(plan, {first, second}, set(), {first, second}) == []


# --- timing ------------------------------------------------------------------------------------


def _log(late_ms: list[float], age_ms: float = 5.0) -> StepLog:
    log = StepLog(len(late_ms))
    log.late_s[:] = np.array(late_ms) / 1e3
    log.age_s[:] = age_ms / 1e3
    log.n = len(late_ms)
    return log


def test_timing_within_the_bound() -> None:
    out = summarize(_log([0.1] * 1000), [20.0] * 50, 500.0, Bound())
    assert out["timing_ok"] and out["missed_deadlines"] == 0 and out["timing_problem"] == ""
    assert out["latency_p95_ms"] == pytest.approx(20.0)


def test_timing_outside_the_bound_says_why() -> None:
    late = [0.1] * 980 + [3.0] * 20  # 2 % of the steps later than one period (2 ms)
    out = summarize(_log(late, age_ms=150.0), [120.0] * 10, 500.0, Bound(max_latency_ms=100))
    assert not out["timing_ok"] and out["missed_deadlines"] == 20
    for words in ("20 of 1000 steps", "sample age p95 150.0 ms", "latency p95 120.0 ms"):
        assert words in out["timing_problem"]
    stalled = _log([0.1] * 10)
    stalled.stalls, stalled.stalled_s = 1, 0.25
    out = summarize(stalled, [], 500.0, Bound())
    assert "1 stall(s) of 250 ms" in out["timing_problem"]
    assert "no input-to-display latency was measured" in out["timing_problem"]


# --- the live operator -------------------------------------------------------------------------


def test_live_operator_returns_the_latest_sample_on_the_wall_clock(tiny) -> None:
    frames: list[str] = []
    channel = InputChannel(frames.append)
    op = LiveOperator(channel, trial=3, capacity=200, frame_hz=100.0)
    from fittsbench.plugin import HumanContext, InputDevice

    ctx = HumanContext(
        params={},
        targets_2d=np.zeros((3, 2)),
        order=(0, 1, 2),
        width_m=0.02,
        device=InputDevice(),
        dt_s=0.002,
        rng=np.random.default_rng(0),
        hand_start_2d=np.array([0.0, 0.02]),
    )
    op.reset(ctx)
    channel.start(3)
    obs = Observation()
    assert list(op.step(obs)) == [0.0, 0.02]  # no sample yet: the stick where it starts
    channel.put_sample(2, 1, 0.0, 0.5, 0.5)  # another trial's: ignored
    channel.put_sample(3, 5, 0.0, 0.01, -0.01)
    channel.put_sample(3, 4, 0.0, 0.9, 0.9)  # older than the latest: ignored
    t0 = time.perf_counter()
    for i in range(1, 100):
        obs.t_s = i * 0.002
        hand = op.step(obs)
    elapsed = time.perf_counter() - t0
    assert list(hand) == [0.01, -0.01]
    assert elapsed == pytest.approx(99 * 0.002, abs=0.03)  # locked to the wall clock
    assert op.log.n == 100 and op.log.seq[99] == 5 and math.isnan(op.log.age_s[0])
    assert len(frames) == 20  # every 5th step at 100 Hz
    channel.abort("the page closed")
    with pytest.raises(TrialAborted, match="page closed"):
        op.step(obs)


class _Straight(HumanModel):
    """Moves the stick straight at the active target, 0.1 mm per step (a test operator)."""

    def reset(self, ctx) -> None:
        super().reset(ctx)
        self.hand = ctx.hand_start_2d.copy()

    def step(self, obs: Observation) -> np.ndarray:
        assert self.ctx is not None
        self.hand += np.clip(obs.target_2d / self.ctx.device.scale - self.hand, -1e-4, 1e-4)
        return self.hand


def test_run_trial_takes_an_injected_operator(tiny) -> None:
    env = preflight(tiny)
    spec = replace(expand_trials(tiny)[0], params=())
    result = run_trial(env, spec, trial_rng(tiny, spec), human=_Straight())
    assert result.status == TrialStatus.OK and len(result.reaches) == 4
    assert {r.human_model for r in result.reaches} == {tiny.human.display}


def test_a_live_trial_through_the_loop_in_real_time(tiny) -> None:
    """The real trial loop with a live operator fed by a thread that steers to the target."""
    env = preflight(tiny)
    spec = replace(expand_trials(tiny)[0], params=())
    published: list[str] = []
    channel = InputChannel(published.append)
    channel.start(1)
    op = LiveOperator(channel, trial=1, capacity=20 * 500 + 2)
    stop = threading.Event()
    ring = env.rings[0]

    def feed() -> None:
        seq = 0
        while not stop.is_set():
            import json

            frame = json.loads(published[-1]) if published else {"a": ring.order[1]}
            target = ring.targets_2d[frame["a"]] / tiny.human.input_scale
            seq += 1
            t_ms = time.perf_counter() * 1e3
            channel.put_sample(1, seq, t_ms, float(target[0]), float(target[1]))
            time.sleep(0.004)

    feeder = threading.Thread(target=feed)
    feeder.start()
    try:
        with MachineProbe() as probe:
            result = run_trial(env, spec, trial_rng(tiny, spec), human=op)
            t_end = time.perf_counter()
    finally:
        stop.set()
        feeder.join()
    assert result.status == TrialStatus.OK, result.reason
    wall = t_end - op.t0  # from the first step to the trial's end
    steps_s = (op.log.n - 1) / 500.0
    assert wall >= steps_s  # never faster than the wall clock
    # a stall pauses the trial clock: the wall time is the steps' plus the stalls'
    extra = wall - steps_s - op.log.stalled_s
    if extra > 0.1 and probe.slow:
        pytest.skip(f"the trial took {extra * 1e3:.0f} ms beyond its steps; {probe.describe()}")
    assert extra < 0.1, (wall, steps_s, op.log.stalled_s, probe.describe())
    assert result.reaches[-1].t_reach_s == pytest.approx(op.log.n / 500.0, abs=0.01)
    timing = summarize(op.log, [10.0], 500.0, Bound())
    assert timing["steps"] == op.log.n and timing["age_p50_ms"] < 50


# --- per-condition measures --------------------------------------------------------------------


def test_condition_columns_join_every_movement_of_their_condition() -> None:
    reaches = pd.DataFrame(
        {
            "participant": [1, 1, 1, 2],
            "arbiter": ["a"] * 4,
            "ring": ["R1"] * 4,
            "gamma": [0.0, 0.8, 0.8, 0.0],
            "mt_s": [1.0, 2.0, 3.0, 4.0],
        }
    )
    answers = pd.DataFrame(
        {
            "participant": [1, 1],
            "arbiter": ["a", "a"],
            "ring": ["R1", "R1"],
            "gamma": [0.8000000001, 0.0],
            "tlx_ave": [7.0, 3.0],
            "note": ["x", "y"],
        }
    )
    out, added = merge_condition_columns(reaches, answers, "q")
    assert added == ["tlx_ave"]
    assert out["mt_s"].tolist() == [1.0, 2.0, 3.0, 4.0]
    assert out["tlx_ave"].tolist()[:3] == [3.0, 7.0, 7.0] and math.isnan(out["tlx_ave"].iloc[3])
    with pytest.raises(DataError, match="more than once"):
        merge_condition_columns(reaches, pd.concat([answers, answers]), "q")
    with pytest.raises(DataError, match="missing column"):
        merge_condition_columns(reaches, answers.drop(columns="ring"), "q")


# --- options and the port ----------------------------------------------------------------------


def test_device_options() -> None:
    assert DeviceSetup.make("mouse", None, None).gain == 0.05
    assert DeviceSetup.make("gamepad", "rate", None).gain == 2.0
    assert DeviceSetup.make("spacemouse", None, 0.5).stick == "position"
    for args, says in (
        (("trackball", None, None), "--device"),
        (("mouse", "rate", None), "position device"),
        (("gamepad", "speed", None), "--stick"),
        (("gamepad", None, -1.0), "--gain"),
    ):
        with pytest.raises(LiveError, match=says):
            DeviceSetup.make(*args)


def test_a_taken_port_is_a_clear_error(tmp_path: Path) -> None:
    taken = socket.socket()
    taken.bind(("127.0.0.1", 0))
    taken.listen(1)
    port = taken.getsockname()[1]
    try:
        with pytest.raises(LiveError, match=f"port {port} on 127.0.0.1 is in use"):
            bind_socket("127.0.0.1", port)
        path = write_yaml(tmp_path / "tiny.yaml", tiny_scenario())
        result = CliRunner().invoke(
            app,
            ["live", str(path), "-p", "1", "--out", str(tmp_path / "s"), "--port", str(port)],
        )
        assert result.exit_code == 2, result.output
        assert "is in use" in result.output and "--port" in result.output
        assert not (tmp_path / "s").exists()  # nothing written
    finally:
        taken.close()


# --- the input's reconstruction ----------------------------------------------------------------


def _min_jerk(t: np.ndarray, t0: float, dur: float, amp: float) -> np.ndarray:
    s = np.clip((t - t0) / dur, 0.0, 1.0)
    return amp * (10 * s**3 - 15 * s**4 + 6 * s**5)


def _replay(hz: float, transport_s: float, jitter_s: float = 0.0) -> tuple[np.ndarray, Any]:
    """A 0.6 s, 4 cm minimum-jerk movement sampled at ``hz`` on the page's clock (1000 s
    behind the server's), each sample received ``transport_s`` (+ up to ``jitter_s``) later;
    the stick reconstructed every 2 ms. Returns the reconstruction [m] and the track."""
    rng = np.random.default_rng(1)
    track = SampleTrack()
    t_page = np.arange(0.0, 3.0, 1.0 / hz)
    x = _min_jerk(t_page, 1.0, 0.6, 0.04)
    arrive = t_page + 1000.0 + transport_s + rng.uniform(0, jitter_s, len(t_page))
    out, j = [], 0
    for now in np.arange(1000.0, 1003.5, 0.002):
        while j < len(t_page) and arrive[j] <= now:
            track.put(j + 1, t_page[j] * 1e3, float(x[j]), 0.0, float(arrive[j]))
            j += 1
        got = track.at(float(now), 0.002)
        out.append(got[0] if got is not None else 0.0)
    return np.array(out), track


@pytest.mark.parametrize("hz", [30.0, 60.0])
def test_the_stick_is_interpolated_between_samples(hz: float) -> None:
    recon, track = _replay(hz, transport_s=0.004, jitter_s=0.003)
    speed = np.abs(np.diff(recon)) / 0.002
    true_peak = 0.04 / 0.6 * 1.875  # a minimum-jerk movement's peak speed
    assert speed.max() == pytest.approx(true_peak, rel=0.05)
    assert recon[-1] == pytest.approx(0.04)
    assert track.late == 0
    # the delay settled a little above one sample interval (+ the jitter)
    assert 1.0 / hz < track.delay_s < 1.0 / hz + 0.012
    jumps = np.abs(np.diff(_min_jerk(np.arange(0, 3, 1 / hz), 1.0, 0.6, 0.04)))
    assert jumps.max() / 0.002 > 5 * true_peak  # what holding the latest sample would give


def test_rest_holds_until_one_interval_before_the_next_sample() -> None:
    track = SampleTrack(initial_delay_s=0.02)
    track.put(1, 0.0, 0.0, 0.0, 10.0)
    track.put(2, 20.0, 0.0, 0.0, 10.02)
    track.put(3, 1020.0, 0.01, 0.0, 11.02)  # after 1 s without a sample
    assert track.samples[-2][:3] == (pytest.approx(1.0), 0.0, 0.0)  # rest until 1.000 s
    assert [s[4] for s in track.samples] == [1, 2, -1, 3]
    assert list(track.table(10.0)["seq"]) == [1, 2, 3]  # the stored samples: as received
    track.lag = 10.0 + 0.005
    x, _, seq, _, _ = track.at(11.0 + 0.005 + 0.01, 0.002)
    assert seq == 3 and x == pytest.approx(0.005, rel=0.05)


def test_a_sample_after_its_instant_is_counted_late() -> None:
    track = SampleTrack()
    track.put(1, 0.0, 0.0, 0.0, 5.0)
    track.at(5.0, 0.002)
    track.put(2, 10.0, 0.0, 0.0, 5.3)  # 300 ms in transit: the delay was 50
    assert track.late == 1
    # the need (300 ms) is above the largest delay: the target stops there
    assert track.target == pytest.approx(5.0 + MAX_DELAY_S + MARGIN_S)


def test_late_samples_take_a_trial_outside_the_bound() -> None:
    out = summarize(_log([0.1] * 1000), [20.0] * 50, 500.0, Bound(), samples=200, late_samples=5)
    assert not out["timing_ok"]
    assert "5 of 200 input samples arrived late" in out["timing_problem"]
    assert summarize(_log([0.1] * 1000), [20.0] * 50, 500.0, Bound(), 200, 2)["timing_ok"]


def test_the_arm_view_projects_the_models_links_onto_the_ring_plane(tiny) -> None:
    env = preflight(tiny)
    arm = ArmView(env)
    assert arm.points() == []  # nothing before the first step
    spec = replace(expand_trials(tiny)[0], params=())
    seen: list[tuple[list[list[float]], np.ndarray]] = []
    ring = env.rings[0]

    def capture(t_s: float, qpos: np.ndarray) -> None:
        arm.capture(t_s, qpos)
        if not seen:
            seen.append((arm.points(), qpos.copy()))

    result = run_trial(env, spec, trial_rng(tiny, spec), human=_Straight(), on_step=capture)
    assert result.status == TrialStatus.OK
    points, _ = seen[0]
    assert len(points) == 10  # fr3_link0..7, the hand, the TCP
    tcp = np.array([result.trajectory["tcp_y"][0], result.trajectory["tcp_z"][0]])
    origin = ring.origin[[1, 2]]
    assert np.allclose(points[-1], tcp - origin, atol=1e-3)
    assert np.allclose(points[0], ring.to_plane(np.zeros(3)), atol=0.05)  # link0 at the base
