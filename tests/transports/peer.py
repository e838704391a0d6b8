"""A robot-side publisher in its own process, for the transport tests.

    python peer.py KIND DOMAIN PREFIX GENERATION [OPTIONS_JSON]

publishes, every 20 ms, a LaserScan, a Range and an Odometry (``messages.BUILDERS``,
sequence number i) on PREFIX/scan, PREFIX/range and PREFIX/odom, and an Int32
GENERATION * 100000 + i on PREFIX/count. It stops by itself after 30 s, so a test that
fails never leaves it behind.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from habsom.transports import open_transport
from tests.transports.messages import BUILDERS, INT32, T

TOPICS = {"scan": "sensor_msgs/msg/LaserScan", "range": "sensor_msgs/msg/Range"}
TOPICS["odom"] = "nav_msgs/msg/Odometry"


def main() -> None:
    kind, domain, prefix, generation = sys.argv[1], int(sys.argv[2]), sys.argv[3], int(sys.argv[4])
    options = json.loads(sys.argv[5]) if len(sys.argv) > 5 else {}
    transport = open_transport(kind, domain_id=domain, **options)
    for name, msgtype in TOPICS.items():
        transport.advertise(f"{prefix}/{name}", msgtype)
    transport.advertise(f"{prefix}/count", INT32)
    print("ready", flush=True)
    deadline = time.monotonic() + 30.0
    i = 0
    try:
        while time.monotonic() < deadline:
            for name, msgtype in TOPICS.items():
                transport.publish(f"{prefix}/{name}", msgtype, BUILDERS[msgtype](i))
            transport.publish(f"{prefix}/count", INT32, T[INT32](data=generation * 100_000 + i))
            i += 1
            time.sleep(0.02)
    finally:
        transport.close()


if __name__ == "__main__":
    main()
