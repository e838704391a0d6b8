"""``habsom replay``: a log published on ROS 2 topics, a stand-in robot for ``habsom live``.

:func:`publish_stream` is also how ``habsom sim publish`` puts the simulated robot on the wire.

The work is :func:`habsom.transports.publish.replay_log`; this module reads the options,
shows the progress and says what was sent.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal

import typer
from rich.progress import Progress, TaskID

from habsom import defaults
from habsom.cli._common import console, user_errors
from habsom.cli.live import Distro, DistroChoice, DomainId, Interface, Peer, ScanType, ZenohMode

if TYPE_CHECKING:
    from habsom.io.stream import ScanStream

__all__ = ["check_pace", "publish_stream", "replay"]

_NET = "Transport"
_JAZZY = DistroChoice(defaults.DISTRO)
#: Seconds between progress lines when stderr is not a terminal.
LINE_EVERY_S = 5.0

Log = Annotated[
    Path, typer.Argument(help="The log to publish: any format habsom reads.", metavar="LOG")
]
Speed = Annotated[float, typer.Option(help="Publish at the log's recorded rate times this.")]
Fast = Annotated[
    bool,
    typer.Option(
        "--fast",
        help="Publish as fast as the transport takes them (ignores --speed); a subscriber "
        "slower than that drops the oldest waiting scans.",
    ),
]
Beams = Annotated[
    int,
    typer.Option(
        "--sectors",
        min=1,
        metavar="N",
        help="Beams of a published LaserScan: a laser log's scans reduced to N sectors.",
    ),
]


def _net(help_: str, metavar: str) -> Any:
    """An option of the transport's panel."""
    return typer.Option(metavar=metavar, help=help_, rich_help_panel=_NET)


Connect = Annotated[
    list[str] | None,
    _net("Zenoh: join a router or peer there (default: none, listen instead).", "ENDPOINT"),
]
To = Annotated[
    Literal["dds", "zenoh"],
    typer.Option("--to", help="dds (ROS 2 over Cyclone DDS) or zenoh (rmw_zenoh)."),
]
ScanTopicOut = Annotated[str, _net("Topic the scans go to.", "TOPIC")]
OdomOut = Annotated[
    str, _net("Topic nav_msgs/Odometry goes to, where the log has positions.", "TOPIC")
]
Listen = Annotated[
    list[str] | None,
    _net("Zenoh: endpoint to listen on (default tcp/127.0.0.1:7447 unless --connect).", "ENDPOINT"),
]
ReadTopic = Annotated[
    list[str] | None,
    typer.Option("--topic", metavar="TOPIC", help="Scan topic of a bag to read (repeatable)."),
]
WaitS = Annotated[
    float,
    typer.Option(
        min=0,
        metavar="S",
        help="Wait this long for a subscriber before the first scan (0: do not wait).",
    ),
]
RateHz = Annotated[
    float, typer.Option(min=0.001, metavar="HZ", help="Scans a second of a log without times.")
]
MaxScans = Annotated[int | None, typer.Option(min=1, metavar="N", help="Stop after N scans.")]


def replay(
    log: Log,
    to: To,
    speed: Speed = 1.0,
    fast: Fast = False,
    scan_type: ScanType = "laser",
    scan_topic: ScanTopicOut = "/scan",
    odom_topic: OdomOut = "/odom",
    topic: ReadTopic = None,
    sectors: Beams = defaults.SECTORS,
    rate_hz: RateHz = 10.0,
    wait_s: WaitS = 60.0,
    max_scans: MaxScans = None,
    domain_id: DomainId = 0,
    interface: Interface = "lo",
    peer: Peer = None,
    connect: Connect = None,
    listen: Listen = None,
    zenoh_mode: ZenohMode = "peer",
    distro: Distro = _JAZZY,
) -> None:
    """Publish a log's scans on ROS 2 topics at its rate: a robot for habsom live to hear.

    Each scan goes out as a sensor_msgs/LaserScan (--scan-type range: one sensor_msgs/Range
    per sonar, frames sonar_0, sonar_1, ...) on --scan-topic, with a nav_msgs/Odometry on
    --odom-topic before it where the log has positions. It waits --wait-s for a
    subscriber first, so habsom live may be started second. In two terminals:

        habsom replay data/ros-laserscan/scan_tools_demo_big.bag --to zenoh
        habsom live --source zenoh --out live.csv --max-results 360
    """
    logging.basicConfig(level=logging.WARNING, format="%(name)s: %(message)s")
    with user_errors():
        _replay(dict(locals()))


def _say(line: str) -> None:
    console.print(line, highlight=False)


class _Shown:
    """The replay's progress: a bar on a terminal (a bag tells how far its reading has
    got), else a line every few seconds."""

    def __init__(self) -> None:
        self.bar = Progress(console=console, transient=True)
        self.task: list[TaskID] = []
        self.last = time.monotonic()

    def read(self, done: int, total: int) -> None:
        if console.is_terminal:
            if not self.task:
                self.bar.start()
                self.task.append(self.bar.add_task("publishing", total=total))
            self.bar.update(self.task[0], completed=done, total=total)

    def on_scan(self, n: int, _scan: Any) -> None:
        if self.task:
            self.bar.update(self.task[0], description=f"published {n} scans")
        elif n == 1:
            self.last = time.monotonic()  # the wait for a subscriber is over
        elif time.monotonic() - self.last >= LINE_EVERY_S:
            self.last = time.monotonic()
            _say(f"published {n} scans")

    def stop(self) -> None:
        if self.task:
            self.bar.stop()


def _replay(p: dict[str, Any]) -> None:
    from habsom.io.formats import ReadOptions
    from habsom.io.stream import iter_scans

    shown = _Shown()
    check_pace(p)
    options = ReadOptions(topics=tuple(p["topic"] or ()), sectors=p["sectors"], progress=shown.read)
    publish_stream(p, iter_scans(p["log"], "auto", options), str(p["log"]), shown)


def _pace(p: dict[str, Any]) -> dict[str, Any]:
    """The pacing keywords of :func:`habsom.transports.publish.replay` from the options."""
    pace = {"speed": None if p["fast"] else p["speed"], "rate_hz": p.get("rate_hz", 10.0)}
    return pace | {"wait_s": p["wait_s"], "max_scans": p["max_scans"]}


def check_pace(p: dict[str, Any]) -> None:
    """Refuse pacing options that cannot be followed, before anything is read or opened."""
    from habsom.transports.publish import check_pace as check

    check(**_pace(p))


def publish_stream(
    p: dict[str, Any], stream: ScanStream, what: str, shown: _Shown | None = None
) -> None:
    """Publish ``stream`` on the transport of the options ``p`` (those of :func:`replay`:
    ``to``, the pacing, the topics and the transport's), show the progress and say what was
    sent; ``what`` names the source in the first line. ``habsom replay`` and ``habsom sim
    publish`` both publish through here."""
    from habsom.live.runner import stop_on_signals
    from habsom.transports.publish import replay_log

    shown = shown or _Shown()
    transport = {
        "domain_id": p["domain_id"],
        "interface": p["interface"],
        "peers": tuple(p["peer"] or ()),
        "connect": tuple(p["connect"] or ()),
        "listen": tuple(p["listen"] or ()),
        "zenoh_mode": p["zenoh_mode"],
        "distro": p["distro"].value,
    }
    if p["wait_s"] > 0:
        _say(
            f"publishing {what} on {p['to']} once {p['scan_topic']} has a subscriber "
            f"(waiting up to {p['wait_s']:g} s)"
        )
    stop = stop_on_signals()
    try:
        stats = replay_log(
            stream,
            p["to"],
            transport_options=transport,
            scan_type=p["scan_type"],
            scan_topic=p["scan_topic"],
            odom_topic=p["odom_topic"],
            **_pace(p),
            stop=stop,
            on_scan=shown.on_scan,
        )
    finally:
        shown.stop()
    _report(p, stats, stream.notes, stopped=stop.is_set())


def _report(p: dict[str, Any], stats: Any, notes: list[str], *, stopped: bool) -> None:
    """What the replay did, and what a user should know of it."""
    say = _say
    for note in notes:
        say(f"note: {note}")
    if p["wait_s"] > 0 and not stats.matched and stats.scans:
        say(f"note: no subscriber to {p['scan_topic']} in {p['wait_s']:g} s: published anyway")
    if stats.shift_ns:
        say("note: the log's clock starts at 0: stamped from this computer's clock instead")
    if stats.shortened:
        say(f"note: {stats.shortened} pauses of the log over 5 s cut to 5 s")
    if stats.too_close:
        say(
            f"note: {stats.too_close} readings of 0 m sent in LaserScans read as invalid "
            "beams: a sonar log goes as --scan-type range"
        )
    say(
        ("stopped: " if stopped else "")
        + f"published {stats.scans} scans"
        + (f" and {stats.odometry} odometry messages" if stats.odometry else "")
        + f" on {p['scan_topic']} over {p['to']} in {stats.wall_s:.1f} s"
    )
