"""`habsom live --foxglove`: a WebSocket client subscribes to the Foxglove server of a replay,
lists its channels and decodes the novelty, which equals the stream's (the run's CSV)."""

from __future__ import annotations

import asyncio
import json
import re
import struct
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import websockets
from websockets.typing import Subprotocol

from habsom.io import read_csv
from habsom.io.mcap_out import CHANNELS, ros2_store

ROOT = Path(__file__).resolve().parents[2]
BAG = ROOT / "data" / "ros-laserscan" / "scan_tools_demo_big.bag"
HABSOM = Path(sys.executable).parent / "habsom"
SUBPROTOCOL = Subprotocol("foxglove.sdk.v1")  # the sdk's name of the Foxglove WebSocket protocol


def _listening(port: int) -> set[str]:
    """Local addresses listening on ``port`` (IPv4, from /proc/net/tcp)."""
    found = set()
    for line in Path("/proc/net/tcp").read_text().splitlines()[1:]:
        local, state = line.split()[1], line.split()[3]
        addr, p = local.split(":")
        if int(p, 16) == port and state == "0A":
            found.add(".".join(str(b) for b in reversed(bytes.fromhex(addr))))
    return found


async def _client(
    port: int, proc: subprocess.Popen[str]
) -> tuple[list[dict[str, Any]], dict[str, list[tuple[int, bytes]]]]:
    channels: list[dict[str, Any]] = []
    got: dict[str, list[tuple[int, bytes]]] = {}
    async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL]) as ws:
        assert ws.subprotocol == SUBPROTOCOL
        by_sub: dict[int, str] = {}
        try:
            async for frame in ws:
                if isinstance(frame, str):
                    msg = json.loads(frame)
                    if msg["op"] == "advertise":
                        channels.extend(msg["channels"])
                        subs = [{"id": k, "channelId": c["id"]} for k, c in enumerate(channels)]
                        by_sub = {s["id"]: c["topic"] for s, c in zip(subs, channels, strict=True)}
                        await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                    continue
                assert frame[0] == 1  # message data
                sub, t = struct.unpack_from("<IQ", frame, 1)
                got.setdefault(by_sub[sub], []).append((t, bytes(frame[13:])))
        except websockets.ConnectionClosed:
            pass  # the replay ended and the server stopped
    return channels, got


def test_foxglove_server_serves_the_stream(tmp_path: Path) -> None:
    table_path = tmp_path / "live.csv"
    cmd = [str(HABSOM), "live", str(BAG), "--foxglove", "--foxglove-port", "0", "--speed", "4",
           "--out", str(table_path)]  # fmt: skip
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    try:
        assert proc.stderr is not None
        port = None
        for line in proc.stderr:
            m = re.search(r"ws://127\.0\.0\.1:(\d+)", line)
            if m:
                port = int(m.group(1))
                break
        assert port is not None, "the server's address was not printed"
        assert _listening(port) == {"127.0.0.1"}  # loopback only, by default
        channels, got = asyncio.run(asyncio.wait_for(_client(port, proc), timeout=120))
        rest = proc.stderr.read()
        assert proc.wait(timeout=60) == 0, rest
    finally:
        proc.kill()
    topics = {c["topic"]: c for c in channels}
    assert set(topics) == {*CHANNELS, "/scan"}
    for topic, c in topics.items():
        assert (c["encoding"], c["schemaEncoding"]) == ("cdr", "ros2msg")
        assert c["schemaName"] == CHANNELS.get(topic, "sensor_msgs/msg/LaserScan")

    store = ros2_store()
    table = read_csv(table_path)
    want_t = np.round(table.column("time_s") * 1e9).astype(np.int64)
    want = dict(zip(want_t.tolist(), table.column("novelty").tolist(), strict=True))
    novelty = [
        (t, store.deserialize_cdr(d, "std_msgs/msg/Float32").data)
        for t, d in got["/habsom/novelty"]
    ]
    assert len(novelty) >= 200, f"only {len(novelty)} of {len(want)} novelty messages arrived"
    for t, v in novelty:
        near = min(want, key=lambda w: abs(w - t))
        assert abs(near - t) < 2000  # the CSV's seconds, to ns
        assert v == np.float32(want[near])
    winners = [
        store.deserialize_cdr(d, "std_msgs/msg/Int32").data for _, d in got["/habsom/winner"]
    ]
    assert len(winners) == len(novelty)
    scan = store.deserialize_cdr(got["/scan"][-1][1], "sensor_msgs/msg/LaserScan")
    assert scan.ranges.size == 16 and scan.angle_increment > 0
    img = store.deserialize_cdr(got["/habsom/efficacy"][-1][1], "sensor_msgs/msg/Image")
    eff = np.frombuffer(img.data.tobytes(), dtype="<f4").reshape(img.height, img.width)
    assert eff.shape == (10, 10) and 0.0 <= eff.min() < 1.0


def test_the_shipped_layout_is_the_generated_one_and_names_served_topics() -> None:
    from habsom.live.foxglove import SCAN_TOPIC, layout_json

    shipped = json.loads((ROOT / "foxglove" / "habsom.json").read_text())
    assert shipped == json.loads(layout_json())
    text = json.dumps(shipped)
    named = set(re.findall(r'"(/[a-z_/]+?)(?:\.data)?"', text))
    assert named and named <= {*CHANNELS, SCAN_TOPIC}, named
    assert {"/habsom/novelty", "/habsom/efficacy", SCAN_TOPIC} <= named
