"""Novelty out as a bare MCAP file of ROS 2 messages (``mcap`` + ``mcap-ros2-support``).

Topics: ``/habsom/novelty`` (``std_msgs/msg/Float32``, one message a presented scan) and
``/habsom/inputs`` (``std_msgs/msg/Float32MultiArray``, the presented inputs), both stamped
with the input's own timestamps (log and publish time, ns), so Foxglove or
``ros2 bag play`` shows the novelty in line with the robot's data.
"""

from __future__ import annotations

import os

import numpy as np
from numpy.typing import NDArray

from habsom._atomic import atomic_path
from habsom.errors import InputError

__all__ = ["INPUTS_TOPIC", "NOVELTY_TOPIC", "write_mcap"]

NOVELTY_TOPIC = "/habsom/novelty"
INPUTS_TOPIC = "/habsom/inputs"

_FLOAT32 = "float32 data\n"
_FLOAT32_MULTI = """std_msgs/MultiArrayLayout layout
float32[] data
================================================================================
MSG: std_msgs/MultiArrayLayout
std_msgs/MultiArrayDimension[] dim
uint32 data_offset
================================================================================
MSG: std_msgs/MultiArrayDimension
string label
uint32 size
uint32 stride
"""


def write_mcap(
    path: str | os.PathLike[str],
    stamp_ns: NDArray[np.int64],
    novelty: NDArray[np.float64],
    inputs: NDArray[np.float64] | None = None,
) -> None:
    """Write novelty (and inputs) to ``path`` atomically (temporary file, then rename).

    Raises
    ------
    InputError
        A time before 0 ns (MCAP times are unsigned nanoseconds since 1970).
    """
    from mcap.writer import CompressionType
    from mcap_ros2.writer import Writer

    if len(stamp_ns) and int(np.min(stamp_ns)) < 0:
        raise InputError(
            f"cannot write {path}: MCAP times are nanoseconds from 0 (1970), and this log's "
            f"times start at {int(np.min(stamp_ns)) / 1e9:.6g} s: write a .csv instead"
        )

    with atomic_path(path) as tmp, tmp.open("wb") as fh:
        w = Writer(fh, compression=CompressionType.NONE)
        s_nov = w.register_msgdef("std_msgs/msg/Float32", _FLOAT32)
        s_in = w.register_msgdef("std_msgs/msg/Float32MultiArray", _FLOAT32_MULTI)
        for k, (t, v) in enumerate(zip(stamp_ns.tolist(), novelty.tolist(), strict=True)):
            w.write_message(NOVELTY_TOPIC, s_nov, {"data": v}, t, t, sequence=k)
            if inputs is not None:
                layout = {"dim": [], "data_offset": 0}
                msg = {"layout": layout, "data": inputs[k].tolist()}
                w.write_message(INPUTS_TOPIC, s_in, msg, t, t, sequence=k)
        w.finish()  # type: ignore[no-untyped-call]  # mcap-ros2 ships no annotation here
