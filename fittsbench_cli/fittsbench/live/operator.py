"""The live operator: a :class:`~fittsbench.plugin.HumanModel` whose stick is a person's.

The page sends timestamped input samples (the stick position the device gave, in metres of
the scenario's stick workspace, and the page time the device was read); the web server's thread
puts each into the :class:`InputChannel`'s :class:`~fittsbench.live.samples.SampleTrack`. Every
control step the trial's thread calls :meth:`LiveOperator.step` (step 1 of
:mod:`fittsbench.sim.step`): it waits for the step's wall-clock deadline, records how late it
is, reconstructs the stick at that instant by interpolating between the samples (see
:mod:`fittsbench.live.samples`), publishes what the display shows (``Observation.seen_2d``,
the blended command or the TCP per the scenario) at the display rate, and returns the stick
position. Everything after it -- the autonomous reference, the arbiter, IK, physics and reach
rule -- is the simulated run's.

The stick follows the reconstruction at most :data:`MAX_SPEED_MPS` in the ring plane: a jump
of a few centimetres in one 2 ms step (the first sample of a trial far from the start, a
sample that arrived late) is more than the arm's IK follows. The limit lies far above what
people do (the study's participants peaked at about 0.3 m/s); the steps it acted on are
counted.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from fittsbench.live.samples import INITIAL_DELAY_S, SampleTrack
from fittsbench.live.timing import STALL_S, StepLog
from fittsbench.plugin import HumanContext, HumanModel, Observation

#: Fastest the stick's command moves in the ring plane [m/s] (see the module's text).
MAX_SPEED_MPS = 1.0


class TrialAborted(Exception):
    """The trial in progress was abandoned (page closed, server stopped); it is not recorded."""


class InputChannel:
    """What the web server's thread and the trial's thread share.

    The server thread calls :meth:`put_sample` and :meth:`put_latency`; the trial's thread
    reads :attr:`track` and calls ``publish`` with each display frame (a JSON text). The
    samples are handed over by list appends (no lock on the step path).

    Args:
        publish: sends one frame (JSON text) to the page; called from the trial's thread.
    """

    def __init__(self, publish: Callable[[str], None]) -> None:
        self.publish = publish
        self.trial = -1
        self.track = SampleTrack()
        self.delay_s = INITIAL_DELAY_S  # the interpolation delay the next trial starts with
        self.latencies_ms: list[float] = []
        self.samples = 0
        self.last_seq = -1
        self.abort_reason: str | None = None

    def start(self, trial: int) -> None:
        """A new trial: samples and latencies of earlier trials no longer count; the
        interpolation delay starts where the last trial's ended."""
        self.track = SampleTrack(self.delay_s)
        self.last_seq = -1
        self.latencies_ms = []
        self.samples = 0
        self.abort_reason = None
        self.trial = trial

    def stop(self) -> None:
        """No trial running: samples are dropped."""
        self.trial = -1
        delay = self.track.delay_s
        if math.isfinite(delay):
            self.delay_s = delay

    def abort(self, reason: str) -> None:
        """Ask the running trial to stop at its next step."""
        self.abort_reason = reason

    def put_sample(self, trial: int, seq: int, t_page_ms: float, x: float, y: float) -> None:
        """One input sample: the page's trial and sample numbers, the page time the device was
        read [ms], the stick position [m]."""
        if trial != self.trial or not all(map(math.isfinite, (x, y, t_page_ms))):
            return
        if seq <= self.last_seq:
            return  # out of order: the newer one is in already
        self.last_seq = seq
        self.track.put(seq, t_page_ms, x, y, time.perf_counter())
        self.samples += 1

    def put_latency(self, trial: int, ms: float) -> None:
        if trial == self.trial and math.isfinite(ms) and 0.0 <= ms < 60_000.0:
            self.latencies_ms.append(ms)


class LiveOperator(HumanModel):
    """A person at the stick, through an :class:`InputChannel`, locked to wall-clock time.

    Args:
        channel: the channel the page's samples arrive on.
        trial: the running trial's number (frames carry it; samples of others are ignored).
        capacity: control steps to preallocate timing for (time-out x control rate + 2).
        frame_hz: rate of the frames published to the page [Hz].
        max_speed_mps: fastest the command follows the samples in the ring plane [m/s].
        arm: gives the arm's links in the ring plane for a frame (None: frames without them).
    """

    def __init__(
        self,
        channel: InputChannel,
        trial: int,
        capacity: int,
        frame_hz: float = 120.0,
        max_speed_mps: float = MAX_SPEED_MPS,
        arm: Callable[[], list[list[float]]] | None = None,
    ) -> None:
        super().__init__()
        self.arm = arm
        self.channel = channel
        self.trial = trial
        self.log = StepLog(capacity)
        self.frame_hz = frame_hz
        self.max_speed_mps = max_speed_mps
        self._hand = np.zeros(2)
        self._start = np.zeros(2)

    def reset(self, ctx: HumanContext) -> None:
        super().reset(ctx)
        self._start = np.array(ctx.hand_start_2d, dtype=float)
        self._hand[:] = self._start
        self._dt = ctx.dt_s
        self._max_step = self.max_speed_mps * ctx.dt_s / ctx.device.scale  # of the stick [m]
        self._every = max(1, int(round(1.0 / (ctx.dt_s * self.frame_hz))))
        self._i = 0
        self._t0 = self._first = 0.0
        self._shown = -1  # the sample behind what the display shows (last step's)
        self._shown_tp = -1.0  # the page time [ms] of the input state it shows

    def step(self, obs: Observation) -> np.ndarray:
        ch, log, i = self.channel, self.log, self._i
        if ch.abort_reason is not None:
            raise TrialAborted(ch.abort_reason)
        now = time.perf_counter()
        if i == 0:
            self._t0 = self._first = now
        deadline = self._t0 + i * self._dt
        wait = deadline - now
        if wait > 0.0:
            time.sleep(wait)
            now = time.perf_counter()
        late = now - deadline
        if late > STALL_S:  # cannot catch up: the trial clock pauses here
            self._t0 += late
            log.stalls += 1
            log.stalled_s += late
        # the input at the step's own instant (its deadline), whenever the step runs
        got = ch.track.at(self._t0 + i * self._dt, self._dt)
        seq = -1
        hand = self._hand
        if got is not None:
            x, y, seq, t_recv, tau = got
            dx, dy = x - hand[0], y - hand[1]
            d = math.hypot(dx, dy)
            if d > self._max_step:
                k = self._max_step / d
                dx, dy = dx * k, dy * k
                log.limited += 1
            hand[0] += dx
            hand[1] += dy
        if i < len(log.late_s):
            log.late_s[i] = late
            log.age_s[i] = now - t_recv if got is not None else math.nan
            log.delay_s[i] = ch.track.delay_s
            log.seq[i] = seq
            log.hand[i] = hand
            log.n = i + 1
        if i % self._every == 0:
            self._publish(obs, i // self._every)
        self._shown_tp = round(tau * 1e3, 2) if got is not None else -1.0
        self._shown = seq
        self._i = i + 1
        return hand

    def _publish(self, obs: Observation, n: int) -> None:
        """Frame ``n`` to the page: the displayed point, the active target, the input behind
        it (sample number, page time) and the arm's links."""
        seen = obs.seen_2d
        frame = {
            "k": "f",
            "tr": self.trial,
            "t": round(obs.t_s, 4),
            "x": float(seen[0]),
            "y": float(seen[1]),
            "a": int(obs.active),
            "s": self._shown,
            "tp": self._shown_tp,
            "n": n,
        }
        if self.arm is not None:
            frame["arm"] = self.arm()
        self.channel.publish(json.dumps(frame))

    @property
    def t0(self) -> float:
        """The server time of the trial's first step (``time.perf_counter``) [s]."""
        return self._first

    def info(self) -> dict[str, Any]:
        """What the session records about the input of this trial."""
        track = self.channel.track
        return {"samples": self.channel.samples, "late_samples": track.late}
