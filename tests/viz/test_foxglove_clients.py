"""Which Foxglove clients the live Foxglove server takes: raw WebSocket handshakes on loopback.

The server speaks the subprotocol ``foxglove.sdk.v1`` only (the ``foxglove-sdk``'s name of the
Foxglove WebSocket protocol, as Foxglove's own ROS bridge since 3.x); a client that offers only
the older name ``foxglove.websocket.v1`` gets HTTP 400, one that offers both (recent Foxglove
apps) gets ``foxglove.sdk.v1``. What docs/views.md ("Foxglove clients") says, checked.
"""

from __future__ import annotations

import base64
import os
import socket
from collections.abc import Iterator

import pytest

from habsom.live.foxglove import FoxgloveSink

OLD, SDK = "foxglove.websocket.v1", "foxglove.sdk.v1"


@pytest.fixture(scope="module")
def fox() -> Iterator[FoxgloveSink]:
    sink = FoxgloveSink(lambda: None, port=0, token="t0k")
    yield sink
    sink.close()


def handshake(port: int, path: str, protocols: list[str]) -> tuple[int, dict[str, str], str]:
    """Open a WebSocket by hand (RFC 6455's upgrade request) offering ``protocols``: the
    response's status, headers (lower-case names) and body."""
    key = base64.b64encode(os.urandom(16)).decode()
    lines = [
        f"GET {path} HTTP/1.1",
        f"Host: 127.0.0.1:{port}",
        "Upgrade: websocket",
        "Connection: Upgrade",
        f"Sec-WebSocket-Key: {key}",
        "Sec-WebSocket-Version: 13",
    ]
    if protocols:
        lines.append(f"Sec-WebSocket-Protocol: {', '.join(protocols)}")
    with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
        s.sendall(("\r\n".join(lines) + "\r\n\r\n").encode())
        data = b""
        while b"\r\n\r\n" not in data:
            chunk = s.recv(4096)
            if not chunk:
                break
            data += chunk
        head, _, body = data.partition(b"\r\n\r\n")
        if b"content-length:" in head.lower() and not body:
            body = s.recv(4096)
    status_line, *header_lines = head.decode().split("\r\n")
    headers = dict(
        (k.strip().lower(), v.strip()) for k, v in (h.split(":", 1) for h in header_lines)
    )
    return int(status_line.split()[1]), headers, body.decode(errors="replace")


def test_a_client_of_the_old_subprotocol_only_gets_400(fox: FoxgloveSink) -> None:
    status, _, body = handshake(fox.port, "/?token=t0k", [OLD])
    assert status == 400
    assert "invalid subprotocol" in body and SDK in body  # the server says what it speaks
    assert handshake(fox.port, "/?token=t0k", [])[0] == 400  # none offered: refused too


@pytest.mark.parametrize("offered", [[SDK], [OLD, SDK], [SDK, OLD]])
def test_a_client_offering_the_sdk_subprotocol_is_served(
    fox: FoxgloveSink, offered: list[str]
) -> None:
    status, headers, _ = handshake(fox.port, "/?token=t0k", offered)
    assert status == 101
    assert headers["sec-websocket-protocol"] == SDK


def test_the_token_is_asked_before_the_subprotocol(fox: FoxgloveSink) -> None:
    assert handshake(fox.port, "/", [SDK])[0] == 403
    assert handshake(fox.port, "/", [OLD])[0] == 403
