"""Input streams for the exactness checks: uniform noise, piecewise-constant, real sonar."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

#: The UCI wall-following robot's 24-sonar log shipped with the repository.
UCI_24 = (
    Path(__file__).resolve().parents[2] / "data" / "uci-wall-following" / "sensor_readings_24.data"
)


def uniform(n: int, dim: int, seed: int) -> NDArray[np.float64]:
    """Independent uniform inputs in ``[0, 1)``."""
    return np.random.default_rng(seed).random((n, dim))


def piecewise(n: int, dim: int, seed: int) -> NDArray[np.float64]:
    """Runs of 20-400 identical scans on a coarse grid of levels, one run in four noisy.

    Repeating an input drives the winner and its neighbours onto it exactly (``w + eta
    (v - w)`` reaches ``v`` in floating point), so later presentations find several units at
    distance exactly 0: exact ties, which must go to the lowest index.
    """
    rng = np.random.default_rng(seed)
    levels = np.linspace(0.0, 1.0, 5)
    out = np.empty((n, dim))
    t = 0
    while t < n:
        length = min(int(rng.integers(20, 401)), n - t)
        run = np.broadcast_to(levels[rng.integers(0, 5, dim)], (length, dim))
        if rng.random() < 0.25:
            run = run + 0.01 * rng.standard_normal((length, dim))
        out[t : t + length] = run
        t += length
    return out


def uci(n: int, dim: int = 16) -> NDArray[np.float64]:
    """The UCI robot's four laps as filter inputs (4 m threshold), repeated to ``n`` scans.

    ``dim=16``: resampled by angle onto 16 sonars (the paper's ring); ``dim=24``: as recorded.
    """
    from habsom.io import read_log
    from habsom.io.prepare import to_inputs

    X = to_inputs(read_log(UCI_24, "uci"), max_range=4.0, ring=dim)
    reps = -(-n // len(X))
    return np.ascontiguousarray(np.tile(X, (reps, 1))[:n])


STREAMS = {"uniform": uniform, "piecewise": piecewise}
