"""Score a log file into its outputs, in blocks of scans with flat memory where it can.

:func:`score_file` is what ``habsom score`` runs: the numbers and the files of
:func:`habsom.pipeline.score_log` followed by :func:`habsom.pipeline.write_outputs`, byte for
byte, but for a CSV log written to a CSV table (or to no table) it never holds the log: it
reads the scans in blocks (:func:`habsom.io.csvlog.iter_blocks`), presents them with one
:class:`~habsom.io.present.Presenter` carried across the blocks, scores each block with the
model's ``trace`` (learning carries over from block to block, so the numbers are those of one
call) and appends each block's rows to the atomic output file
(:class:`~habsom.io.csv.CsvSink`): the file appears whole at the end, or not at all.

Where a whole-log quantity sets the time constants (``time_base="second"`` without a rate,
or ``"metre"`` without ``every_m``), a first pass over the blocks keeps only the presented
scans' time steps (8 bytes each) or the path length at the first and the last presentation,
and takes the same median and spacing as the whole-log path.

The whole log is read into memory, as :func:`~habsom.pipeline.score_log` does, where the
outputs need the whole trace at once: a plot (it draws every presentation) and an MCAP file
(its writer takes whole arrays); and for the other formats (bags, CARMEN, UCI), whose
readers assemble rings and join odometry over the whole log.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from habsom.core.protocol import NoveltyModel
from habsom.errors import InputError
from habsom.io.csv import BLOCK_ROWS
from habsom.io.log import ScanLog
from habsom.pipeline import (
    ScoreConfig,
    apply_time_base,
    build_model,
    score_log,
    write_outputs,
)

__all__ = ["ScoreSummary", "exact_median", "score_file", "streams"]

Report = Callable[[str], None]
Progress = Callable[[int, int], None]


@dataclass
class ScoreSummary:
    """What a run of :func:`score_file` did (the arrays are in its output files).

    Attributes
    ----------
    n_presented : int
        Presentations scored.
    n_scans : int
        Scans in the log.
    model : NoveltyModel
        The model after the run.
    changes : dict of str to float
        The time constants set, converted to presentations.
    notes : list of str
        What the reader had to assume or repair.
    streamed : bool
        Whether the log was read in blocks (else whole).
    """

    n_presented: int
    n_scans: int
    model: NoveltyModel
    changes: dict[str, float] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    streamed: bool = False


def streams(source: str | os.PathLike[str] | ScanLog, config: ScoreConfig) -> bool:
    """Whether :func:`score_file` reads ``source`` in blocks (see the module docstring)."""
    if isinstance(source, ScanLog) or config.plot is not None:
        return False
    if config.out is not None and config.out.suffix.lower() != ".csv":
        return False
    from habsom.io.formats import detect_format

    fmt = detect_format(source) if config.fmt == "auto" else config.fmt
    return fmt == "csv"


def score_file(
    source: str | os.PathLike[str] | ScanLog,
    config: ScoreConfig,
    *,
    title: str = "log",
    report: Report | None = None,
    progress: Progress | None = None,
    read_progress: Progress | None = None,
    rows: int = BLOCK_ROWS,
) -> ScoreSummary:
    """Score a log and write the outputs ``config`` asks for (table, plot, model).

    The same files as :func:`~habsom.pipeline.score_log` then
    :func:`~habsom.pipeline.write_outputs`; streamed in blocks of ``rows`` scans where
    :func:`streams` says so. Call :func:`~habsom.pipeline.check_outputs` first.

    Parameters
    ----------
    source : path-like or ScanLog
    config : ScoreConfig
    title : str
        Named in the plot's legend.
    report, progress, read_progress : callable, optional
        As :func:`~habsom.pipeline.score_log`; streamed, ``progress`` counts scans read
        against the file's line count.
    rows : int
        Scans per block.

    Raises
    ------
    InputError
        A malformed log or one that does not fit the model; no output is written.
    """
    if not streams(source, config):
        result = score_log(
            source, config, report=report, progress=progress, read_progress=read_progress
        )
        log = None if isinstance(source, ScanLog) else source
        write_outputs(result, config, title=title, report=report, source=log)
        return ScoreSummary(
            len(result.novelty),
            result.n_scans,
            result.model,
            result.changes,
            result.notes,
            streamed=False,
        )
    assert not isinstance(source, ScanLog)
    return _streamed(Path(source), config, report or (lambda _l: None), progress, rows)


class _Path:
    """The path length of consecutive blocks, as :meth:`ScanLog.path_length` gives it whole."""

    def __init__(self) -> None:
        self._s: float | None = None
        self._xy: NDArray[np.float64] | None = None

    def of(self, log: ScanLog) -> NDArray[np.float64] | None:
        if log.distance_m is not None:
            return log.distance_m
        if log.xy is None:
            return None
        xy = log.xy if self._xy is None else np.vstack([self._xy, log.xy])
        steps = np.hypot(*np.diff(xy, axis=0).T)
        start = [0.0] if self._s is None else [self._s]
        s = np.cumsum(np.concatenate([start, steps]))  # sequential: the whole log's sums
        s = s if self._s is None else s[1:]
        self._s, self._xy = float(s[-1]), log.xy[-1:]
        out: NDArray[np.float64] = s
        return out


class _Chooser:
    """The presentations of consecutive blocks: which rows, and their inputs."""

    def __init__(self, config: ScoreConfig) -> None:
        from habsom.io.present import Presenter

        self.every_m = config.every_m
        self.every_k = config.every_k
        self.presenter = Presenter(every_m=config.every_m, every_k=config.every_k)
        self.n = 0

    def choose(
        self, X: NDArray[np.float64], s: NDArray[np.float64] | None
    ) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """Rows of this block presented (indices within it) and the inputs presented."""
        lo, self.n = self.n, self.n + len(X)
        if self.every_m is None:
            first = (-lo) % self.every_k
            idx = np.arange(first, len(X), self.every_k, dtype=np.int64)
            return idx, X[idx]
        if s is None:
            self.presenter.feed(X[0])  # refuses with the way out named
        assert s is not None
        keep: list[int] = []
        got_rows: list[NDArray[np.float64]] = []
        for i in range(len(X)):
            got = self.presenter.feed(X[i], distance_m=float(s[i]))
            if got is not None:
                keep.append(i)
                got_rows.append(got.inputs)
        idx = np.array(keep, dtype=np.int64)
        shown = np.array(got_rows) if got_rows else np.empty((0, X.shape[1]))
        return idx, shown


def exact_median(chunks: list[NDArray[np.int64]]) -> float:
    """``np.median`` of the concatenated integer ``chunks``, without concatenating them.

    The middle order statistics are found by bisection over values (counting, chunk by
    chunk), then averaged as :func:`numpy.median` averages them.

    Examples
    --------
    >>> bool(exact_median([np.array([5, 1]), np.array([3, 9])]) == np.median([5, 1, 3, 9]))
    True
    """
    n = sum(len(c) for c in chunks)
    if n == 0:
        raise ValueError("the median of no values")
    nonempty = [c for c in chunks if len(c)]
    lo = min(int(c.min()) for c in nonempty)
    hi = max(int(c.max()) for c in nonempty)

    def kth(k: int) -> int:  # the k-th smallest (from 0)
        a, b = lo, hi
        while a < b:
            mid = (a + b) // 2
            if sum(int(np.count_nonzero(c <= mid)) for c in nonempty) > k:
                b = mid
            else:
                a = mid + 1
        return a

    middle = [kth(n // 2)] if n % 2 else [kth(n // 2 - 1), kth(n // 2)]
    return float(np.median(np.array(middle, dtype=np.int64)))


def _measured(source: Path, config: ScoreConfig, rows: int) -> tuple[float | None, float | None]:
    """First pass: the rate and spacing the whole-log path measures from the presentations."""
    from habsom.io.csvlog import iter_blocks

    chooser, path = _Chooser(config), _Path()
    diffs: list[NDArray[np.int64]] = []
    last: int | None = None
    first_s = last_s = None
    count = 0
    for log in iter_blocks(source, config.read_options(), rows):
        s = path.of(log)
        idx, _ = chooser.choose(np.zeros((len(log.values), 0)), s)
        count += len(idx)
        if log.stamp_ns is not None and len(idx):
            st = log.stamp_ns[idx]
            diffs.append(np.diff(st) if last is None else np.diff(st, prepend=last))
            last = int(st[-1])
        if s is not None and len(idx):
            first_s = float(s[idx[0]]) if first_s is None else first_s
            last_s = float(s[idx[-1]])
    rate = None
    if sum(len(d) for d in diffs) >= 1:
        dt = exact_median(diffs) / 1e9
        rate = 1.0 / dt if dt > 0 else None
    spacing = None  # as measured_spacing: from the first and the last presentation
    if first_s is not None and last_s is not None and count >= 2 and last_s > first_s:
        spacing = (last_s - first_s) / (count - 1)
    return rate, spacing


def _line_count(path: Path) -> int:
    """Lines of a text file (a cheap bound on its scans, for the progress bar)."""
    n = 0
    with path.open("rb") as fh:
        while chunk := fh.read(1 << 22):
            n += chunk.count(b"\n")
    return n


def _streamed(
    source: Path,
    config: ScoreConfig,
    say: Report,
    progress: Progress | None,
    rows: int,
) -> ScoreSummary:
    from contextlib import ExitStack

    from habsom.io.csv import CsvSink
    from habsom.io.csvlog import iter_blocks
    from habsom.io.prepare import to_inputs

    taus = config.taus()
    need_rate = config.time_base == "second" and config.rate is None
    need_spacing = config.time_base == "metre" and config.every_m is None
    rate, spacing = config.rate, config.every_m
    if any(v is not None for v in taus.values()) and (need_rate or need_spacing):
        measured_rate, measured_spacing = _measured(source, config, rows)
        rate = rate if rate is not None else measured_rate
        spacing = spacing if spacing is not None else measured_spacing

    total = max(_line_count(source) - 1, 1) if progress is not None else 0
    blocks: Iterator[ScanLog] = iter_blocks(source, config.read_options(), rows)
    first = next(blocks)
    chooser, path = _Chooser(config), _Path()
    model: NoveltyModel | None = None
    changes: dict[str, float] = {}
    n_scans = n_shown = 0
    notes: list[str] = []
    with ExitStack() as stack:
        sink: CsvSink | None = None
        for log in _chain(first, blocks):
            X = to_inputs(log, max_range=config.max_range, ring=config.ring)
            if model is None:  # the first block: what the whole-log path says before scoring
                notes = list(log.notes)  # the column map's notes, complete on the last block
                for note in notes:
                    say(f"note: {note}")
                k = log.values.shape[1]
                if config.ring is not None and log.angles is None and config.ring != k:
                    say(
                        f"note: the log has no bearings: its {k} scan columns are taken as a "
                        f"full ring, column 0 straight ahead, counter-clockwise, "
                        f"{360 / k:.4g} degrees apart"
                    )
                changes = apply_time_base(taus, config.time_base, rate=rate, spacing=spacing)
                if changes:
                    say(
                        "time constants in presentations: "
                        + ", ".join(f"{k}={v:.4g}" for k, v in changes.items())
                    )
                try:
                    model = build_model(config, X.shape[1], changes)
                except InputError as exc:
                    raise InputError(f"{source}: {exc}") from None
            s = path.of(log)
            idx, shown = chooser.choose(X, s)
            n_scans += len(X)
            if len(idx):
                Xp = model.check_batch(shown)
                t = model.trace(Xp, learn=config.learn, forget=config.forget)
                n_shown += len(Xp)
                columns: dict[str, NDArray[np.generic]] = {}
                if log.stamp_ns is not None:
                    columns["time_s"] = log.stamp_ns[idx].astype(np.float64) / 1e9
                if s is not None:
                    columns["distance_m"] = s[idx]
                columns["novelty"] = np.asarray(t.novelty, dtype=np.float64)
                columns["winner"] = np.asarray(t.winners, dtype=np.int64)
                columns["winner_distance"] = np.asarray(t.distance, dtype=np.float64)
                if config.out is not None:
                    if sink is None:
                        sink = stack.enter_context(CsvSink(config.out, list(columns)))
                    sink.write(columns)
            if progress is not None:
                progress(min(n_scans, total), total)
        assert model is not None
        final = list(log.notes)
        for note in final[len(notes) :]:  # known once every block is read (empty cells)
            say(f"note: {note}")
    if progress is not None:
        progress(n_scans, n_scans)
    if config.save is not None:
        model.save(config.save)
    return ScoreSummary(n_shown, n_scans, model, changes, final, streamed=True)


def _chain(first: ScanLog, rest: Iterator[ScanLog]) -> Iterator[ScanLog]:
    yield first
    yield from rest
