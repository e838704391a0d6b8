"""CSV logs of ranges or normalised inputs: one scan per row, header optional, labels allowed.

Columns are recognised by name where there is a header: ``range_*`` / ``sonar_*`` are ranges
in metres, ``input_*`` normalised inputs; ``time_s`` / ``time`` / ``t`` the time in seconds;
``x_m``, ``y_m`` (or ``x``, ``y``) odometry; ``distance_m`` the path length. Without those
prefixes every numeric column that is not time or pose is part of the scan. Non-numeric
columns (a class label) are kept aside.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from habsom.errors import InputError
from habsom.io.csv import Table, read_csv
from habsom.io.formats import ReadOptions
from habsom.io.log import Kind, ScanLog

__all__ = ["META_COLUMNS", "READER", "scan_columns", "table_to_log"]

#: Columns that describe a scan rather than being part of it.
META_COLUMNS = frozenset(
    {"time_s", "time", "t", "distance_m", "x_m", "y_m", "heading_rad", "x", "y"}
)
_RANGE_PREFIXES = ("sonar_", "range_")


def scan_columns(names: list[str]) -> list[str]:
    """The columns that make up a scan: ``sonar_*`` / ``range_*`` / ``input_*`` if any, else
    every numeric column that is not time or pose."""
    for prefix in (*_RANGE_PREFIXES, "input_"):
        chosen = [n for n in names if n.startswith(prefix)]
        if chosen:
            return chosen
    return [n for n in names if n not in META_COLUMNS]


def table_to_log(table: Table, source: Path, kind: Kind | None = None) -> ScanLog:
    """A :class:`ScanLog` from a parsed table (see the module docstring for the columns)."""
    cols = scan_columns(table.names)
    if not cols:
        raise InputError(f"{source}: no scan columns among {table.names}")
    values = np.column_stack([table.column(c) for c in cols])
    if kind is None:
        kind = "ranges" if cols[0].startswith(_RANGE_PREFIXES) else "inputs"
    stamp = None
    for name in ("time_s", "time", "t"):
        if name in table.names:
            stamp = np.round(table.column(name) * 1e9).astype(np.int64)
            break
    xy = None
    for xn, yn in (("x_m", "y_m"), ("x", "y")):
        if xn in table.names and yn in table.names:
            xy = np.column_stack([table.column(xn), table.column(yn)])
            break
    dist = table.column("distance_m") if "distance_m" in table.names else None
    return ScanLog(values, kind, stamp_ns=stamp, xy=xy, distance_m=dist, labels=table.labels)


class _CsvReader:
    name = "csv"

    def sniff(self, path: Path) -> bool:
        return path.is_file()

    def read(self, path: Path, options: ReadOptions) -> ScanLog:
        return table_to_log(read_csv(path), path, options.kind)


READER = _CsvReader()
