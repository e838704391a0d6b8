"""The typer application: every command is registered here, in one place.

The command modules define plain functions and know nothing of ``app``, so importing one of
them never imports this module (no import cycle); this module imports them all.
"""

from __future__ import annotations

from typing import Annotated

import typer

from habsom.cli import benchmark, curves, datasets, live, reproduce, score, show_map, sim, uci, view
from habsom.cli import replay as replay_command

app = typer.Typer(
    name="habsom",
    help="Real-time novelty detection for mobile robots (Marsland, Nehmzow & Shapiro 2000).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,  # plain help: no type tags, nothing lost at 80 columns
)


def _version(value: bool) -> None:
    if value:
        from importlib.metadata import version

        typer.echo(f"habsom {version('habsom')}")
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_version, is_eager=True, help="Print the version and exit."
        ),
    ] = False,
) -> None:
    """Real-time novelty detection for mobile robots (Marsland, Nehmzow & Shapiro 2000)."""


# Keep this list sorted by command name.
app.command()(benchmark.benchmark)
app.command()(curves.curves)
app.command()(datasets.datasets)
app.command()(live.live)
app.command(name="replay")(replay_command.replay)
app.command()(reproduce.reproduce)
app.command()(score.score)
app.command(name="show-map")(show_map.show_map)
app.add_typer(sim.sim_app, name="sim")
app.command()(uci.uci)
app.command()(view.view)
