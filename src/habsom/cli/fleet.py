"""The many-logs path of ``habsom score``: globs, several paths or ``@list.txt`` in, a folder
of results, an index and the fleet report out; on a process pool, a local Dask cluster or an
existing one."""

from __future__ import annotations

import contextlib
import glob
import os
from collections.abc import Iterator, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from pathlib import Path
from typing import Any

from rich.progress import Progress

from habsom.cli._common import OptionError, console
from habsom.errors import MissingExtraError
from habsom.pipeline import ScoreConfig

__all__ = ["is_fleet", "run_fleet"]


def is_fleet(specs: Sequence[str], out: Path) -> bool:
    """Whether ``habsom score`` was asked for many logs: several paths, a glob, an
    ``@list``, or an ``--out`` that is a folder (or has no file suffix)."""
    if len(specs) != 1:
        return True
    s = specs[0]
    if s.startswith("@") or glob.has_magic(s):
        return True
    return out.is_dir() or out.suffix == ""


@contextlib.contextmanager
def _executor(dask: bool, scheduler: str | None, workers: int | None) -> Iterator[Executor | None]:
    if dask or scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise MissingExtraError.of("dask", "--dask needs Dask") from None
        if scheduler:
            with Client(scheduler) as client:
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
) -> None:
    """Score many logs into ``out_dir`` and write the fleet report there."""
    from habsom.fleet import expand_paths, score_many
    from habsom.fleet.report import write_report

    if config.save is not None:
        raise OptionError("--save: a fleet run keeps no per-log model; score one log to save it")
    if config.plot is not None:
        raise OptionError("--plot: a fleet run draws DIR/fleet.png; drop --plot")
    if out_dir.exists() and not out_dir.is_dir():
        raise OptionError(f"--out {out_dir}: many logs need a folder, and this is a file")
    logs = expand_paths(specs)
    bar = Progress(console=console, transient=True)
    task: Any = None

    def step(done: int, total: int) -> None:
        nonlocal task
        if task is None:
            bar.start()
            task = bar.add_task("logs", total=total)
        bar.update(task, completed=done, total=total)

    try:
        with _executor(dask, scheduler, workers) as ex:
            run = score_many(logs, config, out_dir=out_dir, executor=ex, redo=redo, progress=step)
    finally:
        if bar.live.is_started:
            bar.stop()
    report = write_report(out_dir, top=top)
    idx = run.index
    console.print(
        f"{idx.n_done} of {len(logs)} logs done ({len(run.scored)} scored now), "
        f"{idx.n_failed} failed -> {run.index_path}; report {report}",
        highlight=False,
    )
    for e in idx.logs:
        if e.status == "failed":
            console.print(f"failed: {e.log}: {e.error}", highlight=False)
