"""CSV out: the table of ``habsom score`` (atomic, whole or not at all) and the live CSV of
``habsom live`` (a row per result, into a temporary file that replaces the target whole at
each state save and at the end: :class:`~habsom.sinks.live_file.LiveFile`).

Both write the columns of :data:`~habsom.sinks.base.COLUMNS`, in its order, that the results
have (:meth:`~habsom.sinks.base.Schema.columns`): ``time_s`` (where the log has times; a live
run always), ``distance_m`` (where it has odometry; a score table only), ``novelty``,
``novel``, ``winner``, ``winner_distance``, ``efficacy``. Numbers are written as Python's
``repr`` (round trip exact), a part a model does not report as ``nan``; a live file and a
table of the same results are the same bytes.
"""

from __future__ import annotations

import csv
import os
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from habsom.sinks.base import COLUMNS, Block, Schema, SinkBase

if TYPE_CHECKING:
    from habsom.core.protocol import NoveltyModel
    from habsom.io.csv import TableWriter
    from habsom.pipeline.record import Scored
    from habsom.sinks import SinkContext
    from habsom.sinks.live_file import LiveFile

__all__ = ["LAYOUT", "CsvSink", "make"]

#: The columns of ``habsom score --out x.csv`` and of ``habsom live --out x.csv``.
LAYOUT = tuple(COLUMNS)
#: The readout's parts: a table has them where its first block does.
_PARTS = ("winner_distance", "efficacy")


class CsvSink(SinkBase):
    """Results as CSV rows.

    Parameters
    ----------
    path : path-like
    live : bool, default=False
        ``False``: a table, written atomically (the file appears whole at :meth:`close`;
        :meth:`abort` leaves the target as it was). ``True``: the same columns (those
        the :class:`~habsom.sinks.base.Schema` has), a row at a time, into a temporary
        file (from :meth:`open`) that replaces the target at each :meth:`checkpoint` and
        at :meth:`close`; :meth:`abort` keeps the rows written, or, before the first, the
        target as it was.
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
            self._names = schema.columns(LAYOUT)
            self._writer = csv.writer(fh)  # as the table's: the same bytes for the same rows
            self._writer.writerow(self._names)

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
            if block.records is not None:  # live results: their rows, without arrays
                for r in block.records:
                    self._writer.writerow(_row(r, self._names))
            else:
                columns = self._live_block(block).columns(self._names, self.schema.threshold)
                rows = zip(*(columns[n].tolist() for n in self._names), strict=True)
                self._writer.writerows(rows)
            self._rows += len(block)
            self._fh.flush()
            return
        schema = getattr(self, "schema", Schema())  # open() gives it; a bare sink the default
        if self._table is None:
            from habsom.io.csv import TableWriter

            self._names = [
                n
                for n in schema.columns(LAYOUT)
                if n not in _PARTS or getattr(block, n) is not None
            ]
            self._table = TableWriter(self.path, self._names)
            self._table.__enter__()
        self._table.write(block.columns(self._names, schema.threshold))

    @staticmethod
    def _live_block(block: Block) -> Block:
        """``block`` with a time of 0 where a live source has no clock."""
        if block.stamp_ns is not None:
            return block
        from dataclasses import replace

        return replace(block, stamp_ns=np.zeros(len(block), dtype=np.int64))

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


def _row(r: Scored, names: list[str]) -> list[object]:
    """One result's cells, as :meth:`~habsom.sinks.base.Block.columns` gives them (a time of
    0 where the source has no clock, ``nan`` for a part the model does not report)."""
    nan = float("nan")
    cells: dict[str, object] = {
        "time_s": (r.stamp_ns or 0) / 1e9,
        "distance_m": nan if r.distance_m is None else r.distance_m,
        "novelty": r.novelty,
        "novel": int(r.novel),
        "winner": r.winner,
        "winner_distance": nan if r.winner_distance is None else r.winner_distance,
        "efficacy": nan if r.efficacy is None else r.efficacy,
        "scan_novelty": nan if r.scan_novelty is None else r.scan_novelty,
        "place_novelty": nan if r.place_novelty is None else r.place_novelty,
    }
    return [cells[n] for n in names]


def make(context: SinkContext) -> CsvSink | None:
    """The CSV sink where ``out`` is a ``.csv`` file."""
    if context.out_suffix != ".csv":
        return None
    out: Any = context.config.output.out
    return CsvSink(out, live=context.live is not None)
