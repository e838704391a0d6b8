"""``habsom reproduce``: the paper's experiments end to end (see :mod:`habsom.experiments`)."""

from __future__ import annotations

import shlex
import sys
from enum import Enum
from pathlib import Path
from typing import Annotated

import typer

from habsom.cli._common import console, user_errors
from habsom.cli._common import out as print_result
from habsom.cli._progress import shown
from habsom.experiments.variants import all_variants

#: Every configuration ``--variant`` accepts, the paper's and the candidates first.
VariantChoice = Enum(  # type: ignore[misc]
    "VariantChoice",
    {k: k for k in all_variants()},
    type=str,
)
_PAPER = VariantChoice("paper")


def run(seeds: int, out: Path, variant: str, workers: int | None) -> int:
    """Run the reproduction, print the claims, return the exit code (0: ran)."""
    from habsom.experiments.report import verdict
    from habsom.experiments.runner import reproduce as _reproduce

    command = "habsom reproduce" + (" " + shlex.join(sys.argv[2:]) if len(sys.argv) > 2 else "")
    with shown() as bar:
        r = _reproduce(
            seeds=seeds,
            out=out,
            variant=variant,
            workers=workers,
            command=command,
            progress=bar.step(f"{seeds} seeds, every configuration"),
        )
    for c in r.claims[r.variant]:
        mark = "pass" if c.passed else "fail"
        print_result(f"{mark}  {c.id:<28} {c.fraction_of_seeds:>4.0%} of seeds  ({verdict(c)})")
    n = sum(c.passed for c in r.claims[r.variant])
    console.print(
        f"{n}/{len(r.claims[r.variant])} claims hold for the median seed ({r.variant}, "
        f"{r.seeds} seeds, {r.elapsed_s:.1f} s); wrote {out / 'REPORT.md'} and "
        f"{out / 'summary.json'}",
        highlight=False,
        soft_wrap=True,
    )
    return 0


def reproduce(
    seeds: Annotated[
        int, typer.Option(min=1, help="Seeds: initial weights, start offsets, noise.")
    ] = 20,
    out_dir: Annotated[
        Path, typer.Option("--out", help="Folder for summary.json, REPORT.md, figures.")
    ] = Path("results"),
    variant: Annotated[
        VariantChoice,
        typer.Option(
            metavar="NAME",
            help="The configuration whose claims are printed (every configuration runs and "
            f"is in the report): {', '.join(v.value for v in VariantChoice)}.",
        ),
    ] = _PAPER,
    workers: Annotated[
        int | None, typer.Option(min=1, help="Processes (default: one per core).")
    ] = None,
) -> None:
    """Run Figure 1 and Experiments 1 and 2 of the paper over many seeds; write the report."""
    from habsom._atomic import check_outputs
    from habsom.experiments.runner import check_options

    with user_errors():
        check_options(seeds=seeds, workers=workers)  # before the folder is made
        if out_dir.exists() and not out_dir.is_dir():
            raise NotADirectoryError(f"--out {out_dir}: a file, not a folder")
        out_dir.mkdir(parents=True, exist_ok=True)
        check_outputs([out_dir / "REPORT.md", out_dir / "summary.json"])
        code = run(seeds, out_dir, variant.value, workers)
    raise typer.Exit(code)
