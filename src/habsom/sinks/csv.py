"""CSV out: the table of ``habsom score`` (atomic, whole or not at all) and the live CSV of
``habsom live`` (a row per result, flushed as it comes, so a killed run keeps its rows).

Both layouts are selections of :data:`~habsom.sinks.base.COLUMNS`: :data:`TABLE` (a time
and a distance where the log has them) and :data:`LIVE`.
"""

from __future__ import annotations

import os
from typing import IO, TYPE_CHECKING, Any

from habsom.sinks.base import Block, Schema, SinkBase

if TYPE_CHECKING:
    from habsom.core.protocol import NoveltyModel
    from habsom.io.csv import TableWriter
    from habsom.sinks import SinkContext

__all__ = ["LIVE", "TABLE", "CsvSink", "make"]

#: The columns of ``habsom score --out x.csv``.
TABLE = ("time_s", "distance_m", "novelty", "winner", "winner_distance")
#: The columns of ``habsom live --out x.csv``.
LIVE = ("time_s", "novelty", "winner", "novel")


class CsvSink(SinkBase):
    """Results as CSV rows.

    Parameters
    ----------
    path : path-like
    live : bool, default=False
        ``False``: the :data:`TABLE` layout, written atomically (the file appears whole at
        :meth:`close`; :meth:`abort` leaves the target as it was). ``True``: the
        :data:`LIVE` layout, a row at a time, flushed.
    """

    def __init__(self, path: str | os.PathLike[str], *, live: bool = False) -> None:
        from habsom._atomic import check_target

        self.live = live
        self.path = check_target(path) if live else path
        self._table: TableWriter | None = None
        self._fh: IO[str] | None = None
        self._names: list[str] = []
        if live:
            self._fh = self.path.open("w", encoding="utf-8", newline="")  # type: ignore[union-attr]
            self._fh.write(",".join(LIVE) + "\n")

    def write(self, block: Block) -> None:
        """Append the rows of ``block`` (the table starts at the first: its header names the
        columns the results have)."""
        if self.live:
            if self._fh is None:
                return
            for r in block.rows():
                t = (r.stamp_ns or 0) / 1e9
                self._fh.write(f"{t!r},{r.novelty!r},{r.winner},{int(r.novel)}\n")
            self._fh.flush()
            return
        schema = getattr(self, "schema", Schema())  # open() gives it; a bare sink the default
        if self._table is None:
            from habsom.io.csv import TableWriter

            self._names = [
                n
                for n in schema.columns(TABLE)
                if n != "winner_distance" or block.winner_distance is not None
            ]
            self._table = TableWriter(self.path, self._names)
            self._table.__enter__()
        self._table.write(block.columns(self._names, schema.threshold))

    def close(self, model: NoveltyModel | None = None) -> None:
        """Finish the file (the table appears now); idempotent."""
        self._finish(None)

    def abort(self) -> None:
        """The table is dropped (its target left as it was); the live file is kept."""
        self._finish(RuntimeError("aborted"))

    def _finish(self, exc: BaseException | None) -> None:
        if self._table is not None:
            table, self._table = self._table, None
            table.__exit__(None if exc is None else type(exc), exc, None)
        if self._fh is not None:
            self._fh.close()
            self._fh = None


def make(context: SinkContext) -> CsvSink | None:
    """The CSV sink where ``out`` is a ``.csv`` file."""
    if context.out_suffix != ".csv":
        return None
    out: Any = context.config.output.out
    return CsvSink(out, live=context.live is not None)
