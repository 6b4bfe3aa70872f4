"""Frames paced by the page's acknowledgements, and the latency watched during a trial."""

from __future__ import annotations

import asyncio
import json
import time

import pytest

from fittsbench.live import frames as frames_module
from fittsbench.live.frames import IN_FLIGHT, FrameFlow, LatencyWatch


def _pace(draw_s: float, publish_hz: float = 120.0, seconds: float = 1.0) -> tuple[FrameFlow, int]:
    """A trial publishing at ``publish_hz`` to a page that takes ``draw_s`` per frame and
    acknowledges each it draws; returns the flow and the most frames ever in flight."""
    got: asyncio.Queue[str] = asyncio.Queue()
    worst = 0

    async def main() -> FrameFlow:
        nonlocal worst

        async def send(text: str) -> None:
            await got.put(text)

        flow = FrameFlow(send)
        runner = asyncio.create_task(flow.run())

        async def page() -> None:
            while True:
                frame = json.loads(await got.get())
                await asyncio.sleep(draw_s)  # drawing
                flow.ack(frame["n"])

        drawer = asyncio.create_task(page())
        for n in range(int(seconds * publish_hz)):
            flow.publish(json.dumps({"k": "f", "n": n}))
            worst = max(worst, flow.in_flight)
            await asyncio.sleep(1.0 / publish_hz)
        runner.cancel()
        drawer.cancel()
        return flow

    return asyncio.run(main()), worst


def test_a_slow_page_gets_the_frames_it_can_draw() -> None:
    flow, worst = _pace(draw_s=0.1)  # a page at 10 frames/s
    assert flow.published == 120
    assert 5 <= flow.sent <= 25  # about what it drew, not all 120
    assert worst <= IN_FLIGHT


def test_a_fast_page_gets_every_frame() -> None:
    flow, _ = _pace(draw_s=0.0, publish_hz=60.0)
    assert flow.sent >= 0.9 * flow.published


def test_high_latency_is_said_during_the_trial(monkeypatch: pytest.MonkeyPatch) -> None:
    lines: list[str] = []
    watch = LatencyWatch(100.0, lines.append)
    watch.start("participant 1, condition 2 (measured trial)")
    monkeypatch.setattr(frames_module, "CHECK_EVERY_S", 0.05)
    for ms in [20.0] * 50:
        watch.add(ms)
    time.sleep(0.06)
    watch.add(20.0)
    assert not lines and watch.warnings == 0
    for ms in [20.0] * 10 + [400.0] * 40:
        watch.add(ms)
    time.sleep(0.06)
    watch.add(400.0)
    assert watch.warnings == 1 and len(lines) == 1
    assert "condition 2 (measured trial)" in lines[0] and "> the bound 100 ms" in lines[0]
