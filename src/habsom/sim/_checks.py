"""The checks the simulator's parameters share: a finite, positive number; a table's values."""

from __future__ import annotations

import math
from collections.abc import Collection
from typing import Any

from habsom.core.params import Table
from habsom.sim.errors import SimulationParameterError

__all__ = ["check_table", "positive"]


def check_table(table: Table, optional: Collection[str] = (), **values: Any) -> None:
    """Each of ``values`` checked against its parameter in ``table`` (by name); the first one
    refused raises a :class:`~habsom.sim.errors.SimulationParameterError` naming it. Those
    named in ``optional`` may also be ``None`` (not given).

    >>> from habsom.core.params import Interval, Param
    >>> check_table((Param("length_m", "distance", (Interval(float, 0, 5, "right"),)),), length_m=9)
    Traceback (most recent call last):
    ...
    habsom.sim.errors.SimulationParameterError: length_m=9 must lie in (0, 5]
    """
    for p in table:
        if p.name not in values or (values[p.name] is None and p.name in optional):
            continue
        if not p.ok(values[p.name]):
            raise SimulationParameterError(p.message(values[p.name]))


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
