"""ROS 2 messages for the transport tests, and field-by-field comparison.

Every value is exactly representable in its field's type, so a message that crossed a
transport must come back equal, not merely close.
"""

from __future__ import annotations

import dataclasses
import os
import socket
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from habsom.transports._ros import typestore

STORE = typestore("jazzy")
T = STORE.types

SCAN = "sensor_msgs/msg/LaserScan"
RANGE = "sensor_msgs/msg/Range"
ODOM = "nav_msgs/msg/Odometry"
FLOAT32 = "std_msgs/msg/Float32"
INT32 = "std_msgs/msg/Int32"
BOOL = "std_msgs/msg/Bool"


def header(seq: int, frame: str) -> Any:
    return T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=1_700_000_000 + seq, nanosec=250_000 * seq),
        frame_id=frame,
    )


def laser_scan(seq: int) -> Any:
    ranges = (np.arange(16, dtype=np.float32) * 0.25 + seq).astype(np.float32)
    ranges[3] = np.inf  # REP 117: nothing in range
    ranges[5] = np.nan  # REP 117: no valid reading
    return T[SCAN](
        header=header(seq, "base_laser"),
        angle_min=np.float32(-1.5),
        angle_max=np.float32(1.5),
        angle_increment=np.float32(0.1875),
        time_increment=np.float32(0.0),
        scan_time=np.float32(0.025),
        range_min=np.float32(0.125),
        range_max=np.float32(5.0),
        ranges=ranges,
        intensities=np.linspace(0, 1, 16, dtype=np.float32),
    )


def sonar_range(seq: int) -> Any:
    return T[RANGE](
        header=header(seq, f"sonar_{seq % 16}"),
        radiation_type=T[RANGE].ULTRASOUND,
        field_of_view=np.float32(0.5),
        min_range=np.float32(0.25),
        max_range=np.float32(4.0),
        range=np.float32(1.0 + seq / 8),
        variance=np.float32(0.0625),
    )


def odometry(seq: int) -> Any:
    g = "geometry_msgs/msg/"
    covariance = np.arange(36, dtype=np.float64) / 64
    return T[ODOM](
        header=header(seq, "odom"),
        child_frame_id="base_link",
        pose=T[g + "PoseWithCovariance"](
            pose=T[g + "Pose"](
                position=T[g + "Point"](x=0.5 * seq, y=-0.25, z=0.0),
                orientation=T[g + "Quaternion"](x=0.0, y=0.0, z=0.6, w=0.8),
            ),
            covariance=covariance,
        ),
        twist=T[g + "TwistWithCovariance"](
            twist=T[g + "Twist"](
                linear=T[g + "Vector3"](x=0.3, y=0.0, z=0.0),
                angular=T[g + "Vector3"](x=0.0, y=0.0, z=-0.125),
            ),
            covariance=covariance[::-1].copy(),
        ),
    )


def float32(value: float) -> Any:
    return T[FLOAT32](data=np.float32(value))


BUILDERS: dict[str, Callable[[int], Any]] = {SCAN: laser_scan, RANGE: sonar_range, ODOM: odometry}


def assert_same(got: Any, want: Any, path: str = "msg") -> None:
    """Assert two rosbags messages equal field by field (NaN equal to NaN)."""
    if dataclasses.is_dataclass(want):
        assert type(got).__name__ == type(want).__name__, path
        for field in dataclasses.fields(want):
            assert_same(getattr(got, field.name), getattr(want, field.name), f"{path}.{field.name}")
    elif isinstance(want, np.ndarray):
        assert isinstance(got, np.ndarray), path
        assert got.dtype == want.dtype, path
        np.testing.assert_array_equal(got, want, err_msg=path)
    elif isinstance(want, float) and np.isnan(want):
        assert np.isnan(got), path
    else:
        assert got == want, f"{path}: {got!r} != {want!r}"


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on now."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port: int = sock.getsockname()[1]
        return port


def worker_index() -> int:
    """0, 1, ... for pytest-xdist workers gw0, gw1, ...; 0 without xdist."""
    return int(os.environ.get("PYTEST_XDIST_WORKER", "gw0").removeprefix("gw") or 0)


def unique_prefix(label: str) -> str:
    """A topic namespace no other test run on this machine uses."""
    return f"/t{os.getpid()}_{time.monotonic_ns() % 10**9}_{label}"


def wait_until(check: Callable[[], bool], timeout: float, step: float = 0.02) -> bool:
    """Poll ``check`` until it is true or ``timeout`` seconds have passed."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if check():
            return True
        time.sleep(step)
    return check()
