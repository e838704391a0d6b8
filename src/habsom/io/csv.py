"""The CSV text format: parsing, sniffing and writing tables of numeric and label columns.

This module's job is the text: how a file's cells become a :class:`Table` (delimiter and
header sniffed, numbers parsed, read whole or in blocks of rows) and how rows become a file
(written atomically). It knows tables, not scans: which columns of a table make a scan, and
what they mean, is :mod:`habsom.io.csvlog`'s job. The rules, for every reader here:

- UTF-8, with or without a byte-order mark; comma-, semicolon- or tab-separated (told from
  the first line: ``;`` where it holds one and no more commas than semicolons, else a tab
  where it holds one and no comma, else ``,``).
- The first row is a header when none of its cells is a number, or when one of its
  non-numeric cells stands above a number (so a headerless file whose last column is a
  label, like UCI's, keeps its first row). Header names must be unique.
- A column whose cells are all non-numeric (in the first :data:`SNIFF_ROWS` rows) is a
  label column; every other cell must parse as a float: ``inf`` is allowed, and an empty
  cell or ``nan`` is read as NaN (what it means is the caller's choice).
- At most :data:`MAX_COLUMNS` columns: a wider file is refused at its first line; a line
  longer than :data:`MAX_LINE` characters (a file without line ends) and a NUL character
  anywhere (a binary file, or a field cut by one) are refused at the line that holds them.

:func:`iter_tables` reads a file in blocks of rows with flat memory, however long it is;
:func:`read_csv` is the same blocks joined. :class:`TableWriter` writes rows block by block
into one atomic file.
"""

from __future__ import annotations

import csv
import io
import os
from collections import Counter
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType

import numpy as np
from numpy.typing import NDArray

from habsom._atomic import atomic_path
from habsom.errors import InputError

__all__ = [
    "BLOCK_ROWS",
    "MAX_COLUMNS",
    "MAX_LINE",
    "SNIFF_ROWS",
    "Table",
    "TableWriter",
    "iter_tables",
    "read_csv",
    "write_csv",
]

#: Widest table read (columns); a LaserScan of 0.1 degree beams has 3,600.
MAX_COLUMNS = 65_536
#: Longest line read (characters): a file without line ends is refused, not read whole.
MAX_LINE = 16 * 1024 * 1024
#: Rows per block of :func:`iter_tables`.
BLOCK_ROWS = 10_000
#: Rows looked at to tell label columns from numeric ones.
SNIFF_ROWS = 1_000


@dataclass
class Table:
    """Numeric columns of a table, with the names and the label columns kept apart.

    Attributes
    ----------
    names : list of str
        Names of the numeric columns (``col0``, ``col1``, ... where the file has no header).
    data : ndarray of float64, shape (n_rows, len(names))
        NaN where a cell is empty or ``nan``.
    labels : dict of str to list of str
        Non-numeric columns (a class label, say), by name.
    lines : ndarray of int64, shape (n_rows,), optional
        Line of the file each row was read from (for messages).
    columns : list of str
        Every column of the file in order, label columns included (``names`` where empty).
    header : bool
        Whether the file has a header row.
    """

    names: list[str]
    data: NDArray[np.float64]
    labels: dict[str, list[str]] = field(default_factory=dict)
    lines: NDArray[np.int64] | None = None
    columns: list[str] = field(default_factory=list)
    header: bool = False

    def __post_init__(self) -> None:
        self._index = {n: j for j, n in enumerate(self.names)}
        if not self.columns:
            self.columns = list(self.names)

    def line(self, row: int) -> int:
        """Line of the file that holds row ``row`` (counted from 1; row + 1 if unknown)."""
        return int(self.lines[row]) if self.lines is not None else row + 1

    def column(self, name: str) -> NDArray[np.float64]:
        """One numeric column by name."""
        j = self._index.get(name)
        if j is None:
            raise InputError(f"no column {name!r}; columns are {short_columns(self.names)}")
        return self.data[:, j]

    def index(self, name: str) -> int:
        """Position of a numeric column in :attr:`data`."""
        return self._index[name]


def short_columns(names: Sequence[str], limit: int = 12, *, count: bool = True) -> str:
    """Column names for a message: the first ``limit``, then ``...``; with ``count``, how many.

    >>> short_columns(["a", "b", "c"], 2)
    '[a, b, ...] (3 columns)'
    >>> short_columns(["a", "b"], count=False)
    '[a, b]'
    """
    shown = ", ".join(names[:limit])
    listed = f"[{shown}{', ...' if len(names) > limit else ''}]"
    return f"{listed} ({len(names)} columns)" if count else listed


def _is_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def _is_header(first: list[str], below: list[str] | None) -> bool:
    if not any(_is_number(c) for c in first):
        return True
    if below is None:
        return False
    return any(
        not _is_number(c) and j < len(below) and _is_number(below[j]) for j, c in enumerate(first)
    )


def _delimiter(line: str) -> str:
    if ";" in line and line.count(",") <= line.count(";"):
        return ";"
    if "\t" in line and "," not in line:
        return "\t"
    return ","


class _Rows:
    """Non-blank rows of a CSV file with their line numbers, width-checked as they come."""

    def __init__(self, fh: io.TextIOWrapper, path: Path) -> None:
        self.path = path
        lines = _lines(fh, path)
        first = next(lines, "")
        self.delimiter = _delimiter(first)
        self._reader = csv.reader(_chain(first, lines), delimiter=self.delimiter)
        self.line = 0

    def __iter__(self) -> Iterator[list[str]]:
        return self

    def __next__(self) -> list[str]:
        while True:
            try:
                row = next(self._reader)
            except csv.Error as exc:
                raise InputError(
                    f"{self.path}: line {self._reader.line_num}: not a readable CSV row ({exc})"
                ) from None
            self.line = self._reader.line_num
            if len(row) > MAX_COLUMNS:
                raise InputError(
                    f"{self.path}: line {self.line} has {len(row)} fields, over the limit of "
                    f"{MAX_COLUMNS} (habsom.io.csv.MAX_COLUMNS)"
                )
            if row and any(c.strip() for c in row):
                return row


def _lines(fh: io.TextIOWrapper, path: Path) -> Iterator[str]:
    """The file's lines, each checked: at most :data:`MAX_LINE` characters, no NUL."""
    n = 0
    while line := fh.readline(MAX_LINE + 1):
        n += 1
        if len(line) > MAX_LINE:
            raise InputError(
                f"{path}: line {n} is longer than {MAX_LINE} characters "
                "(habsom.io.csv.MAX_LINE): not a CSV log"
            )
        if "\0" in line:
            col = line.index("\0") + 1
            raise InputError(
                f"{path}: line {n}, character {col}: a NUL byte, which no CSV field holds "
                "(a binary file, or a damaged one)"
            )
        yield line


def _chain(first: str, rest: Iterator[str]) -> Iterator[str]:
    yield first
    yield from rest


def iter_tables(path: str | os.PathLike[str], rows: int = BLOCK_ROWS) -> Iterator[Table]:
    """Read a CSV file in blocks of at most ``rows`` rows (same columns in each block).

    Memory stays flat however long the file is. See the module docstring for the rules.

    Raises
    ------
    InputError
        Missing or empty file, too many columns, duplicate header names, ragged rows, or a
        bad cell (named by line and column).
    """
    from habsom.io.files import check_input

    p = check_input(path)
    if p.is_dir():
        raise InputError(f"{p}: a folder, not a CSV file")
    try:
        with p.open(newline="", encoding="utf-8-sig") as fh:
            yield from _blocks(_Rows(fh, p), p, rows)
    except UnicodeDecodeError as exc:
        raise InputError(f"{p}: not a readable CSV text file ({exc})") from None


def _blocks(src: _Rows, p: Path, rows: int) -> Iterator[Table]:
    head: list[list[str]] = []
    lines: list[int] = []
    for r in src:
        head.append(r)
        lines.append(src.line)
        if len(head) > SNIFF_ROWS:
            break
    if not head:
        raise InputError(f"{p}: the file holds no rows")
    header = None
    if _is_header(head[0], head[1] if len(head) > 1 else None):
        header = [c.strip() for c in head[0]]
        head, lines = head[1:], lines[1:]
        dupes = sorted(n for n, k in Counter(header).items() if k > 1)
        if dupes:
            raise InputError(f"{p}: the header names {dupes} more than once")
    if not head:
        raise InputError(f"{p}: the file has a header but no data rows")
    width = len(header) if header is not None else len(head[0])
    names = header if header is not None else [f"col{j}" for j in range(width)]
    _check_width(head, lines, width, p)
    numeric = [j for j in range(width) if any(_is_number(r[j]) for r in head)]
    is_numeric = set(numeric)
    label_cols = [j for j in range(width) if j not in is_numeric]
    kept = [names[j] for j in numeric]

    def table(block: list[list[str]], at: list[int]) -> Table:
        data = _parse(block, at, numeric, names, p)
        labels = {names[j]: [r[j].strip() for r in block] for j in label_cols}
        where = np.asarray(at, dtype=np.int64)
        return Table(kept, data, labels, where, names, header is not None)

    block, at = head, lines
    for r in src:
        if len(block) >= rows:
            done = table(block, at)
            block, at = [], []  # the raw rows go before the block is handed on
            yield done
        if len(r) != width:
            raise InputError(f"{p}: line {src.line} has {len(r)} fields, expected {width}")
        block.append(r)
        at.append(src.line)
    while len(block) > rows:
        done = table(block[:rows], at[:rows])
        block, at = block[rows:], at[rows:]
        yield done
    done = table(block, at)
    del block, at
    yield done


def _check_width(block: list[list[str]], lines: list[int], width: int, p: Path) -> None:
    for r, line in zip(block, lines, strict=True):
        if len(r) != width:
            raise InputError(f"{p}: line {line} has {len(r)} fields, expected {width}")


def _parse(
    block: list[list[str]], lines: list[int], numeric: list[int], names: list[str], p: Path
) -> NDArray[np.float64]:
    """The numeric cells of ``block`` as floats; empty and ``nan`` cells NaN."""
    if not numeric:
        return np.empty((len(block), 0))
    cells = [[r[j] for j in numeric] for r in block]
    try:
        return np.array(cells, dtype=np.str_).astype(np.float64)
    except ValueError:
        pass  # an empty cell or a bad one: cell by cell, to tell which
    out = np.empty((len(block), len(numeric)))
    for k, row in enumerate(cells):
        for m, cell in enumerate(row):
            s = cell.strip()
            if not s:
                out[k, m] = np.nan
                continue
            try:
                out[k, m] = float(s)
            except ValueError:
                raise InputError(
                    f"{p}: line {lines[k]}, column {names[numeric[m]]!r}: {s!r} is not a number"
                ) from None
    return out


def read_csv(path: str | os.PathLike[str]) -> Table:
    """Read a whole CSV table (the blocks of :func:`iter_tables`, joined).

    Raises
    ------
    InputError
        As :func:`iter_tables`.
    """
    blocks = list(iter_tables(path))
    first = blocks[0]
    if len(blocks) == 1:
        return first
    labels = {k: [v for b in blocks for v in b.labels[k]] for k in first.labels}
    data = np.concatenate([b.data for b in blocks])
    lines = np.concatenate([b.lines for b in blocks if b.lines is not None])
    return Table(first.names, data, labels, lines, first.columns, first.header)


def write_csv(
    path: str | os.PathLike[str],
    columns: Mapping[str, Sequence[object] | NDArray[np.generic]],
) -> None:
    """Write equal-length columns to ``path`` atomically (temporary file, then rename)."""
    with TableWriter(path, list(columns)) as sink:
        sink.write(columns)


class TableWriter:
    """A CSV file written block by block, atomically: it appears whole on :meth:`close`.

    Use as a context manager; on an error inside, the target is left as it was.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with TableWriter(d / "n.csv", ["t", "novelty"]) as sink:
    ...     sink.write({"t": [0.0, 0.1], "novelty": [1.0, 0.7]})
    >>> (d / "n.csv").read_text().splitlines()
    ['t,novelty', '0.0,1.0', '0.1,0.7']
    """

    def __init__(self, path: str | os.PathLike[str], names: Sequence[str]) -> None:
        self.names = list(names)
        self._atomic = atomic_path(path)
        self._tmp: Path | None = None
        self._fh: io.TextIOWrapper | None = None

    def __enter__(self) -> TableWriter:
        self._tmp = self._atomic.__enter__()
        self._fh = self._tmp.open("w", newline="", encoding="utf-8")
        self._writer = csv.writer(self._fh)
        self._writer.writerow(self.names)
        return self

    def write(self, columns: Mapping[str, Sequence[object] | NDArray[np.generic]]) -> None:
        """Append rows: equal-length columns, by the names given at the start."""
        if set(columns) != set(self.names):
            raise ValueError(f"columns {sorted(columns)} are not {sorted(self.names)}")
        lengths = {len(columns[n]) for n in self.names}
        if len(lengths) > 1:
            raise ValueError(f"columns differ in length: { {n: len(columns[n]) for n in columns} }")
        cols = [_strings(columns[n]) for n in self.names]
        self._writer.writerows(zip(*cols, strict=True))

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        assert self._fh is not None
        self._fh.close()
        self._atomic.__exit__(exc_type, exc, tb)


def _strings(col: Sequence[object] | NDArray[np.generic]) -> list[str]:
    a = np.asarray(col)
    if a.dtype.kind == "f":
        return [repr(v) for v in a.astype(np.float64).tolist()]
    return [str(v) for v in (a.tolist() if isinstance(col, np.ndarray) else col)]
