"""The Grow When Required network (Marsland, Shapiro & Nehmzow 2002) as a novelty model.

:mod:`~habsom.models.gwr.params`
    :class:`GWRParams`, every default in one place, and the parameters' table.
:mod:`~habsom.models.gwr._kernels`
    The compiled numerics (the paper's symbols).
:mod:`~habsom.models.gwr.model`
    :class:`GrowingNoveltyFilter`, the public model (validation, state, persistence).
:mod:`~habsom.models.gwr.codec`
    The state codec (arrays and metadata checked and decoded).
"""

from __future__ import annotations

from habsom.models.gwr.model import CapacityWarning, GrowingNoveltyFilter
from habsom.models.gwr.params import GWRParams

__all__ = ["CapacityWarning", "GWRParams", "GrowingNoveltyFilter"]
