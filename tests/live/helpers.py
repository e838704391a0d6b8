"""Scans to publish, a bag of them, ``habsom live`` in its own process, loopback links."""

from __future__ import annotations

import itertools
import os
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.rosbag2 import Writer
from rosbags.typesys import Stores, get_typestore

STORE = get_typestore(Stores.ROS2_JAZZY)
T = STORE.types
LASER = "sensor_msgs/msg/LaserScan"
ODOM = "nav_msgs/msg/Odometry"
T0 = 1_700_000_000 * 10**9
DT = 25_000_000  # 40 scans a second
_domains = itertools.count()


def worker_index() -> int:
    """The pytest-xdist worker's number (0 outside xdist)."""
    return int(os.environ.get("PYTEST_XDIST_WORKER", "gw0").removeprefix("gw") or 0)


def next_domain() -> int:
    """A DDS domain id that no other test of this run uses (100-139)."""
    return 100 + 20 * (worker_index() % 2) + next(_domains) % 20


def free_port() -> int:
    """A free TCP port on 127.0.0.1."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
    return port


def header(t: int, frame: str) -> Any:
    stamp = T["builtin_interfaces/msg/Time"](sec=t // 10**9, nanosec=t % 10**9)
    return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)


def laser_scans(n: int, seed: int = 0, beams: int = 90) -> list[Any]:
    """LaserScans revisiting three places (float32 ranges, some invalid beams)."""
    rng = np.random.default_rng(seed)
    places = rng.uniform(0.3, 4.8, (3, beams))
    out = []
    for i in range(n):
        r = (places[rng.integers(3)] + rng.normal(0, 0.03, beams)).astype(np.float32)
        r[::13] = np.inf
        r[5::17] = np.nan
        out.append(
            T[LASER](
                header=header(T0 + i * DT, "laser"),
                angle_min=np.float32(-2.0),
                angle_max=np.float32(2.0),
                angle_increment=np.float32(4.0 / (beams - 1)),
                time_increment=np.float32(0.0),
                scan_time=np.float32(0.025),
                range_min=np.float32(0.1),
                range_max=np.float32(5.0),
                ranges=r,
                intensities=np.zeros(0, dtype=np.float32),
            )
        )
    return out


def odometry(i: int) -> Any:
    g = "geometry_msgs/msg/"
    pose = T[g + "Pose"](
        position=T[g + "Point"](x=0.01 * i, y=0.0, z=0.0),
        orientation=T[g + "Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
    )
    twist = T[g + "Twist"](
        linear=T[g + "Vector3"](x=0.0, y=0.0, z=0.0),
        angular=T[g + "Vector3"](x=0.0, y=0.0, z=0.0),
    )
    return T[ODOM](
        header=header(T0 + i * DT, "odom"),
        child_frame_id="base_link",
        pose=T[g + "PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
        twist=T[g + "TwistWithCovariance"](twist=twist, covariance=np.zeros(36)),
    )


def write_bag(path: Path, scans: list[Any], topic: str = "/scan") -> None:
    """A ROS 2 bag of ``scans``, each logged at its stamp."""
    with Writer(path, version=9) as w:
        conn = w.add_connection(topic, LASER, typestore=STORE)
        for m in scans:
            t = int(m.header.stamp.sec) * 10**9 + int(m.header.stamp.nanosec)
            w.write(conn, t, bytes(STORE.serialize_cdr(m, LASER)))


def habsom_cmd(*args: str) -> list[str]:
    code = "import sys; from habsom.cli import main; sys.argv[0] = 'habsom'; main()"
    return [sys.executable, "-c", code, *args]


def start_live(*args: str) -> subprocess.Popen[str]:
    """``habsom live ARGS`` in its own process (stderr captured)."""
    return subprocess.Popen(
        habsom_cmd("live", *args), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def wait_until(cond: Callable[[], bool], timeout: float, step: float = 0.02) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(step)
    return cond()


def loopback_links(kind: str) -> tuple[list[str], list[str]]:
    """The options of a publisher (``habsom replay``, ``habsom sim publish``) and of ``habsom
    live`` for one loopback link: DDS on a domain of its own (bound to ``lo``, the commands'
    default), or Zenoh listening on a free ``tcp/127.0.0.1`` port."""
    if kind == "dds":
        d = ["--domain-id", str(next_domain())]
        return ["--to", "dds", *d], ["--source", "dds", *d]
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    return ["--to", "zenoh", "--listen", endpoint], ["--source", "zenoh", "--connect", endpoint]


def run_pair(
    robot_cmd: list[str], live_cmd: list[str], live_timeout: float, robot_timeout: float
) -> tuple[subprocess.CompletedProcess[str], int, str]:
    """Start the publisher ``robot_cmd``, run ``live_cmd`` to its end, then wait for the
    publisher (killed if it outlives ``robot_timeout``): live's result, and the publisher's
    return code and stderr."""
    robot = subprocess.Popen(robot_cmd, stderr=subprocess.PIPE, text=True)
    try:
        live = subprocess.run(live_cmd, capture_output=True, text=True, timeout=live_timeout)
        _, robot_err = robot.communicate(timeout=robot_timeout)
    finally:
        if robot.poll() is None:
            robot.kill()
            robot.wait()
    return live, robot.returncode, robot_err
