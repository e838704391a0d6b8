"""A slow, plain-Python reference of the filter's specification, independent of habsom's code.

Written from the specification (docs/filter.md), not from the kernels: lists of floats, explicit
loops, no numpy in the arithmetic.
"""

from __future__ import annotations

from collections.abc import Sequence


class NaiveFilter:
    def __init__(
        self,
        weights: Sequence[Sequence[Sequence[float]]],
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
        self.rows = len(weights)
        self.cols = len(weights[0])
        self.w = [[list(map(float, u)) for u in row] for row in weights]
        self.y = [[y0] * self.cols for _ in range(self.rows)]
        self.eta = eta
        self.eta_nb = eta if eta_neighbour is None else eta_neighbour
        self.radius = radius
        self.alpha = alpha
        self.y0 = y0
        self.tw, self.tn, self.tr = tau_winner, tau_neighbour, tau_recover
        self.stimulus = stimulus

    def step(
        self, v: Sequence[float], learn: bool = True, forget: bool = True
    ) -> tuple[float, int]:
        d = {}
        for r in range(self.rows):
            for c in range(self.cols):
                total = 0.0
                for wi, vi in zip(self.w[r][c], v, strict=True):
                    total += (wi - vi) ** 2
                d[r, c] = total
        best = min(d.values())
        cr, cc = next(k for k in sorted(d) if d[k] == best)  # lowest row-major index
        novelty = self.y[cr][cc]
        if learn:
            for r in range(self.rows):
                for c in range(self.cols):
                    inside = max(abs(r - cr), abs(c - cc)) <= self.radius
                    if inside:
                        s = d[r, c] if self.stimulus == "distance" else 1.0
                        tau = self.tw if (r, c) == (cr, cc) else self.tn
                        self.y[r][c] += (self.alpha * (self.y0 - self.y[r][c]) - s) / tau
                        eta = self.eta if (r, c) == (cr, cc) else self.eta_nb
                        self.w[r][c] = [
                            wi + eta * (vi - wi) for wi, vi in zip(self.w[r][c], v, strict=True)
                        ]
                    elif forget:
                        self.y[r][c] += (self.alpha * (self.y0 - self.y[r][c]) - 0.0) / self.tr
        return novelty, cr * self.cols + cc
