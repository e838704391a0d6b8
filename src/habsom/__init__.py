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

from habsom.core import habituation
from habsom.core.habituation import HabituationParams
from habsom.core.protocol import NoveltyModel, Trace
from habsom.core.readout import ReadoutParams
from habsom.errors import (
    HabsomError,
    InputError,
    ModelNotAvailableError,
    ParameterError,
    StateFileError,
)
from habsom.models.gwr import GrowingNoveltyFilter
from habsom.models.registry import available_models, make_model
from habsom.models.som import FilterParams, NoveltyFilter
from habsom.preprocessing import DEFAULT_MAX_RANGE, ranges_to_inputs
from habsom.state import load_state as load_model

__version__ = "0.1.0"

__all__ = [
    "DEFAULT_MAX_RANGE",
    "FilterParams",
    "GrowingNoveltyFilter",
    "HabituationParams",
    "HabsomError",
    "InputError",
    "ModelNotAvailableError",
    "NoveltyFilter",
    "NoveltyModel",
    "ParameterError",
    "ReadoutParams",
    "StateFileError",
    "Trace",
    "__version__",
    "available_models",
    "habituation",
    "load_model",
    "make_model",
    "ranges_to_inputs",
]
