"""Time bases of the habituation time constants: per presentation, per second, per metre.

The filter counts time in presentations: ``tau_recover = 100`` means 100 scans. The paper
presented one scan every 10 cm, so there 100 presentations are 10 m of travel; the UCI robot
logs 9 scans a second, so there the same constant is 11 s, and a lap of the room (over 1,300
scans) is more than ten time constants long: with forgetting on, the map has forgotten the
start of a lap before it comes round again.

This module states a constant in the base it is meant in and converts it::

    tau [presentations] = tau [s] * rate [presentations / s]
    tau [presentations] = tau [m] / spacing [m / presentation]

For example, ``habsom score sensor_readings_24.data --out n.csv --time-base second --rate-hz 9
--tau-recover 300`` sets a forgetting time constant of 300 s, which is 2,700 presentations.

>>> to_presentations(300.0, "second", rate=9.0)
2700.0
>>> to_presentations(10.0, "metre", spacing=0.1)   # the paper's 100 presentations
100.0
>>> from_presentations(100.0, "second", rate=9.0)
11.11111111111111
"""

from __future__ import annotations

import math
from typing import Literal, get_args

from habsom.errors import ParameterError

__all__ = ["TimeBase", "from_presentations", "presentations_per_unit", "to_presentations"]

TimeBase = Literal["presentation", "second", "metre"]
TIME_BASES: tuple[str, ...] = get_args(TimeBase)


def presentations_per_unit(
    base: TimeBase, *, rate: float | None = None, spacing: float | None = None
) -> float:
    """Presentations in one unit of ``base``: 1, ``rate`` (per second) or ``1 / spacing``.

    Raises
    ------
    ParameterError
        An unknown base, or the rate / spacing it needs missing or not positive.
    """
    if base == "presentation":
        return 1.0
    if base == "second":
        return _positive("rate (presentations per second)", rate, base)
    if base == "metre":
        return 1.0 / _positive("spacing (metres per presentation)", spacing, base)
    raise ParameterError(f"time base {base!r} is not one of {', '.join(TIME_BASES)}")


def to_presentations(
    tau: float, base: TimeBase, *, rate: float | None = None, spacing: float | None = None
) -> float:
    """A time constant stated in ``base`` units, in presentations."""
    return tau * presentations_per_unit(base, rate=rate, spacing=spacing)


def from_presentations(
    tau: float, base: TimeBase, *, rate: float | None = None, spacing: float | None = None
) -> float:
    """A time constant in presentations, stated in ``base`` units."""
    return tau / presentations_per_unit(base, rate=rate, spacing=spacing)


def _positive(what: str, value: float | None, base: str) -> float:
    if value is None:
        raise ParameterError(f"time base {base!r} needs a {what}")
    if not (math.isfinite(value) and value > 0):
        raise ParameterError(f"{what} must be a positive number, got {value!r}")
    return float(value)
