"""Live-session test helpers: a real server in a subprocess, headless Chromium, and a crude
scripted participant (pointer or gamepad) that heads for each active target."""

from __future__ import annotations

import contextlib
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml

URL_RE = re.compile(r"open (http://\S+)")


def tiny_scenario(**task: Any) -> dict[str, Any]:
    """One ring of five targets (four movements), two autonomy levels: seconds per trial."""
    data: dict[str, Any] = {
        "name": "live-tiny",
        "seed": 5,
        "task": {
            "n_targets": 5,
            "step": 2,
            "rings": [{"radius_m": 0.06, "width_m": 0.02, "reference_duration_s": 0.8}],
            "trial_timeout_s": 20,
            **task,
        },
        "autonomy": {"levels": [0.0, 0.8]},
        "arbiters": [{"name": "linear_blend"}],
        "human": {"name": "min_jerk", "population": "min_jerk", "participants": 2},
    }
    return data


def write_yaml(path: Path, data: dict[str, Any]) -> Path:
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def chromium_path() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        found = shutil.which(name)
        if found:
            return found
    return None


@contextlib.contextmanager
def browser(debug_port: int | None = None) -> Iterator[Any]:
    """Headless Chromium through Playwright, with the system's browser (nothing downloaded);
    ``debug_port``: also open the DevTools protocol on that local port (for :class:`Replay`)."""
    exe = chromium_path()
    if exe is None:
        pytest.skip("chromium is not installed (apt-get install chromium; .ci/run installs it)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.skip("playwright is not installed (pip install '.[test]')")
    with sync_playwright() as p:
        b = p.chromium.launch(
            executable_path=exe,
            headless=True,
            args=[
                "--no-sandbox",
                "--disable-background-timer-throttling",
                "--disable-renderer-backgrounding",
                "--disable-backgrounding-occluded-windows",
                *([f"--remote-debugging-port={debug_port}"] if debug_port else []),
            ],
        )
        try:
            yield b
        finally:
            b.close()


class LiveServer:
    """``fittsbench live ...`` in a subprocess; its printed URL and output."""

    def __init__(self, args: list[str], cwd: Path) -> None:
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "fittsbench.cli", "live", *args],
            cwd=cwd,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=env,
        )
        self.lines: list[str] = []
        self._url = threading.Event()
        self.url = ""
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.append(line.rstrip("\n"))
            match = URL_RE.search(line)
            if match and not self.url:
                self.url = match.group(1)
                self._url.set()
        self._url.set()

    @property
    def output(self) -> str:
        return "\n".join(self.lines)

    def wait_url(self, timeout: float = 120.0) -> str:
        self._url.wait(timeout)
        if not self.url:
            self.kill()
            raise AssertionError(f"the server printed no URL:\n{self.output}")
        return self.url

    def wait(self, timeout: float = 120.0) -> int:
        try:
            rc = self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.kill()
            raise AssertionError(f"the server did not stop:\n{self.output}") from None
        self._reader.join(5)
        return rc

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGKILL)
            self.proc.wait(10)


def view(page: Any) -> dict[str, Any]:
    return page.evaluate("fittsLive.view()")


def wait_screen(page: Any, screens: tuple[str, ...], timeout_ms: float = 60_000) -> str:
    page.wait_for_function(
        "(s) => s.includes(fittsLive.view().screen)", arg=list(screens), timeout=timeout_ms
    )
    return view(page)["screen"]


class Pointer:
    """A crude operator with a mouse: every few milliseconds it moves the mouse by the counts
    that bring its stick toward the active target's stick position (speed-limited)."""

    def __init__(self, page: Any, max_counts: float = 40.0) -> None:
        self.page = page
        self.x, self.y = 640.0, 400.0
        self.max_counts = max_counts

    def trial(self, shot: Path | None = None, shot_after: int = 2) -> int:
        """Drive until the trial ends; returns the movements seen. ``shot``: a screenshot once
        ``shot_after`` targets were reached."""
        page = self.page
        moves, last_active = 0, None
        shoot_at = math.inf
        while True:
            v = view(page)
            if v["screen"] != "trial":
                return moves
            if v["target"] is None:
                page.wait_for_timeout(5)
                continue
            if v["active"] != last_active:
                moves += last_active is not None
                last_active = v["active"]
                if shot is not None and moves == shot_after:
                    shoot_at = time.monotonic() + 0.15  # mid-movement
            if shot is not None and time.monotonic() >= shoot_at:
                page.screenshot(path=str(shot))
                shot = None
            k = v["input_scale"]
            gain_m = v["gain"] * 1e-3
            dx = (v["target"][0] / k - v["hand"][0]) / gain_m
            dy = (v["target"][1] / k - v["hand"][1]) / gain_m
            norm = max(abs(dx), abs(dy), 1e-9)
            scale = min(1.0, self.max_counts / norm)
            self.x += dx * scale
            self.y -= dy * scale
            page.mouse.move(self.x, self.y)
            page.wait_for_timeout(8)


GAMEPAD_INIT = """
(() => {
  const buttons = () => Array.from({length: 17}, (_, i) =>
    ({pressed: i === 0 && window.__padA, touched: false, value: i === 0 && window.__padA ? 1 : 0}));
  window.__padAxes = [0, 0, 0, 0];
  window.__padA = false;
  navigator.getGamepads = () => [{
    id: "Scripted gamepad (test)", index: 0, connected: true, mapping: "standard",
    timestamp: performance.now(), axes: window.__padAxes.slice(), buttons: buttons(),
  }];
})();
"""


class Gamepad:
    """A crude operator with a gamepad in position mode: the stick points at the target."""

    def __init__(self, page: Any) -> None:
        self.page = page

    def press_a(self) -> None:
        self.page.evaluate("window.__padA = true")
        self.page.wait_for_timeout(120)
        self.page.evaluate("window.__padA = false")

    def trial(self, shot: Path | None = None, shot_after: int = 3) -> int:
        page = self.page
        moves, last_active = 0, None
        shoot_at = math.inf
        axes = [0.0, 0.0]
        while True:
            v = view(page)
            if v["screen"] != "trial":
                return moves
            if v["target"] is None:
                page.wait_for_timeout(5)
                continue
            if v["active"] != last_active:
                moves += last_active is not None
                last_active = v["active"]
                if shot is not None and moves == shot_after:
                    shoot_at = time.monotonic() + 0.15  # mid-movement
            if shot is not None and time.monotonic() >= shoot_at:
                page.screenshot(path=str(shot))
                shot = None
            reach = v["input_scale"] * v["workspace_m"]
            goal = [v["target"][0] / reach, v["target"][1] / reach]
            for j in range(2):
                axes[j] += max(-0.06, min(0.06, goal[j] - axes[j]))
            page.evaluate(f"window.__padAxes = [{axes[0]}, {-axes[1]}, 0, 0]")
            page.wait_for_timeout(10)


def answer(page: Any, offset: int = 0) -> dict[str, int]:
    """Fill the questionnaire (every slider moved) and submit it; returns the answers."""
    values = page.evaluate(
        """(offset) => {
          const out = {};
          document.querySelectorAll('#qform input[type=range]').forEach((el, i) => {
            const lo = Number(el.min), hi = Number(el.max);
            const v = lo + ((i + offset) % (hi - lo + 1));
            el.value = String(v);
            el.dispatchEvent(new Event('input', {bubbles: true}));
            out[el.name] = v;
          });
          return out;
        }""",
        offset,
    )
    page.click("#submit")
    return values


def run_protocol(
    page: Any,
    operator: Any,
    stop_after: int | None = None,
    screens: dict[str, Path] | None = None,
    **trial: Any,
) -> int:
    """Go through pause screens, trials and questionnaires until the done screen; returns
    the trials driven. ``stop_after``: return once that many trials have started (mid-trial);
    ``screens``: screen name -> PNG to take the first time it shows."""
    trials = 0
    answered = 0
    shots = dict(screens or {})
    while True:
        screen = wait_screen(page, ("pause", "questionnaire", "done"))
        if screen in shots:
            page.wait_for_timeout(100)
            page.screenshot(path=str(shots.pop(screen)))
        if screen == "done":
            return trials
        if screen == "questionnaire":
            answer(page, answered)
            answered += 1
            page.wait_for_function("() => fittsLive.view().screen !== 'questionnaire'")
            continue
        if isinstance(operator, Gamepad):
            operator.press_a()
        else:
            page.keyboard.press("Space")
        wait_screen(page, ("trial",))
        trials += 1
        if stop_after is not None and trials >= stop_after:
            page.wait_for_timeout(400)
            return trials
        operator.trial(**trial)
        trial = {}


def wait_for(predicate: Any, timeout: float = 30.0) -> None:
    t0 = time.time()
    while time.time() - t0 < timeout:
        if predicate():
            return
        time.sleep(0.1)
    raise AssertionError("timed out")


def socket_participant(
    url: str,
    *,
    drop_mid_trial: bool = False,
    bad_answers_first: bool = False,
    latency_ms: float = 5.0,
    timeout_s: float = 120.0,
    still: bool = False,
) -> dict[str, list[Any]]:
    """A participant without a browser: the page's protocol spoken over the WebSocket by a
    script that steers its stick to each active target. ``drop_mid_trial`` closes the socket
    during the first trial and reconnects; ``bad_answers_first`` submits an incomplete
    questionnaire once; ``still`` never moves the stick (every trial times out). Agrees to a
    consent screen. Returns what the server said (``screens``, ``ends``, ``errors``)."""
    import asyncio
    import json

    import websockets

    from fittsbench.live.questionnaires import ITEMS

    ws_url = url.replace("http://", "ws://").replace("/?token=", "/ws?token=")
    log: dict[str, list[Any]] = {"screens": [], "ends": [], "errors": [], "trials": []}

    async def session() -> None:
        dropped = not drop_mid_trial
        bad = bad_answers_first
        answered = 0
        while True:
            async with websockets.connect(ws_url) as ws:
                cfg: dict[str, Any] = {}
                trial: dict[str, Any] | None = None
                hand = [0.0, 0.0]
                active = 0
                seq = 0
                steps_in_trial = 0
                while True:
                    try:
                        m = json.loads(await asyncio.wait_for(ws.recv(), timeout=0.004))
                    except asyncio.TimeoutError:
                        m = None
                    if m is not None:
                        kind = m["k"]
                        if kind == "config":
                            cfg = m
                        elif kind == "screen":
                            log["screens"].append(m["screen"])
                            if m["screen"] == "pause":
                                await ws.send(json.dumps({"k": "ready"}))
                            elif m["screen"] == "consent":
                                log["consent"] = [m["text"]]
                                await ws.send(json.dumps({"k": "consent"}))
                            elif m["screen"] == "questionnaire":
                                values = {i.column: i.low + (answered % 3) for i in ITEMS}
                                if bad:
                                    values.pop("tlx_mental")
                                    bad = False
                                else:
                                    answered += 1
                                await ws.send(json.dumps({"k": "answers", "values": values}))
                            elif m["screen"] == "done":
                                return
                        elif kind == "error":
                            log["errors"].append(m["text"])
                            values = {i.column: i.low for i in ITEMS}
                            answered += 1
                            await ws.send(json.dumps({"k": "answers", "values": values}))
                        elif kind == "trial":
                            trial, hand, active = m, list(m["start_hand"]), m["order"][1]
                            steps_in_trial = 0
                            log["trials"].append(m["tr"])
                        elif kind == "f" and trial is not None and m["tr"] == trial["tr"]:
                            active = m["a"]
                            if m["s"] >= 0:
                                await ws.send(
                                    json.dumps(
                                        {"k": "lat", "tr": m["tr"], "s": m["s"], "ms": latency_ms}
                                    )
                                )
                        elif kind == "end":
                            log["ends"].append(m)
                            trial = None
                    if trial is not None:
                        steps_in_trial += 1
                        if not dropped and steps_in_trial > 40:
                            dropped = True
                            break  # close the socket mid-trial, then reconnect
                        target = trial["targets"][active]
                        k = cfg["input_scale"]
                        for j in range(2):
                            d = 0.0 if still else target[j] / k - hand[j]
                            hand[j] += max(-0.0006, min(0.0006, d))
                        seq += 1
                        sample = {
                            "k": "s",
                            "tr": trial["tr"],
                            "s": seq,
                            "t": time.perf_counter() * 1e3,
                            "x": hand[0],
                            "y": hand[1],
                        }
                        await ws.send(json.dumps(sample))
            await asyncio.sleep(0.3)

    asyncio.run(asyncio.wait_for(session(), timeout_s))
    return log


NO_POINTER_LOCK = """
HTMLCanvasElement.prototype.requestPointerLock = function () {
  return Promise.reject(new DOMException("no pointer lock in this test", "NotSupportedError"));
};
"""


def min_jerk(s: Any) -> Any:
    """The minimum-jerk profile of a movement's fraction of time ``s`` (0..1)."""
    import numpy as np

    s = np.clip(s, 0.0, 1.0)
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def free_port() -> int:
    import socket

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


class Replay:
    """A synthetic pointer path replayed through Chromium's own input pipeline
    (``Input.dispatchMouseEvent``) at ``hz``, each event dispatched at the instant it stands
    for and stamped with it, as a mouse's reports are: a minimum-jerk movement of ``move_s``
    from each target of the ring to the next, then ``dwell_s`` at rest (no events, as a mouse
    at rest sends none).

    The events go over a DevTools connection of their own (the browser opened with
    ``browser(debug_port)``), sent without waiting for each reply: a round trip takes 20-50 ms
    on a loaded machine, more than a 60 Hz event's interval. ``behind_ms`` says how late after
    its instant an event was sent at most.

    Needs the page without pointer lock (:data:`NO_POINTER_LOCK`), so the pointer's
    fractional positions reach the page unrounded.
    """

    def __init__(
        self, page: Any, hz: float, debug_port: int, move_s: float = 0.6, dwell_s: float = 0.5
    ) -> None:
        import json
        import urllib.request

        from websockets.sync.client import connect

        self.page = page
        self.hz = hz
        self.move_s, self.dwell_s, self.rest_s = move_s, dwell_s, 0.3
        self.behind_s = 0.0
        with urllib.request.urlopen(f"http://127.0.0.1:{debug_port}/json/list", timeout=10) as r:
            targets = json.load(r)
        (target,) = [t for t in targets if t.get("type") == "page" and t["url"] == page.url]
        self._connection = connect(target["webSocketDebuggerUrl"], max_size=None, open_timeout=10)
        self.ws = self._connection.__enter__()
        self._id = 0
        self._drain = threading.Thread(target=self._read, daemon=True)
        self._drain.start()

    def _read(self) -> None:
        with contextlib.suppress(Exception):
            for _ in self.ws:
                pass

    def close(self) -> None:
        self._connection.__exit__(None, None, None)

    def _move(self, x: float, y: float, t_epoch: float) -> None:
        import json

        self._id += 1
        params = {"type": "mouseMoved", "x": x, "y": y, "timestamp": t_epoch}
        self.ws.send(
            json.dumps({"id": self._id, "method": "Input.dispatchMouseEvent", "params": params})
        )

    def park(self) -> None:
        """Put the pointer at the viewport's centre (before a trial: it moves no stick), and
        wait until the page has handled it (a loaded page may still be working through the
        last trial's events, which would otherwise move the next trial's stick)."""
        self._move(640.0, 400.0, time.time())
        self.page.wait_for_function(
            "() => { const p = Array.from(fittsLive.state.lastPos.values()).pop();"
            " return p && p[0] === 640 && p[1] === 400; }",
            timeout=10_000,
        )

    def path(self, t: Any, stick_targets: Any) -> Any:
        """The stick position [m] at plan times ``t`` [s] through ``stick_targets`` (in
        visiting order)."""
        import numpy as np

        t = np.asarray(t, dtype=float)
        period = self.move_s + self.dwell_s
        j = np.clip(((t - self.rest_s) // period).astype(int), 0, len(stick_targets) - 2)
        s = (t - self.rest_s - j * period) / self.move_s
        a, b = stick_targets[j], stick_targets[j + 1]
        return a + (b - a) * min_jerk(s)[:, None]

    def trial(self) -> dict[str, Any]:
        """Replay the path of the running trial; returns the plan (``stick_targets``, the
        replay's ``duration_s``, how late it sent an event at most, ``behind_ms``) once the
        trial is over."""
        import numpy as np

        page = self.page
        self.behind_s = 0.0
        state = page.evaluate(
            "(() => { const s = fittsLive.state; return {t: s.trial, gain: s.cfg.gain,"
            " k: s.cfg.input_scale}; })()"
        )
        targets = np.asarray(state["t"]["targets"], dtype=float)
        order = state["t"]["order"]
        stick = targets[order] / state["k"]
        counts_per_m = 1.0 / (state["gain"] * 1e-3)
        duration = self.rest_s + (len(order) - 1) * (self.move_s + self.dwell_s)
        times = np.arange(0.0, duration, 1.0 / self.hz)
        hand = self.path(times, stick)
        # relative to the viewport's centre, where :meth:`park` left the pointer (an event
        # outside the viewport is lost)
        px = 640.0 + (hand[:, 0] - stick[0, 0]) * counts_per_m
        py = 400.0 - (hand[:, 1] - stick[0, 1]) * counts_per_m
        if not (0 < px.min() and px.max() < 1280 and 0 < py.min() and py.max() < 800):
            raise AssertionError("the replayed path leaves the viewport: use a larger --gain")
        t_epoch0 = time.time() + 0.05
        for i in range(1, len(times)):
            if (px[i], py[i]) == (px[i - 1], py[i - 1]):
                continue  # at rest: a mouse sends nothing
            wait = t_epoch0 + times[i] - time.time()
            if wait > 0:
                time.sleep(wait)
            self.behind_s = max(self.behind_s, -wait)
            self._move(float(px[i]), float(py[i]), float(t_epoch0 + times[i]))
        deadline = time.monotonic() + 30
        while view(page)["screen"] == "trial" and time.monotonic() < deadline:
            time.sleep(0.05)
        return {"stick_targets": stick, "duration_s": duration, "behind_ms": self.behind_s * 1e3}


class MachineProbe:
    """Measures how late this process's own 2 ms sleeps wake while a real-time test runs: a
    slow (loaded) machine delays them as much as it delays the server's loop, a broken server
    does not. ``slow`` says whether the machine itself missed the live timing bound."""

    def __init__(self, period_s: float = 0.002) -> None:
        self.period_s = period_s
        self.late: list[float] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        while not self._stop.is_set():
            t = time.perf_counter()
            time.sleep(self.period_s)
            self.late.append(time.perf_counter() - t - self.period_s)

    def __enter__(self) -> MachineProbe:
        self._thread.start()
        return self

    def __exit__(self, *exc: Any) -> None:
        self._stop.set()
        self._thread.join(5)

    @property
    def missed_fraction(self) -> float:
        if not self.late:
            return 0.0
        return sum(v > self.period_s for v in self.late) / len(self.late)

    @property
    def worst_ms(self) -> float:
        return max(self.late, default=0.0) * 1e3

    @property
    def slow(self) -> bool:
        """More than 1 % of the sleeps woke a period late, or one woke 10 ms late (an idle
        machine wakes a sleeper within a millisecond)."""
        from fittsbench.live.timing import MAX_MISSED_FRACTION

        return self.missed_fraction > MAX_MISSED_FRACTION or self.worst_ms > 10.0

    def describe(self) -> str:
        return (
            f"{100 * self.missed_fraction:.1f} % of this process's 2 ms sleeps woke more than "
            f"2 ms late, the worst {self.worst_ms:.0f} ms"
            + (" (the machine is slow)" if self.slow else "")
        )
