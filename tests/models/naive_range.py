"""A slow, plain-Python reference of the range-aware readouts (docs/filter.md, "Range
readouts"), independent of habsom's code: lists of floats, explicit loops, no numpy.

Written from the specification: per input ``k`` the residual ``r_k = x_k - w_k`` of the scan
to its winner (before any update) splits into a nearer part ``max(r_k, 0)`` and a farther
part ``max(-r_k, 0)``, each divided by the input's scale ``s_k``; each side is summed in the
order ``k = 0, 1, ...`` and divided by ``N``; ``"range"`` takes the larger side; the novelty
is ``A / (1 + A)``, combined with the habituation for ``"range-combined"``. An automatic
scale keeps the last ``window`` rows of ``|r_k|`` and, when due, ``s_k = max(q_k, mean q)``
with ``q_k`` the nearest-rank quantile of input ``k``'s column.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

#: The readouts this reference covers.
RANGE_READOUTS = ("nearer", "farther", "range", "range-combined")


class NaiveRange:
    """One model's range readout and per-input scale (``scale``: ``"auto"`` or a number)."""

    def __init__(
        self,
        dim: int,
        novelty: str,
        scale: float | str,
        scale_quantile: float,
        scale_window: int,
        scale_refresh: int,
        y0: float,
        alpha: float,
    ) -> None:
        self.dim, self.novelty = dim, novelty
        self.auto = scale == "auto"
        self.s = [0.0 if self.auto else float(scale)] * dim
        self.ring = [[0.0] * dim for _ in range(scale_window)]
        self.count = 0
        self.q, self.refresh = scale_quantile, scale_refresh
        self.y0, self.floor = y0, y0 - 1.0 / alpha

    def read(self, x: Sequence[float], w: Sequence[float], y: float) -> float:
        """The novelty of scan ``x`` against its winner's weights ``w`` (efficacy ``y``)."""
        near = 0.0
        far = 0.0
        for xk, wk, sk in zip(x, w, self.s, strict=True):
            r = xk - wk
            if r > 0.0:
                near += r / sk if sk > 0.0 else math.inf
            elif r < 0.0:
                far += -r / sk if sk > 0.0 else math.inf
        if self.novelty == "nearer":
            a = near / self.dim
        elif self.novelty == "farther":
            a = far / self.dim
        else:
            a = max(near, far) / self.dim
        m = 1.0 if a == math.inf else a / (1.0 + a)
        if self.novelty != "range-combined":
            return m
        e = min(max((y - self.floor) / (self.y0 - self.floor), 0.0), 1.0)
        return 1.0 - (1.0 - m) * (1.0 - e)

    def record(self, x: Sequence[float], w: Sequence[float]) -> None:
        """A learning step's residuals, and the scales recomputed when due."""
        if not self.auto:
            return
        window = len(self.ring)
        self.ring[self.count % window] = [abs(xk - wk) for xk, wk in zip(x, w, strict=True)]
        self.count += 1
        n = self.count
        if n <= self.refresh or n % self.refresh == 0:
            m = min(n, window)
            k = min(max(math.ceil(self.q * m) - 1, 0), m - 1)
            qs = [sorted(self.ring[j][i] for j in range(m))[k] for i in range(self.dim)]
            total = 0.0
            for q in qs:
                total += q
            mean = total / self.dim
            self.s = [max(q, mean) for q in qs]
