"""CSV out: the table of ``habsom score`` (atomic, whole or not at all) and the live CSV of
``habsom live`` (a row per result, into a temporary file that replaces the target whole at
each state save and at the end: :class:`~habsom.sinks.live_file.LiveFile`).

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
    from habsom.sinks.live_file import LiveFile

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
        :data:`LIVE` layout, a row at a time, into a temporary file (from :meth:`open`)
        that replaces the target at each :meth:`checkpoint` and at :meth:`close`;
        :meth:`abort` keeps the rows written, or, before the first, the target as it was.
    """

    def __init__(self, path: str | os.PathLike[str], *, live: bool = False) -> None:
        self.live = live
        self.path = path
        self._table: TableWriter | None = None
        self._file: LiveFile | None = None
        self._fh: IO[str] | None = None
        self._rows = 0
        self._names: list[str] = []
        if live:
            from habsom.sinks.live_file import LiveFile

            self._file = LiveFile(path)  # checked now, created at open()
            self.path = self._file.target

    def open(self, schema: Schema) -> None:
        """Keep ``schema``; a live file starts (its header, in a temporary file)."""
        super().open(schema)
        if self._file is not None and self._fh is None:
            fh: Any = self._file.open()
            self._fh = fh
            fh.write(",".join(LIVE) + "\n")

    def checkpoint(self) -> None:
        """The live file's target replaced by the rows so far (a run's state save)."""
        if self._file is not None:
            self._file.checkpoint()

    def write(self, block: Block) -> None:
        """Append the rows of ``block`` (the table starts at the first: its header names the
        columns the results have)."""
        if self.live:
            if self._fh is None:
                return
            for r in block.rows():
                t = (r.stamp_ns or 0) / 1e9
                self._fh.write(f"{t!r},{r.novelty!r},{r.winner},{int(r.novel)}\n")
                self._rows += 1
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
        """The table is dropped (its target left as it was); the live file keeps the rows
        written, and is dropped where there were none (the target left as it was)."""
        self._finish(RuntimeError("aborted"))

    def _finish(self, exc: BaseException | None) -> None:
        if self._table is not None:
            table, self._table = self._table, None
            table.__exit__(None if exc is None else type(exc), exc, None)
        if self._file is not None and self._fh is not None:
            self._fh = None
            if exc is not None and self._rows == 0:
                self._file.discard()
            else:
                self._file.commit()


def make(context: SinkContext) -> CsvSink | None:
    """The CSV sink where ``out`` is a ``.csv`` file."""
    if context.out_suffix != ".csv":
        return None
    out: Any = context.config.output.out
    return CsvSink(out, live=context.live is not None)
