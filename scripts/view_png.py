"""A picture of the browser view (``habsom view LOG``) at one presentation, for docs/.

Serves ``habsom view LOG`` on a free port, opens it in Debian's Chromium through Playwright
(launched as the browser tests launch it: ``tests/viz/chromium.py``), waits for the run to
end, moves the slider to the presentation asked for and saves the page as a PNG.

Run from the repository's root, e.g. (the picture in docs/views.md)::

    .venv/bin/python scripts/view_png.py data/ros-laserscan/scan_tools_demo_big.bag docs/view.png

Options after the two paths go to ``habsom view`` (``--model gwr``, say); ``--at N`` picks
the presentation (default: the last).
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.viz.chromium import launched  # noqa: E402  (the repository's root, just put first)
from tests.viz.servers import start  # noqa: E402

VIEW_AT = r"view at (http://127\.0\.0\.1:\d+/)"


def main(argv: list[str] | None = None) -> None:
    """Serve, open, slide, save."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n", 1)[0])
    ap.add_argument("log", type=Path)
    ap.add_argument("png", type=Path)
    ap.add_argument("--at", type=int, default=None, help="presentation shown (default: last)")
    args, extra = ap.parse_known_args(argv)
    habsom = Path(sys.executable).parent / "habsom"
    cmd = [str(habsom), "view", str(args.log.resolve()), "--port", "0", *extra]
    proc, url = start(cmd, VIEW_AT, ROOT)
    try:
        browsers = launched()
        browser = next(browsers)
        page = browser.new_page(viewport={"width": 1300, "height": 820})
        page.goto(url)
        page.wait_for_function("window.habsom.ended", timeout=120_000)
        at = -1 if args.at is None else args.at
        page.evaluate(
            "(k) => { const s = document.getElementById('slider');"
            " s.value = String(k < 0 ? Number(s.max) : k); s.dispatchEvent(new Event('input')); }",
            at,
        )
        page.wait_for_timeout(500)  # plotly redraws on the next animation frame
        page.screenshot(path=str(args.png))
        page.close()
        next(browsers, None)  # the rest of the generator closes Chromium
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)
    print(f"wrote {args.png}")


if __name__ == "__main__":
    main()
