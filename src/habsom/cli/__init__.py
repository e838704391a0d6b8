"""The ``habsom`` command line: a thin layer over the library (needs the ``cli`` extra)."""

from __future__ import annotations

import sys

__all__ = ["main"]


def main() -> None:
    """Entry point of the ``habsom`` command."""
    try:
        from habsom.cli.app import app
    except ImportError as exc:  # typer, rich or matplotlib missing
        print(
            f"habsom's command line needs the 'cli' extra ({exc.name} is missing): "
            "pip install 'habsom[cli]'",
            file=sys.stderr,
        )
        raise SystemExit(2) from None
    app()
