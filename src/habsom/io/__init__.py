"""Readers and writers at the edge: robot logs in, novelty out.

Every reader returns a :class:`ScanLog`; :func:`read_log` picks the reader by sniffing the
file (see :mod:`habsom.io.formats` for the interface: a new format is one new module).
Optional dependencies (``rosbags``, ``mcap``) are imported only when a bag or MCAP is used.
"""

from __future__ import annotations

from habsom.io.csv import Table, read_csv, write_csv
from habsom.io.formats import FORMATS, ReadOptions, detect_format, read_log
from habsom.io.log import ScanLog
from habsom.io.present import Presented, present

__all__ = [
    "FORMATS",
    "Presented",
    "ReadOptions",
    "ScanLog",
    "Table",
    "detect_format",
    "present",
    "read_csv",
    "read_log",
    "write_csv",
]
