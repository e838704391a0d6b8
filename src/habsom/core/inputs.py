"""The values every model accepts: finite numbers within :data:`INPUT_LIMIT`.

Both models refuse the same inputs with the same messages, so the checks live here once.

>>> as_array([[1.0, 2.0]], "batch", ndim=2).dtype
dtype('float64')
>>> bad_values_message(np.array([0.0, np.nan]), "scan")
'scan holds NaN or infinite values at [1]'
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from habsom.errors import InputError

__all__ = ["INPUT_LIMIT", "as_array", "as_float", "bad_values_message"]

#: Largest magnitude of an input value or weight. Weights stay within the range of the
#: inputs and the initial weights (eq. 2 is a convex combination; the GWR's moves are too),
#: so with every value within +-1e150 the squared distances stay finite for any map of fewer
#: than 4e7 inputs; larger values are refused rather than left to overflow to inf/NaN.
INPUT_LIMIT = 1e150


def as_float(x: ArrayLike, what: str) -> NDArray[np.float64]:
    """``x`` as a float64 array, refusing what is not plain real numbers."""
    if isinstance(x, np.ma.MaskedArray):
        if np.ma.getmaskarray(x).any():
            raise InputError(
                f"{what} is a masked array with masked values: fill or drop them first"
            )
        x = x.data
    try:
        a = np.asarray(x)
        kind = a.dtype.kind
        if kind == "c":
            raise InputError(f"{what} holds complex numbers; real values are needed")
        if kind in "mM":
            raise InputError(f"{what} holds dates or durations ({a.dtype}), not numbers")
        if kind in "USV":
            raise InputError(f"{what} must be numeric, got {a.dtype} values")
        return a.astype(np.float64, copy=False)
    except (TypeError, ValueError, OverflowError) as exc:
        if isinstance(exc, InputError):
            raise
        raise InputError(f"{what} must be numeric: {exc}") from None


def bad_values_message(a: NDArray[np.float64], what: str) -> str:
    """Name the first entry that is NaN, infinite or beyond the limit."""
    nonfinite = ~np.isfinite(a)
    if nonfinite.any():
        if a.ndim == 1:
            return f"{what} holds NaN or infinite values at {np.flatnonzero(nonfinite).tolist()}"
        where = tuple(np.argwhere(nonfinite)[0].tolist())
        return f"{what} holds NaN or infinite values (first at index {where})"
    big = np.abs(a) > INPUT_LIMIT
    if a.ndim == 1:
        at = f"at {np.flatnonzero(big).tolist()}"
    else:
        where = tuple(np.argwhere(big)[0].tolist())
        at = f"(first at index {where}, {a[where]:g})"
    return (
        f"{what} holds values beyond +-{INPUT_LIMIT:g} {at}: the squared distances would "
        "overflow; rescale the inputs"
    )


def as_array(x: ArrayLike, what: str, *, ndim: int) -> NDArray[np.float64]:
    a = as_float(x, what)
    if a.ndim != ndim:
        raise InputError(f"{what} must be {ndim}-d, got {a.ndim}-d array of shape {a.shape}")
    return np.ascontiguousarray(a)
