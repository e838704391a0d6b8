"""``habsom view``: the browser view of a finished log or ``habsom score`` output, with a slider."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from habsom import defaults
from habsom.cli import _options as O
from habsom.cli._common import console, user_errors

if TYPE_CHECKING:
    from habsom.pipeline import ScoreConfig


def view(
    file: Annotated[
        Path,
        typer.Argument(
            help="A log (any format habsom reads: it is scored now) or a habsom score output "
            "(.csv or .mcap).",
            metavar="FILE",
        ),
    ],
    port: Annotated[
        int, typer.Option(min=0, max=65535, help="Port (0: any free one).")
    ] = defaults.VIEW_PORT,
    host: Annotated[
        str,
        typer.Option(
            help="Address to bind (this machine only by default; any other needs --allow-remote)."
        ),
    ] = "127.0.0.1",
    allow_remote: Annotated[
        bool,
        typer.Option(
            "--allow-remote",
            help="Let --host be an address other machines reach: the page then asks for a "
            "token in its URL (--token, or one made now and printed).",
        ),
    ] = False,
    token: Annotated[
        str | None, typer.Option(help="Token the page asks in its URL (?token=...).")
    ] = None,
    state: Annotated[
        Path | None, typer.Option(help="Score a log starting from this saved model.")
    ] = None,
    preset: O.Preset = O.PAPER,
    model: O.Model = None,
    novelty: O.Novelty = None,
    sectors: O.Sectors = defaults.SECTORS,
    threshold: O.Threshold = None,
    learn: O.Learn = True,
    max_range_m: Annotated[
        float, typer.Option(help="Threshold for ranges, metres.")
    ] = defaults.MAX_RANGE,
) -> None:
    """Serve a page with the novelty over time, the scan and the map of a finished run, and a
    slider through time, until Ctrl-C. A log is scored (replayed as fast as possible), so
    the map is shown at every presentation; a score output's MCAP holds the map at its end."""
    p = dict(locals())
    with user_errors():
        for k in ("file", "port", "host", "allow_remote", "token"):
            p.pop(k)
        _view(file, port, (host, allow_remote, token), O.run_config(p))


def _view(file: Path, port: int, bind: tuple[str, bool, str | None], config: ScoreConfig) -> None:
    """Serve the page of ``file`` until a signal.

    The options were checked first, by the tables of a scoring run's options
    (:class:`~habsom.pipeline.ScoreConfig`), whether ``file`` is scored now or is a score
    output: nothing is served with a threshold or a range it would refuse."""
    from habsom.live.access import remote_warning
    from habsom.live.runner import stop_on_signals
    from habsom.live.view import ViewServer
    from habsom.live.view.frames import is_score_output, output_frames

    threshold = config.output.threshold
    if not file.exists():
        raise FileNotFoundError(f"{file}: no such file or folder")
    host, allow_remote, token = bind
    header = {"threshold": threshold, "max_range": config.present.max_range, "x": "time"}
    page = ViewServer(header, host=host, port=port, allow_remote=allow_remote, token=token)
    warning = remote_warning(host)
    if warning:
        console.print(warning, highlight=False)
    try:
        if is_score_output(file):
            frames = output_frames(file, threshold=threshold)
            for f in frames:
                page.publish(f)
            page.finish()
            n = len(frames)
        else:
            n = _replay(file, page, config)
        console.print(
            f"{n} presentations of {file.name}: view at {page.url} (Ctrl-C ends)",
            highlight=False,
        )
        stop = stop_on_signals()
        while not stop.wait(0.5):
            pass
    finally:
        page.close()


def _replay(file: Path, page: Any, config: ScoreConfig) -> int:
    """Score ``file`` as fast as it reads into ``page``'s sink; the presentations."""
    from habsom.io.stream import iter_scans
    from habsom.live.runner import ReplaySource, run
    from habsom.live.scorer import LiveScorer
    from habsom.live.view import ViewSink
    from habsom.pipeline import stream_model

    src = ReplaySource(iter_scans(file, config.fmt, config.read_options()), speed=None)
    try:
        threshold = config.output.threshold
        scorer = LiveScorer(lambda dim: stream_model(config, dim), config, threshold=threshold)
        scorer.scan_kind = src.stream.kind
        scorer.set_angles(src.stream.angles)
        stream = src.stream  # a bag's bearings are known at its first scan
        sink = ViewSink(
            page, lambda: scorer.model, angles=lambda: stream.angles, sectors=config.sectors
        )
        return run(src, scorer, sinks=[sink]).results
    finally:
        src.close()
