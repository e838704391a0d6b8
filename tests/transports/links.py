"""Pairs of transports joined over loopback, and a publisher in another process.

DDS tests take domain ids 150-229 (one band of 40 per pytest-xdist worker) and topic
names no other run shares; Zenoh tests take free ports on 127.0.0.1. Nothing here
binds or sends to any other address.
"""

from __future__ import annotations

import itertools
import json
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from habsom.transports import Message, open_transport
from habsom.transports.dds import DdsTransport
from habsom.transports.zenoh import ZenohTransport
from tests.transports.messages import free_port, wait_until, worker_index

#: The links every round-trip test runs over.
LINKS = ("dds", "zenoh-peer", "zenoh-client")

PEER = Path(__file__).with_name("peer.py")
_domains = itertools.count()


def next_domain() -> int:
    """A DDS domain id no other test of this worker is using."""
    return 150 + 40 * (worker_index() % 2) + next(_domains) % 40


@contextmanager
def pair(link: str, **options: Any) -> Iterator[tuple[Any, Any]]:
    """Two transports on one loopback link: (publisher side, subscriber side)."""
    a: DdsTransport | ZenohTransport
    b: DdsTransport | ZenohTransport
    if link == "dds":
        domain = next_domain()
        a = DdsTransport(domain_id=domain, **options)
        try:
            b = DdsTransport(domain_id=domain, **options)
        except BaseException:
            a.close()
            raise
    else:
        port = free_port()
        a = ZenohTransport(listen=[f"tcp/127.0.0.1:{port}"], connect=[], **options)
        mode = link.removeprefix("zenoh-")
        try:
            b = ZenohTransport(mode=mode, connect=[f"tcp/127.0.0.1:{port}"], **options)
        except BaseException:
            a.close()
            raise
    try:
        yield a, b
    finally:
        a.close()
        b.close()


def join(publisher: Any, subscriber: Any, topic: str, msgtype: str, probe: Any) -> None:
    """Subscribe, advertise, and publish ``probe`` until one arrives (10 s at most)."""
    subscriber.subscribe(topic, msgtype)
    publisher.advertise(topic, msgtype)
    got: list[Message] = []

    def arrived() -> bool:
        publisher.publish(topic, msgtype, probe)
        got.extend(subscriber.receive(0.05))
        return bool(got)

    assert wait_until(arrived, 10.0, step=0.0), f"nothing arrived on {topic} in 10 s"
    # Let the probes still in flight land, then forget them.
    wait_until(lambda: not subscriber.receive(0.1), 2.0, step=0.0)


def receive_n(transport: Any, n: int, timeout: float) -> list[Message]:
    """Receive until ``n`` messages have arrived or ``timeout`` seconds passed."""
    got: list[Message] = []

    def enough() -> bool:
        got.extend(transport.receive(0.05))
        return len(got) >= n

    wait_until(enough, timeout, 0.0)
    return got


def subscriber_options(link: str, port: int) -> dict[str, Any]:
    """Options for the side that stays while the peer process comes and goes."""
    if link == "dds":
        return {}
    return {"mode": link.removeprefix("zenoh-"), "connect": [f"tcp/127.0.0.1:{port}"]}


def start_peer(
    link: str, domain: int, prefix: str, generation: int, port: int
) -> subprocess.Popen[str]:
    """Start ``peer.py`` publishing on ``prefix``; it listens on ``port`` for Zenoh links."""
    kind = "dds" if link == "dds" else "zenoh"
    options = {} if kind == "dds" else {"listen": [f"tcp/127.0.0.1:{port}"], "connect": []}
    process = subprocess.Popen(
        [
            sys.executable,
            str(PEER),
            kind,
            str(domain),
            prefix,
            str(generation),
            json.dumps(options),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert process.stdout is not None
    line = process.stdout.readline()
    assert line.strip() == "ready", f"peer did not start: {line!r}"
    return process


def open_link(link: str, **options: Any) -> Any:
    """One transport of the kind ``link`` names."""
    return open_transport("dds" if link == "dds" else "zenoh", **options)
