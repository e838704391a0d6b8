"""The view's and Foxglove's servers answer only this machine's own pages: a foreign ``Host``,
another site's ``Origin`` or a missing token gets 403; the view's own origin, no origin (a
program) and Foxglove's app are served. All on loopback."""

from __future__ import annotations

import asyncio
import contextlib
import http.client
import json
import socket
import ssl
import struct
import threading
from collections.abc import Iterator
from typing import Any

import pytest
import websockets
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner
from websockets.exceptions import InvalidStatus
from websockets.typing import Origin, Subprotocol

from habsom.cli.app import app
from habsom.errors import ParameterError
from habsom.live.access import Access, is_loopback, remote_warning
from habsom.live.foxglove import FoxgloveSink
from habsom.live.view import ViewServer

HEADER = {"threshold": 0.5, "max_range": 4.0, "x": "time"}
FOX = Subprotocol("foxglove.sdk.v1")


@pytest.fixture(scope="module")
def view() -> Iterator[ViewServer]:
    server = ViewServer(HEADER, port=0)
    yield server
    server.close()


@pytest.fixture(scope="module")
def fox() -> Iterator[FoxgloveSink]:
    sink = FoxgloveSink(lambda: None, port=0)
    yield sink
    sink.close()


def _get(port: int, path: str, **headers: str) -> int:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=5)
    conn.putrequest("GET", path, skip_host="Host" in headers)
    for k, v in headers.items():
        conn.putheader(k, v)
    conn.endheaders()
    status = conn.getresponse().status
    conn.close()
    return status


def _upgrade(port: int, host: str) -> int:
    """The status of a Foxglove WebSocket handshake sent with this ``Host``."""
    return _get(
        port,
        "/",
        Host=host,
        Connection="Upgrade",
        Upgrade="websocket",
        **{"Sec-WebSocket-Key": "dGhlIHNhbXBsZSBub25jZQ==", "Sec-WebSocket-Version": "13",
           "Sec-WebSocket-Protocol": FOX},
    )  # fmt: skip


def _first(url: str, **kw: Any) -> str | bytes:
    async def go() -> str | bytes:
        async with websockets.connect(url, open_timeout=5, **kw) as ws:
            return await asyncio.wait_for(ws.recv(), 5)

    return asyncio.run(go())


def _refused(url: str, **kw: Any) -> int:
    with pytest.raises(InvalidStatus) as err:
        _first(url, **kw)
    return err.value.response.status_code


# --- the view ---------------------------------------------------------------------------


@pytest.mark.parametrize("path", ["/", "/app.js", "/plotly.min.js", "/ws", "/nothing"])
def test_view_refuses_a_foreign_host(view: ViewServer, path: str) -> None:
    assert _get(view.port, path, Host="attacker.example") == 403
    assert _get(view.port, path, Host=f"attacker.example:{view.port}") == 403
    assert _get(view.port, path, Host=f"127.0.0.1:{view.port + 1}") == 403


@pytest.mark.parametrize("name", ["127.0.0.1", "localhost", "LOCALHOST", "[::1]"])
def test_view_serves_its_own_names(view: ViewServer, name: str) -> None:
    assert _get(view.port, "/", Host=f"{name}:{view.port}") == 200
    assert _get(view.port, "/app.js", Host=f"{name}:{view.port}") == 200


def test_view_refuses_a_request_without_host(view: ViewServer) -> None:
    with socket.create_connection(("127.0.0.1", view.port), timeout=5) as s:
        s.sendall(b"GET / HTTP/1.1\r\n\r\n")
        assert s.recv(64).startswith(b"HTTP/1.1 403")


@pytest.mark.parametrize(
    "origin",
    ["http://evil.example", "null", "file://", "https://127.0.0.1:{p}", "http://127.0.0.1:1",
     "http://127.0.0.1.evil.example:{p}", "http://localhost:{p}/x"],
)  # fmt: skip
def test_view_websocket_refuses_other_origins(view: ViewServer, origin: str) -> None:
    url = f"ws://127.0.0.1:{view.port}/ws"
    assert _refused(url, origin=Origin(origin.format(p=view.port))) == 403
    assert _get(view.port, "/", Host=f"127.0.0.1:{view.port}", Origin="http://evil.example") == 403


@pytest.mark.parametrize("origin", [None, "http://127.0.0.1:{p}", "http://localhost:{p}"])
def test_view_websocket_serves_its_own_origin(view: ViewServer, origin: str | None) -> None:
    kw = {} if origin is None else {"origin": Origin(origin.format(p=view.port))}
    got = _first(f"ws://127.0.0.1:{view.port}/ws", **kw)
    assert json.loads(got) == {**HEADER, "type": "init"}


def test_view_with_a_token_asks_it_on_the_stream_only() -> None:
    server = ViewServer(HEADER, port=0, token="s3cret")
    try:
        p = server.port
        assert server.url == f"http://127.0.0.1:{p}/?token=s3cret"
        assert _get(p, "/", Host=f"127.0.0.1:{p}") == 200  # the page and scripts are public
        for q in ("", "?token=", "?token=s3cre", "?token=s3cret2", "?tok=s3cret"):
            assert _refused(f"ws://127.0.0.1:{p}/ws{q}") == 403
        assert json.loads(_first(f"ws://127.0.0.1:{p}/ws?token=s3cret"))["type"] == "init"
        assert _get(p, "/ws?token=s3cret", Host="attacker.example") == 403  # Host still counts
    finally:
        server.close()


def test_a_server_for_other_machines_needs_asking() -> None:
    for host in ("0.0.0.0", "::", "192.0.2.7", "robot.example"):
        with pytest.raises(ParameterError, match="allow_remote"):
            ViewServer(HEADER, host=host, port=0)
        with pytest.raises(ParameterError, match="allow_remote"):
            FoxgloveSink(lambda: None, host=host, port=0)
        assert remote_warning(host) is not None
    for host in ("127.0.0.1", "localhost", "::1", "127.8.0.1"):
        assert is_loopback(host) and remote_warning(host) is None
    with pytest.raises(ParameterError, match="token"):
        Access.of("127.0.0.1", token="  ")


@pytest.mark.parametrize("extra", [["--view"], ["--foxglove"]])
def test_live_refuses_a_remote_host_before_anything_runs(tmp_path: Any, extra: list[str]) -> None:
    log, out = tmp_path / "log.csv", tmp_path / "o.csv"
    log.write_text("0,1,1,1\n")
    out.write_text("kept\n")
    res = CliRunner().invoke(
        app, ["live", str(log), "--fast", *extra, "--host", "0.0.0.0", "--out", str(out)]
    )
    assert res.exit_code != 0
    assert "--allow-remote" in res.output
    assert out.read_text() == "kept\n"


def test_remote_rules_need_the_token_and_a_same_origin_page() -> None:
    a = Access.of("0.0.0.0", allow_remote=True).bound(8050)
    assert a.remote and a.token and len(a.token) >= 20
    assert Access.of("0.0.0.0", allow_remote=True).token != a.token  # made fresh each time
    ok = f"/ws?token={a.token}"
    assert a.refusal({"Host": "robot.lan:8050"}, ok) is None
    assert a.refusal({"Host": "robot.lan:8050"}, "/ws") is not None
    assert a.refusal({"Host": "robot.lan:8051"}, ok) is not None
    assert a.refusal({"Host": "robot.lan:8050", "Origin": "http://robot.lan:8050"}, ok) is None
    for origin in ("http://evil.example:8050", "http://robot.lan:8051", "https://robot.lan:8050"):
        assert a.refusal({"Host": "robot.lan:8050", "Origin": origin}, ok) is not None


@settings(max_examples=40, deadline=None)
@given(
    name=st.sampled_from(["localhost", "127.0.0.1", "attacker.example"])
    | st.text("abcl0127.-", min_size=1, max_size=20),
    port=st.sampled_from([8050, 80]) | st.integers(1, 65535),
)
def test_any_other_host_or_origin_is_refused(name: str, port: int) -> None:
    a = Access.of("127.0.0.1").bound(8050)
    own = name in {"localhost", "127.0.0.1"} and port == 8050
    assert (a.refusal({"Host": f"{name}:{port}"}, "/ws") is None) == own
    origin = {"Host": "127.0.0.1:8050", "Origin": f"http://{name}:{port}"}
    assert (a.refusal(origin, "/ws") is None) == own
    twice = {"Host": "127.0.0.1:8050"}, {"host": f"{name}:{port}"}
    assert a.refusal({**twice[0], **twice[1]}, "/ws") is not None  # a repeated Host


# --- Foxglove ---------------------------------------------------------------------------


def _fox_url(fox: FoxgloveSink) -> str:
    return f"ws://127.0.0.1:{fox.port}"


@pytest.mark.parametrize(
    "origin", ["http://evil.example", "null", "https://foxglove.dev", "http://127.0.0.1:8050"]
)
def test_foxglove_refuses_other_origins(fox: FoxgloveSink, origin: str) -> None:
    assert _refused(_fox_url(fox), subprotocols=[FOX], origin=Origin(origin)) == 403


@pytest.mark.parametrize("host", ["attacker.example", "attacker.example:{p}", "127.0.0.1:1"])
def test_foxglove_refuses_a_foreign_host(fox: FoxgloveSink, host: str) -> None:
    assert _upgrade(fox.port, host.format(p=fox.port)) == 403
    assert _upgrade(fox.port, f"127.0.0.1:{fox.port}") == 101  # the same handshake, at home


@pytest.mark.parametrize("origin", [None, "https://app.foxglove.dev", "file://"])
def test_foxglove_serves_its_app_and_programs(fox: FoxgloveSink, origin: str | None) -> None:
    kw: dict[str, Any] = {"subprotocols": [FOX]}
    if origin is not None:
        kw["origin"] = Origin(origin)
    info = json.loads(_first(_fox_url(fox), **kw))
    assert info["op"] == "serverInfo" and info["name"] == "habsom"


def test_foxglove_relays_subscriptions_and_messages(fox: FoxgloveSink) -> None:
    async def go() -> tuple[int, int, bytes]:
        async with websockets.connect(_fox_url(fox), subprotocols=[FOX], open_timeout=5) as ws:
            assert ws.subprotocol == FOX
            while True:
                msg = json.loads(await asyncio.wait_for(ws.recv(), 5))
                if msg["op"] == "advertise":
                    break
            ch = next(c for c in msg["channels"] if c["topic"] == "/habsom/novelty")
            await ws.send(
                json.dumps({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": ch["id"]}]})
            )
            for _ in range(100):  # the subscription reaches the sdk's server
                fox._channels["/habsom/novelty"].log(b"\x00\x01\x02\x03", log_time=42)
                try:
                    frame = await asyncio.wait_for(ws.recv(), 0.1)
                except TimeoutError:
                    continue
                if isinstance(frame, bytes):
                    sub, t = struct.unpack_from("<IQ", frame, 1)
                    return sub, t, frame[13:]
            raise AssertionError("no message relayed")

    assert asyncio.run(go()) == (7, 42, b"\x00\x01\x02\x03")


def test_foxglove_token_is_asked_and_printed() -> None:
    sink = FoxgloveSink(lambda: None, port=0, token="t0k")
    try:
        assert sink.url == f"ws://127.0.0.1:{sink.port}/?token=t0k"
        assert _refused(_fox_url(sink), subprotocols=[FOX]) == 403
        assert _refused(f"{_fox_url(sink)}/?token=t0", subprotocols=[FOX]) == 403
        assert json.loads(_first(sink.url, subprotocols=[FOX]))["op"] == "serverInfo"
    finally:
        sink.close()


def test_the_sdk_s_own_port_speaks_only_tls_to_the_guard(fox: FoxgloveSink) -> None:
    inner = int(fox._server.port)
    assert inner != fox.port
    with pytest.raises((websockets.InvalidMessage, ConnectionError, OSError, EOFError)):
        _first(f"ws://127.0.0.1:{inner}", subprotocols=[FOX])  # no plain WebSocket
    with pytest.raises(ssl.SSLCertVerificationError):
        _first(f"wss://127.0.0.1:{inner}", subprotocols=[FOX])  # nobody trusts its certificate


def test_what_was_logged_before_close_reaches_the_client() -> None:
    sink = FoxgloveSink(lambda: None, port=0)
    got: dict[int, list[int]] = {7: [], 8: []}
    ready = threading.Event()
    n = 300

    async def client() -> None:
        async with websockets.connect(_fox_url(sink), subprotocols=[FOX], open_timeout=5) as ws:
            while (msg := json.loads(await ws.recv()))["op"] != "advertise":
                pass
            ids = {c["topic"]: c["id"] for c in msg["channels"]}
            subs = [{"id": 7, "channelId": ids["/habsom/novelty"]},
                    {"id": 8, "channelId": ids["/habsom/winner"]}]  # fmt: skip
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
            while True:  # until the subscription is in place
                sink._channels["/habsom/winner"].log(b"probe", log_time=0)
                with contextlib.suppress(TimeoutError):
                    if isinstance(await asyncio.wait_for(ws.recv(), 0.05), bytes):
                        break
            ready.set()
            with contextlib.suppress(websockets.ConnectionClosed):
                async for frame in ws:
                    if isinstance(frame, bytes):  # message data (text: the server's news)
                        sub, t = struct.unpack_from("<IQ", frame, 1)
                        got[sub].extend([t] if t > 0 else [])

    thread = threading.Thread(target=lambda: asyncio.run(client()))
    thread.start()
    try:
        assert ready.wait(10)
        for i in range(1, n + 1):
            sink._channels["/habsom/novelty"].log(b"novelty!", log_time=i)
            sink._channels["/habsom/winner"].log(b"win!", log_time=i)
    finally:
        sink.close()
        thread.join(10)
    assert got == {7: list(range(1, n + 1)), 8: list(range(1, n + 1))}


def test_view_command_refuses_a_remote_host(tmp_path: Any) -> None:
    log = tmp_path / "log.csv"
    log.write_text("0,1,1,1\n")
    res = CliRunner().invoke(app, ["view", str(log), "--host", "192.0.2.1", "--port", "0"])
    assert res.exit_code != 0
    assert "--allow-remote" in res.output
