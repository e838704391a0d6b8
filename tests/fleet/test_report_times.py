"""The fleet figure's axis: times only where every log's times can be one."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from habsom.fleet.report import _ordered


def test_times_that_wrap_step_back_stand_still_or_are_not_numbers_are_no_axis() -> None:
    t = np.arange(300, dtype=np.float64) / 10
    wrapped, back, still, nan = t - 0.45, t.copy(), np.zeros(300, dtype=np.float64), t.copy()
    wrapped[150:] += 2.0**32
    back[100:] -= 3.0
    nan[7] = np.nan
    calendar: NDArray[np.float64] = t + 1e9
    assert _ordered(t) and _ordered(calendar)  # a calendar clock is fine
    assert not any(_ordered(x) for x in (wrapped, back, still, nan))
