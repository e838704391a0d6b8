"""A model's random generator from the seed a user gives (every random choice takes one)."""

from __future__ import annotations

from typing import Any

import numpy as np

from habsom.errors import ParameterError

__all__ = ["generator"]


def generator(seed: int | np.integer[Any] | np.random.Generator | None) -> np.random.Generator:
    """``seed`` itself if it is a generator, else a new one seeded by it (``None``: fresh
    entropy).

    Raises
    ------
    ParameterError
        A seed that is not a whole number of 0 or more.
    """
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is not None and (
        isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0
    ):
        raise ParameterError(f"seed={seed!r} must be a whole number, 0 or more (or None)")
    return np.random.default_rng(seed)
