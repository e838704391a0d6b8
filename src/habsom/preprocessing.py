"""The paper's sonar preprocessing: threshold, normalise, invert.

Marsland et al. (2000): "The input vector to the novelty filter consisted of the 16 sonar
sensors, each normalised to be between 0 and 1, [...] thresholded at about 4 metres. The
readings were inverted so that inputs from sonar responses received from closer objects were
greater." For a range ``r`` (metres) and threshold ``r_max``::

    v = 1 - min(r, r_max) / r_max

so a touching object gives 1 and anything at or beyond ``r_max`` (or no echo) gives 0.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from habsom import defaults
from habsom.errors import InputError, ParameterError

__all__ = ["DEFAULT_MAX_RANGE", "ranges_to_inputs"]

#: The paper's threshold, "about 4 metres".
DEFAULT_MAX_RANGE = defaults.MAX_RANGE


def ranges_to_inputs(
    ranges: ArrayLike,
    max_range: float = DEFAULT_MAX_RANGE,
    *,
    nan: Literal["raise", "no-echo"] = "raise",
) -> NDArray[np.float64]:
    """Turn ranges in metres into the filter's inputs in ``[0, 1]``.

    Parameters
    ----------
    ranges : array_like of float
        Ranges in metres, any shape (one scan or a batch), read as ROS's REP 117 says:
        ``+inf`` means nothing in range (no echo) and maps to 0, ``-inf`` an object too
        close to measure and maps to 1 (as a range of 0 m).
    max_range : float, default=4.0
        Threshold in metres; readings at or beyond it give 0.
    nan : {"raise", "no-echo"}, default="raise"
        NaN is REP 117's "no valid reading": refused by default (in a plain array it is
        more often a bug), or read as no echo (0), as a sensor stream means it.

    Returns
    -------
    ndarray of float64, same shape as ``ranges``

    Raises
    ------
    InputError
        For non-numeric values, finite negative ranges, or NaN (unless ``nan="no-echo"``).
    ParameterError
        For a ``max_range`` that is not a positive finite number, or an unknown ``nan``.

    Examples
    --------
    >>> ranges_to_inputs([0.0, 1.0, 4.0, 6.5, float("inf"), -float("inf")]).tolist()
    [1.0, 0.75, 0.0, 0.0, 0.0, 1.0]
    >>> ranges_to_inputs([float("nan"), 2.0], nan="no-echo").tolist()
    [0.0, 0.5]
    """
    if nan not in ("raise", "no-echo"):
        raise ParameterError(f"nan={nan!r}: 'raise' or 'no-echo'")
    if not (isinstance(max_range, (int, float)) and math.isfinite(max_range) and max_range > 0):
        raise ParameterError(f"max_range={max_range!r} must be a positive finite number of metres")
    try:
        r = np.asarray(ranges, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"ranges must be numeric: {exc}") from None
    bad = np.isnan(r)
    if nan == "raise" and bad.any():
        raise InputError(
            f"ranges hold NaN at index {_first(bad)} (REP 117: no valid reading; "
            "nan='no-echo' reads it as no echo)"
        )
    with np.errstate(invalid="ignore"):
        negative = (r < 0) & (r != -np.inf)
    if negative.any():
        raise InputError(f"ranges must be >= 0 m; negative value at index {_first(negative)}")
    close = r == -np.inf
    if bad.any() or close.any():  # REP 117: -inf too close (0 m); NaN, allowed here, no echo
        r = np.where(close, 0.0, np.where(bad, np.inf, r))
    return np.asarray(1.0 - np.minimum(r, max_range) / max_range, dtype=np.float64)


def _first(mask: NDArray[np.bool_]) -> tuple[int, ...] | int:
    idx = tuple(int(i[0]) for i in np.nonzero(mask))
    return idx[0] if len(idx) == 1 else idx
