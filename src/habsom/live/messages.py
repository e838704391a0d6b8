"""ROS messages in, scans out; novelty messages out.

Readings are taken from message objects by their field names, so a message built by
``rosbags`` and one received by ``rclpy`` read the same: ``sensor_msgs/LaserScan`` (reduced to
sectors), ``sensor_msgs/Range`` (one reading of a ring) and ``nav_msgs/Odometry`` (the
position). Anything else, or a message whose fields do not hold what its type says, is a
:class:`MessageError`, which the caller counts and skips.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from habsom.errors import InputError
from habsom.io.mcap_out import CHANNELS, NOVEL_TOPIC, NOVELTY_TOPIC, WINNER_TOPIC

__all__ = [
    "BOOL",
    "FLOAT32",
    "INT32",
    "LASER",
    "ODOMETRY",
    "OUTPUT_TOPICS",
    "RANGE",
    "MessageError",
    "laser_scan",
    "msgtype_of",
    "odometry_xy",
    "range_reading",
    "stamp_ns",
]

LASER = "sensor_msgs/msg/LaserScan"
RANGE = "sensor_msgs/msg/Range"
ODOMETRY = "nav_msgs/msg/Odometry"
FLOAT32 = "std_msgs/msg/Float32"
INT32 = "std_msgs/msg/Int32"
BOOL = "std_msgs/msg/Bool"

#: What ``habsom live`` publishes: topic -> type (novelty, winner, novel flag), as recorded.
OUTPUT_TOPICS: dict[str, str] = {t: CHANNELS[t] for t in (NOVELTY_TOPIC, WINNER_TOPIC, NOVEL_TOPIC)}

_SHORT = {
    "LaserScan": LASER,
    "Range": RANGE,
    "Odometry": ODOMETRY,
}


class MessageError(InputError):
    """A message that cannot be scored: wrong type, size or contents (counted, skipped)."""


def msgtype_of(msg: Any) -> str:
    """The ROS type name of a message object (``rosbags`` or ``rclpy``), by its class."""
    name = getattr(msg, "__msgtype__", None)
    if isinstance(name, str):
        return name
    cls = type(msg).__name__
    module = type(msg).__module__ or ""
    if cls in _SHORT and module.split(".")[0] in _SHORT[cls]:
        return _SHORT[cls]
    return f"{module}.{cls}"


def stamp_ns(msg: Any, fallback_ns: int) -> int:
    """``header.stamp`` in ns, or ``fallback_ns`` where it is zero (a source without a clock)."""
    try:
        s = msg.header.stamp
        ns = int(s.sec) * 10**9 + int(getattr(s, "nanosec", getattr(s, "nsec", 0)))
    except (AttributeError, TypeError, ValueError) as exc:
        raise MessageError(f"no header stamp ({exc})") from None
    return ns if ns > 0 else fallback_ns


def laser_scan(msg: Any, sectors: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """A LaserScan's ranges reduced to ``sectors`` sectors, and the sectors' bearings."""
    from habsom.io.rings import sector_angles
    from habsom.io.rings import sectors as reduce

    try:
        r = np.asarray(msg.ranges, dtype=np.float64)
        lo, hi = float(msg.range_min), float(msg.range_max)
        a0, da = float(msg.angle_min), float(msg.angle_increment)
    except (AttributeError, TypeError, ValueError) as exc:
        raise MessageError(f"not a LaserScan ({exc})") from None
    if r.ndim != 1:
        raise MessageError(f"LaserScan ranges of shape {r.shape}")
    if not (math.isfinite(a0) and math.isfinite(da)):
        raise MessageError("LaserScan angles are not finite")
    try:
        values = reduce(r, sectors, range_min=lo, range_max=hi)
    except InputError as exc:
        raise MessageError(str(exc)) from None
    return values, sector_angles(r.size, sectors, angle_min=a0, angle_increment=da)


def range_reading(msg: Any) -> float:
    """A Range reading under REP 117 (see :func:`habsom.io.rosbag.range_value`)."""
    try:
        r = float(msg.range)
        top = float(msg.max_range)
    except (AttributeError, TypeError, ValueError) as exc:
        raise MessageError(f"not a Range ({exc})") from None
    if r == -math.inf:
        return 0.0
    if math.isnan(r):
        return r
    if r < 0:
        raise MessageError(f"Range reading {r} m is negative")
    return math.inf if r > top else r


def odometry_xy(msg: Any) -> tuple[float, float]:
    """An Odometry message's position (m)."""
    try:
        p = msg.pose.pose.position
        x, y = float(p.x), float(p.y)
    except (AttributeError, TypeError, ValueError) as exc:
        raise MessageError(f"not an Odometry ({exc})") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise MessageError(f"Odometry position ({x}, {y}) is not finite")
    return x, y
