"""``habsom live``: novelty while the robot drives (a replayed log, or ROS 2 over DDS / Zenoh)."""

from __future__ import annotations

import logging
from enum import Enum
from pathlib import Path
from typing import Annotated, Any, Literal

import typer

from habsom import defaults
from habsom.cli import _options as O
from habsom.cli._common import console, user_errors
from habsom.core.protocol import NoveltyReadout
from habsom.timebase import TimeBase
from habsom.transports._ros import DISTROS

__all__ = ["live"]

_SCAN_TYPES = {"laser": "sensor_msgs/msg/LaserScan", "range": "sensor_msgs/msg/Range"}
DistroChoice = Enum("DistroChoice", {k: k for k in DISTROS}, type=str)  # type: ignore[misc]
_JAZZY = DistroChoice(defaults.DISTRO)
_SOM = O.ModelChoice(defaults.MODEL)


def live(
    log: Annotated[
        Path | None,
        typer.Argument(help="The log to replay (with --source replay): any format.", metavar="LOG"),
    ] = None,
    source: Annotated[
        Literal["replay", "dds", "zenoh"],
        typer.Option(help="replay (a log), dds (ROS 2 over Cyclone DDS) or zenoh (rmw_zenoh)."),
    ] = "replay",
    speed: Annotated[
        float, typer.Option(help="Replay at the log's recorded rate times this.")
    ] = 1.0,
    fast: Annotated[
        bool, typer.Option("--fast", help="Replay as fast as possible (ignores --speed).")
    ] = False,
    scan_topic: Annotated[
        list[str] | None,
        typer.Option(
            metavar="TOPIC",
            help="Scan topic (repeat for one Range topic per sonar). Default /scan.",
        ),
    ] = None,
    scan_type: Annotated[
        Literal["laser", "range"],
        typer.Option(help="laser (sensor_msgs/LaserScan) or range (sensor_msgs/Range)."),
    ] = "laser",
    odom_topic: Annotated[
        str | None, typer.Option(help="nav_msgs/Odometry topic (needed for --every-m).")
    ] = None,
    domain_id: Annotated[
        int, typer.Option(min=0, max=232, help="ROS 2 domain id (ROS_DOMAIN_ID).")
    ] = 0,
    interface: Annotated[
        str, typer.Option(help="DDS: network interface (lo keeps everything on this machine).")
    ] = "lo",
    peer: Annotated[
        list[str] | None,
        typer.Option(metavar="PEER", help="DDS: a unicast discovery peer (repeatable)."),
    ] = None,
    connect: Annotated[
        list[str] | None,
        typer.Option(
            metavar="ENDPOINT", help="Zenoh: endpoint to connect to (default tcp/127.0.0.1:7447)."
        ),
    ] = None,
    zenoh_mode: Annotated[
        Literal["peer", "client"], typer.Option(help="Zenoh: peer or client.")
    ] = "peer",
    distro: Annotated[DistroChoice, typer.Option(help="ROS 2 distribution of the robot.")] = _JAZZY,
    threshold: Annotated[
        float, typer.Option(help="Novelty flagged novel from here up.")
    ] = defaults.THRESHOLD,
    out: Annotated[
        Path | None, typer.Option(help="Also write every result to this CSV as it comes.")
    ] = None,
    record: Annotated[
        Path | None, typer.Option(help="Record inputs and outputs into this MCAP file.")
    ] = None,
    foxglove: Annotated[
        bool,
        typer.Option("--foxglove", help="Serve the scan, novelty and map to Foxglove (WebSocket)."),
    ] = False,
    foxglove_port: Annotated[
        int, typer.Option(min=0, max=65535, help="Port of --foxglove (0: any free one).")
    ] = 8765,
    view: Annotated[
        bool,
        typer.Option(
            "--view",
            help="Serve a page with the novelty, the scan and the map, live (a replay's page "
            "stays up with a slider until Ctrl-C).",
        ),
    ] = False,
    view_port: Annotated[
        int, typer.Option(min=0, max=65535, help="Port of --view (0: any free one).")
    ] = 8050,
    host: Annotated[
        str, typer.Option(help="Address --foxglove and --view bind (this machine only by default).")
    ] = "127.0.0.1",
    state: Annotated[
        Path | None,
        typer.Option(help="Model state: loaded at start if it exists, saved as it learns."),
    ] = None,
    save_every: Annotated[
        float, typer.Option(help="Seconds between saves of --state (and on exit).")
    ] = 30.0,
    model: Annotated[O.ModelChoice, typer.Option(help="Model of a fresh run: som or gwr.")] = _SOM,
    param: O.ModelParams = None,
    novelty: Annotated[
        NoveltyReadout | None,
        typer.Option(help="Readout: efficacy (the paper's), mismatch or combined."),
    ] = None,
    seed: Annotated[int, typer.Option(help="Seed of a fresh model's weights.")] = 0,
    learn: Annotated[bool, typer.Option("--learn/--no-learn", help="Learn while scoring.")] = True,
    forget: Annotated[
        bool, typer.Option("--forget/--no-forget", help="Let unused units recover.")
    ] = True,
    sectors: Annotated[
        int, typer.Option(min=1, help="Sectors a LaserScan is reduced to.")
    ] = defaults.SECTORS,
    max_range_m: Annotated[
        float, typer.Option(help="Threshold for ranges, metres.")
    ] = defaults.MAX_RANGE,
    ring: Annotated[
        int | None, typer.Option(min=1, help="Resample a full sensor ring onto this many.")
    ] = None,
    every_m: Annotated[
        float | None, typer.Option(help="Present one scan per this many metres (odometry).")
    ] = None,
    every_k: Annotated[int, typer.Option(min=1, help="Else present every k-th scan.")] = 1,
    time_base: Annotated[
        TimeBase,
        typer.Option(help="Unit of --tau-*: presentation, second (needs --rate-hz) or metre."),
    ] = "presentation",
    rate_hz: Annotated[float | None, typer.Option(help="Presentations per second.")] = None,
    tau_winner: Annotated[float | None, typer.Option(help="Winner's time constant.")] = None,
    tau_neighbour: Annotated[float | None, typer.Option(help="Neighbours' time constant.")] = None,
    tau_recover: Annotated[float | None, typer.Option(help="Forgetting time constant.")] = None,
    duration_s: Annotated[float | None, typer.Option(help="Stop after this many seconds.")] = None,
    max_results: Annotated[
        int | None, typer.Option(min=1, help="Stop after this many results.")
    ] = None,
) -> None:
    """Score scans as they arrive and publish novelty back.

    With --source dds or zenoh, subscribes to --scan-topic and --odom-topic and publishes
    /habsom/novelty (std_msgs/Float32), /habsom/winner (std_msgs/Int32) and /habsom/novel
    (std_msgs/Bool) on the same transport. Ctrl-C or SIGTERM stops it and saves --state.
    Example, replaying the repository's bag at twice its speed:

        habsom live data/ros-laserscan/scan_tools_demo_big.bag --speed 2 --out n.csv
    """
    from habsom.io.log import Kind
    from habsom.live.runner import run, stop_on_signals, warm_up
    from habsom.live.scorer import LiveScorer
    from habsom.pipeline import ScoreConfig, stream_model
    from habsom.transports.base import TransportError

    logging.basicConfig(level=logging.WARNING, format="%(name)s: %(message)s")
    opened: list[Any] = []
    with user_errors():
        try:
            if (source == "replay") != (log is not None):
                raise ValueError(
                    "--source replay needs a LOG to replay"
                    if log is None
                    else f"--source {source} takes no LOG (got {log})"
                )
            kind: Kind | None = None
            config = ScoreConfig(
                sectors=sectors,
                max_range=max_range_m,
                ring=ring,
                every_m=every_m,
                every_k=every_k,
                time_base=time_base,
                rate=rate_hz,
                tau_winner=tau_winner,
                tau_neighbour=tau_neighbour,
                tau_recover=tau_recover,
                model=model.value,
                filter_params=O.model_params(model.value, param),
                novelty=novelty,
                state=state if state is not None and state.exists() else None,
                seed=seed,
                learn=learn,
                forget=forget,
                odom_topic=odom_topic,
                topics=tuple(scan_topic or ()),
                kind=kind,
            )
            topics = tuple(scan_topic or ("/scan",))
            sources, sinks, recorder, keeper = _open(
                source, log, config, speed=None if fast else speed, topics=topics,
                scan_type=_SCAN_TYPES[scan_type], domain_id=domain_id, interface=interface,
                peer=peer, connect=connect, zenoh_mode=zenoh_mode, distro=distro.value, out=out,
                record=record, state=state, save_every=save_every, opened=opened,
            )  # fmt: skip
            scorer = LiveScorer(
                lambda dim: stream_model(config, dim),
                config,
                threshold=threshold,
                scan_topics=topics if source != "replay" else (),
            )
            if foxglove:
                from habsom.live.foxglove import FoxgloveSink

                angles = sources.stream.angles if source == "replay" else None
                fox = FoxgloveSink(
                    lambda: scorer.model,
                    host=host,
                    port=foxglove_port,
                    angles=lambda: angles,
                    max_range=max_range_m,
                )
                opened.append(fox)
                sinks.append(fox)
                console.print(
                    f"serving Foxglove on ws://{host}:{fox.port} (open it in Foxglove: "
                    "Open connection, Foxglove WebSocket)",
                    highlight=False,
                )
            page = None
            if view:
                from habsom.live.view import ViewServer, ViewSink

                bearings = sources.stream.angles if source == "replay" else None
                header = {
                    "threshold": threshold,
                    "max_range": max_range_m,
                    "x": "distance" if every_m is not None else "time",
                }
                page = ViewServer(header, host=host, port=view_port)
                opened.append(page)
                sinks.append(
                    ViewSink(page, lambda: scorer.model, angles=lambda: bearings, sectors=sectors)
                )
                console.print(f"view at {page.url}", highlight=False)
            if source == "replay":
                scorer.scan_kind = sources.stream.kind
                scorer.set_angles(sources.stream.angles)
                for note in sources.stream.notes:
                    console.print(f"note: {note}", highlight=False)
            else:
                console.print(
                    f"listening on {source} (domain {domain_id}) to {', '.join(topics)}"
                    + (f" and {odom_topic}" if odom_topic else "")
                    + "; publishing /habsom/novelty, /habsom/winner, /habsom/novel",
                    highlight=False,
                )
            warm_up(model.value)
            stop = stop_on_signals()
            stats = run(
                sources,
                scorer,
                sinks=sinks,
                recorder=recorder,
                keeper=keeper,
                stop=stop,
                max_results=max_results,
                duration_s=duration_s,
            )
            if page is not None and not stop.is_set():
                console.print(
                    f"replay done ({stats.results} results): the view stays at {page.url} "
                    "until Ctrl-C",
                    highlight=False,
                )
                while not stop.wait(0.5):  # a signal handler sets it
                    pass
        except TransportError as exc:
            raise ValueError(str(exc)) from None
        finally:
            for thing in reversed(opened):
                thing.close()
    c = scorer.counts
    lat = stats.latency_ms()
    console.print(
        f"scored {c.scored} scans from {c.received or c.scored} messages in {stats.wall_s:.1f} s"
        f"; rejected {c.n_rejected}; malformed {sources.malformed}; dropped {sources.dropped}"
        + (f"; latency median {lat['median']:.3f} ms, p99 {lat['p99']:.3f} ms" if lat else "")
        + (f"; state saved to {state} ({keeper.saves} saves)" if state else ""),
        highlight=False,
    )


def _open(
    source: str,
    log: Path | None,
    config: Any,
    *,
    speed: float | None,
    topics: tuple[str, ...],
    scan_type: str,
    domain_id: int,
    interface: str,
    peer: list[str] | None,
    connect: list[str] | None,
    zenoh_mode: str,
    distro: str,
    out: Path | None,
    record: Path | None,
    state: Path | None,
    save_every: float,
    opened: list[Any],
) -> tuple[Any, list[Any], Any, Any]:
    """Open the source, the sinks, the recorder and the state keeper (outputs checked first)."""
    from habsom._atomic import check_outputs
    from habsom.io.stream import iter_scans
    from habsom.live.runner import ReplaySource, StateKeeper, TransportSource
    from habsom.live.sinks import CsvSink, McapRecorder, TransportSink
    from habsom.transports import open_transport

    # the state is read and saved back (allowed); no output may be the replayed log
    check_outputs([out, record, state], inputs=[log])
    check_outputs([out, record], inputs=[state])
    if out is not None and out.suffix.lower() != ".csv":
        raise ValueError(f"--out {out}: write a .csv file")
    if record is not None and record.suffix.lower() != ".mcap":
        raise ValueError(f"--record {record}: write a .mcap file")
    keeper = StateKeeper(state, every_s=save_every)
    sinks: list[Any] = []
    src: Any
    if source == "replay":
        assert log is not None
        src = ReplaySource(iter_scans(log, config.fmt, config.read_options()), speed=speed)
        opened.append(src)
    else:
        options: dict[str, Any] = {"distro": distro}
        if source == "dds":
            options["interface"] = interface
            if peer:
                options["peers"] = tuple(peer)
        else:
            options["mode"] = zenoh_mode
            if connect:
                options["connect"] = tuple(connect)
        transport = open_transport(source, domain_id=domain_id, **options)
        src = TransportSource(
            transport, scan_topics=topics, scan_type=scan_type, odom_topic=config.odom_topic
        )
        opened.append(src)
        sinks.append(TransportSink(transport, distro=distro))
    if out is not None:
        sinks.append(CsvSink(out))
    recorder = McapRecorder(record, distro=distro) if record is not None else None
    return src, sinks, recorder, keeper
