"""A run's outputs: checked before any work (:func:`check_outputs`), written after a whole
log is scored (:func:`write_outputs`: the sinks the configuration asks for, the plot, the
model)."""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from habsom.errors import ParameterError
from habsom.io.log import ScanLog
from habsom.pipeline.config import ScoreConfig

if TYPE_CHECKING:
    from habsom.core.protocol import NoveltyModel
    from habsom.pipeline.record import ScoreResult

__all__ = ["check_outputs", "write_outputs"]

Report = Callable[[str], None]


def check_outputs(
    config: ScoreConfig,
    *,
    source: str | os.PathLike[str] | ScanLog | None = None,
    stream: bool = False,
) -> None:
    """Check every output of ``config`` before any work, so that nothing is half done.

    No output may be the log ``source`` or another output; the table and the plot may not
    be the state file read either (saving the model back over it is allowed: it is
    written whole or not at all). See :mod:`habsom._atomic` for the rest of the policy.
    ``stream``: ``source`` is a stream read once later (see :mod:`habsom.io.files`), so it
    is not opened here.
    """
    from habsom._atomic import check_outputs as check

    log = None if isinstance(source, ScanLog) else source
    o = config.output
    if o.copy_topics:
        from habsom.io.formats import detect_format

        if o.out is None or o.out.suffix.lower() != ".mcap":
            raise ParameterError("`copy_topics` copies the input's messages into an .mcap `out`")
        if stream:
            raise ParameterError("`copy_topics`: write the stream to a bag file and score that")
        fmt = config.fmt if config.fmt != "auto" or log is None else detect_format(log)
        if log is None or fmt != "ros":
            raise ParameterError("`copy_topics`: only a bag or an MCAP file has topics to copy")
    check([o.out, o.plot, o.save], inputs=[log])
    check([o.out, o.plot], inputs=[config.scoring.state])


def write_outputs(
    result: ScoreResult,
    config: ScoreConfig,
    *,
    title: str = "log",
    report: Report | None = None,
    source: str | os.PathLike[str] | None = None,
) -> None:
    """Write ``result`` where ``config`` asks: its sinks (the table or MCAP), the plot, the
    model.

    Each file is written atomically; call :func:`check_outputs` before scoring so that a bad
    path fails before any work. ``source``: the log, for ``config.copy_topics``.
    """
    from habsom.sinks import SinkContext, sinks_for
    from habsom.sinks.base import Schema

    say = report or (lambda _line: None)
    o = config.output
    r = result
    sinks = sinks_for(SinkContext(config, source=source, report=say))
    schema = Schema(r.stamp_ns is not None, r.distance_m is not None, o.threshold)
    schema = replace(schema, has_place=r.place_novelty is not None)
    block = replace(r, novel=None)
    block.novel = block.flags(o.threshold)  # flagged at the output's threshold
    for sink in sinks:
        try:
            sink.open(schema)
            sink.write(block)
        except BaseException:
            sink.abort()
            raise
        sink.close(r.model)
    if o.plot is not None:
        _plot(o.plot, title, r, o.threshold)
    if o.save is not None:
        from habsom.pipeline.place import save_model

        save_model(o.save, r.model, r.place)


def _describe(model: NoveltyModel) -> str:
    """The model and its readout, as a plot's title names them (``"som model, efficacy
    readout"``)."""
    params = model.state_meta().get("params", {})
    readout = params.get("novelty") if isinstance(params, dict) else None
    return f"{model.name} model" + ("" if readout is None else f", {readout} readout")


def _plot(path: Path, title: str, r: ScoreResult, threshold: float) -> None:
    """Novelty over distance, else time, else presentation, with the threshold and the novel
    scans; the log, the model and its readout in the title; written atomically.

    Times that wrap, step back or stand still (:mod:`habsom.io.times`) make no axis: the
    plot is then over presentations, and its label says why."""
    from habsom._atomic import atomic_path
    from habsom.io.times import TimeCheck
    from habsom.viz.figures import plot_novelty

    stamp, dist, novelty = r.stamp_ns, r.distance_m, r.novelty
    x, xlabel = np.arange(len(novelty), dtype=np.float64), "presentation"
    if dist is not None:
        x, xlabel = dist, "distance travelled (m)"
    elif stamp is not None and len(stamp):
        times = TimeCheck()
        times.extend(stamp)
        if times.ordered:
            x, xlabel = (stamp - stamp[0]).astype(np.float64) / 1e9, "time (s)"
        else:
            xlabel = "presentation (the log's times wrap, step back or stand still)"
    panel = f"novelty of each presented scan (novel: at or above {threshold:g}; high is novel)"
    with atomic_path(path) as tmp:
        plot_novelty(
            tmp,
            [(panel, novelty)],
            x=x,
            xlabel=xlabel,
            title=f"{title}: {_describe(r.model)}",
            threshold=threshold,
        )
