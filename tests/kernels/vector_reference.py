"""The filter's specification as plain NumPy, one step at a time: the same arithmetic as
``tests/naive.py``, vectorised across units.

Every number is produced by the same IEEE-754 operations, on the same operands, in the same
order as in ``tests/naive.py``: per unit the distance is ``0.0 + e_0^2 + e_1^2 + ...`` added
left to right (``np.cumsum`` along the inputs, whose last column is that sequential sum; the
leading ``0.0 +`` changes nothing because a square is never ``-0.0``), each ``e_i^2`` is the
correctly rounded product ``e_i * e_i``, the winner is the first minimum (``np.argmin``), and
the updates are the elementwise ``w + eta (v - w)`` and ``y + (alpha (y0 - y) - S) / tau``.
The one deliberate difference: ``tests/naive.py`` squares with Python's ``** 2``, which calls
the C library's ``pow``, and that is not always correctly rounded (here it differs from
``e * e`` in about one square in a thousand); this reference squares by multiplying, as the
kernels do. ``test_vector_reference.py`` checks it against ``tests/naive.py`` run with squares
as products, bit for bit.

No numba, no habsom code: an independent statement of the arithmetic.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray


class VectorReference:
    """The filter of ``tests/naive.py``: ``weights`` of shape (rows, cols, dim)."""

    def __init__(
        self,
        weights: NDArray[np.float64],
        *,
        eta: float = 0.25,
        eta_neighbour: float | None = None,
        radius: int = 1,
        alpha: float = 1.05,
        y0: float = 1.0,
        tau_winner: float = 3.33,
        tau_neighbour: float = 14.33,
        tau_recover: float = 100.0,
        stimulus: str = "unit",
    ) -> None:
        rows, cols, dim = weights.shape
        self.rows, self.cols, self.dim = rows, cols, dim
        self.w = np.array(weights, dtype=np.float64).reshape(rows * cols, dim)
        self.y = np.full(rows * cols, float(y0))
        self.eta = float(eta)
        self.eta_nb = float(eta if eta_neighbour is None else eta_neighbour)
        self.radius = int(radius)
        self.alpha, self.y0 = float(alpha), float(y0)
        self.tw, self.tn, self.tr = float(tau_winner), float(tau_neighbour), float(tau_recover)
        self.literal = stimulus == "distance"
        self.R, self.C = np.divmod(np.arange(rows * cols), cols)
        #: Steps so far whose smallest distance was shared by two or more units (exact ties).
        self.ties = 0

    @classmethod
    def like(cls, weights: NDArray[np.float64], params: dict[str, Any]) -> VectorReference:
        return cls(weights, **params)

    def distances(self, v: NDArray[np.float64]) -> NDArray[np.float64]:
        e = self.w - v
        return np.cumsum(e * e, axis=1)[:, -1]

    def step(
        self, v: NDArray[np.float64], learn: bool = True, forget: bool = True
    ) -> tuple[float, int]:
        d = self.distances(v)
        c = int(np.argmin(d))
        if np.count_nonzero(d == d[c]) > 1:
            self.ties += 1
        novelty = float(self.y[c])
        if learn:
            cr, cc = divmod(c, self.cols)
            inside = (np.abs(self.R - cr) <= self.radius) & (np.abs(self.C - cc) <= self.radius)
            eta = np.where(np.arange(self.y.size) == c, self.eta, self.eta_nb)[inside, None]
            wn = self.w[inside]
            self.w[inside] = wn + eta * (v - wn)
            s = np.where(inside, d if self.literal else 1.0, 0.0)
            tau = np.where(inside, self.tn, self.tr)
            tau[c] = self.tw
            new = self.y + (self.alpha * (self.y0 - self.y) - s) / tau
            self.y = np.where(inside | forget, new, self.y)
        return novelty, c

    def run(
        self, X: NDArray[np.float64], learn: bool = True, forget: bool = True
    ) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
        """:meth:`step` over every row: novelty and winners."""
        nov = np.empty(len(X))
        win = np.empty(len(X), dtype=np.int64)
        for t in range(len(X)):
            nov[t], win[t] = self.step(X[t], learn, forget)
        return nov, win

    @property
    def weights(self) -> NDArray[np.float64]:
        return self.w.reshape(self.rows, self.cols, self.dim)

    @property
    def efficacy(self) -> NDArray[np.float64]:
        return self.y.reshape(self.rows, self.cols)
