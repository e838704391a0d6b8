"""The typer application; each command lives in its own module and registers itself here."""

from __future__ import annotations

import typer

app = typer.Typer(
    name="habsom",
    help="Real-time novelty detection for mobile robots (Marsland, Nehmzow & Shapiro 2000).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

# Command modules register on ``app`` when imported (keep this list sorted).
from habsom.cli import curves, reproduce, score, sim, uci  # noqa: E402, F401
