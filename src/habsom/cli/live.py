"""``habsom live``: novelty while the robot drives (a replayed log, or ROS 2 over DDS / Zenoh)."""

from __future__ import annotations

import logging
from dataclasses import replace
from enum import Enum
from pathlib import Path
from typing import Annotated, Any, Literal

import typer

from habsom import defaults
from habsom.cli import _options as O
from habsom.cli._common import console, user_errors
from habsom.errors import ParameterError
from habsom.transports._ros import DISTROS

__all__ = ["live"]

DistroChoice = Enum("DistroChoice", {k: k for k in DISTROS}, type=str)  # type: ignore[misc]
_JAZZY = DistroChoice(defaults.DISTRO)
_NET = "Transport"
_OUT = "Outputs"


def _opt(help_: str, panel: str | None = None, **kw: Any) -> Any:
    return typer.Option(help=help_, rich_help_panel=panel, **kw)


Log = Annotated[
    Path | None,
    typer.Argument(help="The log to replay (with --source replay): any format.", metavar="LOG"),
]
Source = Annotated[
    Literal["replay", "dds", "zenoh"],
    _opt("replay (a log), dds (ROS 2 over Cyclone DDS) or zenoh (rmw_zenoh)."),
]
Speed = Annotated[float, _opt("Replay at the log's recorded rate times this.")]
Fast = Annotated[bool, typer.Option("--fast", help="Replay as fast as possible (ignores --speed).")]
ScanTopic = Annotated[
    list[str] | None,
    _opt(
        "Scan topic (repeat for one Range topic per sonar). Default /scan.", _NET, metavar="TOPIC"
    ),
]
ScanType = Annotated[
    Literal["laser", "range"],
    _opt("laser (sensor_msgs/LaserScan) or range (sensor_msgs/Range).", _NET),
]
DomainId = Annotated[int, _opt("ROS 2 domain id (ROS_DOMAIN_ID).", _NET, min=0, max=232)]
Interface = Annotated[
    str, _opt("DDS: network interface (lo keeps everything on this machine).", _NET)
]
Peer = Annotated[
    list[str] | None, _opt("DDS: a unicast discovery peer (repeatable).", _NET, metavar="PEER")
]
Connect = Annotated[
    list[str] | None,
    _opt("Zenoh: endpoint to connect to (default tcp/127.0.0.1:7447).", _NET, metavar="ENDPOINT"),
]
ZenohMode = Annotated[Literal["peer", "client"], _opt("Zenoh: peer or client.", _NET)]
Distro = Annotated[DistroChoice, _opt("ROS 2 distribution of the robot.", _NET)]
Out = Annotated[
    Path | None,
    _opt(
        "Also write every result to this CSV as it comes: the columns of habsom score's "
        "table (time_s, novelty, novel, winner, winner_distance, efficacy; docs/io.md).",
        _OUT,
    ),
]
Record = Annotated[Path | None, _opt("Record inputs and outputs into this MCAP file.", _OUT)]
Foxglove = Annotated[
    bool,
    typer.Option(
        "--foxglove",
        help="Serve the scan, novelty and map to Foxglove (WebSocket).",
        rich_help_panel=_OUT,
    ),
]
FoxglovePort = Annotated[int, _opt("Port of --foxglove (0: any free one).", _OUT, min=0, max=65535)]
View = Annotated[
    bool,
    typer.Option(
        "--view",
        help="Serve a page with the novelty, the scan and the map, live (a replay's page "
        "stays up with a slider until Ctrl-C).",
        rich_help_panel=_OUT,
    ),
]
ViewPort = Annotated[int, _opt("Port of --view (0: any free one).", _OUT, min=0, max=65535)]
Host = Annotated[
    str,
    _opt(
        "Address --foxglove and --view bind (this machine only by default; any other needs "
        "--allow-remote).",
        _OUT,
    ),
]
AllowRemote = Annotated[
    bool,
    typer.Option(
        "--allow-remote",
        help="Let --host be an address other machines reach: the servers then ask for a "
        "token in their URLs (--token, or one made for the run and printed).",
        rich_help_panel=_OUT,
    ),
]
Token = Annotated[
    str | None,
    _opt("Token the servers ask in their URLs (?token=...; made when remote and not given).", _OUT),
]
State = Annotated[
    Path | None, _opt("Model state: loaded at start if it exists, saved as it learns.")
]
SaveEvery = Annotated[float, _opt("Seconds between saves of --state (and on exit).")]
MaxRange = Annotated[float, _opt("Threshold for ranges, metres.")]
Duration = Annotated[float | None, _opt("Stop after this many seconds.")]
MaxResults = Annotated[int | None, _opt("Stop after this many results.", min=1)]


@O.place_options
def live(
    log: Log = None,
    source: Source = "replay",
    speed: Speed = 1.0,
    fast: Fast = False,
    scan_topic: ScanTopic = None,
    scan_type: ScanType = "laser",
    odom_topic: O.OdomTopic = None,
    domain_id: DomainId = 0,
    interface: Interface = "lo",
    peer: Peer = None,
    connect: Connect = None,
    zenoh_mode: ZenohMode = "peer",
    distro: Distro = _JAZZY,
    threshold: O.Threshold = None,
    out: Out = None,
    record: Record = None,
    foxglove: Foxglove = False,
    foxglove_port: FoxglovePort = defaults.FOXGLOVE_PORT,
    view: View = False,
    view_port: ViewPort = defaults.VIEW_PORT,
    host: Host = "127.0.0.1",
    allow_remote: AllowRemote = False,
    token: Token = None,
    state: State = None,
    save_every: SaveEvery = 30.0,
    preset: O.Preset = O.PAPER,
    model: O.Model = None,
    param: O.ModelParams = None,
    novelty: O.Novelty = None,
    delay: O.Delay = None,
    delay_form: O.DelayFormOpt = None,
    seed: O.Seed = 0,
    learn: O.Learn = True,
    forget: O.Forget = True,
    sectors: O.Sectors = defaults.SECTORS,
    max_range_m: MaxRange = defaults.MAX_RANGE,
    ring: O.Ring = None,
    every_m: O.EveryM = None,
    every_k: O.EveryK = 1,
    time_base: O.TimeBaseOpt = "presentation",
    rate_hz: O.RateHz = None,
    tau_winner: O.TauWinner = None,
    tau_neighbour: O.TauNeighbour = None,
    tau_recover: O.TauRecover = None,
    duration_s: Duration = None,
    max_results: MaxResults = None,
) -> None:
    """Score scans as they arrive and publish novelty back.

    With --source dds or zenoh, subscribes to --scan-topic and --odom-topic and publishes
    /habsom/novelty (std_msgs/Float32), /habsom/winner (std_msgs/Int32) and /habsom/novel
    (std_msgs/Bool) on the same transport. Ctrl-C or SIGTERM stops it and saves --state.
    Example, replaying the repository's bag at twice its speed:

        habsom live data/ros-laserscan/scan_tools_demo_big.bag --speed 2 --out n.csv
    """
    logging.basicConfig(level=logging.WARNING, format="%(name)s: %(message)s")
    with user_errors():
        _live(dict(locals()))


def _live(p: dict[str, Any]) -> None:
    """Assemble the run (:func:`habsom.live.app.build_runtime`), run it, say how it went."""
    from habsom.live.access import remote_warning
    from habsom.live.app import LiveOptions, build_runtime
    from habsom.sinks import Published

    def say(line: str) -> None:
        console.print(line, highlight=False)

    if (p["source"] == "replay") != (p["log"] is not None):
        no = "needs a LOG to replay" if p["log"] is None else f"takes no LOG (got {p['log']})"
        raise ParameterError(f"--source {p['source']} {no}")
    keys = "source log out topics scan_type domain_id interface zenoh_mode "
    keys += "state save_every duration_s max_results"
    served = "record foxglove foxglove_port view view_port host allow_remote token"
    given: dict[str, Any] = {k: p[k] for k in keys.split() if k in p} | {
        "topics": tuple(p["scan_topic"] or ()),
        "publish": Published(**{k: p[k] for k in served.split() if k in p}),
    }
    options = LiveOptions(
        config=O.run_config({k: v for k, v in p.items() if k != "state"}),
        speed=p["speed"],  # checked even where --fast ignores it
        peers=tuple(p["peer"] or ()),
        connect=tuple(p["connect"] or ()),
        distro=p["distro"].value,
        **given,
    )
    runtime = build_runtime(replace(options, speed=None) if p["fast"] else options)
    warning = remote_warning(p["host"]) if p["foxglove"] or p["view"] else None
    if warning:
        say(warning)
    for line in runtime.notes():
        say(line)
    runtime.run(say)
    say(runtime.summary())
