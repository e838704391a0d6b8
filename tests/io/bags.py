"""Write small ROS bags and MCAP files with rosbags, for the round-trip tests; read them back."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Writer2
from rosbags.typesys import Stores, get_typestore

T0 = 1_700_000_000 * 10**9
DT = 100_000_000  # 10 Hz


def _hdr(ts: Any, t: int, frame: str, seq: int = 0) -> Any:
    Time = ts.types["builtin_interfaces/msg/Time"]
    Header = ts.types["std_msgs/msg/Header"]
    number = {"seq": seq} if "seq" in Header.__dataclass_fields__ else {}
    return Header(stamp=Time(sec=t // 10**9, nanosec=t % 10**9), frame_id=frame, **number)


def laser_scan(ts: Any, t: int, ranges: NDArray[Any], seq: int = 0) -> Any:
    """A ``sensor_msgs/LaserScan`` of ``ts`` at time ``t`` (ns): beams over -2..2 rad, 0.1..5 m."""
    return ts.types["sensor_msgs/msg/LaserScan"](
        header=_hdr(ts, t, "laser", seq),
        angle_min=-2.0,
        angle_max=2.0,
        angle_increment=4.0 / (len(ranges) - 1),
        time_increment=0.0,
        scan_time=0.1,
        range_min=0.1,
        range_max=5.0,
        ranges=np.asarray(ranges, dtype=np.float32),
        intensities=np.zeros(0, dtype=np.float32),
    )


def _open(
    path: Path, ros: str, storage: str = "sqlite3", version: Literal[8, 9] = 9
) -> tuple[Any, Any]:
    if ros == "1":
        return Writer1(path), get_typestore(Stores.ROS1_NOETIC)
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    return Writer2(path, version=version, storage_plugin=plugin), None


def write_ranges(
    path: Path,
    rings: NDArray[np.float64],
    *,
    ros: str,
    layout: str = "topics",
    store: Stores = Stores.ROS2_HUMBLE,
    storage: str = "sqlite3",
    version: Literal[8, 9] = 9,
    odom: NDArray[np.float64] | None = None,
) -> None:
    """One ``sensor_msgs/Range`` per sonar and ring; ``layout``: a topic or a frame per sonar."""
    writer, ts1 = _open(path, ros, storage, version)
    ts = ts1 or get_typestore(store)
    Range = ts.types["sensor_msgs/msg/Range"]
    extra = {"variance": 0.0} if "variance" in getattr(Range, "__dataclass_fields__", {}) else {}
    ser = ts.serialize_ros1 if ros == "1" else ts.serialize_cdr
    with writer:
        k = rings.shape[1]
        if layout == "topics":
            conns = [
                writer.add_connection(f"/sonar_{j}", Range.__msgtype__, typestore=ts)
                for j in range(k)
            ]
        else:
            conns = [writer.add_connection("/sonar", Range.__msgtype__, typestore=ts)] * k
        oconn = None
        if odom is not None:
            Odo = ts.types["nav_msgs/msg/Odometry"]
            oconn = writer.add_connection("/odom", Odo.__msgtype__, typestore=ts)
        for i, ring in enumerate(rings):
            for j, r in enumerate(ring):
                t = T0 + i * DT + j * 1000
                msg = Range(
                    header=_hdr(ts, t, f"sonar_{j}"),
                    radiation_type=0,
                    field_of_view=0.4,
                    min_range=0.05,
                    max_range=5.0,
                    range=float(r),
                    **extra,
                )
                writer.write(conns[j], t, ser(msg, Range.__msgtype__))
            if oconn is not None and odom is not None:
                writer.write(
                    oconn,
                    T0 + i * DT,
                    ser(_odometry(ts, T0 + i * DT, odom[i]), "nav_msgs/msg/Odometry"),
                )


def _odometry(ts: Any, t: int, xy: NDArray[np.float64]) -> Any:
    T = ts.types
    pose = T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=float(xy[0]), y=float(xy[1]), z=0.0),
        orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
    )
    twist = T["geometry_msgs/msg/Twist"](
        linear=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
        angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
    )
    return T["nav_msgs/msg/Odometry"](
        header=_hdr(ts, t, "odom"),
        child_frame_id="base_link",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)),
    )


def write_scans(
    path: Path, scans: NDArray[np.float32], *, ros: str, storage: str = "sqlite3"
) -> None:
    """One ``sensor_msgs/LaserScan`` per row of ``scans`` (beams over -2..2 rad, 0.1..5 m)."""
    writer, ts1 = _open(path, ros, storage)
    ts = ts1 or get_typestore(Stores.ROS2_HUMBLE)
    Scan = ts.types["sensor_msgs/msg/LaserScan"]
    ser = ts.serialize_ros1 if ros == "1" else ts.serialize_cdr
    with writer:
        conn = writer.add_connection("/scan", Scan.__msgtype__, typestore=ts)
        for i, r in enumerate(scans):
            t = T0 + i * DT
            writer.write(conn, t, ser(laser_scan(ts, t, r), Scan.__msgtype__))


def read_messages(path: Path) -> tuple[dict[str, str], dict[str, list[tuple[int, Any]]]]:
    """A bag's or an MCAP file's topics (topic -> type) and messages (topic -> [(time ns,
    message)]), read with rosbags."""
    from rosbags.highlevel import AnyReader

    got: dict[str, list[tuple[int, Any]]] = defaultdict(list)
    with AnyReader([path]) as r:
        topics = {c.topic: c.msgtype for c in r.connections}
        for c, t, raw in r.messages():
            got[c.topic].append((t, r.deserialize(raw, c.msgtype)))
    return topics, got
