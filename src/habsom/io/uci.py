"""The UCI wall-following robot files (Freire, Veloso & Barreto 2010): 24 or 4 real sonars.

``sensor_readings_24.data``: no header, 24 ranges in metres (US1..US24, 15 degrees apart,
clockwise from US1, which UCI's notes put at the front), then the action label;
``sensor_readings_4.data``: front, left, right, back. Rows are in time order at 9 Hz and carry
no time or odometry, so the reader gives each row the time ``i / 9`` s and says so.
Readings near 5 m mean no echo; they are kept as they are (the paper's 4 m threshold in
:func:`habsom.ranges_to_inputs` maps them to 0 anyway).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from habsom.errors import InputError
from habsom.io.csv import read_csv
from habsom.io.formats import ReadOptions
from habsom.io.log import ScanLog
from habsom.io.rings import ring_angles
from habsom.io.sniff import SNIFF_CHARS

__all__ = ["LABELS", "RATE_HZ", "READER"]

#: The documented sampling rate of the UCI robot (Hz).
RATE_HZ = 9.0
#: The four action labels of the UCI files.
LABELS = frozenset({"Move-Forward", "Sharp-Right-Turn", "Slight-Right-Turn", "Slight-Left-Turn"})
_NAME = re.compile(r"sensor_readings_(24|4)\.data$")
# Bearings (rad, counter-clockwise from the front) of the 4-sensor file's columns.
_FOUR = np.deg2rad([0.0, 90.0, 270.0, 180.0])


class _UciReader:
    name = "uci"

    def sniff(self, path: Path) -> bool:
        if _NAME.search(path.name):
            return True
        try:
            with path.open(encoding="utf-8") as fh:
                first = fh.readline(SNIFF_CHARS).strip().split(",")
        except (OSError, UnicodeDecodeError):
            return False
        return len(first) in (25, 5) and first[-1] in LABELS

    def read(self, path: Path, options: ReadOptions) -> ScanLog:
        table = read_csv(path)
        n = table.data.shape[1]
        if n not in (24, 4) or len(table.labels) != 1:
            raise InputError(
                f"{path}: a UCI wall-following file has 24 or 4 ranges and a label a row, "
                f"found {n} numeric and {len(table.labels)} label columns"
            )
        angles = ring_angles(24, clockwise=True) if n == 24 else _FOUR
        stamp = np.round(np.arange(table.data.shape[0]) * (1e9 / RATE_HZ)).astype(np.int64)
        (labels,) = table.labels.values()
        return ScanLog(
            table.data,
            options.kind or "ranges",
            angles=angles,
            stamp_ns=stamp,
            labels={"label": labels},
            notes=[
                f"UCI file: no timestamps, times are row / {RATE_HZ:g} Hz; no odometry",
            ],
        )


READER = _UciReader()
