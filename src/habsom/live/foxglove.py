"""Foxglove, live: a Foxglove WebSocket server (``foxglove-sdk``) that a live run feeds.

Channels (ROS 2 messages, CDR, ``ros2msg`` schemas, the same as in the MCAP that
``habsom score --out x.mcap`` writes, so a recording and a live connection look alike):
``/scan`` (``sensor_msgs/LaserScan``), ``/habsom/novelty``, ``/habsom/winner``,
``/habsom/winner_distance``, ``/habsom/novel``, ``/habsom/inputs`` and
``/habsom/efficacy`` (the map's efficacies, a ``32FC1`` image, at most every
``efficacy_every_s`` seconds), each stamped with its scan's time.

The server binds ``127.0.0.1`` unless another host is asked for, and answers only the Foxglove
app and this machine's own clients (:data:`ORIGINS`, :mod:`habsom.live.ws_guard`): a handshake
under a foreign ``Host``, from another site's page, or, where there is a token, without it,
gets 403.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from habsom import defaults
from habsom.io.mcap_out import CHANNELS, SCAN_TOPIC, Record, msgdef, ros2_store, scan_message
from habsom.io.stream import Scan
from habsom.live.messages import LASER
from habsom.sinks.base import Block, SinkBase
from habsom.sinks.mcap import live_records

if TYPE_CHECKING:
    from habsom.core.protocol import NoveltyModel
    from habsom.sinks import SinkContext

__all__ = [
    "DEFAULT_PORT",
    "ORIGINS",
    "SCAN_TOPIC",
    "FoxgloveSink",
    "layout_json",
    "make",
    "scan_message",
]

#: The port Foxglove connects to by default.
DEFAULT_PORT = defaults.FOXGLOVE_PORT
#: The origins a handshake may come from beside none (a program, Foxglove's desktop app):
#: Foxglove's web app, and a page of this machine's files (``file://``).
ORIGINS = ("https://app.foxglove.dev", "file://")


class FoxgloveSink(SinkBase):
    """Serve every result (and the scans it came from) to Foxglove over WebSocket.

    Parameters
    ----------
    model : callable
        Returns the live model (``None`` before the first scan), for its efficacies.
    host : str, default="127.0.0.1"
    port : int, default=8765
        0: any free port (see :attr:`port`).
    angles : callable, optional
        Returns the sensors' bearings, for the ``/scan`` of a replayed log.
    max_range : float, default=4.0
        ``range_max`` of that ``/scan``.
    efficacy_every_s : float, default=0.2
        Least time between two ``/habsom/efficacy`` images.
    allow_remote, token
        As for the view (:class:`~habsom.live.view.server.ViewServer`, which raises the
        same errors); a Foxglove user gives the token in the URL, ``ws://HOST:PORT/?token=...``.
    origins : sequence of str, default=ORIGINS
        Browser origins accepted (a handshake without ``Origin`` always is).
    """

    def __init__(
        self,
        model: Callable[[], NoveltyModel | None],
        *,
        host: str = "127.0.0.1",
        port: int = DEFAULT_PORT,
        angles: Callable[[], NDArray[np.float64] | None] | None = None,
        max_range: float = defaults.MAX_RANGE,
        efficacy_every_s: float = 0.2,
        allow_remote: bool = False,
        token: str | None = None,
        origins: tuple[str, ...] = ORIGINS,
    ) -> None:
        import foxglove

        from habsom.live.access import Access
        from habsom.live.ws_guard import Guard, run_certificate

        access = Access.of(host, allow_remote=allow_remote, token=token, origins=origins)
        access = access.bound(port)
        self._model = model
        self._angles = angles or (lambda: None)
        self.max_range = float(max_range)
        self.efficacy_every_s = float(efficacy_every_s)
        self._ctx = foxglove.Context()
        self._channels: dict[str, Any] = {}
        for topic, msgtype in {SCAN_TOPIC: LASER, **CHANNELS}.items():
            schema = foxglove.Schema(
                name=msgtype, encoding="ros2msg", data=msgdef(msgtype).encode()
            )
            self._channels[topic] = foxglove.Channel(
                topic, schema=schema, message_encoding="cdr", context=self._ctx
            )
        cert, key = run_certificate()
        try:  # the sdk's server, reached only through the guard (see habsom.live.ws_guard)
            self._server: Any = foxglove.start_server(
                name="habsom", host="127.0.0.1", port=0, context=self._ctx, tls_cert=cert,
                tls_key=key,
            )  # fmt: skip
        except Exception as exc:  # the sdk raises its own error types
            raise OSError(f"cannot serve Foxglove on {host}:{port}: {exc}") from None
        try:
            self._guard: Guard | None = Guard(
                access, upstream_port=int(self._server.port), certificate=cert
            )
        except BaseException:
            self._server.stop()
            raise
        self.host = host
        self._last_eff = -math.inf

    @property
    def port(self) -> int:
        """The port served."""
        assert self._guard is not None
        return self._guard.port

    @property
    def url(self) -> str:
        """The address to open in Foxglove (with its token, where there is one)."""
        from habsom.live.access import url_host

        assert self._guard is not None
        return f"ws://{url_host(self.host)}:{self.port}/{self._guard.access.query()}"

    def _log(self, rec: Record) -> None:
        self._channels[rec.topic].log(rec.data, log_time=rec.time_ns)

    def observe(self, item: Any) -> None:
        """Take an input before it is scored: a replayed :class:`Scan` or a transport's
        LaserScan is served on ``/scan``."""
        if isinstance(item, Scan):
            if item.stamp_ns is None:
                return
            angles = item.angles if item.angles is not None else self._angles()
            msg = scan_message(item.values, angles, item.stamp_ns, self.max_range)
            t = item.stamp_ns
        elif getattr(item, "msgtype", None) == LASER:
            from habsom.io.bag_copy import to_store
            from habsom.live.messages import stamp_ns

            msg = to_store(item.data, ros2_store())
            t = stamp_ns(item.data, time.time_ns())
        else:
            return
        data = bytes(ros2_store().serialize_cdr(msg, LASER))
        self._channels[SCAN_TOPIC].log(data, log_time=max(int(t), 0))

    def write(self, block: Block) -> None:
        """Serve the results."""
        for result in block.rows():
            model = self._model()
            eff = None
            now = time.monotonic()
            if model is not None and now - self._last_eff >= self.efficacy_every_s:
                eff = getattr(model, "efficacy", None)
                self._last_eff = now
            for rec in live_records(result, efficacy=eff):
                self._log(rec)

    def close(self, model: NoveltyModel | None = None) -> None:
        """Stop the server, once what was logged has reached the clients (at most 2 s);
        idempotent."""
        if self._guard is not None:
            self._guard.settle()
        if self._server is not None:
            self._server.stop()
            self._server = None
        if self._guard is not None:
            self._guard.close()
            self._guard = None


def make(context: SinkContext) -> FoxgloveSink | None:
    """A live run's Foxglove server, where it is asked for."""
    live = context.live
    if live is None or not live.foxglove:
        return None
    fox = FoxgloveSink(
        live.model,
        host=live.host,
        port=live.foxglove_port,
        angles=live.angles,
        max_range=context.config.present.max_range,
        allow_remote=live.allow_remote,
        token=live.token,
    )
    live.notes.append(
        f"serving Foxglove on {fox.url} (open it in Foxglove: Open connection, Foxglove WebSocket)"
    )
    return fox


def layout_json(*, threshold: float = defaults.THRESHOLD) -> str:
    """The Foxglove layout habsom ships (``foxglove/habsom.json``), built with the sdk's
    :mod:`foxglove.layouts`: the scan in 3-D, novelty over time with the novel flag, the
    winner, and the map's efficacies as an image."""
    import foxglove.layouts as fl

    scan = fl.ThreeDeePanel(
        title="scan",
        config=fl.ThreeDeeConfig(
            topics={SCAN_TOPIC: fl.BaseRendererLaserScanTopicSettings(visible=True, point_size=6)},
            follow_tf="laser",
        ),
    )
    plot = fl.PlotPanel(
        title=f"novelty (novel from {threshold:g} up)",
        config=fl.PlotConfig(
            paths=[
                fl.PlotSeries(value="/habsom/novelty.data", label="novelty"),
                fl.PlotSeries(value="/habsom/winner_distance.data", label="distance to winner"),
            ],
            min_y_value=0.0,
            show_legend=True,
        ),
    )
    novel = fl.IndicatorPanel(
        title="novel?",
        config=fl.IndicatorConfig(
            path="/habsom/novel.data",
            rules=[
                fl.IndicatorRule(raw_value="true", operator="=", color="#d62728", label="NOVEL")
            ],
            fallback_color="#2ca02c",
            fallback_label="familiar",
        ),
    )
    winner = fl.PlotPanel(
        title="winner", config=fl.PlotConfig(paths=[fl.PlotSeries(value="/habsom/winner.data")])
    )
    efficacy = fl.ImagePanel(
        title="map efficacy (1 = not habituated)",
        config=fl.ImageConfig(
            image_mode=fl.ImageModeConfig(
                image_topic="/habsom/efficacy", min_value=0.0, max_value=1.0
            )
        ),
    )
    right = fl.SplitContainer(
        direction="column",
        items=[
            fl.SplitItem(proportion=3, content=plot),
            fl.SplitItem(proportion=1, content=novel),
            fl.SplitItem(proportion=2, content=winner),
        ],
    )
    left = fl.SplitContainer(
        direction="column",
        items=[
            fl.SplitItem(proportion=3, content=scan),
            fl.SplitItem(proportion=2, content=efficacy),
        ],
    )
    root = fl.SplitContainer(
        direction="row",
        items=[fl.SplitItem(proportion=1, content=left), fl.SplitItem(proportion=1, content=right)],
    )
    return str(fl.Layout(content=root).to_json())
