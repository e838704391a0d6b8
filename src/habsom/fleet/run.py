"""Score many logs: one task per log on any ``concurrent.futures`` executor or a Dask client.

Each task is a plain function of picklable arguments (a path, a frozen
:class:`~habsom.pipeline.ScoreConfig`, the result's path), so it runs unchanged in a
process pool, on a Dask worker of this machine or on one of another machine.
"""

from __future__ import annotations

import contextlib
import glob
import os
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from habsom._atomic import clean_stale
from habsom.core.params import Interval, Param, check_value
from habsom.errors import MissingExtraError
from habsom.fleet.index import (
    ENTRIES,
    SCHEMA_VERSION,
    FleetError,
    FleetIndex,
    LogEntry,
    Mode,
    config_fingerprint,
    read_entry,
    result_name,
    write_entry,
    write_index,
)
from habsom.pipeline import ScoreConfig

__all__ = [
    "FleetRun",
    "check_one_out",
    "expand_paths",
    "is_fleet",
    "mode_of",
    "run_fleet",
    "score_many",
    "score_one",
]

Progress = Callable[[int, int], None]
#: Least seconds between two rewrites of ``index.json`` while a run goes on.
INDEX_EVERY_S = 2.0
#: Seconds a Dask cluster may have no worker at all before the run stops, saying so (workers
#: killed and not restarted); what is done is kept and a rerun scores the rest.
NO_WORKER_S = 60.0
#: Most processes a fleet run starts on this machine (a local pool or a local Dask cluster).
MAX_WORKERS = 1024
#: The fleet's own options, checked before any worker starts.
FLEET_PARAMS = (
    Param("workers", "processes (None: one per core)", (Interval(int, 1, MAX_WORKERS),)),
)
#: Seconds between two looks at the Dask cluster's workers while waiting for results.
_LOOK_S = 1.0


def expand_paths(
    specs: Iterable[str | os.PathLike[str]], *, exclude: str | os.PathLike[str] | None = None
) -> list[str]:
    """The logs named by ``specs``: paths, globs (``logs/**/*.mcap``, recursive) or
    ``@list.txt`` (a text file, one path or glob a line; blank lines and ``#`` comments
    skipped; relative paths taken from the list's folder). Duplicates are dropped, order kept.

    ``exclude``: a folder whose files a glob never matches (the run's out folder, so that a
    rerun does not score its own results), compared after following symbolic links.

    Raises
    ------
    FleetError
        A glob that matches nothing (outside ``exclude``), a missing list file, or no logs.
    """
    skip = None if exclude is None else Path(os.path.realpath(exclude))

    def kept(hit: str) -> bool:
        if skip is None:
            return True
        real = Path(os.path.realpath(hit))
        return real != skip and skip not in real.parents

    out: dict[str, None] = {}
    for spec in specs:
        s = os.fspath(spec)
        if s.startswith("@"):
            listing = Path(s[1:])
            try:
                lines = listing.read_text().splitlines()
            except OSError as exc:
                raise FleetError(f"cannot read the list {listing}: {exc.strerror}") from None
            items = [ln.strip() for ln in lines]
            names = [
                str(listing.parent / i) if not Path(i).is_absolute() else i
                for i in items
                if i and not i.startswith("#")
            ]
            out.update(dict.fromkeys(expand_paths(names, exclude=exclude)))
        elif glob.has_magic(s):
            every = sorted(glob.glob(s, recursive=True))
            hits = [h for h in every if kept(h)]
            if not hits:
                where = f" outside the out folder {exclude}" if every else ""
                raise FleetError(f"{s}: no file matches{where}")
            out.update(dict.fromkeys(hits))
        else:
            out[s] = None
    if not out:
        raise FleetError("no logs given")
    return list(out)


def mode_of(config: ScoreConfig) -> Mode:
    """``"frozen"`` (one reference model, no learning) or ``"per-log learning"``."""
    return "per-log learning" if config.learn else "frozen"


def _index(config: ScoreConfig, fingerprint: str, entries: list[LogEntry]) -> FleetIndex:
    """The index of a run of ``config``: its mode, the reference state of a frozen run, the
    range threshold, and the entries done so far."""
    state = config.state
    reference = os.fspath(state) if state is not None and not config.learn else None
    return FleetIndex(
        SCHEMA_VERSION, mode_of(config), fingerprint, entries, reference, config.present.max_range
    )


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    msg = text[0] if text else ""
    return f"{type(exc).__name__}: {msg}" if msg else type(exc).__name__


def _mean(values: Any) -> float | None:
    """The mean of ``values`` (``None`` for none, or where the model reports none)."""
    return float(np.mean(values)) if values is not None and len(values) else None


def score_one(
    log: str, config: ScoreConfig, result: str, out_dir: str, fingerprint: str
) -> LogEntry:
    """Score one log, write its result and its entry (each atomically); never raises for a
    bad log: the entry says ``failed`` with the one-line error.

    A top-level function of picklable arguments: the task every executor runs.
    """
    from habsom.pipeline import score_log, write_outputs
    from habsom.pipeline.coverage import out_of_range_share

    t0 = time.perf_counter()
    folder = Path(out_dir)
    try:
        r = score_log(log, config)
        write_outputs(r, config.with_options(out=folder / result, plot=None, save=None))
        nov = r.novelty
        entry = LogEntry(
            log=log,
            status="done",
            result=result,
            fingerprint=fingerprint,
            n_scans=r.n_scans,
            n_presented=len(nov),
            mean_novelty=float(np.mean(nov)) if len(nov) else None,
            peak_novelty=float(np.max(nov)) if len(nov) else None,
            seconds=time.perf_counter() - t0,
            mean_distance=_mean(r.winner_distance),
            out_of_range=out_of_range_share(r.inputs) if len(nov) else None,
        )
    except Exception as exc:  # a failing log never stops the others
        entry = LogEntry(
            log=log,
            status="failed",
            result=result,
            fingerprint=fingerprint,
            error=_one_line(exc),
            seconds=time.perf_counter() - t0,
        )
    write_entry(folder, entry)
    return entry


@dataclass(frozen=True)
class FleetRun:
    """What :func:`score_many` did.

    Attributes
    ----------
    index : FleetIndex
        Every log's entry (also in ``out_dir/index.json``).
    scored : list of str
        The logs scored by this call (the others were done already).
    index_path : Path
    """

    index: FleetIndex
    scored: list[str]
    index_path: Path


def _done_already(
    logs: list[str], names: dict[str, str], folder: Path, fp: str, redo: bool
) -> dict[str, LogEntry]:
    """The entries of the logs already done with this configuration (none with ``redo``)."""
    done: dict[str, LogEntry] = {}
    for log in logs:
        old = None if redo else read_entry(folder, names[log])
        if (
            old is not None
            and old.status == "done"
            and old.fingerprint == fp
            and old.log == log
            and (folder / old.result).is_file()
        ):
            done[log] = old
    return done


def _on_executor(
    executor: Executor,
    jobs: dict[str, tuple[str, ScoreConfig, str, str, str]],
    stalled: Callable[[int], FleetError],
) -> Iterator[tuple[str, LogEntry]]:
    """Each log's entry as its :func:`score_one` ends on ``executor`` (``jobs``: its
    arguments, by log); a task that fails to run gives a failed entry. A cluster left with
    no worker for :data:`NO_WORKER_S` cancels the rest and raises ``stalled(pending)``."""
    futures: dict[Future[LogEntry], str] = {
        executor.submit(score_one, *args): log for log, args in jobs.items()
    }
    pending = set(futures)
    idle = _NoWorkers(executor)
    while pending:
        finished, pending = wait(pending, timeout=_LOOK_S, return_when=FIRST_COMPLETED)
        if not finished and idle.for_too_long():
            for fut in pending:
                fut.cancel()
            raise stalled(len(pending))
        for fut in finished:
            log = futures[fut]
            try:
                yield log, fut.result()
            except Exception as exc:  # the worker died, or the task could not be shipped
                _, _, name, folder, fp = jobs[log]
                entry = LogEntry(log, "failed", name, fp, error=_one_line(exc))
                write_entry(Path(folder), entry)
                yield log, entry


def score_many(
    paths: Sequence[str | os.PathLike[str]],
    config: ScoreConfig,
    *,
    out_dir: str | os.PathLike[str],
    executor: Executor | None = None,
    client: Any | None = None,
    redo: bool = False,
    progress: Progress | None = None,
) -> FleetRun:
    """Score every log of ``paths`` with ``config``: one result per log in ``out_dir`` and an
    index, ``out_dir/index.json``.

    Two modes, by ``config.learn``: with ``learn=False`` every log is scored against one
    frozen reference model (``config.state``), so logs are independent and the run is
    embarrassingly parallel; with ``learn=True`` each log starts from the same state (a saved
    one, or a fresh model of ``config.seed``) and learns on its own. Either way each log's
    numbers equal those of :func:`~habsom.pipeline.score_log` on that log alone.

    Parameters
    ----------
    paths : sequence of path-like
        The logs (see :func:`expand_paths` for globs and list files).
    config : ScoreConfig
        Its ``out``, ``plot`` and ``save`` are ignored (each log's result goes to ``out_dir``).
    out_dir : path-like
        Made if missing. A rerun into it skips the logs already done with the same
        configuration (and retries those that failed).
    executor : concurrent.futures.Executor, optional
        Runs the tasks (a ``ProcessPoolExecutor``, a Dask client's ``get_executor()``, ...);
        it is used, never shut down. Default: in this process, one log after another.
    client : distributed.Client, optional
        A Dask client: the same as ``executor=client.get_executor()``.
    redo : bool, default=False
        Score every log again, done or not.
    progress : callable, optional
        Called as ``progress(done, total)`` after each log (``total``: every log).

    Returns
    -------
    FleetRun

    Raises
    ------
    FleetError
        Both an executor and a client, or an out folder that cannot be made.
    """
    if executor is not None and client is not None:
        raise FleetError("give an executor or a Dask client, not both")
    if client is not None:
        executor = client.get_executor(pure=False)
    folder = Path(out_dir)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FleetError(f"cannot make the out folder {folder}: {exc.strerror}") from None
    logs = [os.fspath(p) for p in paths]
    fp = config_fingerprint(config)
    names = {log: result_name(log) for log in logs}
    if len(set(names.values())) != len(names):
        raise FleetError("two logs map to the same result name")  # a hash collision
    entries = _done_already(logs, names, folder, fp, redo)
    todo = [log for log in logs if log not in entries]

    def index() -> FleetIndex:
        return _index(config, fp, [entries[k] for k in logs if k in entries])

    def stalled(pending: int) -> FleetError:
        write_index(folder, index())
        return FleetError(
            f"the Dask cluster has had no worker for {NO_WORKER_S:g} s (killed and "
            f"not restarted): {pending} of {len(logs)} logs not scored; the "
            f"{len(entries)} finished are kept, a rerun scores the rest"
        )

    def tasks() -> Iterator[tuple[str, LogEntry]]:
        if executor is None:
            for log in todo:
                yield log, score_one(log, config, names[log], str(folder), fp)
            return
        jobs = {log: (log, config, names[log], str(folder), fp) for log in todo}
        yield from _on_executor(executor, jobs, stalled)

    if progress is not None:
        progress(len(entries), len(logs))
    last = time.monotonic()
    for log, entry in tasks():
        entries[log] = entry
        if progress is not None:
            progress(len(entries), len(logs))
        if time.monotonic() - last > INDEX_EVERY_S:
            write_index(folder, index())
            last = time.monotonic()
    final = index()
    path = write_index(folder, final)
    for where in (folder, folder / ENTRIES):  # what a killed worker left half-written
        clean_stale(where)
    return FleetRun(final, todo, path)


class _NoWorkers:
    """How long the Dask cluster behind ``executor`` has had no worker (never, for an
    executor that is not a Dask client's)."""

    def __init__(self, executor: Executor) -> None:
        self._client = getattr(executor, "_client", None)
        self._since: float | None = None

    def for_too_long(self) -> bool:
        """Whether the cluster has had no worker for :data:`NO_WORKER_S` seconds now."""
        if self._client is None:
            return False
        try:
            n = len(self._client.nthreads())
        except Exception:  # the scheduler itself is gone: its own errors will say so
            return False
        now = time.monotonic()
        if n:
            self._since = None
            return False
        if self._since is None:
            self._since = now
        return now - self._since >= NO_WORKER_S


def is_fleet(specs: Sequence[str], out: Path | None = None) -> bool:
    """Whether ``habsom score`` was asked for many logs: several paths, a glob or an
    ``@list``. One plain path is one log, whatever ``out`` is (a folder ``out`` for it is
    refused by :func:`check_one_out`, not taken as a fleet of one)."""
    if len(specs) != 1:
        return True
    s = specs[0]
    return s.startswith("@") or glob.has_magic(s)


def check_one_out(out: Path) -> None:
    """Refuse a folder as the ``out`` of one log, saying what to pass instead.

    Raises
    ------
    FleetError
        ``out`` is an existing folder.
    """
    from habsom._atomic import check_target

    try:
        odd = out.exists() and not out.is_file() and not out.is_dir()
    except OSError:  # a name too long to look up, say
        odd = True
    if odd:
        check_target(out)  # a device, a FIFO, a socket, a name too long: refused, saying which
    if out.is_dir():
        raise FleetError(
            f"out={out} is a folder: one log is scored into a file (OUT.csv or OUT.mcap); "
            "many logs (several paths, a quoted glob or @list.txt) into a folder"
        )


@contextlib.contextmanager
def executor_for(
    dask: bool = False, scheduler: str | None = None, workers: int | None = None
) -> Iterator[Executor | None]:
    """The executor of a fleet run: a Dask scheduler's, a local Dask cluster's, a process
    pool of ``workers`` (default: one per core; at most :data:`MAX_WORKERS`), or ``None``
    (this process) for one worker."""
    if workers is not None:
        check_value(FLEET_PARAMS[0], workers)
    if dask or scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise MissingExtraError.of("dask", "`dask` needs Dask") from None
        if scheduler:
            with Client(scheduler) as client:  # type: ignore[no-untyped-call]
                yield client.get_executor(pure=False)
            return
        from habsom.fleet.cluster import local_client

        with local_client(workers or os.cpu_count() or 1) as local:
            yield local.get_executor(pure=False)
        return
    n = workers or os.cpu_count() or 1
    if n == 1:
        yield None  # in this process
        return
    with ProcessPoolExecutor(max_workers=n) as pool:
        yield pool


def run_fleet(
    specs: Sequence[str],
    config: ScoreConfig,
    out_dir: Path,
    *,
    dask: bool = False,
    scheduler: str | None = None,
    workers: int | None = None,
    top: int = 10,
    redo: bool = False,
    progress: Progress | None = None,
) -> tuple[FleetRun, Path, int]:
    """Score many logs into ``out_dir`` (see :func:`score_many`, on :func:`executor_for`'s
    executor) and write the fleet report there.

    Returns
    -------
    run : FleetRun
    report : Path
        The report written.
    n_logs : int
        Logs named by ``specs``.

    Raises
    ------
    FleetError
        Options a fleet run does not take (``save``, ``plot``), or an ``out_dir`` that is a
        file.
    """
    from habsom.fleet.report import write_report

    if config.output.save is not None:
        raise FleetError("`save`: a fleet run keeps no per-log model; score one log to save it")
    if config.output.plot is not None:
        raise FleetError("`plot`: a fleet run draws DIR/fleet.png; drop `plot`")
    if out_dir.exists() and not out_dir.is_dir():
        raise FleetError(f"out={out_dir}: many logs need a folder, and this is a file")
    logs = expand_paths(specs, exclude=out_dir)  # never the run's own results
    with executor_for(dask, scheduler, workers) as ex:
        run = score_many(logs, config, out_dir=out_dir, executor=ex, redo=redo, progress=progress)
    return run, write_report(out_dir, top=top), len(logs)
