"""The browser view: a page on 127.0.0.1 with the novelty, the scan and the map, live.

:class:`~habsom.live.view.server.ViewServer` serves the page, its scripts (plotly's own
``plotly.min.js`` from the installed package: nothing from the network) and a WebSocket
that carries every result; :class:`~habsom.live.view.sink.ViewSink` feeds it from a live
run; :func:`~habsom.live.view.frames.frames_of_log` makes the frames of a finished log.
"""

from __future__ import annotations

from habsom.live.view.server import ViewServer
from habsom.live.view.sink import ViewSink, map_frame

__all__ = ["ViewServer", "ViewSink", "map_frame"]
