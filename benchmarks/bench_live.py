"""Latency of ``habsom live``: from a scan's receipt to its novelty's publication.

Run: ``.venv/bin/python benchmarks/bench_live.py`` (``--transport zenoh``, ``--seconds``).

A publisher in another process sends ``sensor_msgs/LaserScan`` messages (360 beams) at a
fixed rate over loopback; this process runs the live loop (:func:`habsom.live.runner.run`:
the transport's queue, the scorer, the 10x10 map learning, and publication of
``/habsom/novelty``, ``/habsom/winner`` and ``/habsom/novel``) and measures, for every scan,
the time from the transport taking the message in (``Message.recv_ns``) to the end of the
three publications. Targets: median under 1 ms and 99th percentile under 5 ms at 40 scans/s.
A warm-up round (2 s, not reported) comes first. Then the rate is doubled until scans are lost (dropped from the bounded queue, or never
answered); the highest rate at which every scan was answered is reported. The publisher's
own achieved rate is shown beside it: on a busy machine it, not the scorer, may be the limit.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]

PUBLISHER = r"""
import json, sys, time
import numpy as np
from habsom.transports import open_transport
kind, rate, seconds, options = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), json.loads(sys.argv[4])
t = open_transport(kind, **options)
from rosbags.typesys import Stores, get_typestore
T = get_typestore(Stores.ROS2_JAZZY).types
rng = np.random.default_rng(0)
places = rng.uniform(0.3, 4.8, (5, 360)).astype(np.float32)
t.advertise("/bench/scan", "sensor_msgs/msg/LaserScan")
print("ready", flush=True)
sys.stdin.readline()  # go
n = int(rate * seconds)
start = time.monotonic()
for i in range(n):
    due = start + i / rate
    while time.monotonic() < due:
        time.sleep(max(0.0, min(0.002, due - time.monotonic())))
    ns = time.time_ns()
    hdr = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9), frame_id="laser")
    msg = T["sensor_msgs/msg/LaserScan"](header=hdr, angle_min=-3.14, angle_max=3.14,
        angle_increment=6.28 / 359, time_increment=0.0, scan_time=1 / rate, range_min=0.1,
        range_max=5.0, ranges=places[i % 5] + np.float32(0.01) * (i % 7),
        intensities=np.zeros(0, dtype=np.float32))
    t.publish("/bench/scan", "sensor_msgs/msg/LaserScan", msg)
print(json.dumps({"sent": n, "seconds": time.monotonic() - start}), flush=True)
time.sleep(1.0)
t.close()
"""


def one_rate(kind: str, rate: float, seconds: float, domain: int, port: int) -> dict[str, Any]:
    """Publish at ``rate`` for ``seconds``; what the live loop answered and how fast."""
    from habsom import NoveltyFilter
    from habsom.live.runner import TransportSource, run
    from habsom.live.scorer import LiveScorer
    from habsom.pipeline import ScoreConfig
    from habsom.sinks.ros import TransportSink
    from habsom.transports import open_transport

    if kind == "dds":
        mine: dict[str, Any] = {"domain_id": domain}
        theirs: dict[str, Any] = {"domain_id": domain}
    else:
        mine = {"listen": [f"tcp/127.0.0.1:{port}"], "connect": []}
        theirs = {"connect": [f"tcp/127.0.0.1:{port}"]}
    transport = open_transport(kind, queue_size=256, **mine)
    source = TransportSource(transport, scan_topics=["/bench/scan"])
    sink = TransportSink(transport)
    scorer = LiveScorer(NoveltyFilter(16, seed=0), ScoreConfig())
    pub = subprocess.Popen(
        [sys.executable, "-c", PUBLISHER, kind, str(rate), str(seconds), json.dumps(theirs)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        cwd=ROOT,
    )
    try:
        assert pub.stdout is not None and pub.stdin is not None
        assert pub.stdout.readline().strip() == "ready"
        time.sleep(2.0)  # discovery
        stop = threading.Event()
        timer = threading.Timer(seconds + 3.0, stop.set)
        timer.start()
        pub.stdin.write("go\n")
        pub.stdin.flush()
        stats = run(source, scorer, sinks=[sink], stop=stop, poll_s=0.05)
        timer.cancel()
        report = json.loads(pub.stdout.readline())
        pub.wait(timeout=30)
    finally:
        if pub.poll() is None:
            pub.kill()
        transport.close()
    lat = stats.latency_ms()
    return {
        "rate": rate,
        "sent": report["sent"],
        "achieved": report["sent"] / report["seconds"],
        "answered": stats.results,
        "dropped": transport.dropped,
        "rejected": scorer.counts.n_rejected,
        **{f"{k}_ms": v for k, v in lat.items()},
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--transport", choices=["dds", "zenoh"], default="dds")
    ap.add_argument("--seconds", type=float, default=10.0, help="per rate")
    ap.add_argument("--max-rate", type=float, default=5120.0)
    args = ap.parse_args()
    from habsom.live.runner import warm_up

    warm_up()
    import socket

    def port() -> int:
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            p: int = s.getsockname()[1]
        return p

    print(f"command: {' '.join(['python', *sys.argv])}")
    print(f"transport: {args.transport} over loopback; {args.seconds:g} s per rate\n")
    print(
        "| rate (scans/s) | sent | publisher achieved | answered | dropped | median ms | p99 ms | max ms |"
    )
    print("|---|---|---|---|---|---|---|---|")
    held = None
    first: dict[str, Any] | None = None
    rate = 40.0
    domain = 140
    one_rate(args.transport, 40.0, 2.0, domain, port())  # warm-up round, not reported
    domain += 1
    while rate <= args.max_rate:
        r = one_rate(args.transport, rate, args.seconds, domain, port())
        domain += 1
        first = first or r
        print(
            f"| {rate:g} | {r['sent']} | {r['achieved']:.0f} | {r['answered']} | {r['dropped']} "
            f"| {r.get('median_ms', float('nan')):.3f} | {r.get('p99_ms', float('nan')):.3f} "
            f"| {r.get('max_ms', float('nan')):.3f} |",
            flush=True,
        )
        if r["answered"] != r["sent"] or r["dropped"]:
            break
        held = r
        rate *= 2
    assert first is not None
    med, p99 = first.get("median_ms", float("inf")), first.get("p99_ms", float("inf"))
    print()
    print(
        f"at 40 scans/s: median {med:.3f} ms (target < 1: {'met' if med < 1 else 'NOT met'}), "
        f"99th percentile {p99:.3f} ms (target < 5: {'met' if p99 < 5 else 'NOT met'})"
    )
    if held is None:
        print("no rate was held without losing scans")
    else:
        print(
            f"highest rate held without dropping: {held['rate']:g} scans/s requested, "
            f"{held['achieved']:.0f} achieved by the publisher, every scan answered"
            + ("" if held["rate"] * 2 <= args.max_rate else " (the highest rate tried)")
        )


if __name__ == "__main__":
    main()
