"""``habsom datasets``: the data sets shipped with habsom, and where they are."""

from __future__ import annotations

from typing import Annotated

import typer

from habsom.cli._common import out, user_errors


def datasets(
    name: Annotated[
        str | None,
        typer.Argument(help="A data set's name: print only its file's path.", show_default=False),
    ] = None,
) -> None:
    """List the shipped data sets (name, file, licence), or print one's path for scripts.

    Example: habsom score "$(habsom datasets uci-24)" --out n.csv
    """
    from habsom.datasets import DATASETS, dataset_path

    if name is not None:
        with user_errors():
            out(str(dataset_path(name)))
        return
    for key, d in DATASETS.items():
        out(f"{key}\t{d.path}\t{d.about}; licence {d.licence}")
