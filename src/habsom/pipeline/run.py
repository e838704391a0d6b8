"""The one scorer loop: blocks of a log in, presented and scored, each block to the sinks.

:func:`score_blocks` is the loop. A whole log is one block (:func:`score_log`, which
collects the result in memory); a CSV log is read in blocks of scans with flat memory
(:func:`score_file`, which writes each block to the sinks as it is scored, so an output
appears whole at the end, or not at all). One :class:`~habsom.io.present.Presenter` is
carried across the blocks and the model's ``trace`` learns on from block to block, so the
numbers are those of one call.

Where a whole-log quantity sets the time constants (``time_base="second"`` without a rate,
or ``"metre"`` without ``every_m``), a first pass over the blocks keeps only the presented
scans' time steps (8 bytes each) or the path length at the first and the last presentation,
and takes the same median and spacing as the whole-log path.

The whole log is read into memory where an output needs the whole trace at once (a plot,
an MCAP file) and for the formats whose readers assemble rings and join odometry over the
whole log (bags, CARMEN, UCI).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from habsom.core.protocol import NoveltyModel
from habsom.errors import InputError
from habsom.io.csv import BLOCK_ROWS
from habsom.io.log import ScanLog
from habsom.pipeline.config import ScoreConfig
from habsom.pipeline.coverage import ZeroCount, frozen_notes, out_of_range_line
from habsom.pipeline.model import apply_time_base, build_model, measured_rate, measured_spacing
from habsom.pipeline.outputs import Report, write_outputs
from habsom.pipeline.place import PlaceStage, memory_of, place_columns, read_here, save_model
from habsom.pipeline.record import ScoreResult, ScoreSummary
from habsom.sinks.base import Block, Schema, Sink, SinkBase

__all__ = ["CHUNK", "exact_median", "score_blocks", "score_file", "score_log", "streams"]

Progress = Callable[[int, int], None]
#: Scans scored per call of the model (a progress step).
CHUNK = 20_000


@dataclass
class _Collect(SinkBase):
    """Keep the blocks of a run in memory (:func:`score_log`'s result)."""

    blocks: list[Block] = field(default_factory=list)

    def write(self, block: Block) -> None:
        self.blocks.append(block)

    def result(
        self, log: ScanLog, dim: int, s: NDArray[np.float64] | None, run: ScoreSummary
    ) -> ScoreResult:
        """The blocks as one, the whole log's, with what ``run`` says beside them."""

        def cat(arrays: list[Any], empty: Any) -> Any:
            return np.concatenate(arrays) if arrays else empty

        b = self.blocks
        none = np.empty(0)
        stamps = [x.stamp_ns for x in b if x.stamp_ns is not None]
        dists = [x.distance_m for x in b if x.distance_m is not None]
        return ScoreResult(
            cat([x.novelty for x in b], none),
            cat([x.winners for x in b], np.empty(0, dtype=np.int64)),
            np.ascontiguousarray(cat([x.inputs for x in b], np.empty((0, dim)))),
            None if log.stamp_ns is None else cat(stamps, np.empty(0, dtype=np.int64)),
            None if s is None else cat(dists, none),
            cat([x.winner_distance for x in b if x.winner_distance is not None], none),
            efficacy=cat([x.efficacy for x in b if x.efficacy is not None], none),
            n_scans=run.n_scans,
            model=run.model,
            changes=run.changes,
            notes=run.notes,
            place=run.place,
            **place_columns(b),
        )


def _say_ring_note(log: ScanLog, config: ScoreConfig, say: Report) -> None:
    k, ring = log.values.shape[1], config.present.ring
    if ring is not None and log.angles is None and ring != k:
        say(
            f"note: the log has no bearings: its {k} scan columns are taken as a full ring, "
            f"column 0 straight ahead, counter-clockwise, {360 / k:.4g} degrees apart"
        )


def _say_frozen(model: NoveltyModel, config: ScoreConfig, say: Report) -> None:
    """A frozen run's notes (:func:`~habsom.pipeline.coverage.frozen_notes`)."""
    m = config.scoring
    if not m.learn:
        readout = getattr(getattr(model, "params", None), "novelty", None)
        for note in frozen_notes(forget=m.forget, readout=readout):
            say(f"note: {note}")


def _changes(
    config: ScoreConfig, rate: float | None, spacing: float | None, say: Report
) -> dict[str, float]:
    """The time constants in presentations, by the given (else the measured) rate and
    spacing; said where any is set."""
    p = config.present
    changes = apply_time_base(
        p.taus(),
        p.time_base,
        rate=p.rate if p.rate is not None else rate,
        spacing=p.every_m if p.every_m is not None else spacing,
    )
    if changes:
        say(
            "time constants in presentations: "
            + ", ".join(f"{k}={v:.4g}" for k, v in changes.items())
        )
    return changes


def _trace(
    model: NoveltyModel, shown: NDArray[np.float64], config: ScoreConfig, progress: Progress | None
) -> Block:
    """One block's presentations scored (refused whole, before any update, if bad)."""
    m = config.scoring
    if not len(shown):
        none = np.empty(0)
        return Block(
            none, np.empty(0, np.int64), shown, winner_distance=none, novel=none > 0, efficacy=none
        )
    Xp = model.check_batch(shown)
    n = len(Xp)
    novelty, winners, delta, eff = np.empty(n), np.empty(n, np.int64), np.empty(n), np.empty(n)
    for lo in range(0, n, CHUNK):
        hi = min(lo + CHUNK, n)
        t = model.trace(Xp[lo:hi], learn=m.learn, forget=m.forget)
        novelty[lo:hi], winners[lo:hi], delta[lo:hi] = t.novelty, t.winners, t.distance
        eff[lo:hi] = t.efficacy
        if progress is not None:
            progress(hi, n)
    novel = novelty >= config.output.threshold
    return Block(novelty, winners, Xp, winner_distance=delta, novel=novel, efficacy=eff)


def score_blocks(
    blocks: Iterable[ScanLog],
    config: ScoreConfig,
    sinks: Sequence[Sink],
    *,
    report: Report | None = None,
    name: str | os.PathLike[str] | None = None,
    measured: tuple[float | None, float | None] | None = None,
    progress: Progress | None = None,
    on_block: Callable[[int], None] | None = None,
) -> ScoreSummary:
    """Score consecutive blocks of one log, writing each block's results to ``sinks``.

    Parameters
    ----------
    blocks : iterable of ScanLog
        The log, in order (one block: the whole log).
    config : ScoreConfig
    sinks : sequence of Sink
        Opened at the first block, closed with the model at the end, aborted on an error.
    report : callable, optional
        Called with each line a user should see.
    name : path-like, optional
        The log, named in errors.
    measured : (rate, spacing), optional
        The rate and spacing measured over the whole log (a first pass); ``None``: measure
        them from the first block's presentations (right when it is the whole log).
    progress : callable, optional
        Called as ``progress(done, total)`` over each block's presentations, every
        :data:`CHUNK`.
    on_block : callable, optional
        Called with the scans read so far after each block.

    Raises
    ------
    InputError
        A malformed block or one that does not fit the model; the sinks are aborted.
    """
    from habsom.io.prepare import to_inputs
    from habsom.io.present import PathLength, Presenter

    say = report or (lambda _line: None)
    stage: PlaceStage | None = None
    p = config.present
    presenter, path = Presenter(every_m=p.every_m, every_k=p.every_k), PathLength()
    model: NoveltyModel | None = None
    changes: dict[str, float] = {}
    n_scans = n_shown = 0
    notes: list[str] = []
    log: ScanLog | None = None
    zeros = ZeroCount()
    try:
        for log in blocks:
            if model is None:  # what a run says before it scores
                notes = list(log.notes)  # a streamed CSV's: complete on the last block
                for note in notes:
                    say(f"note: {note}")
            X = to_inputs(log, max_range=p.max_range, ring=p.ring)
            s = path.of(log)
            idx, shown = presenter.block(X, s)
            stamp = None if log.stamp_ns is None else log.stamp_ns[idx]
            dist = None if s is None else s[idx]
            if model is None:
                _say_ring_note(log, config, say)
                rate, spacing = measured or (measured_rate(stamp), measured_spacing(dist))
                changes = _changes(config, rate, spacing, say)
                try:
                    model = build_model(config, X.shape[1], changes)
                except InputError as exc:
                    raise InputError(f"{name}: {exc}" if name else str(exc)) from None
                _say_frozen(model, config, say)
                schema = Schema(log.stamp_ns is not None, s is not None, config.output.threshold)
                stage, schema = PlaceStage.begin(config, model, schema, say)
                for sink in sinks:
                    sink.open(schema)
            block = _trace(model, shown, config, progress)
            read_here(stage, block, log, idx, s, config.output.threshold)
            zeros.add(block.inputs)
            block.stamp_ns, block.distance_m = stamp, dist
            for sink in sinks:
                sink.write(block)
            n_scans += len(X)
            n_shown += len(block)
            if on_block is not None:
                on_block(n_scans)
        if model is None or log is None:
            raise InputError(f"{name}: no scans" if name else "no scans")
        for note in log.notes[len(notes) :]:  # known once every block is read (empty cells)
            say(f"note: {note}")
        ranges = p.max_range if log.kind == "ranges" else None
        warning = out_of_range_line(str(name or "the log"), zeros.share, ranges)
        if warning is not None:
            say(warning)
    except BaseException:
        for sink in sinks:
            sink.abort()
        raise
    for sink in sinks:
        sink.close(model)
    return ScoreSummary(n_shown, n_scans, model, changes, list(log.notes), place=memory_of(stage))


def score_log(
    source: str | os.PathLike[str] | ScanLog,
    config: ScoreConfig,
    *,
    report: Report | None = None,
    progress: Progress | None = None,
    read_progress: Progress | None = None,
) -> ScoreResult:
    """Score a whole log: read, prepare, present, and run the model over it in order.

    Parameters
    ----------
    source : path-like or ScanLog
        A log in any format :func:`habsom.io.read_log` reads, or one already read.
    config : ScoreConfig
    report : callable, optional
        Called with each line a user should see (reader notes, converted time constants).
    progress : callable, optional
        Called as ``progress(done, total)`` while scoring.
    read_progress : callable, optional
        Called as ``read_progress(done, total)`` while reading, by readers that know their
        size (the messages of a bag).

    Returns
    -------
    ScoreResult
        Nothing is written: see :func:`~habsom.pipeline.write_outputs`.

    Raises
    ------
    InputError
        A malformed log (refused whole, before the model changes) or one that does not fit
        the model; the file is named.
    """
    if isinstance(source, ScanLog):
        log, name = source, None
    else:
        from habsom.io.formats import read_log

        options = replace(config.read, progress=read_progress)
        log, name = read_log(source, config.fmt, options), Path(source)
    keep = _Collect()
    run = score_blocks([log], config, [keep], report=report, name=name, progress=progress)
    return keep.result(log, run.model.dim, log.path_length(), run)


def streams(source: str | os.PathLike[str] | ScanLog, config: ScoreConfig) -> bool:
    """Whether :func:`score_file` reads ``source`` in blocks: a CSV log, no plot, and an
    output (if any) whose sink takes blocks as they come (see :mod:`habsom.sinks`)."""
    from habsom.sinks import streams_out

    if isinstance(source, ScanLog):
        return False
    from habsom.io.files import check_input

    check_input(source)  # a stream is refused before anything is opened
    if config.output.plot is not None:
        return False
    if config.output.out is not None and not streams_out(config.output.out):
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
    """Score a log and write the outputs ``config`` asks for (table or MCAP, plot, model).

    The same files as :func:`score_log` then :func:`~habsom.pipeline.write_outputs`;
    streamed in blocks of ``rows`` scans where :func:`streams` says so. Call
    :func:`~habsom.pipeline.check_outputs` first.

    Parameters
    ----------
    source : path-like or ScanLog
    config : ScoreConfig
    title : str
        Named in the plot's legend.
    report, progress, read_progress : callable, optional
        As :func:`score_log`; streamed, ``progress`` counts scans read against the file's
        line count.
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
        n = len(result.novelty)
        return ScoreSummary(n, result.n_scans, result.model, result.changes, result.notes)
    assert not isinstance(source, ScanLog)
    return _streamed(Path(source), config, report, progress, rows)


def _streamed(
    source: Path, config: ScoreConfig, report: Report | None, progress: Progress | None, rows: int
) -> ScoreSummary:
    from habsom.io.csvlog import iter_blocks
    from habsom.sinks import SinkContext, sinks_for

    p = config.present
    need_rate = p.time_base == "second" and p.rate is None
    need_spacing = p.time_base == "metre" and p.every_m is None
    measured: tuple[float | None, float | None] = (None, None)
    if any(v is not None for v in p.taus().values()) and (need_rate or need_spacing):
        measured = _measured(source, config, rows)
    total = max(_line_count(source) - 1, 1) if progress is not None else 0

    def on_block(n: int) -> None:
        if progress is not None:
            progress(min(n, total), total)

    sinks = sinks_for(SinkContext(config, report=report or (lambda _l: None)))
    blocks: Iterator[ScanLog] = iter_blocks(source, config.read, rows)
    run = score_blocks(
        blocks, config, sinks, report=report, name=source, measured=measured, on_block=on_block
    )
    if progress is not None:
        progress(run.n_scans, run.n_scans)
    if config.output.save is not None:
        save_model(config.output.save, run.model, run.place)
    run.streamed = True
    return run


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
    from habsom.io.present import PathLength, Presenter

    p = config.present
    presenter, path = Presenter(every_m=p.every_m, every_k=p.every_k), PathLength()
    diffs: list[NDArray[np.int64]] = []
    last: int | None = None
    first_s = last_s = None
    count = 0
    for log in iter_blocks(source, config.read, rows, check_times=False):  # warned on scoring
        s = path.of(log)
        idx, _ = presenter.block(np.zeros((len(log.values), 0)), s)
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
