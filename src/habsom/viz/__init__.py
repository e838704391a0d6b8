"""Figures, in one place (matplotlib, the ``plot`` extra), with one colour table.

- :mod:`habsom.viz.figures`: habituation curves, novelty over time, per-lap novelty, and the
  shared ``pyplot`` and ``save_figure``;
- :mod:`habsom.viz.environment`: an environment's map, a route and the sonar cones;
- :mod:`habsom.viz.experiments`: the reproduction's experiment, recovery and evidence figures;
- :mod:`habsom.viz.mapview`: a saved model's map (U-matrix, efficacy, hits; a GWR's graph),
  :func:`show_map`;
- :mod:`habsom.viz.colours`: the colours every figure uses.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from habsom.viz.mapview import show_map

__all__ = ["show_map"]


def __getattr__(name: str) -> Any:
    if name == "show_map":  # lazy: importing habsom.viz never imports matplotlib
        from habsom.viz.mapview import show_map

        return show_map
    raise AttributeError(f"module 'habsom.viz' has no attribute {name!r}")
