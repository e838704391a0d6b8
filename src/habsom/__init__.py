"""habsom: real-time novelty detection for mobile robots.

The habituating self-organising map of Marsland, Nehmzow & Shapiro (2000): a Kohonen map
clusters sonar scans, each unit reaches the output through a habituable synapse (Stanley's
model), and the winner's efficacy is the novelty of a scan.

>>> import habsom
>>> f = habsom.NoveltyFilter(16, seed=1)
>>> novelty = f.process(habsom.ranges_to_inputs([[1.0] * 16] * 3))
>>> novelty.round(3).tolist()
[1.0, 0.7, 0.494]
"""

from __future__ import annotations

from habsom import habituation
from habsom.errors import InputError, StateFileError
from habsom.filter import FilterParams, NoveltyFilter
from habsom.models.gwr import GrowingNoveltyFilter
from habsom.preprocessing import DEFAULT_MAX_RANGE, ranges_to_inputs

__version__ = "0.1.0"

__all__ = [
    "DEFAULT_MAX_RANGE",
    "FilterParams",
    "GrowingNoveltyFilter",
    "InputError",
    "NoveltyFilter",
    "StateFileError",
    "__version__",
    "habituation",
    "ranges_to_inputs",
]
