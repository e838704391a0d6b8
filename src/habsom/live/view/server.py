"""An HTTP + WebSocket server for the browser view (``websockets``, in a thread of its own).

``GET /`` is the page, ``/app.js`` its script, ``/plotly.min.js`` plotly's bundle from the
installed ``plotly`` package; ``/ws`` is the WebSocket: on connecting, a client gets the
header (``{"type": "init", ...}``) and every frame so far, then each frame as it comes.
It binds ``127.0.0.1`` unless another host is asked for, and answers only this machine's own
pages (:class:`~habsom.live.access.Access`): a request under a foreign ``Host``, from another
site's page (``Origin``) or, where there is a token, without it, gets 403.
"""

from __future__ import annotations

import asyncio
import json
import threading
from http import HTTPStatus
from importlib import resources
from pathlib import Path
from typing import Any

from habsom import defaults
from habsom.errors import MissingExtraError
from habsom.live._serving import ServerThread
from habsom.live.access import Access, url_host

__all__ = ["DEFAULT_PORT", "ViewServer"]

#: The view's default port.
DEFAULT_PORT = defaults.VIEW_PORT


def _plotly_js() -> bytes:
    try:
        import plotly
    except ImportError:
        raise MissingExtraError.of("view", "the view needs plotly") from None
    return (Path(plotly.__file__).parent / "package_data" / "plotly.min.js").read_bytes()


def _static(name: str) -> bytes:
    return (resources.files("habsom.live.view") / "static" / name).read_bytes()


class ViewServer(ServerThread):
    """Serve the page and stream frames to every connected page.

    Parameters
    ----------
    header : dict
        What the page needs first (threshold, the map's kind and size, the x axis, whether
        this is a finished run with a slider).
    host : str, default="127.0.0.1"
    port : int, default=8050
        0: any free port (see :attr:`port`).
    allow_remote : bool, default=False
        Needed to bind an address other than loopback (a token is then always asked).
    token : str, optional
        Asked in the WebSocket's URL (``?token=...``; the page passes on its own).

    Raises
    ------
    ParameterError
        A host other than loopback without ``allow_remote``.
    OSError
        The port cannot be bound.
    """

    def __init__(
        self,
        header: dict[str, Any],
        *,
        host: str = "127.0.0.1",
        port: int = DEFAULT_PORT,
        allow_remote: bool = False,
        token: str | None = None,
    ) -> None:
        self.access = Access.of(host, allow_remote=allow_remote, token=token)
        self._files = {
            "/": (_static("index.html"), "text/html; charset=utf-8"),
            "/index.html": (_static("index.html"), "text/html; charset=utf-8"),
            "/app.js": (_static("app.js"), "text/javascript; charset=utf-8"),
            "/plotly.min.js": (_plotly_js(), "text/javascript; charset=utf-8"),
        }
        self.header = dict(header, type="init")
        self.host = host
        self._frames: list[str] = []
        self._clients: set[Any] = set()
        self._lock = threading.Lock()
        self._port = port
        self._start("habsom-view", f"the view on {host}:{port}")

    @property
    def port(self) -> int:
        """The port served."""
        return self._port

    @property
    def url(self) -> str:
        """The page's address (with its token, where there is one)."""
        return f"http://{url_host(self.host)}:{self.port}/{self.access.query()}"

    async def _main(self) -> None:
        from websockets.asyncio.server import serve
        from websockets.datastructures import Headers
        from websockets.http11 import Response

        def process_request(connection: Any, request: Any) -> Any:
            path = request.path.split("?", 1)[0]
            refused = self.access.refusal(request.headers, request.path, data=path == "/ws")
            if refused is not None:
                return connection.respond(HTTPStatus.FORBIDDEN, refused)
            if path == "/ws":
                return None
            if path == "/favicon.ico":
                return Response(204, "No Content", Headers([("Content-Length", "0")]), b"")
            if path not in self._files:
                return connection.respond(HTTPStatus.NOT_FOUND, "not found\n")
            body, ctype = self._files[path]
            headers = Headers([("Content-Type", ctype), ("Content-Length", str(len(body))),
                               ("Cache-Control", "no-store")])  # fmt: skip
            return Response(200, "OK", headers, body)

        async with serve(
            self._handler, self.host, self._port, process_request=process_request
        ) as srv:
            self._port = int(next(iter(srv.sockets)).getsockname()[1])
            self.access = self.access.bound(self._port)
            await self._until_closed()

    async def _handler(self, ws: Any) -> None:
        try:
            await ws.send(json.dumps(self.header))
            sent = 0
            while True:  # the frames so far, then the live ones, in order
                with self._lock:
                    backlog = self._frames[sent:]
                    if not backlog:
                        self._clients.add(ws)
                        break
                for frame in backlog:
                    await ws.send(frame)
                sent += len(backlog)
            await ws.wait_closed()
        finally:
            with self._lock:
                self._clients.discard(ws)

    def publish(self, frame: dict[str, Any]) -> None:
        """Send one frame to every page (and keep it for pages that connect later)."""
        text = json.dumps(frame, allow_nan=False)
        with self._lock:
            self._frames.append(text)
            clients = list(self._clients)
        for ws in clients:
            asyncio.run_coroutine_threadsafe(self._send(ws, text), self._loop)

    @staticmethod
    async def _send(ws: Any, text: str) -> None:
        try:
            await ws.send(text)
        except Exception:  # a page that went away
            return

    def finish(self) -> None:
        """Tell the pages the run is over (they show the slider)."""
        self.publish({"type": "end"})
