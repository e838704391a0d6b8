"""Where results go: one :class:`~habsom.sinks.base.Sink` protocol for batch and live.

The registry :data:`SINKS` names each sink's factory (``"module:function"``, imported when
first used); :func:`sinks_for` asks every factory whether the run's configuration wants its
sink. A factory takes a :class:`SinkContext` and returns a sink, or ``None``. A new output is
one module with a factory, registered with one line (:func:`register`; a suffix of ``out``
it writes, if any)::

    register("parquet", "mypackage.parquet_sink:make", suffix=".parquet")

A package of its own registers its sink for the command line by an entry point in the group
``habsom.sinks`` naming that module (``parquet = "mypackage.parquet_sink"`` under
``[project.entry-points."habsom.sinks"]``): :func:`discover` imports it, and its
``register`` line runs.

=========  ==============================  ==============================================
name       batch (``habsom score``)        live (``habsom live``)
=========  ==============================  ==============================================
csv        ``--out x.csv``: the table      ``--out x.csv``: rows, whole at each save
mcap       ``--out x.mcap``                ``--record x.mcap``: inputs and outputs
ros        -                               ``/habsom/*`` topics on the transport
foxglove   -                               ``--foxglove``: a WebSocket server
view       -                               ``--view``: the browser page
=========  ==============================  ==============================================
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from habsom import defaults
from habsom.sinks.base import COLUMNS, Block, Schema, Sink, SinkBase

if TYPE_CHECKING:
    from habsom.pipeline.config import ScoreConfig

__all__ = [
    "COLUMNS",
    "ENTRY_POINTS",
    "SINKS",
    "Block",
    "LiveOutputs",
    "Published",
    "Schema",
    "Sink",
    "SinkBase",
    "SinkContext",
    "discover",
    "out_suffixes",
    "register",
    "sinks_for",
    "streams_out",
]

Factory = Callable[["SinkContext"], "Sink | None"]

#: Sink name -> its factory (``"module:function"`` or the function).
SINKS: dict[str, str | Factory] = {
    "csv": "habsom.sinks.csv:make",
    "mcap": "habsom.sinks.mcap:make",
    "ros": "habsom.sinks.ros:make",
    "foxglove": "habsom.live.foxglove:make",
    "view": "habsom.live.view.sink:make",
}
#: Suffix of ``out`` -> the sink that writes it (batch); whether it takes blocks as they come.
SUFFIXES: dict[str, tuple[str, bool]] = {".csv": ("csv", True), ".mcap": ("mcap", False)}


@dataclass
class Published:
    """What a live run is asked to record and serve beside ``out``: the options that
    :class:`~habsom.live.app.LiveOptions` takes and :class:`LiveOutputs` hands the sinks.

    Attributes
    ----------
    record : path, optional
        Record inputs and outputs into this MCAP file.
    foxglove, view : bool
        Serve Foxglove (WebSocket) and the browser page.
    foxglove_port, view_port : int
    host : str
        Address both bind.
    allow_remote : bool
        ``host`` may be one other machines reach.
    token : str, optional
        Asked in both servers' URLs.
    """

    record: Path | None = None
    foxglove: bool = False
    foxglove_port: int = defaults.FOXGLOVE_PORT
    view: bool = False
    view_port: int = defaults.VIEW_PORT
    host: str = "127.0.0.1"
    allow_remote: bool = False
    token: str | None = None


@dataclass
class LiveOutputs(Published):
    """What a live run may be asked to publish, beside ``out`` (see :mod:`habsom.live.app`):
    the :class:`Published` options, and what the sinks publish on and from.

    Attributes
    ----------
    transport : Transport, optional
        The ROS 2 transport results are published on (``None``: a replay).
    distro : str
    model : callable
        The live model (``None`` before the first scan).
    angles : callable
        The sensors' bearings (``None``: unknown).
    opened : list
        Things the sinks opened that the run closes (servers).
    notes : list of str
        What the sinks want a user to read (where they serve).
    page : ViewServer, optional
        The browser page served, once a sink made it.
    """

    transport: Any = None
    distro: str = defaults.DISTRO
    model: Callable[[], Any] = lambda: None
    angles: Callable[[], Any] = lambda: None
    opened: list[Any] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    page: Any = None


@dataclass
class SinkContext:
    """What a factory is told: the run's configuration, its log, and a live run's outputs.

    Attributes
    ----------
    config : ScoreConfig
    source : path-like, optional
        The log (``copy_topics`` copies its messages).
    report : callable
        Lines a user should see.
    live : LiveOutputs, optional
        ``None``: a batch run.
    """

    config: ScoreConfig
    source: Any = None
    report: Callable[[str], None] = lambda _line: None
    live: LiveOutputs | None = None

    @property
    def out_suffix(self) -> str | None:
        """The suffix of ``config.out`` (lower case), if there is one."""
        out = self.config.output.out
        return None if out is None else out.suffix.lower()


def register(
    name: str, factory: str | Factory, *, suffix: str | None = None, streams: bool = True
) -> None:
    """Add (or replace) a sink: ``factory`` (a function or ``"module:function"``), and the
    suffix of ``out`` it writes in a batch run (``streams``: whether it takes blocks as they
    come, so a CSV log is read in blocks)."""
    SINKS[name] = factory
    if suffix is not None:
        SUFFIXES[suffix.lower()] = (name, streams)


def out_suffixes() -> tuple[str, ...]:
    """The suffixes ``out`` may have."""
    return tuple(SUFFIXES)


def streams_out(out: Path) -> bool:
    """Whether the sink of ``out`` takes blocks as they come."""
    return SUFFIXES.get(out.suffix.lower(), ("", False))[1]


def _factory(name: str) -> Factory:
    target = SINKS[name]
    if callable(target):
        return target
    module, _, function = target.partition(":")
    found: Factory = getattr(importlib.import_module(module), function)
    return found


def sinks_for(context: SinkContext) -> list[Sink]:
    """The sinks ``context`` asks for, in registry order (each factory decides)."""
    out: list[Sink] = []
    for name in SINKS:
        sink = _factory(name)(context)
        if sink is not None:
            out.append(sink)
    return out


#: The entry-point group a package registers its sinks in: each names a module whose import
#: calls :func:`register`.
ENTRY_POINTS = "habsom.sinks"


def discover() -> None:
    """Import every sink module that an installed package declares in :data:`ENTRY_POINTS`
    (run when this package is imported; again for packages installed since)."""
    import importlib.metadata

    for ep in importlib.metadata.entry_points(group=ENTRY_POINTS):
        if ep.name not in SINKS:
            ep.load()


discover()
