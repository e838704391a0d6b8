"""A live run assembled from its options: the source, the scorer, the sinks, the state keeper.

:func:`build_runtime` opens everything a :class:`LiveOptions` asks for (outputs checked
first, so that nothing is half done); :meth:`Runtime.run` runs the loop
(:func:`habsom.live.runner.run`) until the source ends or a signal stops it, and closes
what was opened, however it ends. ``habsom live`` is these two calls.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Literal

from habsom import defaults
from habsom.core.params import Interval, Param, Table, check
from habsom.errors import ParameterError
from habsom.live.runner import LiveStats, ReplaySource, StateKeeper, TransportSource, warm_up
from habsom.live.scorer import LiveScorer
from habsom.pipeline.config import ScoreConfig
from habsom.sinks import LiveOutputs, Published, Sink

__all__ = ["LIVE_PARAMS", "PUBLISH_PARAMS", "LiveOptions", "Runtime", "build_runtime"]

SCAN_TYPES = {"laser": "sensor_msgs/msg/LaserScan", "range": "sensor_msgs/msg/Range"}

_POSITIVE = (Interval(float, 0, None, "neither"),)
#: The numbers of :class:`LiveOptions` and the values each accepts (finite, in range);
#: those of :data:`_OPTIONAL` may also be ``None`` (not given). An infinite ``speed`` is
#: refused: ``None`` (``--fast``) is "as fast as possible".
LIVE_PARAMS: Table = (
    Param("speed", "replay pace: the recorded rate times this", _POSITIVE),
    Param("domain_id", "ROS 2 domain id", (Interval(int, 0, 232),)),
    Param("save_every", "seconds between saves of the state", _POSITIVE),
    Param("duration_s", "stop after this many seconds", _POSITIVE),
    Param("max_results", "stop after this many results", (Interval(int, 1, None),)),
)
_OPTIONAL = frozenset({"speed", "duration_s", "max_results"})
_PORT = (Interval(int, 0, 65535),)
#: The ports of a live run's :class:`~habsom.sinks.Published` servers (0: any free one).
PUBLISH_PARAMS: Table = (
    Param("foxglove_port", "port of the Foxglove server", _PORT),
    Param("view_port", "port of the view", _PORT),
)


@dataclass(frozen=True)
class LiveOptions:
    """Everything a live run is asked to do, beside the scoring options (``config``).

    Attributes
    ----------
    config : ScoreConfig
        Reading, presentation, model, ``threshold``.
    source : {"replay", "dds", "zenoh"}
    log : path, optional
        The log a replay plays.
    speed : float, optional
        Replay pace (``None``: as fast as possible).
    topics : tuple of str
        Scan topics of a transport (default ``/scan``).
    scan_type : {"laser", "range"}
    domain_id, interface, peers, connect, zenoh_mode, distro
        The transport's options.
    out : path, optional
        Write every result to this file as it comes (a CSV, or a registered sink's suffix).
    publish : Published
        What is recorded and served, where.
    state : path, optional
        Loaded at start if it exists, saved as the model learns (every ``save_every`` s).
    duration_s, max_results
        Stop after this long, or this many results.

    Every number must be finite and within its range (:data:`LIVE_PARAMS`, and the ports
    :data:`PUBLISH_PARAMS`), else :class:`~habsom.errors.ParameterError` names it.
    """

    config: ScoreConfig = field(default_factory=ScoreConfig)
    source: Literal["replay", "dds", "zenoh"] = "replay"
    log: Path | None = None
    speed: float | None = 1.0
    topics: tuple[str, ...] = ()
    scan_type: Literal["laser", "range"] = "laser"
    domain_id: int = 0
    interface: str = "lo"
    peers: tuple[str, ...] = ()
    connect: tuple[str, ...] = ()
    zenoh_mode: Literal["peer", "client"] = "peer"
    distro: str = defaults.DISTRO
    out: Path | None = None
    publish: Published = field(default_factory=Published)
    state: Path | None = None
    save_every: float = 30.0
    duration_s: float | None = None
    max_results: int | None = None

    def __post_init__(self) -> None:
        check(self, LIVE_PARAMS, optional=_OPTIONAL)
        check(self.publish, PUBLISH_PARAMS)

    @property
    def scan_topics(self) -> tuple[str, ...]:
        """The scan topics listened to."""
        return self.topics or ("/scan",)


@dataclass
class Runtime:
    """An assembled live run (see :func:`build_runtime`)."""

    options: LiveOptions
    source: ReplaySource | TransportSource
    scorer: LiveScorer
    sinks: list[Sink]
    keeper: StateKeeper
    live: LiveOutputs
    opened: list[Any]
    stats: LiveStats | None = None
    stopped: bool = False
    start: str = ""  # the model the run starts from: resumed from a state, or fresh

    def notes(self) -> list[str]:
        """What a user should read before the run: the log's notes, where things are served,
        what is listened to."""
        o = self.options
        out = [self.start] if self.start else []
        out += self.live.notes
        if isinstance(self.source, ReplaySource):
            out += [f"note: {n}" for n in self.source.stream.notes]
        else:
            odom = o.config.read.odom_topic
            out.append(
                f"listening on {o.source} (domain {o.domain_id}) to {', '.join(o.scan_topics)}"
                + (f" and {odom}" if odom else "")
                + "; publishing /habsom/novelty, /habsom/winner, /habsom/novel"
            )
        return out

    def run(self, say: Callable[[str], None] = lambda _line: None) -> LiveStats:
        """Run the loop; a replay with a page keeps it up until a signal; close everything."""
        from habsom.live.runner import run, stop_on_signals

        o = self.options
        try:
            stop = stop_on_signals()
            self.stats = run(
                self.source,
                self.scorer,
                sinks=self.sinks,
                keeper=self.keeper,
                stop=stop,
                max_results=o.max_results,
                duration_s=o.duration_s,
            )
            page = self.live.page
            if page is not None and not stop.is_set():
                say(
                    f"replay done ({self.stats.results} results): the view stays at "
                    f"{page.url} until Ctrl-C"
                )
                while not stop.wait(0.5):  # a signal handler sets it
                    pass
        finally:
            self.close()
        return self.stats

    def close(self) -> None:
        """Close what was opened, the last first."""
        for thing in reversed(self.opened):
            thing.close()
        self.opened.clear()

    def summary(self) -> str:
        """One line: what was scored, rejected, dropped; the latency; the state saved."""
        c, src, st = self.scorer.counts, self.source, self.stats or LiveStats()
        lat = st.latency_ms()
        state = self.options.state
        return (
            f"scored {c.scored} scans from {c.received or c.scored} messages in "
            f"{st.wall_s:.1f} s; rejected {c.n_rejected}; malformed {src.malformed}; "
            f"dropped {src.dropped}"
            + (f"; latency median {lat['median']:.3f} ms, p99 {lat['p99']:.3f} ms" if lat else "")
            + (f"; state saved to {state} ({self.keeper.saves} saves)" if state else "")
        )


def _check(o: LiveOptions) -> Any:
    """Refuse options that do not go together; the model of ``o.state`` if it exists."""
    from habsom._atomic import check_outputs
    from habsom.sinks import streams_out

    if (o.source == "replay") != (o.log is not None):
        raise ParameterError(
            "source='replay' needs a `log` to replay"
            if o.log is None
            else f"source={o.source!r} takes no `log` (got {o.log})"
        )
    out, record = o.out, o.publish.record
    # the state is read and saved back (allowed); no output may be the replayed log
    check_outputs([out, record, o.state], inputs=[o.log])
    check_outputs([out, record], inputs=[o.state])
    resumed = None
    if o.state is not None and o.state.exists():  # a bad state fails before any output opens
        from habsom.pipeline.delayed import load_model

        resumed = load_model(o.state)  # with its queue, where it learns with a delay
    if out is not None and not streams_out(out):  # a live output is written as it comes
        raise ParameterError(f"out={out}: write a .csv file")
    if record is not None and record.suffix.lower() != ".mcap":
        raise ParameterError(f"record={record}: write a .mcap file")
    if o.publish.foxglove or o.publish.view:  # a server other machines reach only when asked
        from habsom.live.access import Access

        p = o.publish
        Access.of(p.host, allow_remote=p.allow_remote, token=p.token)
    return resumed


def _inner(model: Any) -> Any:
    """The model that learns: the one a delayed model wraps, else the model itself."""
    from habsom.pipeline.delayed import DelayedLearning

    return model.model if isinstance(model, DelayedLearning) else model


def _source(o: LiveOptions, opened: list[Any]) -> tuple[ReplaySource | TransportSource, Any]:
    from habsom.io.stream import iter_scans
    from habsom.transports import open_transport

    c = o.config
    if o.source == "replay":
        assert o.log is not None
        src = ReplaySource(iter_scans(o.log, c.fmt, c.read), speed=o.speed)
        opened.append(src)
        return src, None
    options: dict[str, Any] = {"distro": o.distro}
    if o.source == "dds":
        options["interface"] = o.interface
        if o.peers:
            options["peers"] = tuple(o.peers)
    else:
        options["mode"] = o.zenoh_mode
        if o.connect:
            options["connect"] = tuple(o.connect)
    transport = open_transport(o.source, domain_id=o.domain_id, **options)
    tsrc = TransportSource(
        transport,
        scan_topics=o.scan_topics,
        scan_type=SCAN_TYPES[o.scan_type],
        odom_topic=c.read.odom_topic,
    )
    opened.append(tsrc)
    return tsrc, transport


def _token(p: Published) -> str | None:
    """The servers' token: the one given, or one made for a run other machines may reach."""
    from habsom.live.access import is_loopback, new_token

    if p.token is None and p.allow_remote and not is_loopback(p.host):
        return new_token()
    return p.token


def build_runtime(options: LiveOptions) -> Runtime:
    """Open the source, the scorer, the sinks and the state keeper ``options`` ask for.

    Raises
    ------
    ParameterError
        Options that do not go together, or outputs that would overwrite an input.
    OSError
        A server that cannot bind its port.
    """
    from habsom.pipeline.model import stream_model
    from habsom.sinks import SinkContext, sinks_for

    o = options
    resumed = _check(o)
    state = o.state if resumed is not None else None
    config = o.config.with_options(state=state, out=o.out)
    opened: list[Any] = []
    try:
        keeper = StateKeeper(o.state, every_s=o.save_every)
        # compiled before anything is listened to: no scan waits in a queue meanwhile
        dim = resumed.dim if resumed is not None else o.config.read.sectors
        warm_up(o.config.scoring.model if resumed is None else _inner(resumed).name, dim)
        src, transport = _source(o, opened)
        scorer = LiveScorer(
            lambda dim: stream_model(config, dim),
            config,
            threshold=config.output.threshold,
            scan_topics=o.scan_topics if o.source != "replay" else (),
        )
        stream = src.stream if isinstance(src, ReplaySource) else None
        publish: dict[str, Any] = asdict(o.publish) | {"token": _token(o.publish)}
        live = LiveOutputs(
            **publish,
            transport=transport,
            distro=o.distro,
            model=lambda: scorer.model,
            angles=lambda: None if stream is None else stream.angles,  # known at its first scan
            opened=opened,
        )
        sinks = sinks_for(SinkContext(config, source=o.log, live=live))
        if isinstance(src, ReplaySource):
            scorer.scan_kind = src.stream.kind
            scorer.set_angles(src.stream.angles)
    except BaseException:
        for thing in reversed(opened):
            thing.close()
        raise
    start = (
        f"resuming {resumed.name} from {o.state}: {resumed.n_learned} scans learned"
        if resumed is not None
        else f"a fresh {o.config.scoring.model} model"
        + (f" (its state will be saved to {o.state})" if o.state is not None else "")
    )
    return Runtime(o, src, scorer, sinks, keeper, live, opened, start=start)
