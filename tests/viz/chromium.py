"""Debian's Chromium for the browser tests, launched headless by Playwright."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

CHROMIUM = "/usr/bin/chromium"  # Debian's; `make system-deps` installs it
ARGS = ("--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run")  # fmt: skip


def launched(*extra: str) -> Iterator[Any]:
    """One Chromium (``extra``: more command-line switches) until the generator is closed:
    the body of a module's ``browser`` fixture."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        chromium = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=[*ARGS, *extra])
        yield chromium
        chromium.close()
