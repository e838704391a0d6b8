"""``habsom curves``: the paper's Figure 1."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from habsom.cli._common import console, user_errors
from habsom.cli._options import DEFAULTS


def curves(
    out: Annotated[Path, typer.Option("--out", help="PNG file to write.")] = Path("fig1.png"),
    tau: Annotated[
        list[float] | None,
        typer.Option(
            "--tau",
            metavar="TAU",
            help="Time constant(s) in presentations; repeat for several. [default: "
            f"{DEFAULTS['tau_winner']:g} and {DEFAULTS['tau_neighbour']:g}, the paper's]",
            show_default=False,
        ),
    ] = None,
    alpha: Annotated[float, typer.Option(metavar="A", help="Recovery constant α.")] = DEFAULTS[
        "alpha"
    ],
    y0: Annotated[float, typer.Option(metavar="Y0", help="Resting efficacy y₀.")] = DEFAULTS["y0"],
) -> None:
    """Draw habituation curves (paper's Figure 1): S=1 until t=60, 0 until t=100, then 1."""
    from habsom._atomic import check_outputs, figure_path
    from habsom.viz.figures import plot_habituation_curves

    with user_errors():
        out = figure_path(out)
        check_outputs([out])
        taus = tau or [DEFAULTS["tau_winner"], DEFAULTS["tau_neighbour"]]
        plot_habituation_curves(out, taus=taus, alpha=alpha, y0=y0)
    console.print(f"wrote {out}")
