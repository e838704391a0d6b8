"""A slow, plain-Python reference of the filter's specification, independent of habsom's code.

Written from the specification (docs/filter.md), not from the kernels: lists of floats, explicit
loops, no numpy in the arithmetic. Each operation of the equations is one IEEE-754 operation,
so each is correctly rounded: in particular eq. 1's square ``(w_i - v_i)^2`` is the product
``e * e`` (Python's ``e ** 2`` calls the C library's ``pow``, which is not always correctly
rounded: about one square in a thousand differs in its last bit).

:class:`Spec` holds the parameters, for this reference and for the vectorised one
(``tests/kernels/vector_reference.py``); :data:`PARAMS` are parameter sets that take every
branch of the specification, which the compiled filter is checked on against them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True, kw_only=True)
class Spec:
    """The filter's parameters, named as in docs/filter.md; the defaults are the paper's."""

    eta: float = 0.25
    eta_neighbour: float | None = None
    radius: int = 1
    alpha: float = 1.05
    y0: float = 1.0
    tau_winner: float = 3.33
    tau_neighbour: float = 14.33
    tau_recover: float = 100.0
    stimulus: str = "unit"

    @property
    def eta_nb(self) -> float:
        """The neighbours' learning rate (the winner's unless given)."""
        return self.eta if self.eta_neighbour is None else self.eta_neighbour


#: Parameter sets that take every branch of the specification (the paper's first).
PARAMS: list[dict[str, Any]] = [
    {},
    {"radius": 0},
    {"radius": 2, "eta": 0.6},
    {"eta_neighbour": 0.05},
    {"stimulus": "distance", "tau_winner": 30.0, "tau_neighbour": 60.0},
    {"alpha": 2.0, "y0": 0.7, "tau_winner": 2.5, "tau_neighbour": 9.0, "tau_recover": 40.0},
]


class NaiveFilter:
    """The filter on ``weights`` (rows x cols x dim nested lists), parameters as in :class:`Spec`."""

    def __init__(self, weights: Sequence[Sequence[Sequence[float]]], **params: Any) -> None:
        self.p = Spec(**params)
        self.rows = len(weights)
        self.cols = len(weights[0])
        self.w = [[list(map(float, u)) for u in row] for row in weights]
        self.y = [[self.p.y0] * self.cols for _ in range(self.rows)]

    def step(
        self, v: Sequence[float], learn: bool = True, forget: bool = True
    ) -> tuple[float, int]:
        p = self.p
        d = {}
        for r in range(self.rows):
            for c in range(self.cols):
                total = 0.0
                for wi, vi in zip(self.w[r][c], v, strict=True):
                    e = wi - vi
                    total += e * e
                d[r, c] = total
        best = min(d.values())
        cr, cc = next(k for k in sorted(d) if d[k] == best)  # lowest row-major index
        novelty = self.y[cr][cc]
        if learn:
            for r in range(self.rows):
                for c in range(self.cols):
                    inside = max(abs(r - cr), abs(c - cc)) <= p.radius
                    if inside:
                        s = d[r, c] if p.stimulus == "distance" else 1.0
                        tau = p.tau_winner if (r, c) == (cr, cc) else p.tau_neighbour
                        self.y[r][c] += (p.alpha * (p.y0 - self.y[r][c]) - s) / tau
                        eta = p.eta if (r, c) == (cr, cc) else p.eta_nb
                        self.w[r][c] = [
                            wi + eta * (vi - wi) for wi, vi in zip(self.w[r][c], v, strict=True)
                        ]
                    elif forget:
                        self.y[r][c] += (p.alpha * (p.y0 - self.y[r][c]) - 0.0) / p.tau_recover
        return novelty, cr * self.cols + cc
