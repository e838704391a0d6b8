"""A CSV table as a scan log: which columns make a scan, what they mean, and the CSV reader.

This module's job is the meaning of a table's columns: it maps them (:func:`map_columns`,
:class:`ColumnMap`), turns a table into a :class:`~habsom.io.log.ScanLog`, and is the ``csv``
reader of :func:`habsom.io.read_log`. The text itself (delimiters, header, cells, writing)
is :mod:`habsom.io.csv`'s job.

Columns are recognised by name where there is a header: ``range_*`` / ``sonar_*`` are ranges
in metres, ``input_*`` normalised inputs; ``time_s`` / ``time`` / ``t`` the time in seconds;
``x_m``, ``y_m`` (or ``x``, ``y``) odometry; ``distance_m`` the path length. Non-numeric
columns (a class label) are kept aside. Other names are mapped with
``ReadOptions(range_columns=..., time_column=...)`` (``--range-columns``, ``--time-column``):
names, globs (``front*``) or ranges of column positions (``1-16``, counted from 0, both ends
included, as ``col0``, ``col1``, ... of a headerless file). A header whose columns are none
of these, and not mapped, is refused with a message that says how to map it; a file without
a header gives every numeric column that is not time or pose to the scan.

Cell by cell: an empty or ``nan`` scan cell is no echo (REP 117, as the bag reader reads
NaN): ``+inf`` for ranges, 0 for inputs, with a note; an input outside ``[0, 1]`` is refused
(it is most likely a range in metres); a time must be a finite number of seconds (within
+-292 years of 0, as nanoseconds in int64); a position or distance must be finite.
"""

from __future__ import annotations

import fnmatch
import itertools
import os
import re
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from habsom.errors import InputError
from habsom.io.csv import BLOCK_ROWS, Table, iter_tables, read_csv, short_columns
from habsom.io.formats import ReadOptions
from habsom.io.log import Kind, ScanLog
from habsom.io.times import TimeCheck, fill_non_finite

if TYPE_CHECKING:
    from habsom.io.stream import ScanStream

__all__ = [
    "META_COLUMNS",
    "READER",
    "ColumnMap",
    "iter_blocks",
    "map_columns",
    "scan_columns",
    "select_columns",
    "table_to_log",
]

#: Columns that describe a scan rather than being part of it.
META_COLUMNS = frozenset(
    {"time_s", "time", "t", "distance_m", "x_m", "y_m", "heading_rad", "x", "y"}
)
_RANGE_PREFIXES = ("sonar_", "range_")
_TIME_NAMES = ("time_s", "time", "t")
_SPAN = re.compile(r"^(\d+)(?:-(\d+))?$")
_MAX_TIME_S = (2**63 - 1) / 1e9
_DEFAULT_SECTORS = 16


def scan_columns(names: list[str]) -> list[str]:
    """The columns that make up a scan: ``sonar_*`` / ``range_*`` / ``input_*`` if any, else
    every numeric column that is not time or pose."""
    for prefix in (*_RANGE_PREFIXES, "input_"):
        chosen = [n for n in names if n.startswith(prefix)]
        if chosen:
            return chosen
    return [n for n in names if n not in META_COLUMNS]


def select_columns(columns: Sequence[str], specs: Sequence[str], what: str) -> list[str]:
    """Columns named by ``specs``: names, globs or ``A-B`` position ranges, in order.

    Each spec may hold several, separated by commas. Positions count from 0 over every
    column of the file; ``A-B`` includes both ends. ``what`` names the parameter that gave
    ``specs``, in an error's message.

    Examples
    --------
    >>> cols = ["timestamp", "front", "front_left", "left", "label"]
    >>> select_columns(cols, ["front*", "left"], "`range_columns`")
    ['front', 'front_left', 'left']
    >>> select_columns(cols, ["1-2"], "`range_columns`")
    ['front', 'front_left']
    """
    out: list[str] = []
    seen: set[str] = set()
    for spec in (s.strip() for group in specs for s in group.split(",")):
        if not spec:
            continue
        m = _SPAN.match(spec)
        if spec in columns:
            got = [spec]
        elif m:
            lo, hi = int(m[1]), int(m[2] if m[2] is not None else m[1])
            if hi < lo or hi >= len(columns):
                raise InputError(
                    f"{what} {spec!r}: positions run from 0 to {len(columns) - 1} "
                    f"(this file has {len(columns)} columns)"
                )
            got = list(columns[lo : hi + 1])
        else:
            got = [c for c in columns if fnmatch.fnmatchcase(c, spec)]
            if not got:
                raise InputError(
                    f"{what} {spec!r} matches no column; "
                    f"columns are {short_columns(columns, count=False)}"
                )
        for c in got:
            if c not in seen:
                seen.add(c)
                out.append(c)
    return out


@dataclass(eq=False)
class ColumnMap:
    """Which columns of a table are the scan, the time and the pose, and what the scan holds.

    Built once from the first block of a file (:func:`map_columns`), then applied to every
    block with :meth:`log`, counting what it had to read as no echo.
    """

    source: Path
    scan: list[str]
    kind: Kind
    time: str | None
    xy: tuple[str, str] | None
    distance: str | None
    notes: list[str]
    no_echo: int = field(default=0, init=False)
    #: The last time read, for a non-finite one.
    _last_time: float | None = field(default=None, init=False)

    def log(self, table: Table) -> ScanLog:
        """The scans of one block of the table."""
        values = table.data[:, [table.index(c) for c in self.scan]]
        holes = np.isnan(values)
        if holes.any():
            self.no_echo += int(holes.sum())
            values[holes] = np.inf if self.kind == "ranges" else 0.0
        if self.kind == "inputs":
            bad = (values < 0.0) | (values > 1.0)
            if bad.any():
                k, m = (int(i) for i in np.argwhere(bad)[0])
                raise InputError(
                    f"{self.source}: line {table.line(k)}, column {self.scan[m]!r}: "
                    f"{float(values[k, m])!r} is outside [0, 1], so not a normalised input; for "
                    "ranges in metres name the columns range_* or sonar_*, or read them as "
                    "ranges: kind='ranges'"
                )
        stamp, filled = None, 0
        if self.time is not None:
            t, filled = fill_non_finite(table.column(self.time), self._last_time)
            t = self._finite(table, t, self.time, "a time in seconds", limit=_MAX_TIME_S)
            stamp = np.round(t * 1e9).astype(np.int64)
            self._last_time = float(t[-1]) if len(t) else self._last_time
        xy = None
        if self.xy is not None:
            xy = np.column_stack(
                [self._finite(table, table.column(c), c, "a position in metres") for c in self.xy]
            )
        dist = (
            self._finite(table, table.column(self.distance), self.distance, "a distance in metres")
            if self.distance
            else None
        )
        return ScanLog(
            values,
            self.kind,
            stamp_ns=stamp,
            xy=xy,
            distance_m=dist,
            labels=table.labels,
            non_finite_times=filled,
        )

    def _finite(
        self, table: Table, v: NDArray[np.float64], name: str, what: str, limit: float = np.inf
    ) -> NDArray[np.float64]:
        bad = ~(np.abs(v) <= limit) if np.isfinite(limit) else ~np.isfinite(v)
        if bad.any():
            k = int(np.argmax(bad))
            extra = f" (at most {limit:.3g} in magnitude)" if np.isfinite(limit) else ""
            raise InputError(
                f"{self.source}: line {table.line(k)}, column {name!r}: {float(v[k])!r} is not "
                f"{what}{extra}"
            )
        return v

    def final_notes(self) -> list[str]:
        """What the user should know once every block is read."""
        notes = list(self.notes)
        if self.no_echo:
            as_what = "+inf m" if self.kind == "ranges" else "input 0"
            notes.append(
                f"{self.no_echo} empty or NaN scan cell(s) read as no echo ({as_what}, REP 117)"
            )
        return notes


def _find(table: Table, spec: str, what: str) -> str:
    got = select_columns(table.columns, [spec], what)
    if len(got) != 1:
        raise InputError(f"{what} {spec!r} must name one column, it names {got}")
    if got[0] not in table.names:
        raise InputError(f"{what} {spec!r}: the column {got[0]!r} holds no numbers")
    return got[0]


def map_columns(table: Table, source: Path, options: ReadOptions) -> ColumnMap:
    """Decide which columns make the scan (see the module docstring); refuse a header it
    cannot map, saying how to map it."""
    notes: list[str] = []
    time = None
    if options.time_column is not None:
        time = _find(table, options.time_column, "`time_column`")
    else:
        time = next((n for n in _TIME_NAMES if n in table.names), None)
        text = next((n for n in _TIME_NAMES if n in table.columns), None) if time is None else None
        if text is not None:  # named as the time, but not numbers: said, not passed over
            notes.append(
                f"the column {text!r} holds no numbers: the scans are read without times "
                "(give `time_column` one in seconds)"
            )
    if options.range_columns:
        scan = select_columns(table.columns, options.range_columns, "`range_columns`")
        numeric = set(table.names)
        words = [c for c in scan if c not in numeric]
        if words:
            raise InputError(f"{source}: `range_columns`: {words} hold no numbers")
        if time in scan:
            raise InputError(f"{source}: the time column {time!r} is also a range column")
        kind: Kind = options.kind or "ranges"
    else:
        scan = scan_columns(table.names)
        known = any(c.startswith((*_RANGE_PREFIXES, "input_")) for c in scan)
        if table.header and not known:
            raise InputError(_how_to_map(source, table))
        scan = [c for c in scan if c != time]
        kind = options.kind or (
            "ranges" if scan and scan[0].startswith(_RANGE_PREFIXES) else "inputs"
        )
    if not scan:
        raise InputError(
            f"{source}: no scan columns among {short_columns(table.names, count=False)}"
        )
    xy = next(
        ((a, b) for a, b in (("x_m", "y_m"), ("x", "y")) if a in table.names and b in table.names),
        None,
    )
    dist = "distance_m" if "distance_m" in table.names else None
    if options.sectors != _DEFAULT_SECTORS:
        notes.append(
            f"--sectors {options.sectors} is ignored: it reduces a bag's LaserScan; a CSV's "
            f"{len(scan)} scan columns are fed as they are (--ring N resamples a full ring)"
        )
    return ColumnMap(source, scan, kind, time, xy, dist, notes)


def _how_to_map(source: Path, table: Table) -> str:
    cols = [c for c in table.names if c not in META_COLUMNS]
    timeish = [c for c in table.names if re.search(r"time|stamp|^t$|^sec", c, re.IGNORECASE)]
    rest = [c for c in cols if c not in timeish]
    where = {c: j for j, c in enumerate(table.columns)}
    pos = [where[c] for c in rest]
    if len(pos) > 1 and pos == list(range(pos[0], pos[-1] + 1)):
        example = f"range_columns={pos[0]}-{pos[-1]}"
    else:
        example = f"range_columns={','.join(rest[:3]) or 'NAME'}{',...' if len(rest) > 3 else ''}"
    hint = f" time_column={timeish[0]}" if timeish else ""
    return (
        f"{source}: no column is named as part of a scan (range_*, sonar_*, input_*) among "
        f"{short_columns(table.columns, count=False)}; say which are ranges in metres and "
        "which is the time, "
        f"e.g. {example}{hint} (names, globs like 'front*', or positions from 0), or rename "
        "them range_*"
    )


def table_to_log(table: Table, source: Path, kind: Kind | None = None) -> ScanLog:
    """A :class:`ScanLog` from a parsed table (see the module docstring for the columns)."""
    cmap = map_columns(table, source, ReadOptions(kind=kind))
    log = cmap.log(table)
    log.notes = cmap.final_notes()
    return log


def iter_blocks(
    path: str | os.PathLike[str],
    options: ReadOptions | None = None,
    rows: int = BLOCK_ROWS,
    *,
    check_times: bool = True,
) -> Iterator[ScanLog]:
    """A CSV log in blocks of at most ``rows`` scans, read with flat memory.

    The columns are mapped from the first block; each block is a :class:`ScanLog` of its
    own rows. The notes of the whole file come with the last block, and with it (unless
    ``check_times`` is false: a second pass over a file) a
    :class:`~habsom.errors.TimeWarning` per kind of broken time (:mod:`habsom.io.times`).
    """
    p = Path(path)
    opts = options or ReadOptions()
    cmap: ColumnMap | None = None
    pending: ScanLog | None = None
    times = TimeCheck()
    for table in iter_tables(p, rows):
        if cmap is None:
            cmap = map_columns(table, p, opts)
        if pending is not None:
            yield pending
        pending = cmap.log(table)
        if pending.stamp_ns is not None:
            times.extend(pending.stamp_ns, non_finite=pending.non_finite_times)
    assert pending is not None and cmap is not None  # iter_tables yields at least one block
    pending.notes = cmap.final_notes()
    if check_times:
        times.warn(p.name)
    yield pending


class _CsvReader:
    name = "csv"

    def sniff(self, path: Path) -> bool:
        return path.is_file()

    def iter_scans(self, path: Path, options: ReadOptions) -> ScanStream:
        """The file's scans one at a time, read in blocks (flat memory); label columns are
        not kept, and the notes are complete once the stream is exhausted."""
        from habsom.io.stream import Scan, ScanStream

        blocks = iter_blocks(path, options)
        first = next(blocks)  # maps the columns (and fails) now, not at the first scan
        stream = ScanStream(iter(()), first.kind, notes=list(first.notes), times_checked=True)

        def scans() -> Iterator[Scan]:
            for block in itertools.chain([first], blocks):
                st, xy, d = block.stamp_ns, block.xy, block.distance_m
                for i in range(len(block.values)):
                    yield Scan(
                        block.values[i],
                        None if st is None else int(st[i]),
                        None if xy is None else (float(xy[i, 0]), float(xy[i, 1])),
                        None if d is None else float(d[i]),
                    )
                stream.notes[:] = block.notes or stream.notes

        stream.scans = scans()
        return stream

    def read(self, path: Path, options: ReadOptions) -> ScanLog:
        table = read_csv(path)
        cmap = map_columns(table, path, options)
        log = cmap.log(table)  # its times are checked by read_log
        log.notes = cmap.final_notes()
        return log


READER = _CsvReader()
