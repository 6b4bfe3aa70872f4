"""Display frames to the page at the rate the page draws them, and the latency watched while a
trial runs.

The trial's thread publishes a frame (the displayed point, the active target) at the live
operator's frame rate (120 Hz). A page that draws slower -- a slow machine, a throttled
browser tab -- would fall behind if every frame were sent: its socket buffers frames and what
it shows grows seconds old. :class:`FrameFlow` therefore sends a frame only while fewer than
:data:`IN_FLIGHT` sent frames wait for the page's acknowledgement (the ``lat`` message the page
sends once it has drawn a frame, carrying its number ``n``); a newer frame replaces one that
waits. The frame rate follows what the page draws. A page that never acknowledges still gets
a frame every :data:`ACK_TIMEOUT_S`.

:class:`LatencyWatch` checks the input-to-display latency the page reports, once a second,
against the session's bound (``--max-latency-ms``): when the 95th percentile of the last second
exceeds it, the experimenter's console says so during the trial (at most every
:data:`WARN_EVERY_S`), not only in the trial's timing afterwards.
"""

from __future__ import annotations

import asyncio
import json
import time
from collections import deque
from collections.abc import Awaitable, Callable

import numpy as np

#: Frames sent and not yet acknowledged at most.
IN_FLIGHT = 2
#: A frame is sent anyway after this long without an acknowledgement [s].
ACK_TIMEOUT_S = 0.25
#: How often the latency is checked [s], and the shortest time between two warnings [s].
CHECK_EVERY_S = 1.0
WARN_EVERY_S = 5.0


class FrameFlow:
    """The event loop's side of the frames: the latest published frame, what was sent and
    acknowledged.

    Args:
        send: sends one text to the page (a coroutine function).
    """

    def __init__(self, send: Callable[[str], Awaitable[None]]) -> None:
        self.send = send
        self._pending: tuple[int, str] | None = None
        self._wake = asyncio.Event()
        self.start()

    def start(self) -> None:
        """A new trial: its frames count from 0 again."""
        self._pending = None
        self._waiting: deque[int] = deque()  # numbers of the frames sent, not yet drawn
        self.published = 0
        self.sent = 0
        self._last_send = 0.0

    def publish(self, text: str) -> None:
        """A frame from the trial's thread (called on the event loop): it replaces any frame
        still waiting."""
        n = int(json.loads(text).get("n", self.published))
        self._pending = (n, text)
        self.published += 1
        self._wake.set()

    @property
    def in_flight(self) -> int:
        """Frames sent and not yet acknowledged."""
        return len(self._waiting)

    def ack(self, n: int | None) -> None:
        """The page drew frame ``n`` and so every frame before it (None: a page that does
        not number its frames; every frame sent counts as drawn)."""
        waiting = self._waiting
        while waiting and (n is None or waiting[0] <= n):
            waiting.popleft()
        self._wake.set()

    def _may_send(self) -> bool:
        if len(self._waiting) < IN_FLIGHT:
            return True
        return time.monotonic() - self._last_send >= ACK_TIMEOUT_S

    async def run(self) -> None:
        """Send frames as the page takes them (the session's lifetime)."""
        while True:
            try:
                await asyncio.wait_for(self._wake.wait(), timeout=ACK_TIMEOUT_S)
            except asyncio.TimeoutError:
                pass
            self._wake.clear()
            pending = self._pending
            if pending is None or not self._may_send():
                continue
            self._pending = None
            self._waiting.append(pending[0])
            if len(self._waiting) > IN_FLIGHT:  # sent on the time-out: the oldest is lost
                self._waiting.popleft()
            self._last_send = time.monotonic()
            self.sent += 1
            await self.send(pending[1])


class LatencyWatch:
    """The latencies of the running trial, checked against the bound as they arrive.

    Args:
        bound_ms: the session's latency bound [ms].
        say: prints a line for the experimenter.
    """

    def __init__(self, bound_ms: float, say: Callable[[str], None]) -> None:
        self.bound_ms = bound_ms
        self.say = say
        self.start("")

    def start(self, what: str) -> None:
        """A new trial (``what``: how the warning names it)."""
        self.what = what
        self._recent: list[float] = []
        self._checked = time.monotonic()
        self._warned = -float("inf")
        self.warnings = 0

    def add(self, ms: float) -> None:
        self._recent.append(ms)
        now = time.monotonic()
        if now - self._checked < CHECK_EVERY_S:
            return
        p95 = float(np.percentile(self._recent, 95))
        self._recent = []
        self._checked = now
        if p95 > self.bound_ms:
            self.warnings += 1
            if now - self._warned >= WARN_EVERY_S:
                self._warned = now
                self.say(
                    f"warning: {self.what}: input-to-display latency p95 {p95:.0f} ms over the "
                    f"last second > the bound {self.bound_ms:g} ms (a slow machine or browser; "
                    "the trial goes on and is marked)"
                )
