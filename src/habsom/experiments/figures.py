"""The reproduction's figures: they live in :mod:`habsom.viz.experiments` (one place for
every figure); this name stays so that ``habsom.experiments.figures`` imports keep working."""

from __future__ import annotations

from habsom.viz.experiments import (
    KIND_COLOURS,
    Column,
    on_grid,
    plot_evidence,
    plot_experiment,
    plot_recovery,
)

__all__ = ["KIND_COLOURS", "Column", "on_grid", "plot_evidence", "plot_experiment", "plot_recovery"]
