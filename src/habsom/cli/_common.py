"""Shared pieces of the commands: one-line errors instead of tracebacks, stdout and stderr.

Results (tables, numbers a user may pipe on) go to stdout through :func:`out`; progress,
notes and "wrote ..." lines go to stderr through :data:`console`.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import typer
from rich.console import Console
from rich.markup import escape

#: Progress, notes and warnings: stderr.
console = Console(stderr=True)


def out(text: str) -> None:
    """Print a result on stdout, as it is (never wrapped, no markup)."""
    typer.echo(text)


@contextmanager
def user_errors() -> Iterator[None]:
    """Turn the library's ``ValueError``s and file errors into ``error: ...`` and exit code 2."""
    try:
        yield
    except (ValueError, OSError, ImportError) as exc:
        console.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False, soft_wrap=True)
        raise typer.Exit(2) from None
