"""The habituating self-organising map (Marsland, Nehmzow & Shapiro 2000).

- :mod:`~habsom.models.som.model`: :class:`NoveltyFilter`, the estimator;
- :mod:`~habsom.models.som.params`: :class:`FilterParams`, its hyper-parameters, and their
  table;
- :mod:`~habsom.models.som.picture`: its map picture (U-matrix, efficacy, hits);
- :mod:`~habsom.models.som.codec`: reading its state files;
- ``_kernels*``: its numerics (numba): eq. 1 and 2, the learning step, the non-learning
  scoring paths and their single-precision screen.
"""

from __future__ import annotations

from habsom.models.som.model import NoveltyFilter
from habsom.models.som.params import DEFAULT_COLS, DEFAULT_ROWS, FilterParams, Stimulus

__all__ = ["DEFAULT_COLS", "DEFAULT_ROWS", "FilterParams", "NoveltyFilter", "Stimulus"]
