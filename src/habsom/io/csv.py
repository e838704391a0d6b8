"""CSV logs: one scan per row, an optional header, optional non-numeric label columns."""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from habsom._atomic import atomic_path
from habsom.errors import InputError

__all__ = ["Table", "read_csv", "write_csv"]


@dataclass
class Table:
    """Numeric columns of a log, with the names and the label columns kept apart.

    Attributes
    ----------
    names : list of str
        Names of the numeric columns (``col0``, ``col1``, ... where the file has no header).
    data : ndarray of float64, shape (n_rows, len(names))
    labels : dict of str to list of str
        Non-numeric columns (a class label, say), by name.
    """

    names: list[str]
    data: NDArray[np.float64]
    labels: dict[str, list[str]] = field(default_factory=dict)

    def column(self, name: str) -> NDArray[np.float64]:
        """One numeric column by name."""
        try:
            return self.data[:, self.names.index(name)]
        except ValueError:
            raise InputError(f"no column {name!r}; columns are {self.names}") from None


def _is_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def _is_header(rows: list[list[str]]) -> bool:
    """The first row is a header if no cell of it is a number, or if one of its non-numeric
    cells stands above a number (a label column's first cell is no header: UCI's files)."""
    first = rows[0]
    if not any(_is_number(c) for c in first):
        return True
    if len(rows) < 2:
        return False
    below = rows[1]
    return any(
        not _is_number(c) and j < len(below) and _is_number(below[j]) for j, c in enumerate(first)
    )


def read_csv(path: str | os.PathLike[str]) -> Table:
    """Read a CSV log of scans.

    The first row is a header when none of its cells is a number, or when one of its
    non-numeric cells stands above a number (so a headerless file whose last column is a
    label, like UCI's, keeps its first row). A column whose cells
    are all non-numeric (outside the header) is a label column. Every other cell must parse
    as a float; ``inf`` is allowed (no echo), an empty cell or NaN is refused with its row and
    column.

    Raises
    ------
    InputError
        Missing or empty file, ragged rows, or a bad cell (named by line and column).
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such file")
    try:
        with p.open(newline="", encoding="utf-8") as fh:
            rows = [r for r in csv.reader(fh) if r and any(c.strip() for c in r)]
    except (UnicodeDecodeError, csv.Error) as exc:
        raise InputError(f"{p}: not a readable CSV text file ({exc})") from None
    if not rows:
        raise InputError(f"{p}: the file holds no rows")
    header = None
    first_line = 1
    if _is_header(rows):
        header = [c.strip() for c in rows[0]]
        rows = rows[1:]
        first_line = 2
    if not rows:
        raise InputError(f"{p}: the file has a header but no data rows")
    width = len(header) if header is not None else len(rows[0])
    for k, r in enumerate(rows):
        if len(r) != width:
            raise InputError(f"{p}: line {k + first_line} has {len(r)} fields, expected {width}")
    names = header if header is not None else [f"col{j}" for j in range(width)]
    numeric: list[int] = []
    labels: dict[str, list[str]] = {}
    for j in range(width):
        if any(_is_number(r[j]) for r in rows):
            numeric.append(j)
        else:
            labels[names[j]] = [r[j].strip() for r in rows]
    data = np.empty((len(rows), len(numeric)))
    for k, r in enumerate(rows):
        for m, j in enumerate(numeric):
            cell = r[j].strip()
            try:
                value = float(cell)
            except ValueError:
                value = math.nan
            if math.isnan(value):
                raise InputError(
                    f"{p}: line {k + first_line}, column {names[j]!r}: {cell!r} is not a number"
                )
            data[k, m] = value
    return Table([names[j] for j in numeric], data, labels)


def write_csv(
    path: str | os.PathLike[str],
    columns: Mapping[str, Sequence[object] | NDArray[np.generic]],
) -> None:
    """Write equal-length columns to ``path`` atomically (temporary file, then rename)."""
    names = list(columns)
    lengths = {len(columns[n]) for n in names}
    if len(lengths) > 1:
        raise ValueError(f"columns differ in length: { {n: len(columns[n]) for n in names} }")
    with atomic_path(path) as tmp, tmp.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        for row in zip(*(columns[n] for n in names), strict=True):
            w.writerow([_fmt(v) for v in row])


def _fmt(v: object) -> str:
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return str(v)
