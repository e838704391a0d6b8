"""In Debian's Chromium (Playwright): a page of another local origin cannot read the view's or
Foxglove's stream, nor a name rebound to 127.0.0.1 read the view, while the view's own page
streams its frames. Everything is on loopback; every script is served locally."""

from __future__ import annotations

import threading
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

import pytest
from websockets.sync.server import ServerConnection, serve

from habsom.live.foxglove import FoxgloveSink
from habsom.live.view import ViewServer
from tests.viz.chromium import launched

REBOUND = "rebound.example"  # a name an attacker's DNS answers with 127.0.0.1
HEADER = {"threshold": 0.5, "max_range": 4.0, "x": "time"}
N = 25

# the other site's page: opens each WebSocket it is given, and records what it could read
PROBE = b"""<!doctype html><meta charset="utf-8"><title>another site</title><script>
window.probe = {};
for (const [name, url, protocol] of JSON.parse(decodeURIComponent(location.hash.slice(1)))) {
  const r = { opened: false, messages: 0, first: null, code: null };
  window.probe[name] = r;
  const ws = protocol ? new WebSocket(url, [protocol]) : new WebSocket(url);
  ws.onopen = () => { r.opened = true; };
  ws.onmessage = (ev) => { r.messages += 1; if (r.first === null) r.first = String(ev.data); };
  ws.onclose = (ev) => { r.code = ev.code; };
}
</script>"""


class _Site(BaseHTTPRequestHandler):
    def do_GET(self) -> None:
        self.send_response(200)
        self.send_header("Content-Type", "text/html; charset=utf-8")
        self.send_header("Content-Length", str(len(PROBE)))
        self.end_headers()
        self.wfile.write(PROBE)

    def log_message(self, format: str, *args: Any) -> None:
        return


def _frame(i: int) -> dict[str, Any]:
    return {"type": "frame", "i": i, "t": 0.1 * i, "stamp_ns": i, "d": None,
            "novelty": 1.0 / (1 + i), "winner": i % 4, "novel": i < 3, "scan": None, "map": None}  # fmt: skip


def _view(**kw: Any) -> ViewServer:
    server = ViewServer(HEADER, port=0, **kw)
    for i in range(N):
        server.publish(_frame(i))
    server.finish()
    return server


@pytest.fixture(scope="module")
def servers() -> Iterator[dict[str, Any]]:
    """The view, Foxglove, another site's web server, and an open WebSocket server (the
    control: what the probe reads where nothing is checked)."""

    def hello(ws: ServerConnection) -> None:
        ws.send("anyone may read this")

    view, fox = _view(), FoxgloveSink(lambda: None, port=0)
    site = ThreadingHTTPServer(("127.0.0.1", 0), _Site)
    open_ws = serve(hello, "127.0.0.1", 0)
    threads = [threading.Thread(target=s.serve_forever, daemon=True) for s in (site, open_ws)]
    for t in threads:
        t.start()
    try:
        yield {"view": view, "fox": fox, "site": site.server_address[1],
               "open": open_ws.socket.getsockname()[1]}  # fmt: skip
    finally:
        site.shutdown()
        open_ws.shutdown()
        view.close()
        fox.close()


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    yield from launched(f"--host-resolver-rules=MAP {REBOUND} 127.0.0.1")


@pytest.mark.slow
def test_another_site_s_page_reads_nothing(servers: dict[str, Any], browser: Any) -> None:
    import json
    from urllib.parse import quote

    view, fox = servers["view"].port, servers["fox"]
    inner = int(fox._server.port)  # the sdk's own port, behind the guard
    probes = [
        ["control", f"ws://127.0.0.1:{servers['open']}/", None],
        ["view", f"ws://127.0.0.1:{view}/ws", None],
        ["view_localhost", f"ws://localhost:{view}/ws", None],
        ["foxglove", f"ws://127.0.0.1:{fox.port}/", "foxglove.sdk.v1"],
        ["sdk_tls", f"wss://127.0.0.1:{inner}/", "foxglove.sdk.v1"],
        ["sdk_plain", f"ws://127.0.0.1:{inner}/", "foxglove.sdk.v1"],
    ]
    page = browser.new_page()
    page.goto(f"http://127.0.0.1:{servers['site']}/#{quote(json.dumps(probes))}")
    page.wait_for_function(
        "Object.values(window.probe).every((r) => r.code !== null || r.messages > 0)",
        timeout=20_000,
    )
    got = page.evaluate("window.probe")
    page.close()
    # the probe works: where nothing is checked, the page reads the stream
    assert got["control"]["opened"] and got["control"]["first"] == "anyone may read this"
    for name in ("view", "view_localhost", "foxglove", "sdk_tls", "sdk_plain"):
        assert got[name] == {"opened": False, "messages": 0, "first": None, "code": 1006}, name


@pytest.mark.slow
def test_a_rebound_name_gets_403(servers: dict[str, Any], browser: Any) -> None:
    page = browser.new_page()
    response = page.goto(f"http://{REBOUND}:{servers['view'].port}/")
    assert response is not None and response.status == 403
    assert "own address" in page.inner_text("body")
    page.close()


@pytest.mark.slow
@pytest.mark.parametrize("token", [None, "s3cret"])
def test_the_view_s_own_page_streams(browser: Any, token: str | None) -> None:
    server = _view(token=token)
    try:
        page = browser.new_page()
        page.goto(server.url)
        page.wait_for_function("window.habsom.ended", timeout=20_000)
        frames = page.evaluate("window.habsom.frames")
        assert [f["novelty"] for f in frames] == [_frame(i)["novelty"] for i in range(N)]
        assert page.inner_text("#status").startswith(f"finished: {N} presentations")
        if token is not None:  # the page without its token gets nothing
            page.goto(server.url.split("?")[0])
            page.wait_for_function(
                "document.getElementById('status').textContent.startsWith('disconnected')",
                timeout=20_000,
            )
            assert page.evaluate("window.habsom.frames.length") == 0
        page.close()
    finally:
        server.close()
