"""The one check the simulator's parameters share: a finite, positive number."""

from __future__ import annotations

import math

from habsom.sim.errors import SimulationParameterError

__all__ = ["positive"]


def positive(name: str, value: float, *, allow_zero: bool = False) -> float:
    """``value`` as a float when it is a finite number ``> 0`` (``>= 0`` with ``allow_zero``),
    else a :class:`~habsom.sim.errors.SimulationParameterError` naming ``name``.

    >>> positive("length_m", 10)
    10.0
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SimulationParameterError(f"{name}={value!r} must be a finite number")
    if value < 0 or (value == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise SimulationParameterError(f"{name}={value!r} must be {bound}")
    return float(value)
