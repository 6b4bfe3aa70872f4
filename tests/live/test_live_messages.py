"""Malformed messages from the page: each a clear close with one log line, never a traceback,
and the session goes on with the next connection."""

from __future__ import annotations

import asyncio
import json
from pathlib import Path

import pytest

from fittsbench.live.messages import (
    INVALID,
    MAX_CHARS,
    TOO_BIG,
    UNSUPPORTED,
    BadMessage,
    decode,
)

from .helpers import LiveServer, socket_participant, tiny_scenario, write_yaml

SAMPLE = {"k": "s", "tr": 1, "s": 3, "t": 12.5, "x": 0.01, "y": -0.02}


def _text(obj: object) -> dict:
    return {"type": "websocket.receive", "text": obj if isinstance(obj, str) else json.dumps(obj)}


@pytest.mark.parametrize(
    ("frame", "code", "says"),
    [
        (
            {"type": "websocket.receive", "bytes": b"\x00\x01"},
            UNSUPPORTED,
            "binary frame (2 bytes)",
        ),
        (_text('{"k": "s", "tr": 1e400, "s": 1, "t": 0, "x": 0, "y": 0}'), INVALID, "1e400"),
        (_text("[" * 2000 + "]" * 2000), INVALID, "nested 2000 deep"),
        (_text('{"a": ' * 5 + "1" + "}" * 5), INVALID, "nested 5 deep"),
        (_text('{"k": "lat", "tr": 1, "ms": NaN}'), INVALID, "NaN is not a number"),
        (_text("x" * (MAX_CHARS + 1)), TOO_BIG, f"at most {MAX_CHARS}"),
        (_text("{not json"), INVALID, "not JSON"),
        (_text([1, 2]), INVALID, "a JSON list, not an object"),
        (_text({"k": "boom"}), INVALID, 'kind "boom" is not valid; valid: s, lat'),
        (_text({**SAMPLE, "tr": "1"}), INVALID, "field 'tr' is \"1\", not an integer"),
        (_text({**SAMPLE, "tr": True}), INVALID, "field 'tr' is true, not an integer"),
        (_text({**SAMPLE, "x": None}), INVALID, "field 'x' is missing, not a number"),
        (_text({**SAMPLE, "s": 10**30}), INVALID, "field 's'"),
        (_text({"k": "answers", "values": [1]}), INVALID, "field 'values'"),
    ],
)
def test_malformed_messages_are_named(frame: dict, code: int, says: str) -> None:
    with pytest.raises(BadMessage) as err:
        decode(frame)
    assert err.value.code == code and says in err.value.reason, err.value.reason


def test_the_pages_messages_pass() -> None:
    assert decode(_text(SAMPLE)) == SAMPLE
    for message in (
        {"k": "lat", "tr": 2, "s": 5, "ms": 16.7},
        {"k": "ready"},
        {"k": "info", "ua": "Chrome", "pointer": "raw"},
        {"k": "answers", "values": {"tlx_mental": 3}},
        {"k": "s", "tr": 1, "s": 2, "t": 1e3, "x": 0, "y": 0},  # whole numbers are numbers
    ):
        assert decode(_text(message)) == message


async def _send_bad(ws_url: str, payload: str | bytes) -> tuple[int | None, str]:
    import websockets

    async with websockets.connect(ws_url) as ws:
        await ws.send(payload)
        try:
            while True:
                await asyncio.wait_for(ws.recv(), timeout=20)
        except websockets.ConnectionClosed as closed:
            return (
                closed.rcvd.code if closed.rcvd else None,
                closed.rcvd.reason if closed.rcvd else "",
            )


@pytest.mark.slow
@pytest.mark.realtime
def test_a_live_server_closes_malformed_connections_and_goes_on(tmp_path: Path) -> None:
    data = tiny_scenario()
    data["autonomy"]["levels"] = [0.8]
    scenario = write_yaml(tmp_path / "one.yaml", data)
    out = tmp_path / "study"
    server = LiveServer(
        [str(scenario), "-p", "1", "--out", str(out), "--port", "0", "--practice", "0"],
        tmp_path,
    )
    try:
        url = server.wait_url()
        ws_url = url.replace("http://", "ws://").replace("/?token=", "/ws?token=")
        closes = [
            asyncio.run(_send_bad(ws_url, payload))
            for payload in (
                b"\x00binary",
                '{"k": "s", "tr": 1e400, "s": 1, "t": 0, "x": 0, "y": 0}',
                "[" * 3000 + "]" * 3000,
            )
        ]
        log = socket_participant(url)
        rc = server.wait()
    finally:
        server.kill()
    assert [c for c, _ in closes] == [UNSUPPORTED, INVALID, INVALID], closes
    assert "binary frame" in closes[0][1] and "1e400" in closes[1][1]
    lines = [line for line in server.lines if "closed the page's connection" in line]
    assert len(lines) == 3, server.output
    assert "Traceback" not in server.output
    assert rc == 0 and log["ends"] and log["ends"][0]["status"] == "ok", server.output
