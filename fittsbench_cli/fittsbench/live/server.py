"""The live session's web app: one page, one WebSocket, the protocol it drives, the real-time
trial loop it runs.

Safe by default: the server binds 127.0.0.1 unless told otherwise, every request needs the
session's token (a fresh random one per start, in the URL printed), the WebSocket also checks
the page's origin, and only the page's own three files are served (package data, no build
step, nothing fetched from elsewhere). A second tab opened with the URL takes the session over;
the first is told so.

Messages (JSON). The page sends ``s`` (an input sample: trial, number, page time [ms], stick
position [m]), ``lat`` (the input-to-display latency of a drawn frame [ms]), ``ready`` (start
the next trial), ``answers`` (a questionnaire) and ``info`` (pointer-lock state, gamepad,
browser). The server sends ``config``, ``screen`` (pause, questionnaire, done), ``trial`` (the
ring and where the stick starts), ``f`` (a display frame: the displayed point and the active
target, with the number of the input sample behind it) and ``end``.
"""

from __future__ import annotations

import asyncio
import errno
import gc
import html
import json
import math
import os
import secrets
import socket
import sys
from collections.abc import AsyncIterator, Callable
from concurrent.futures import ThreadPoolExecutor
from contextlib import asynccontextmanager
from dataclasses import dataclass, field, replace
from datetime import datetime, timezone
from importlib import resources
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

import numpy as np

from fittsbench.config.scenario import SHIPPED_DIR, Scenario, load_scenario
from fittsbench.core.errors import FittsbenchError
from fittsbench.core.schema import TrialResult, TrialStatus
from fittsbench.live.arm_view import ArmView
from fittsbench.live.frames import FrameFlow, LatencyWatch
from fittsbench.live.messages import BadMessage, decode
from fittsbench.live.operator import InputChannel, LiveOperator, TrialAborted
from fittsbench.live.protocol import PRACTICE_SLOTS, Condition, Step, conditions, remaining, steps
from fittsbench.live.questionnaires import AnswerError, check_answers, definition
from fittsbench.live.study import Finished, Study
from fittsbench.live.timing import DEFAULT_MAX_LATENCY_MS, Bound, summarize
from fittsbench.runner.executor import population, preflight, trial_rng
from fittsbench.sim.trial import TrialEnvironment, run_trial

DEVICES = ("mouse", "gamepad", "spacemouse")
STICK_MODES = ("position", "rate")
DEFAULT_PORT = 8765
#: Default gains: mouse [mm of stick per count]; position [fraction of the stick's workspace at
#: full deflection]; rate [workspace half-widths per second at full deflection].
DEFAULT_GAINS = {"mouse": 0.05, "position": 1.0, "rate": 2.0}
#: The page's files: name -> media type.
ASSETS = {"live.js": "text/javascript; charset=utf-8", "live.css": "text/css; charset=utf-8"}
EXIT_INTERRUPTED = 130
EXIT_TRIAL_FAILED = 3


class LiveError(FittsbenchError):
    """A live session cannot start (port taken, bad option)."""


@dataclass(frozen=True)
class DeviceSetup:
    """The input device and how its reading becomes the stick position.

    Attributes:
        device: ``mouse`` (pointer, with pointer lock), ``gamepad`` (the Gamepad API's first
            analogue stick) or ``spacemouse`` (a 3Dconnexion device through WebHID).
        stick: ``position`` (deflection sets the stick position) or ``rate`` (deflection sets
            its velocity); the mouse is always a position device (its counts add up).
        gain: mouse: mm of stick per count; position: the fraction of the stick's workspace
            reached at full deflection; rate: workspace half-widths per second at full
            deflection.
    """

    device: str = "mouse"
    stick: str = "position"
    gain: float = DEFAULT_GAINS["mouse"]

    @classmethod
    def make(cls, device: str, stick: str | None, gain: float | None) -> DeviceSetup:
        if device not in DEVICES:
            raise LiveError(f"--device: {device!r} is not valid; valid: {', '.join(DEVICES)}")
        if stick is not None and stick not in STICK_MODES:
            raise LiveError(f"--stick: {stick!r} is not valid; valid: {', '.join(STICK_MODES)}")
        if device == "mouse" and stick == "rate":
            raise LiveError(
                "--stick rate: the mouse is a position device; use it with a gamepad or spacemouse"
            )
        mode = "position" if device == "mouse" else (stick or "position")
        key = "mouse" if device == "mouse" else mode
        value = DEFAULT_GAINS[key] if gain is None else float(gain)
        if not (math.isfinite(value) and value > 0):
            raise LiveError(f"--gain: {gain!r} is not valid; valid: a number > 0")
        return cls(device, mode, value)

    def text(self, scenario: Scenario) -> str:
        """The gain in words, with what it means in the ring plane."""
        scale, ws = scenario.human.input_scale, scenario.human.workspace_m
        if self.device == "mouse":
            return (
                f"1 mouse count = {self.gain:g} mm of stick = {self.gain * scale:g} mm in the "
                "ring plane"
            )
        if self.stick == "position":
            return (
                f"full deflection = {self.gain:g} x the stick workspace "
                f"({self.gain * ws * 1e3:g} mm of stick, {self.gain * ws * scale * 1e3:g} mm in "
                "the ring plane)"
            )
        return (
            f"full deflection moves the stick {self.gain:g} workspace half-widths per second "
            f"({self.gain * ws * 1e3:g} mm/s of stick, {self.gain * ws * scale * 1e3:g} mm/s in "
            "the ring plane)"
        )


@dataclass
class LiveOptions:
    """How a live session runs (everything but the scenario and the folder)."""

    participant: int
    device: DeviceSetup = field(default_factory=DeviceSetup)
    host: str = "127.0.0.1"
    port: int = DEFAULT_PORT
    practice: int = 1
    resume: bool = False
    max_latency_ms: float = DEFAULT_MAX_LATENCY_MS
    frame_hz: float = 120.0


@dataclass(frozen=True)
class LiveSummary:
    """How a live session ended."""

    out_dir: Path
    participant: int
    complete: bool
    finished: Finished
    url: str


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def _static(name: str) -> bytes:
    return (resources.files("fittsbench.live") / "static" / name).read_bytes()


SECURITY_HEADERS = {
    "Cache-Control": "no-store",
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",
    "Content-Security-Policy": (
        "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; "
        "connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'"
    ),
}


def bind_socket(host: str, port: int) -> socket.socket:
    """A listening socket on ``host:port`` (port 0: a free one).

    Raises:
        LiveError: the port is taken, or the address cannot be bound.
    """
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except socket.gaierror as err:
        raise LiveError(f"--host: cannot use {host!r}: {err.strerror}") from None
    family, kind, proto, _, addr = infos[0]
    sock = socket.socket(family, kind, proto)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind(addr)
    except OSError as err:
        sock.close()
        if err.errno == errno.EADDRINUSE:
            raise LiveError(
                f"port {port} on {host} is in use (another live session or server?); stop it, "
                "or choose another with --port N (--port 0 picks a free one)"
            ) from None
        raise LiveError(f"cannot listen on {host}:{port}: {err.strerror or err}") from None
    sock.listen(16)
    return sock


def session_url(sock: socket.socket, host: str, token: str) -> str:
    """The URL to open: the bound port, a loopback address for a wildcard host."""
    port = sock.getsockname()[1]
    shown = {"0.0.0.0": "127.0.0.1", "::": "::1", "": "127.0.0.1"}.get(host, host)
    if ":" in shown:
        shown = f"[{shown}]"
    return f"http://{shown}:{port}/?token={token}"


class Session:
    """One participant's session: the protocol's state, the page's socket, the trial thread.

    Everything here runs on the server's event loop, except :meth:`_run_blocking`, which runs in
    the session's one trial thread.
    """

    def __init__(
        self,
        study: Study,
        env: TrialEnvironment,
        conds: list[Condition],
        todo: list[Step],
        options: LiveOptions,
        token: str,
        say: Callable[[str], None],
    ) -> None:
        self.study, self.env, self.conds, self.steps = study, env, conds, todo
        self.options, self.token, self.say = options, token, say
        self.scenario = study.scenario
        self.channel = InputChannel(self._publish)
        self.bound = Bound(max_latency_ms=options.max_latency_ms)
        self.state = _screen_for(todo)
        record = study.participant_record(options.participant) or {}
        self.consented = str(record.get("consented", ""))
        if self.scenario.live.consent and self.state != "done" and not self.consented:
            self.state = "consent"  # the scenario's consent text comes first
        self.ws: Any = None
        self.loop: asyncio.AbstractEventLoop | None = None
        self.server: Any = None  # the uvicorn server (set by run_live)
        self.pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="fittsbench-trial")
        self.running = 0  # number of the trial the page drives (increments per start)
        self.page: dict[str, Any] = {}
        self.complete = not todo
        self.finished: Finished | None = None  # the study's tables, once written at the end
        self._repeats: dict[int, int] = {}  # measured trial -> times it was run again
        self.arm: ArmView | None = None  # made by the trial thread
        self.frames: FrameFlow | None = None  # made on the server's event loop
        self.latency = LatencyWatch(options.max_latency_ms, say)
        self._send_lock = asyncio.Lock()
        self._tasks: set[asyncio.Task[Any]] = set()
        self._trial_task: asyncio.Task[Any] | None = None
        self.realtime = ""  # the trial thread's scheduling policy, once a trial ran
        self.trial_pointer = ""  # the pointer lock during the last trial (mouse)

    # --- the event loop's side -------------------------------------------------------------

    @asynccontextmanager
    async def lifespan(self, app: Any) -> AsyncIterator[None]:
        self.loop = asyncio.get_running_loop()
        self._send_lock = asyncio.Lock()
        self.frames = FrameFlow(self._send_text)
        sender = asyncio.create_task(self.frames.run())
        try:
            yield
        finally:
            self.channel.abort("the server stopped")
            sender.cancel()

    def _spawn(self, coro: Any) -> asyncio.Task[Any]:
        task = asyncio.create_task(coro)
        self._tasks.add(task)
        task.add_done_callback(self._tasks.discard)
        return task

    def _publish(self, text: str) -> None:
        """A display frame from the trial thread: handed to the loop, latest wins."""
        loop = self.loop
        if loop is not None:
            loop.call_soon_threadsafe(self._set_frame, text)

    def _set_frame(self, text: str) -> None:
        if self.frames is not None:
            self.frames.publish(text)

    async def _send_text(self, text: str) -> None:
        ws = self.ws
        if ws is None:
            return
        try:
            async with self._send_lock:
                await ws.send_text(text)
        except Exception:  # the page went away; its disconnect is handled by the receiver
            pass

    async def send(self, message: dict[str, Any]) -> None:
        await self._send_text(json.dumps(message))

    async def attach(self, ws: Any) -> None:
        """A page connected: it takes the session over from any earlier tab."""
        old, self.ws = self.ws, ws
        if old is not None:
            try:
                async with self._send_lock:
                    await old.send_text(json.dumps({"k": "taken"}))
                await old.close(code=4000)
            except Exception:
                pass
        if self.state == "trial":
            self.channel.abort("the page was opened again")
        await self.send(self._config())
        if self.state != "trial":
            await self.show()

    def detach(self, ws: Any) -> None:
        if self.ws is ws:
            self.ws = None
            if self.state == "trial":
                self.channel.abort("the page closed")

    async def handle(self, message: dict[str, Any]) -> None:
        kind = message.get("k")
        if kind == "s":
            self.channel.put_sample(
                int(message.get("tr", -1)),
                int(message.get("s", -1)),
                float(message.get("t", 0.0)),
                float(message.get("x", math.nan)),
                float(message.get("y", math.nan)),
            )
        elif kind == "lat":
            trial, ms = message["tr"], float(message["ms"])
            self.channel.put_latency(trial, ms)
            if trial == self.channel.trial and self.frames is not None:
                self.frames.ack(message.get("n"))
                if ms >= 0:  # (negative: a frame drawn before any input)
                    self.latency.add(ms)
        elif kind == "ready":
            if self.state == "pause" and self.steps:
                self.state = "trial"
                self._trial_task = self._spawn(self._trial(self.steps[0]))
        elif kind == "answers":
            if self.state == "questionnaire":
                await self._answers(message.get("values"))
        elif kind == "consent":
            if self.state == "consent":
                self.consented = _now()
                self._record_participant("running")
                self.say(f"participant {self.options.participant}: consent given")
                self.state = _screen_for(self.steps)
                await self.show()
        elif kind == "info":
            info = {k: message[k] for k in ("pointer", "gamepad", "hid", "ua") if k in message}
            self.page.update({k: str(v)[:200] for k, v in info.items()})

    # --- screens ---------------------------------------------------------------------------

    def _config(self) -> dict[str, Any]:
        sc, dev = self.scenario, self.options.device
        extent = max(r.radius_m + r.width_m for r in self.env.rings) * 1.2
        return {
            "k": "config",
            "participant": self.options.participant,
            "device": dev.device,
            "stick": dev.stick,
            "gain": dev.gain,
            "gain_text": dev.text(sc),
            "workspace_m": sc.human.workspace_m,
            "input_scale": sc.human.input_scale,
            "extent_m": extent,
            "control_hz": sc.rates.control_hz,
            "scenario": sc.name,
            "questionnaire": definition(),
            "instructions": sc.live.instructions,
        }

    def _progress(self, step: Step) -> dict[str, Any]:
        n = len(self.conds)
        c = step.condition.position + 1
        if step.kind == "practice":
            what = f"practice trial {step.practice} of {self.options.practice}"
        elif step.kind == "trial":
            what = "measured trial"
        else:
            what = "questions"
        return {"condition": c, "conditions": n, "what": what, "kind": step.kind}

    async def show(self) -> None:
        if self.state in ("done", "saving"):
            await self.send({"k": "screen", "screen": self.state})
            return
        if self.state == "consent":
            text = self.scenario.live.consent
            await self.send({"k": "screen", "screen": "consent", "text": text})
            return
        step = self.steps[0]
        screen = "questionnaire" if self.state == "questionnaire" else "pause"
        first = self.running == 0  # the session's first screen: with the instructions
        await self.send(
            {"k": "screen", "screen": screen, "first": first, "progress": self._progress(step)}
        )

    async def _advance(self) -> None:
        if not self.steps:
            await self._finish()
            return
        self.state = _screen_for(self.steps)
        await self.show()

    async def _finish(self) -> None:
        """The protocol is done: the tables, scores and report are written first (the page
        says it is saving), then the page thanks the participant, then the server stops."""
        assert self.loop is not None
        self.state = "saving"
        self.complete = True
        await self.send({"k": "screen", "screen": "saving"})
        p = self.options.participant
        self.say(f"participant {p}: protocol complete; writing the tables and the report ...")
        self._record_participant("complete")
        planned = _planned(self.study, len(self.conds))
        self.finished = await self.loop.run_in_executor(
            self.pool, self.study.finalize, "complete", planned
        )
        self.say(f"participant {p}: tables and report written")
        self.state = "done"
        await self.show()
        self._spawn(self._stop_soon())

    async def _stop_soon(self) -> None:
        await asyncio.sleep(0.5)  # let the last screen reach the page
        if self.server is not None:
            self.server.should_exit = True

    async def _answers(self, values: Any) -> None:
        step = self.steps[0]
        try:
            answers = check_answers(values)
        except AnswerError as err:
            await self.send({"k": "error", "text": str(err)})
            return
        assert self.loop is not None
        await self.loop.run_in_executor(
            self.pool, self.study.write_answers, step.condition, answers
        )
        self.steps.pop(0)
        self.say(
            f"participant {self.options.participant}: condition {step.condition.position + 1} "
            f"answered (tlx_ave {answers['tlx_ave']:.1f}, mdmt_ave {answers['mdmt_ave']:.1f})"
        )
        await self._advance()

    # --- a trial ---------------------------------------------------------------------------

    async def _trial(self, step: Step) -> None:
        assert self.loop is not None
        self.running += 1
        number = self.running
        spec = step.spec
        ring = self.env.rings[spec.ring_index]
        sc = self.scenario
        start = ring.targets_2d[ring.order[0]]
        self.channel.start(number)
        if self.frames is not None:
            self.frames.start()
        what = f"practice {step.practice}" if step.kind == "practice" else "measured trial"
        self.latency.start(
            f"participant {self.options.participant}, condition {step.condition.position + 1} "
            f"({what})"
        )
        await self.send(
            {
                "k": "trial",
                "tr": number,
                "kind": step.kind,
                "targets": ring.targets_2d.tolist(),
                "order": list(ring.order),
                "width": ring.width_m,
                "start": [float(start[0]), float(start[1])],
                "start_hand": [float(v) for v in start / sc.human.input_scale],
                "timeout_s": sc.task.trial_timeout_s,
                "progress": self._progress(step),
            }
        )
        try:
            outcome = await self.loop.run_in_executor(self.pool, self._run_blocking, step, number)
        finally:
            self.channel.stop()
        if outcome is None:  # abandoned: the same step again
            self.state = "pause"
            if self.ws is not None:
                await self.show()
            return
        result, timing = outcome
        self.trial_pointer = timing["pointer"] if self.options.device.device == "mouse" else ""
        again, note = self._repeat(step, result)
        if not again:
            self.steps.pop(0)
        mts = [r.mt_s for r in result.reaches if not r.excluded]
        await self.send(
            {
                "k": "end",
                "tr": number,
                "status": result.status.value,
                "reason": result.reason,
                "movements": len(result.reaches),
                "mean_mt_s": float(np.mean(mts)) if mts else None,
                "timing_ok": bool(timing["timing_ok"]),
            }
        )
        c = step.condition
        what = f"practice {step.practice}" if step.kind == "practice" else "measured"
        mean = f"mean MT {np.mean(mts):.2f} s" if mts else "no scored movement"
        lat = timing["latency_p95_ms"]
        self.say(
            f"participant {self.options.participant}: condition {c.position + 1}/{len(self.conds)} "
            f"({c.arbiter}, {c.ring}, gamma {c.gamma:g}) {what}: {result.status.value}, "
            f"{len(result.reaches)} movements, {mean}; missed deadlines "
            f"{timing['missed_deadlines']}/{timing['steps']}, latency p95 "
            f"{lat:.1f} ms"
            + ("" if timing["timing_ok"] else f" [timing: {timing['timing_problem']}]")
            + (f"; {note}" if note else "")
        )
        self._record_participant("running")
        await self._advance()

    def _repeat(self, step: Step, result: TrialResult) -> tuple[bool, str]:
        """Whether a failed measured trial runs again (the scenario's ``live.repeat_failed``
        times, its attempt moved to ``attempts/``), and what the console says about it."""
        trial = step.condition.spec.trial
        done = self._repeats.get(trial, 0)
        if step.kind != "trial" or result.status == TrialStatus.OK:
            return False, ""
        if done >= self.scenario.live.repeat_failed:
            return False, "recorded as failed" if done else ""
        self._repeats[trial] = done + 1
        stem = self.study.set_aside(trial)
        return True, f"runs again (attempt {done + 2}; this one kept as {stem.name}.*)"

    def _run_blocking(self, step: Step, number: int) -> tuple[TrialResult, dict[str, Any]] | None:
        """The trial in real time (the trial thread); None when it was abandoned."""
        sc = self.scenario
        spec = step.spec
        capacity = int(math.ceil(sc.task.trial_timeout_s * sc.rates.control_hz)) + 2
        arm = self.arm = self.arm or ArmView(self.env)
        human = LiveOperator(self.channel, number, capacity, self.options.frame_hz, arm=arm.points)
        gc.collect()
        gc.disable()  # no collector pause inside the real-time loop
        self.realtime = self.realtime or _realtime_priority()
        try:
            result = run_trial(
                self.env, spec, trial_rng(sc, spec), human=human, on_step=arm.capture
            )
        except TrialAborted as why:
            self.say(
                f"participant {self.options.participant}: trial abandoned ({why}); it runs again"
            )
            return None
        finally:
            gc.enable()
        ch = self.channel
        timing = summarize(
            human.log,
            list(ch.latencies_ms),
            sc.rates.control_hz,
            self.bound,
            ch.samples,
            ch.track.late,
        )
        timing["samples"] = ch.samples
        timing["late_samples"] = ch.track.late
        frames = self.frames
        timing["frames_published"] = frames.published if frames is not None else 0
        timing["frames_sent"] = frames.sent if frames is not None else 0
        timing["latency_warnings"] = self.latency.warnings
        timing["pointer"] = self.page.get("pointer", "")
        timing["scheduling"] = self.realtime
        steps_table = human.log.arrays(1.0 / sc.rates.control_hz)
        samples = self.channel.track.table(human.t0)
        self.study.write_trial(
            result,
            self.env.rings,
            step.kind == "practice",
            timing,
            steps_table,
            step.condition,
            samples,
        )
        return result, timing

    # --- records ---------------------------------------------------------------------------

    def _record_participant(self, status: str) -> None:
        p = self.options.participant
        record = self.study.participant_record(p) or {"participant": p, "started": _now()}
        dev = self.options.device
        record.update(
            {
                "participant": p,
                "device": dev.device,
                "stick": dev.stick,
                "gain": dev.gain,
                "gain_text": dev.text(self.scenario),
                "practice": self.options.practice,
                "status": status,
                "pointer": self.trial_pointer or record.get("pointer", ""),
                "gamepad": self.page.get("gamepad", record.get("gamepad", "")),
                "browser": self.page.get("ua", record.get("browser", "")),
                "conditions": len(self.conds),
                "scheduling": self.realtime or record.get("scheduling", ""),
                "consented": self.consented,
            }
        )
        if status == "complete":
            record["finished"] = _now()
        sessions = list(record.get("sessions", []))
        if status in ("complete", "interrupted"):
            sessions.append({"ended": _now(), "status": status})
        record["sessions"] = sessions
        self.study.write_participant(p, record)


def _screen_for(todo: list[Step]) -> str:
    """The screen the next step starts on: a pause before a trial, or the questions."""
    if not todo:
        return "done"
    return "questionnaire" if todo[0].kind == "questionnaire" else "pause"


def _realtime_priority() -> str:
    """Ask the OS to schedule the calling (trial) thread first (SCHED_FIFO), where allowed (root,
    CAP_SYS_NICE or an rtprio limit); the thread sleeps between steps, so it never starves the
    machine. Returns the policy in force: ``fifo`` or ``normal``."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(10))  # type: ignore[attr-defined]
    except (AttributeError, OSError):
        return "normal"
    return "fifo"


def build_app(session: Session) -> Any:
    """The Starlette app of a session."""
    from starlette.applications import Starlette
    from starlette.requests import Request
    from starlette.responses import HTMLResponse, PlainTextResponse, Response
    from starlette.routing import Route, WebSocketRoute
    from starlette.websockets import WebSocket, WebSocketDisconnect

    token = session.token
    index = _static("index.html").decode("utf-8")

    def token_ok(value: str | None) -> bool:
        return value is not None and secrets.compare_digest(value.encode(), token.encode())

    forbidden = PlainTextResponse(
        "forbidden: open the URL `fittsbench live` printed (it carries the session's token)\n",
        status_code=403,
    )

    async def page(request: Request) -> Response:
        if not token_ok(request.query_params.get("token")):
            return forbidden
        return HTMLResponse(
            index.replace("__TOKEN__", html.escape(token)), headers=SECURITY_HEADERS
        )

    async def asset(request: Request) -> Response:
        name = request.path_params["name"]
        if name not in ASSETS:
            return PlainTextResponse("not found\n", status_code=404)
        if not token_ok(request.query_params.get("token")):
            return forbidden
        return Response(_static(name), media_type=ASSETS[name], headers=SECURITY_HEADERS)

    async def ws_endpoint(websocket: WebSocket) -> None:
        origin = websocket.headers.get("origin")
        host = websocket.headers.get("host", "")
        if not token_ok(websocket.query_params.get("token")) or (
            origin is not None and urlsplit(origin).netloc != host
        ):
            await websocket.close(code=1008)
            return
        await websocket.accept()
        await session.attach(websocket)
        try:
            while True:
                frame = await websocket.receive()
                if frame["type"] == "websocket.disconnect":
                    break
                try:
                    message = decode(frame)
                except BadMessage as bad:
                    session.say(f"closed the page's connection: {bad.reason}")
                    session.detach(websocket)
                    await websocket.close(code=bad.code, reason=bad.reason[:120])
                    break
                await session.handle(message)
        except WebSocketDisconnect:
            pass
        finally:
            session.detach(websocket)

    routes = [
        Route("/", page),
        Route("/assets/{name}", asset),
        WebSocketRoute("/ws", ws_endpoint),
    ]
    return Starlette(routes=routes, lifespan=session.lifespan)


def _warm_up(env: TrialEnvironment, scenario: Scenario, spec: Any) -> None:
    """One synthetic trial at full speed, so compiled kernels and caches are loaded before the
    first real-time step (nothing is written)."""
    people = population(scenario)
    params = tuple(sorted(people[0].items()))
    run_trial(env, replace(spec, params=params), trial_rng(scenario, spec))


def run_live(
    scenario: Scenario | None,
    out_dir: Path,
    options: LiveOptions,
    say: Callable[[str], None] = print,
) -> LiveSummary:
    """Run one participant's live session into the study folder ``out_dir``.

    Args:
        scenario: the scenario (None: the folder's, for ``--resume`` or a further
            participant; the study replica for a new folder).
        out_dir: the study folder (new, or one whose live study runs this scenario).
        options: participant, device, address, practice, resume, timing bound.
        say: prints a line for the experimenter (the URL, progress).

    Raises:
        LiveError, ResultsError, ScenarioError: before the server starts, for anything that
            cannot run; KeyboardInterrupt after saving the finished trials.
    """
    _check_options(options)
    folder_scenario = Study.scenario_of(out_dir)
    if scenario is None:
        scenario = folder_scenario or load_scenario(SHIPPED_DIR / "pan2025.yaml")
    study = Study.open(out_dir, scenario, options.participant, options.resume)
    sock = bind_socket(options.host, options.port)  # a taken port fails before the slow part
    try:
        env = preflight(study.live)
        conds = conditions(study.scenario, options.participant, [r.label for r in env.rings])
    except BaseException:
        sock.close()
        raise
    plan = steps(conds, options.practice)
    todo = remaining(plan, study.trials_done(), study.practice_done(), study.answered())
    if not todo:
        sock.close()
        finished = study.finalize("complete", _planned(study, len(conds)))
        say(f"participant {options.participant} has finished every step already")
        return LiveSummary(out_dir, options.participant, True, finished, "")
    token = secrets.token_urlsafe(18)
    url = session_url(sock, options.host, token)
    session = Session(study, env, conds, todo, options, token, say)
    try:
        _warm_up(env, study.scenario, conds[0].spec)
        out_dir.mkdir(parents=True, exist_ok=True)
        session._record_participant("running")
        study.write_manifest("running")
        planned = _planned(study, len(conds))
        _announce(say, study, options, len(conds), len(plan), len(plan) - len(todo), url)
        interrupted = _serve(session, sock)
        if session.finished is not None:  # written before the page said thank you
            return LiveSummary(out_dir, options.participant, True, session.finished, url)
        complete = session.complete and interrupted is None
        session._record_participant("complete" if complete else "interrupted")
        finished = study.finalize("complete" if complete else "interrupted", planned)
        if not complete:
            raise interrupted or KeyboardInterrupt()
        return LiveSummary(out_dir, options.participant, complete, finished, url)
    finally:
        sock.close()


def _announce(
    say: Callable[[str], None],
    study: Study,
    options: LiveOptions,
    n_conditions: int,
    n_steps: int,
    done: int,
    url: str,
) -> None:
    """Tell the experimenter the session's plan, the device, a warning where the server
    listens beyond this machine, and the URL to open."""
    say(
        f"participant {options.participant}: {n_conditions} conditions x "
        f"({options.practice} practice + 1 measured trial + questions)"
        + (f"; {done} of {n_steps} steps already done" if done else "")
    )
    say(
        f"device: {options.device.device} ({options.device.stick}); gain: {options.device.text(study.scenario)}"
    )
    if options.host not in ("127.0.0.1", "::1", "localhost"):
        say(
            f"warning: listening on {options.host}: anyone who can reach this machine and "
            "has the URL (with its token) can drive the session"
        )
    say(f"open {url}")


def _serve(session: Session, sock: socket.socket) -> KeyboardInterrupt | None:
    """Serve the session's page on ``sock`` until the server stops; the Ctrl-C or SIGTERM
    that stopped it, if one did. The trial thread and the pool are stopped after it."""
    import uvicorn

    config = uvicorn.Config(
        build_app(session),
        log_level="warning",
        access_log=False,
        lifespan="on",
        timeout_graceful_shutdown=2,
    )
    server = uvicorn.Server(config)
    session.server = server
    previous = sys.getswitchinterval()
    sys.setswitchinterval(0.0005)  # the trial thread gets the interpreter back quickly
    interrupted: KeyboardInterrupt | None = None
    try:
        server.run(sockets=[sock])
    except KeyboardInterrupt as exc:  # uvicorn stopped on Ctrl-C / SIGTERM and re-raised it
        interrupted = exc
    finally:
        sys.setswitchinterval(previous)
        session.channel.abort("the server stopped")
        session.pool.shutdown(wait=True)
    return interrupted


def _check_options(options: LiveOptions) -> None:
    """Raises LiveError for a participant, practice count or latency bound out of range."""
    if options.participant < 1:
        raise LiveError(f"--participant: {options.participant} is not valid; valid: 1, 2, ...")
    if not 0 <= options.practice < PRACTICE_SLOTS:
        raise LiveError(
            f"--practice: {options.practice} is not valid; valid: 0..{PRACTICE_SLOTS - 1}"
        )
    if not (math.isfinite(options.max_latency_ms) and options.max_latency_ms > 0):
        raise LiveError(f"--max-latency-ms: {options.max_latency_ms} is not valid; valid: > 0")


def _planned(study: Study, per_participant: int) -> int:
    """Measured trials planned for every participant the folder has (this one included)."""
    return per_participant * max(1, len(study._participants()))


__all__ = [
    "DEVICES",
    "DeviceSetup",
    "LiveError",
    "LiveOptions",
    "LiveSummary",
    "Session",
    "bind_socket",
    "build_app",
    "run_live",
]
