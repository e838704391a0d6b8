"""What the models' flat state shares: a count kept in the integer array the kernels see, and
the check of one scan on the way to a step kernel.

Each model keeps its state in flat arrays that its named arrays view (so that a kernel call
unboxes a few arrays); a model's ``_ibuf`` is its integer array.
"""

from __future__ import annotations

from typing import Any, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from habsom.core.inputs import as_float
from habsom.errors import InputError

__all__ = ["Count", "scan"]


class Count:
    """An integer attribute stored at ``_ibuf[index]``, where a kernel may count it too."""

    def __init__(self, index: int, doc: str) -> None:
        self.index = index
        self.__doc__ = doc

    @overload
    def __get__(self, obj: None, owner: type | None = None) -> Count: ...
    @overload
    def __get__(self, obj: object, owner: type | None = None) -> int: ...
    def __get__(self, obj: Any, owner: type | None = None) -> Count | int:
        return self if obj is None else int(obj._ibuf[self.index])

    def __set__(self, obj: Any, n: int) -> None:
        obj._ibuf[self.index] = n


def scan(x: ArrayLike, shape: tuple[int]) -> NDArray[np.float64]:
    """``x`` as a float64 array of ``shape`` (any strides), or an :class:`InputError`."""
    v = as_float(x, "scan")
    if v.shape != shape:
        raise InputError(f"scan must have shape ({shape[0]},), got {v.shape}")
    return v
