"""Figures, in one place (matplotlib, the ``plot`` extra), with one colour table.

- :mod:`habsom.viz.figures`: habituation curves, novelty over time, per-lap novelty, and the
  shared ``pyplot`` and ``save_figure``;
- :mod:`habsom.viz.environment`: an environment's map, a route and the sonar cones;
- :mod:`habsom.viz.experiments`: the reproduction's experiment, recovery and evidence figures;
- :mod:`habsom.viz.colours`: the colours every figure uses.
"""
