"""``habsom curves``: the paper's Figure 1."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from habsom.cli._common import console, user_errors


def curves(
    out: Annotated[Path, typer.Option("--out", help="PNG file to write.")] = Path("fig1.png"),
    tau: Annotated[
        list[float] | None, typer.Option("--tau", help="Time constant(s); repeat for several.")
    ] = None,
    alpha: Annotated[float, typer.Option(help="Recovery constant α.")] = 1.05,
    y0: Annotated[float, typer.Option(help="Resting efficacy y₀.")] = 1.0,
) -> None:
    """Draw habituation curves (paper's Figure 1): S=1 until t=60, 0 until t=100, then 1."""
    from habsom._atomic import check_outputs, figure_path
    from habsom.figures import plot_habituation_curves

    with user_errors():
        out = figure_path(out)
        check_outputs([out])
        plot_habituation_curves(out, taus=tau or [3.33, 14.33], alpha=alpha, y0=y0)
    console.print(f"wrote {out}")
