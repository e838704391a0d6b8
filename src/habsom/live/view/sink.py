"""Frames for the browser view, from a live run (:class:`ViewSink`) or a model (:func:`map_frame`)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from habsom import defaults
from habsom.io.stream import Scan
from habsom.live.messages import LASER
from habsom.sinks.base import Block, SinkBase

if TYPE_CHECKING:
    from habsom.core.protocol import NoveltyModel
    from habsom.live.view.server import ViewServer
    from habsom.sinks import SinkContext

__all__ = ["ViewSink", "make", "map_frame", "map_header", "scan_frame"]


def _finite(a: NDArray[np.float64]) -> list[float | None]:
    return [float(v) if math.isfinite(v) else None for v in np.asarray(a, dtype=np.float64)]


def map_header(model: NoveltyModel | None) -> dict[str, Any]:
    """The map's kind and size, for the page's header (the model says; ``kind`` is its name
    when it has no picture)."""
    from habsom.core.protocol import HasPicture

    if model is None:
        return {"kind": None}
    return model.view_header() if isinstance(model, HasPicture) else {"kind": model.name}


def map_frame(model: NoveltyModel | None) -> dict[str, Any] | None:
    """The map now, as the model draws it for the page (a grid's efficacy ``z``, or a
    graph's nodes ``x``, ``y``, efficacy ``c``, ids and edges); ``None`` without a picture."""
    from habsom.core.protocol import HasPicture

    if model is None or not isinstance(model, HasPicture):
        return None
    return model.view_frame()


def scan_frame(ranges: NDArray[np.float64], angles: NDArray[np.float64] | None) -> dict[str, Any]:
    """A scan for the polar plot: bearings (degrees, counter-clockwise from ahead), ranges
    (m; ``None``: no echo), and the field of view they cover.

    ``fov`` is ``[from, to]`` (degrees): the measured bearings' span, half a sensor's spacing
    wider at each end; ``bearings`` is ``"measured"`` where the source gave them, else
    ``"unknown"``: the ranges are then drawn as an even ring from straight ahead, and the
    page says so.

    Examples
    --------
    >>> f = scan_frame(np.array([1.0, np.inf]), np.radians([-60.0, 60.0]))
    >>> f["theta"], f["r"], f["fov"], f["bearings"]
    ([-60.0, 60.0], [1.0, None], [-120.0, 120.0], 'measured')
    >>> scan_frame(np.ones(4), None)["fov"], scan_frame(np.ones(4), None)["bearings"]
    ([-45.0, 315.0], 'unknown')
    """
    r = np.asarray(ranges, dtype=np.float64)
    known = angles is not None and len(angles) == r.size and r.size > 0
    a = (
        np.unwrap(np.asarray(angles, dtype=np.float64))
        if known
        else np.arange(r.size) * 2 * math.pi / max(r.size, 1)
    )
    return {
        "theta": _finite(np.asarray(np.round(np.degrees(a), 6), dtype=np.float64)),
        "r": _finite(r),
        "fov": _field_of_view(a),
        "bearings": "measured" if known else "unknown",
    }


def _field_of_view(a: NDArray[np.float64]) -> list[float]:
    """``[from, to]`` (degrees) of bearings in order (unwrapped): their span, half a spacing
    wider at each end, at most the whole circle."""
    if a.size < 2:
        return [-180.0, 180.0] if a.size == 0 else [float(np.degrees(a[0]))] * 2
    lo, hi = float(a.min()), float(a.max())
    half = float(np.median(np.abs(np.diff(a)))) / 2
    lo, hi = lo - half, hi + half
    if hi - lo > 2 * math.pi:
        mid = (lo + hi) / 2
        lo, hi = mid - math.pi, mid + math.pi
    return [round(float(np.degrees(lo)), 6), round(float(np.degrees(hi)), 6)]


class ViewSink(SinkBase):
    """Feed every result of a live run to a :class:`ViewServer`.

    Parameters
    ----------
    server : ViewServer
    model : callable
        Returns the live model (``None`` before the first scan).
    angles : callable, optional
        Returns the sensors' bearings (rad).
    sectors : int, default=16
        Sectors a transport's LaserScan is reduced to for the polar plot.
    """

    def __init__(
        self,
        server: ViewServer,
        model: Callable[[], NoveltyModel | None],
        *,
        angles: Callable[[], NDArray[np.float64] | None] | None = None,
        sectors: int = defaults.SECTORS,
    ) -> None:
        self.server = server
        self._model = model
        self._angles = angles or (lambda: None)
        self.sectors = sectors
        self._scan: dict[str, Any] | None = None
        self._t0: int | None = None
        self._n = 0

    def observe(self, item: Any) -> None:
        """Keep the latest scan for the next frame."""
        if isinstance(item, Scan):
            angles = item.angles if item.angles is not None else self._angles()
            self._scan = scan_frame(item.values, angles)
        elif getattr(item, "msgtype", None) == LASER:
            from habsom.live.messages import MessageError, laser_scan

            try:
                values, angles = laser_scan(item.data, self.sectors)
            except MessageError:
                return
            self._scan = scan_frame(values, angles)

    def write(self, block: Block) -> None:
        """Publish one frame per result: the result, the scan it came from, the map now."""
        for result in block.rows():
            self._frame(result)

    def _frame(self, result: Any) -> None:
        stamp = int(result.stamp_ns or 0)
        if self._t0 is None:
            self._t0 = stamp
        self.server.publish(
            {
                "type": "frame",
                "i": self._n,
                "t": (stamp - self._t0) / 1e9,
                "stamp_ns": stamp,
                "d": _finite(np.array([result.distance_m]))[0]
                if result.distance_m is not None
                else None,
                "novelty": float(result.novelty),
                "winner": int(result.winner),
                "novel": bool(result.novel),
                "scan": self._scan,
                "map": map_frame(self._model()),
            }
        )
        self._n += 1

    def close(self, model: NoveltyModel | None = None) -> None:
        """Tell the pages the run is over."""
        self.server.finish()


def make(context: SinkContext) -> ViewSink | None:
    """A live run's browser page, where it is asked for (its server is closed by the run)."""
    live = context.live
    if live is None or not live.view:
        return None
    from habsom.live.view.server import ViewServer

    c = context.config
    header = {
        "threshold": c.output.threshold,
        "max_range": c.present.max_range,
        "x": "distance" if c.present.every_m is not None else "time",
    }
    page = ViewServer(
        header,
        host=live.host,
        port=live.view_port,
        allow_remote=live.allow_remote,
        token=live.token,
    )
    live.opened.append(page)
    live.notes.append(f"view at {page.url}")
    live.page = page
    return ViewSink(page, live.model, angles=live.angles, sectors=c.read.sectors)
